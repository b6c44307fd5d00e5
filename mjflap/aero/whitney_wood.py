"""The quasi-steady model of Whitney & Wood (2010), "Aeromechanics of passive rotation in
flapping flight", J. Fluid Mech. 660.

Per strip, with the leading-edge velocity V of aero.blade, U = |V| and alpha = atan2(|Vx|, |Vz|):
- translational force normal to the wing (W&W's assumption that the resultant of lift and drag is
  normal to the plate): |dF| = rho/2 U^2 c dr sqrt(C_L^2 + C_D^2), C_L = 1.8 sin 2 alpha,
  C_D = 1.9 - 1.5 cos 2 alpha, at the centre of pressure x_cp / c = 0.82 |alpha| / pi + 0.05
  from whichever edge leads into the flow;
- rotational damping of the pitching plate: normal drag on each chord element of the velocity
  x dtheta_r, dF_rd = (1/6) C_rd rho dtheta_r |dtheta_r| c^3 dr, moment about the leading edge
  (1/8) C_rd rho dtheta_r |dtheta_r| c^4 dr, opposing the rotation;
- added mass: -m_a d(Vx)/dt of the mid-chord point, m_a = rho pi c^2 dr / 4, at mid-chord.

On a free body (aero.base, kernel API 2) each strip's leading-edge velocity also carries the body's
u + w x (0, r, 0): Vx += u_x - w_z r, Vz += u_z + w_x r (alpha then differs from strip to strip), and
the rotational damping acts on the wing's whole rate about its span, dtheta_r + w_y; the added mass
keeps the hinges' accelerations (the state carries no body acceleration). A fixed rig (all six body
fields 0) takes the path that shares one direction over the span.

Constant chosen where implementations differ: W&W write the rotational damping as C_rd times
an integral whose normalisation varies (some codes use 1/2 C_rd on the mid-chord velocity, some
fold the 1/6 into C_rd). Here C_rd multiplies the local dynamic pressure rho/2 (x dtheta_r)^2 of
each chord element, and C_rd = C_D(90 deg) = 3.4, the broadside drag of the same fit, so a plate
pitching in still air sees the drag coefficient it would see translating broadside.
"""
import math

import numba
import numpy as np

from .base import AeroModel
from .blade import add_strip_load, added_mass_normal_force, clear, normal_direction, on_moving_body


@numba.njit(cache=True)
def _translational(vx, vz, rho):
    """(normal force per c dr, N/m^2; x_cp / c) of a strip whose leading edge moves at (vx, 0, vz) m/s."""
    e2 = vx * vx + vz * vz
    alpha = math.atan2(abs(vx), abs(vz))
    cl, cd = 1.8 * math.sin(2.0 * alpha), 1.9 - 1.5 * math.cos(2.0 * alpha)
    x_cp_frac = 0.82 * alpha / math.pi + 0.05
    if vz < 0.0:
        x_cp_frac = 1.0 - x_cp_frac      # trailing edge first: measured from the edge that leads
    return normal_direction(vx) * 0.5 * rho * e2 * math.sqrt(cl * cl + cd * cd), x_cp_frac


@numba.njit(cache=True)
def _rotational_damping(out, r, c, dr, rho, rate, c_rd):
    """Add one strip's rotational damping: pressure c_rd rho rate |rate| x^2 along the chord (x from
    the leading edge), for a pitch rate ``rate`` rad/s; wing frame, moment about B."""
    k = c_rd * rho * rate * abs(rate) * dr
    f_rd = k * c ** 3 / 6.0
    out[0] += f_rd
    out[4] -= k * c ** 4 / 8.0
    out[5] -= r * f_rd


@numba.njit(cache=True)
def _free_body(state, r, c, dr, rho, coeffs, out):
    """The kernel on a moving body: each strip's own inflow (module docstring)."""
    theta_r, dthf, dthr, ddthf, ddthr = state[0], state[1], state[2], state[3], state[4]
    ux, uz, wx, wy, wz = state[7], state[9], state[10], state[11], state[12]
    c_rd, xi_am = coeffs[0], coeffs[1]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    pitch = dthr + wy
    clear(out)
    for i in range(r.shape[0]):
        vx = -r[i] * dthf * ct + ux - wz * r[i]
        vz = -r[i] * dthf * st + uz + wx * r[i]
        if vx * vx + vz * vz > 0.0:
            k_tr, x_cp_frac = _translational(vx, vz, rho)
            add_strip_load(out, r[i], x_cp_frac * c[i], k_tr * c[i] * dr[i], 0.0)
        if pitch != 0.0:
            _rotational_damping(out, r[i], c[i], dr[i], rho, pitch, c_rd)
        fam = added_mass_normal_force(rho, r[i], c[i], dr[i], ct, st, dthf, dthr, ddthf, ddthr, xi_am)
        add_strip_load(out, r[i], 0.5 * c[i], fam, 0.0)


@numba.njit(cache=True)
def whitney_wood_kernel(state, r, c, dr, rho, coeffs, out):
    if on_moving_body(state):
        _free_body(state, r, c, dr, rho, coeffs, out)
        return
    theta_r, dthf, dthr, ddthf, ddthr = state[0], state[1], state[2], state[3], state[4]
    c_rd, xi_am = coeffs[0], coeffs[1]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    clear(out)
    # alpha and the coefficient are the same on every strip (the velocity is r times one vector)
    ex, ez = -dthf * ct, -dthf * st
    e2 = ex * ex + ez * ez
    k_tr, x_cp_frac = 0.0, 0.5
    if e2 > 0.0:
        k_tr, x_cp_frac = _translational(ex, ez, rho)
    for i in range(r.shape[0]):
        if e2 > 0.0:
            add_strip_load(out, r[i], x_cp_frac * c[i], k_tr * r[i] * r[i] * c[i] * dr[i], 0.0)
        if dthr != 0.0:
            _rotational_damping(out, r[i], c[i], dr[i], rho, dthr, c_rd)
        fam = added_mass_normal_force(rho, r[i], c[i], dr[i], ct, st, dthf, dthr, ddthf, ddthr, xi_am)
        add_strip_load(out, r[i], 0.5 * c[i], fam, 0.0)


class WhitneyWoodModel(AeroModel):
    """Whitney & Wood (2010) quasi-steady model (module docstring).

    Args:
        c_rd: rotational damping coefficient (C_D(90 deg) = 3.4).
        xi_added_mass: chord fraction whose normal acceleration drives the added mass (1/2).
    """

    kernel_api = 2                   # reads the body's motion (free flight)
    name = "whitney-wood"
    source = ("Whitney & Wood, J. Fluid Mech. 660 (2010): C_L = 1.8 sin 2a, C_D = 1.9 - 1.5 cos 2a, "
              "x_cp/c = 0.82 |a|/pi + 0.05, rotational damping, added mass")
    notes = ("Translational force normal to the wing with |C| = sqrt(C_L^2 + C_D^2); rotational damping "
             "normalised on each chord element's dynamic pressure with C_rd = C_D(90 deg) = 3.4 (implementations "
             "differ); added mass from the mid-chord normal acceleration.")
    coefficient_names = ("C_rd", "xi_added_mass")

    def __init__(self, c_rd=3.4, xi_added_mass=0.5):
        self.c_rd = float(c_rd)
        self.xi_added_mass = float(xi_added_mass)

    def coefficients(self):
        return np.array([self.c_rd, self.xi_added_mass])

    @staticmethod
    def kernel():
        return whitney_wood_kernel
