"""Blade-element model after Dickinson, Lehmann & Sane (1999) and Sane & Dickinson (2002).

Per strip, with the wing's velocity V at the leading edge (aero.blade), U = |V| and the angle of
attack alpha = atan2(|Vx|, |Vz|) in [0, pi/2]:
- translational lift and drag, perpendicular and parallel to the inflow (not normal-only):
  C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)
  (alpha in degrees; Dickinson et al. 1999, Fig. 3), dL = C_L q, dD = C_D q, q = rho/2 U^2 c dr;
  drag opposes V, lift is perpendicular to V on the side of the wing's normal force;
- rotational circulation (Sane & Dickinson 2002, Eq. 3): dF_rot = C_rot rho U c^2 dr dalpha/dt
  along the normal, C_rot = pi (3/4 - x_0) with the rotation axis at the leading edge (x_0 = 0),
  dalpha/dt the pitch-up rate (a pitch-up during translation adds normal force);
- added mass (Sane & Dickinson 2002, Eq. 5, 2-D flat plate): -m_a d(Vx)/dt of the quarter-chord
  point, m_a = rho pi c^2 dr / 4, acting at mid-chord;
- chordwise centre of pressure of the translational and rotational forces, from whichever edge
  leads into the flow: x_cp / c = 0.05 + 0.82 alpha / pi. Sane & Dickinson give no formula; this
  is the fit Whitney & Wood (2010) later made to the same Dickinson et al. (1999) robofly data.
  With the trailing edge leading (Vz < 0, e.g. around the flips) the rotation axis lies a chord
  behind the leading edge of the flow, x_0 = 1, so C_rot = pi (3/4 - 1).
Properties of the published fits kept as they are: C_L(90 deg) = 0.10, not 0, so the lift flips
direction as the inflow passes broadside (a step in F_z of C_L(90) / C_D(90) = 0.10 / 3.46 of F_x once
per reversal); and the rotational term can exceed the translational force during a fast pitch-down, so
the model can momentarily put power into the wing.
On a free body (aero.base, kernel API 2) each strip's leading-edge velocity also carries the body's
u + w x (0, r, 0): Vx += u_x - w_z r, Vz += u_z + w_x r, so alpha and the force directions differ
from strip to strip, and the pitch-up rate is the wing's whole rate about its span, dtheta_r + w_y;
the added mass keeps the hinges' accelerations (the state carries no body acceleration). A fixed
rig (all six body fields 0) takes the path that shares one direction over the span.
Moments about B follow aero.blade. The added-mass term uses the accelerations of the state; in
the step loop they are the previous step's (rig.py).
"""
import math

import numba
import numpy as np

from .base import AeroModel
from .blade import add_strip_load, added_mass_normal_force, clear, normal_direction, on_moving_body, pitch_up_rate

CL_OFFSET = math.radians(7.20)
CD_OFFSET = math.radians(9.82)


@numba.njit(cache=True)
def sane_dickinson_cl(alpha):
    """Dickinson et al. (1999) lift coefficient; alpha in rad (the fit's 2.13 multiplies the
    angle itself, so it carries over from degrees unchanged)."""
    return 0.225 + 1.58 * math.sin(2.13 * alpha - CL_OFFSET)


@numba.njit(cache=True)
def sane_dickinson_cd(alpha):
    """Dickinson et al. (1999) drag coefficient; alpha in rad."""
    return 1.92 - 1.55 * math.cos(2.04 * alpha - CD_OFFSET)


@numba.njit(cache=True)
def _strip_translation(vx, vz, c_rot, rho, alpha_rate):
    """(dir_x, dir_z, x_cp / c, rotational factor) of one strip whose leading edge moves at (vx, 0, vz)
    m/s relative to the air: force per q = dir (N per N of rho/2 U^2 c dr), and the rotational
    force n C_rot rho U dalpha/dt per c^2 dr."""
    e = math.sqrt(vx * vx + vz * vz)
    alpha = math.atan2(abs(vx), abs(vz))
    cl, cd = sane_dickinson_cl(alpha), sane_dickinson_cd(alpha)
    n = normal_direction(vx)
    # lift direction: perpendicular to V in the x-z plane, on the normal force's side
    s = 0.0 if vz == 0.0 else (1.0 if n * vz > 0.0 else -1.0)
    x_cp_frac = 0.05 + 0.82 * alpha / math.pi
    c_rot_here = c_rot
    if vz < 0.0:
        # Trailing edge first: the centre of pressure is measured from the edge that leads,
        # and the rotation axis (our leading edge) sits a whole chord behind it (x0 = 1).
        x_cp_frac = 1.0 - x_cp_frac
        c_rot_here = c_rot - math.pi
    return (cl * s * vz / e - cd * vx / e, -cl * s * vx / e - cd * vz / e, x_cp_frac,
            n * c_rot_here * rho * e * alpha_rate)


