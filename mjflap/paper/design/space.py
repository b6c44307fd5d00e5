"""The design search's space: which thorax parameters are searched, within which bounds, and the
scaled variable CMA-ES moves on.

Inputs: ThoraxParams field names and values in their ThoraxParams units (``parse_fix`` also takes
``NAME=VALUE`` strings). Outputs: ``SEARCH_SPACE`` ({name: Bound}), and ``encode``/``decode``
between a parameter's value and its scaled variable z in [0, 1] (logarithmic for the strictly
positive parameters, linear for the angles and J_yz). ``decode`` clips z into [0, 1], so every
decoded value lies within its bounds.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from mjflap.errors import InputError
from mjflap.thorax.params import ThoraxParams


@dataclass(frozen=True)
class Bound:
    """Physical bounds of one searched parameter.

    Attributes:
        lo, hi: the bounds, in the parameter's ThoraxParams unit.
        log: search on log(value) (strictly positive parameters).
        why: where the bounds come from.
    """
    lo: float
    hi: float
    log: bool
    why: str


_JYZ_MAX = 0.9 * math.sqrt(ThoraxParams().jy * ThoraxParams().jz)
SEARCH_SPACE = {
    "kf1": Bound(1e-3, 0.2, True, "linear flapping spring, N m/rad: 1/16 to 12x Fig. 4's 0.016"),
    "kf2": Bound(1e-4, 0.2, True, "cubic flapping spring, N m/rad^3: nearly linear up to 12x Fig. 4's 0.016"),
    "kr1": Bound(1e-6, 1e-2, True, "linear rotation spring, N m/rad: 1/100 to 100x Fig. 4's 1e-4"),
    "kr2": Bound(1e-6, 1e-2, True, "cubic rotation spring, N m/rad^3: 1/100 to 100x Fig. 4's 1e-4"),
    "kr3": Bound(0.01, 1.5, True, "clamp stiffness, N m/rad: a soft stop to 10x Fig. 4's 0.15"),
    "theta_r_star_deg": Bound(30.0, 85.0, False, "clamp angle, deg: alpha* = 90 - theta_r* from 5 to 60 deg "
                                                 "(Exp. 3's range)"),
    "mu_r": Bound(1e-7, 1e-4, True, "rotation damping, N m s/rad: 1/100 to 10x Fig. 4's 1e-5"),
    "theta_e_deg": Bound(10.0, 60.0, False, "excitation amplitude, deg: within the thorax's (0, 90)"),
    "omega_e": Bound(20.0, 150.0, True, "excitation frequency, rad/s: 3.2 to 24 Hz around Fig. 4's 57 rad/s"),
    "jyz": Bound(0.0, _JYZ_MAX, False, "wing product of inertia, kg m^2: centre of mass on the rotation axis (0) to "
                                       "0.9 of the positive-definite limit sqrt(J_y J_z) behind it (Fig. 4: 8.82e-7)"),
}
"""The searched parameters (ThoraxParams names) and their physical bounds."""
ALIASES = {"theta_r_star": "theta_r_star_deg", "theta_e": "theta_e_deg"}
"""Shorter names ``parse_fix`` accepts for the _deg fields."""


def encode(name: str, value: float) -> float:
    """The scaled variable z of ``value`` (the parameter ``name``'s unit): 0 at its lower bound,
    1 at its upper, outside [0, 1] for a value outside the bounds."""
    b = SEARCH_SPACE[name]
    if b.log:
        return (math.log(value) - math.log(b.lo)) / (math.log(b.hi) - math.log(b.lo))
    return (value - b.lo) / (b.hi - b.lo)


def decode(name: str, z: float) -> float:
    """The value (the parameter ``name``'s unit) of the scaled variable ``z``, clipped into [0, 1]."""
    b = SEARCH_SPACE[name]
    z = min(max(float(z), 0.0), 1.0)
    if b.log:
        return math.exp(math.log(b.lo) + z * (math.log(b.hi) - math.log(b.lo)))
    return b.lo + z * (b.hi - b.lo)


def parse_fix(items: Iterable[str] | None) -> dict[str, float]:
    """{name: value} from ``NAME=VALUE`` strings (ThoraxParams names; ``theta_r_star`` and
    ``theta_e`` accepted for the _deg fields). InputError on anything else."""
    out: dict[str, float] = {}
    for item in items or ():
        if "=" not in item:
            raise InputError(f"--fix {item!r} must be NAME=VALUE, e.g. kr3=0.15")
        name, text = (s.strip() for s in item.split("=", 1))
        name = ALIASES.get(name, name)
        if name not in SEARCH_SPACE:
            raise InputError(f"--fix {item!r}: {name!r} is not a searched parameter; choose one of "
                             f"{', '.join(SEARCH_SPACE)}")
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"--fix {item!r}: {text!r} is not a number") from None
        if not math.isfinite(value):
            raise InputError(f"--fix {item!r}: {text!r} is not a finite number")
        if name in out:
            raise InputError(f"--fix {item!r}: {name} is already fixed (at {out[name]:g}); give each parameter once")
        out[name] = value
    return out
