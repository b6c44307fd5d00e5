"""A quasi-steady flat-plate aero model, as an example of an mjflap plugin.

Each blade element's force is normal to the plate (along x_w) and opposes the normal velocity of
its leading edge; its size is

    dF = C_N(alpha) rho/2 |V|^2 c dr,   C_N(alpha) = cn_max sin(alpha),

with alpha the geometric angle of attack of the element (``alpha = atan2(|Vx|, |Vz|)``, mjflap's
blade-element frame, docs/conventions.md), acting at ``x_cp`` of the chord behind the leading edge.
``cn_max`` = 3.4 approximates the normal force of Dickinson, Lehmann & Sane's (Science 284, 1999)
translational fits, C_N = C_L cos(alpha) + C_D sin(alpha): 3.46 at 90 deg and 2.47 at 45 deg against
3.4 and 2.40 here. No rotational or added-mass term: that is the point of the example, a model of
one's own, not a better one.

Use it as ``--physics flat-plate`` or ``--physics flat-plate:cn_max=3.0,x_cp=0.3`` once this package is
installed (``pip install ./examples/flat-plate-plugin``), in every command and every sweep worker.
"""
import math

import numba
import numpy as np

from mjflap.aero import AeroModel, ModelOption
from mjflap.aero.blade import add_strip_load, clear, normal_direction

__all__ = ["FlatPlateModel", "flat_plate_kernel"]


@numba.njit(cache=True)
def flat_plate_kernel(state, r, c, dr, rho, coeffs, out):
    """mjflap's kernel contract (mjflap.aero.base): state (7,), strips r, c, dr (N,) m, rho kg/m^3,
    coeffs (cn_max, x_cp), out (6,) N and N m about B, wing frame."""
    theta_r, dthf = state[0], state[1]
    cn_max, x_cp = coeffs[0], coeffs[1]
    ct, st = math.cos(theta_r), math.sin(theta_r)
    clear(out)
    for i in range(r.shape[0]):
        vx = -r[i] * dthf * ct
        vz = -r[i] * dthf * st
        alpha = math.atan2(abs(vx), abs(vz))
        fx = normal_direction(vx) * cn_max * math.sin(alpha) * 0.5 * rho * (vx * vx + vz * vz) * c[i] * dr[i]
        add_strip_load(out, r[i], x_cp * c[i], fx, 0.0)


class FlatPlateModel(AeroModel):
    """The flat plate: C_N = cn_max sin(alpha) at x_cp of the chord (module docstring)."""

    source = ("example plugin (mjflap-flat-plate): C_N = 3.4 sin(alpha), approximating Dickinson, Lehmann & Sane, "
              "Science 284 (1999)")
    coefficient_names = ("cn_max", "x_cp")
    options = (
        ModelOption("cn_max", float, 3.4, 0.0, 10.0, doc="normal-force coefficient at alpha = 90 deg"),
        ModelOption("x_cp", float, 0.25, 0.0, 1.0, unit="chords", doc="centre of pressure behind the leading edge"),
    )
    notes = "Normal force only, no rotational or added-mass term."

    def __init__(self, cn_max: float = 3.4, x_cp: float = 0.25):
        self.name = "flat-plate"
        self.cn_max, self.x_cp = float(cn_max), float(x_cp)

    def coefficients(self) -> np.ndarray:
        return np.array([self.cn_max, self.x_cp])

    @staticmethod
    def kernel():
        return flat_plate_kernel
