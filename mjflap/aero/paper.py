"""The paper's blade-element model (Eqs. 3-7, 9) and its truncated form C1 F1.

Each strip's normal force acts along x_w and opposes the normal velocity of the point p1 at
C2 c behind the leading edge (docs/conventions.md, "Blade elements"):

    Vx = -(C2 c dtheta_r + r dtheta_f cos theta_r),  Vz = -r dtheta_f sin theta_r
    alpha_i = atan2(|Vx|, |Vz|),  C1(alpha) = (dC1/dalpha) alpha
    dF = -sign(Vx) C1(alpha_i) rho/2 (Vx^2 + Vz^2) c dr            (along x_w)
    M = sum (r y_w - C_my c z_w) x dF x_w = (0, -C_my sum c dF, -sum r dF)

On a free body (aero.base, kernel API 2) the body's motion adds u + w x p1 to the velocity of
p1 = (0, r, -C2 c): Vx += u_x - w_y C2 c - w_z r, Vz += u_z + w_x r (the spanwise part is left out,
as every blade element does); on a fixed rig it adds exactly 0.

Coefficients from Sec. III.C: dC1/dalpha = 6/pi per rad, C2 = 0.65, C_my = 0.5. The truncated
model sets C2 = 0: then |V|^2 = r^2 dtheta_f^2, alpha_i is the geometric angle of attack on
every strip and F_x = C1 F1 exactly (F2 of Eq. 7 vanishes).
"""
import math

import numba
import numpy as np

from .base import AeroModel


@numba.njit(cache=True)
def paper_kernel(state, r, c, dr, rho, coeffs, out):
    theta_r, dthf, dthr = state[0], state[1], state[2]
    dc1, c2, cmy = coeffs[0], coeffs[1], coeffs[2]
    ux, uz, wx, wy, wz = state[7], state[9], state[10], state[11], state[12]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    fx = 0.0
    my = 0.0
    mz = 0.0
    for i in range(r.shape[0]):
        # the body's part is added last: x + 0.0 is x, so a fixed rig's numbers stay bit for bit
        vx = -(c2 * c[i] * dthr + r[i] * dthf * ct) + (ux - wy * c2 * c[i] - wz * r[i])
        vz = -r[i] * dthf * st + (uz + wx * r[i])
        alpha = math.atan2(abs(vx), abs(vz))
        mag = dc1 * alpha * 0.5 * rho * (vx * vx + vz * vz) * c[i] * dr[i]
        df = -mag if vx > 0.0 else (mag if vx < 0.0 else 0.0)
        fx += df
        my -= cmy * c[i] * df
        mz -= r[i] * df
    out[0] = fx
    out[1] = 0.0
    out[2] = 0.0
    out[3] = 0.0
    out[4] = my
    out[5] = mz


class PaperModel(AeroModel):
    """Blade-element normal-force model of the paper, Eqs. 3-7 and 9.

    Args:
        dc1_dalpha: dC1/dalpha, per rad (paper: 6/pi).
        c2: C2, chord fraction of the velocity point p1 (paper: 0.65).
        c_my: C_my, chord fraction of the force point p2 (paper: 0.5).
        truncated: drop the rotational term (C2 = 0, i.e. F_x = C1 F1).
    """

    kernel_api = 2                   # reads the body's motion (free flight)
    source = ("Sec. II.B.2 and III.C of 'Optimal Hovering Kinematics of Flapping Wings for Micro Air "
              "Vehicles': Eqs. 3-7, 9; dC1/dalpha = 6/pi, C2 = 0.65, C_my = 0.5")
    coefficient_names = ("dC1_dalpha", "C2", "C_my")

    def __init__(self, dc1_dalpha=6.0 / math.pi, c2=0.65, c_my=0.5, truncated=False):
        self.dc1_dalpha = float(dc1_dalpha)
        self.c2 = 0.0 if truncated else float(c2)
        self.c_my = float(c_my)
        self.truncated = bool(truncated)
        self.name = "paper-truncated" if truncated else "paper"
        self.notes = ("Truncated form: C2 = 0, so F_x = C1 F1 (no rotational term)." if truncated else
                      "Normal force only, at C_my of the chord; the velocity point p1 at C2 of the chord carries "
                      "the rotational term F2.")

    def coefficients(self):
        return np.array([self.dc1_dalpha, self.c2, self.c_my])

    @staticmethod
    def kernel():
        return paper_kernel