@numba.njit(cache=True)
def _free_body(state, r, c, dr, rho, coeffs, out):
    """The kernel on a moving body: each strip's own inflow (module docstring)."""
    theta_r, dthf, dthr, ddthf, ddthr = state[0], state[1], state[2], state[3], state[4]
    ux, uz, wx, wy, wz = state[7], state[9], state[10], state[11], state[12]
    c_rot, xi_am = coeffs[0], coeffs[1]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    alpha_rate = pitch_up_rate(theta_r, dthr + wy)
    clear(out)
    for i in range(r.shape[0]):
        vx = -r[i] * dthf * ct + ux - wz * r[i]
        vz = -r[i] * dthf * st + uz + wx * r[i]
        if vx * vx + vz * vz > 0.0:
            dir_x, dir_z, x_cp_frac, rot = _strip_translation(vx, vz, c_rot, rho, alpha_rate)
            q = 0.5 * rho * (vx * vx + vz * vz) * c[i] * dr[i]
            add_strip_load(out, r[i], x_cp_frac * c[i], q * dir_x + rot * c[i] * c[i] * dr[i], q * dir_z)
        fam = added_mass_normal_force(rho, r[i], c[i], dr[i], ct, st, dthf, dthr, ddthf, ddthr, xi_am)
        add_strip_load(out, r[i], 0.5 * c[i], fam, 0.0)


@numba.njit(cache=True)
def sane_dickinson_kernel(state, r, c, dr, rho, coeffs, out):
    if on_moving_body(state):
        _free_body(state, r, c, dr, rho, coeffs, out)
        return
    theta_r, dthf, dthr, ddthf, ddthr = state[0], state[1], state[2], state[3], state[4]
    c_rot, xi_am = coeffs[0], coeffs[1]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    alpha_rate = pitch_up_rate(theta_r, dthr)
    clear(out)
    # The leading-edge velocity is r times one direction, so alpha, the coefficients and the
    # force directions are the same on every strip; only the magnitudes scale with r.
    ex, ez = -dthf * ct, -dthf * st          # V / r
    e = math.sqrt(ex * ex + ez * ez)
    moving = e > 0.0
    if moving:
        dir_x, dir_z, x_cp_frac, rot = _strip_translation(ex, ez, c_rot, rho, alpha_rate)
    for i in range(r.shape[0]):
        if moving:
            q = 0.5 * rho * (r[i] * e) ** 2 * c[i] * dr[i]
            fx = q * dir_x + rot * r[i] * c[i] * c[i] * dr[i]
            add_strip_load(out, r[i], x_cp_frac * c[i], fx, q * dir_z)
        fam = added_mass_normal_force(rho, r[i], c[i], dr[i], ct, st, dthf, dthr, ddthf, ddthr, xi_am)
        add_strip_load(out, r[i], 0.5 * c[i], fam, 0.0)


class SaneDickinsonModel(AeroModel):
    """Dickinson et al. (1999) force coefficients with Sane & Dickinson (2002) rotational
    circulation and added mass (module docstring).

    Args:
        c_rot: rotational-circulation coefficient (pi (3/4 - x_0), x_0 = 0: 3 pi / 4).
        xi_added_mass: chord fraction whose normal acceleration drives the added mass (1/4).
    """

    kernel_api = 2                   # reads the body's motion (free flight)
    name = "sane-dickinson"
    source = ("Dickinson, Lehmann & Sane, Science 284 (1999): C_L = 0.225 + 1.58 sin(2.13 a - 7.20), "
              "C_D = 1.92 - 1.55 cos(2.04 a - 9.82) (a in deg); Sane & Dickinson, J. Exp. Biol. 205 (2002): "
              "rotational circulation C_rot = pi (3/4 - x0), added mass of a 2-D plate")
    notes = ("Lift and drag perpendicular/parallel to each strip's inflow at the leading edge; rotation axis at "
             "the leading edge (x0 = 0); centre of pressure 0.05 + 0.82 alpha/pi of the chord (Whitney & Wood's "
             "fit to the same robofly data); added mass from the quarter-chord normal acceleration, at mid-chord.")
    coefficient_names = ("C_rot", "xi_added_mass")

    def __init__(self, c_rot=0.75 * math.pi, xi_added_mass=0.25):
        self.c_rot = float(c_rot)
        self.xi_added_mass = float(xi_added_mass)

    def coefficients(self):
        return np.array([self.c_rot, self.xi_added_mass])

    @staticmethod
    def kernel():
        return sane_dickinson_kernel
