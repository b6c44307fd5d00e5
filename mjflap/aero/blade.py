"""Blade-element pieces shared by the literature models (numba, scalar, per strip).

Frame and signs (docs/conventions.md): the strip at span r is the chord from the leading edge
(the rotation axis y_w) towards -z_w; x_w is the wing normal. The wing's velocity at the leading
edge of the strip is V = omega x r y_w, i.e. Vx = -r dtheta_f cos theta_r, Vz = -r dtheta_f
sin theta_r (the rotation about the leading edge adds nothing there). A force (Fx, 0, Fz) acting
on the strip at chord position x behind the leading edge has the moment about B

    M = (0, r, -x) x (Fx, 0, Fz) = (r Fz, -x Fx, -r Fx).
"""
import math

import numba


@numba.njit(cache=True)
def add_strip_load(out, r, x, fx, fz):
    """Accumulate a strip load (N) acting at span r and chord position x (m) into ``out``."""
    out[0] += fx
    out[2] += fz
    out[3] += r * fz
    out[4] -= x * fx
    out[5] -= r * fx


@numba.njit(cache=True)
def on_moving_body(state) -> bool:
    """Whether ``state`` (KERNEL_API 2) carries any body motion: the six fields after ``t`` (the wing
    base's velocity and the body's angular velocity); all zero on a fixed rig."""
    for k in range(7, 13):
        if state[k] != 0.0:
            return True
    return False


@numba.njit(cache=True)
def clear(out):
    for i in range(6):
        out[i] = 0.0


@numba.njit(cache=True)
def normal_direction(vx):
    """+-1: the normal force opposes the wing's normal velocity."""
    return -1.0 if vx > 0.0 else (1.0 if vx < 0.0 else 0.0)


@numba.njit(cache=True)
def pitch_up_rate(theta_r, dtheta_r):
    """rad/s, d(alpha)/dt from the wing's own rotation: alpha = pi/2 - |theta_r| for |theta_r| <= pi/2."""
    return -dtheta_r if theta_r > 0.0 else (dtheta_r if theta_r < 0.0 else -abs(dtheta_r))


@numba.njit(cache=True)
def added_mass_normal_force(rho, r, c, dr, ct, st, dthf, dthr, ddthf, ddthr, xi):
    """N along x_w: -m_a d(Vx)/dt of the chord point xi c behind the leading edge, with the
    two-dimensional flat-plate added mass m_a = rho pi c^2 / 4 dr (Sane & Dickinson 2002, Eq. 5;
    Whitney & Wood 2010). Vx(xi) = -(xi c dtheta_r + r dtheta_f cos theta_r); ct, st are
    cos and sin of theta_r. Zero at constant rates and angles; odd in the accelerations."""
    ma = rho * math.pi * c * c * 0.25 * dr
    dvx = -(xi * c * ddthr + r * ddthf * ct - r * dthf * dthr * st)
    return -ma * dvx
