"""Parameters of the insect-thorax model (Sec. II.B-C, Eqs. 12-16, Fig. 4).

Defaults are the Fig. 4 caption's (docs/conventions.md, "Thorax model"), plus the few things the
paper leaves out, each stated with its reason: the wing span of the aerodynamic planform, the
clamp wall's time constant and the physics step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from mjflap.errors import InputError, require_finite, require_int, require_range
from mjflap.records import quantity

THORAX_SPAN = 0.18
"""m, span of the thorax wing's aerodynamic planform: the flapper's planform (cbar / R = 0.2419,
so K is the experiments') scaled to this span. The paper does not give the wing it simulated;
this is the span, to 5 mm, at which the Fig. 4 parameters come closest to its Theta_f ~ 90 deg
(the span against Theta_f: models/thorax/README.md, docs/background/thorax.md)."""


OMEGA_E_MIN = 2 * math.pi * 0.05
"""rad/s, slowest excitation (0.05 Hz, the flapper's slowest beat)."""


THETA_E_MIN_DEG = 0.1
"""deg, the least excitation amplitude Theta_e."""
SPAN_MIN = 1e-3
"""m, the least span of the thorax's planform (the least wing length a planform table may have)."""


@dataclass(frozen=True)
class ThoraxParams:
    """One thorax model.

    Attributes:
        jx, jy, jz, jyz: kg m^2, Eq. 12's wing inertia about the base B, wing frame.
        kf1: N m/rad, linear flapping-spring stiffness (Eq. 13).
        kf2: N m/rad^3, cubic flapping-spring stiffness.
        kr1: N m/rad, linear rotational-spring stiffness.
        kr2: N m/rad^3, cubic rotational-spring stiffness.
        kr3: N m/rad, clamp stiffness past theta_r^* (Eq. 14).
        mu_r: N m s/rad, viscous rotational damping (Eq. 15).
        theta_e_deg: Theta_e, deg, excitation amplitude.
        omega_e: rad/s, excitation frequency (the flapping frequency is omega_e / 2 pi).
        theta_r_star_deg: theta_r^*, deg, clamp angle (alpha^* = 90 - theta_r^*).
        beta_deg: deg, stroke-plane inclination.
        span: m, span of the aerodynamic planform (see THORAX_SPAN).
        clamp_timeconst: s, time constant of the critically damped clamp wall; 0 removes the
            wall and leaves only the K_r3 deadband spring.
        steps_per_cycle: physics steps per excitation period.
    """
    jx: float = quantity("kg m^2", "Eq. 12's wing inertia about B, J_x", default=1.12e-5)
    jy: float = quantity("kg m^2", "Eq. 12's wing inertia about B, J_y", default=2.24e-7)
    jz: float = quantity("kg m^2", "Eq. 12's wing inertia about B, J_z", default=1.1e-5)
    jyz: float = quantity("kg m^2", "Eq. 12's product of inertia, J_yz", default=8.82e-7)
    kf1: float = quantity("N m/rad", "linear flapping-spring stiffness (Eq. 13)", default=0.016)
    kf2: float = quantity("N m/rad^3", "cubic flapping-spring stiffness (Eq. 13)", default=0.016)
    kr1: float = quantity("N m/rad", "linear rotational-spring stiffness (Eq. 14)", default=1e-4)
    kr2: float = quantity("N m/rad^3", "cubic rotational-spring stiffness (Eq. 14)", default=1e-4)
    kr3: float = quantity("N m/rad", "clamp stiffness past theta_r^* (Eq. 14)", default=0.15)
    mu_r: float = quantity("N m s/rad", "viscous rotational damping (Eq. 15)", default=1e-5)
    theta_e_deg: float = quantity("deg", "excitation amplitude Theta_e", default=30.0)
    omega_e: float = quantity("rad/s", "excitation frequency (the flapping frequency is omega_e / 2 pi)",
                              default=57.0)
    theta_r_star_deg: float = quantity("deg", "clamp angle theta_r^* (alpha^* = 90 - theta_r^*)", default=60.0)
    beta_deg: float = quantity("deg", "stroke-plane inclination", default=0.0)
    span: float = quantity("m", "span of the aerodynamic planform", default=THORAX_SPAN)
    clamp_timeconst: float = quantity("s", "time constant of the clamp wall; 0: no wall", default=1e-3)
    steps_per_cycle: int = quantity("", "physics steps per excitation period", default=4000)

    def __post_init__(self):
        steps = require_int("steps_per_cycle", self.steps_per_cycle, 500, 200000)
        for f in fields(self):
            if f.name != "steps_per_cycle":
                object.__setattr__(self, f.name, require_finite(f.name, getattr(self, f.name)))
        for name in ("jx", "jy", "jz"):
            require_range(name, getattr(self, name), 0.0, 1.0, "kg m^2", lo_open=True)
        require_range("jyz", self.jyz, -1.0, 1.0, "kg m^2")
        if self.jyz ** 2 >= self.jy * self.jz:
            raise InputError(f"jyz = {self.jyz!r} kg m^2 must satisfy jyz^2 < jy jz = {self.jy * self.jz:g} "
                             "(a positive-definite wing inertia)")
        if self.jx > self.jy + self.jz:
            raise InputError(f"jx = {self.jx!r} kg m^2 must not exceed jy + jz = {self.jy + self.jz:g} kg m^2 "
                             "(a physical rigid body; a thin wing has jx ~ jy + jz)")
        for name in ("kf1", "kf2", "kr1", "kr2", "kr3"):
            require_range(name, getattr(self, name), 0.0, 1e3, PARAMETER_UNITS[name])
        if self.kf1 + self.kf2 <= 0:
            raise InputError("kf1 = kf2 = 0: the flapping spring must connect the drive to the wing (kf1 + kf2 > 0)")
        require_range("mu_r", self.mu_r, 0.0, 1.0, "N m s/rad")
        # The steady-state test's tolerance is in absolute degrees: below THETA_E_MIN_DEG it would be a
        # tenth of the motion or more, and pass before the beat settles.
        require_range("theta_e", self.theta_e_deg, THETA_E_MIN_DEG, 90.0, "deg")
        # Below 2 pi x 0.05 rad/s (the flapper's slowest beat, 0.05 Hz) a beat takes minutes of
        # physics time and the clamp's time constant could not span 2 physics steps.
        require_range("omega_e", self.omega_e, OMEGA_E_MIN, 2000.0, "rad/s")
        require_range("theta_r_star", self.theta_r_star_deg, 0.0, 90.0, "deg", lo_open=True, hi_open=True)
        require_range("beta", self.beta_deg, 0.0, 90.0, "deg")
        require_range("span", self.span, SPAN_MIN, 10.0, "m")      # a planform's least length, as for the flapper
        dt = self.period / steps
        if self.clamp_timeconst != 0 and 2.0 * dt > 1.0:
            raise InputError(f"clamp_timeconst = {self.clamp_timeconst!r} s needs at least 2 physics steps, but the "
                             f"step T / steps_per_cycle = {dt:g} s is too long; raise omega_e or steps_per_cycle")
        if self.clamp_timeconst != 0 and not 2.0 * dt <= self.clamp_timeconst <= 1.0:
            # MuJoCo's own rule: a constraint time constant under 2 steps is silently stiffened.
            raise InputError(f"clamp_timeconst = {self.clamp_timeconst!r} s must be 0 (no wall) or in "
                             f"[{2 * dt:g}, 1] s (at least 2 physics steps of T / steps_per_cycle = {dt:g} s)")
        # The rotation's damping is explicit: stable only while mu_r dt stays below its inertia.
        j_rot = self.jy - self.jyz ** 2 / self.jz
        if self.mu_r * dt >= j_rot:
            raise InputError(f"mu_r = {self.mu_r!r} N m s/rad is too large for the physics step {dt:g} s: "
                             f"needs mu_r < {j_rot / dt:.3g} N m s/rad (raise steps_per_cycle)")

    @property
    def period(self) -> float:
        """T, s, excitation period 2 pi / omega_e."""
        return 2.0 * math.pi / self.omega_e

    @property
    def f(self) -> float:
        """Hz, flapping frequency."""
        return self.omega_e / (2.0 * math.pi)

    @property
    def timestep(self) -> float:
        """s, physics step."""
        return self.period / self.steps_per_cycle

    def with_(self, **changes: float) -> ThoraxParams:
        return replace(self, **changes)


PARAMETER_UNITS = {f.name: f.metadata["unit"] for f in fields(ThoraxParams)}
"""{field: unit} of ThoraxParams (from its field metadata)."""


def load_thorax_params(path: str, base: ThoraxParams | None = None) -> ThoraxParams:
    """Read a JSON object of ThoraxParams fields (any subset; the rest keep ``base``'s values)."""
    from mjflap.input_files import read_json_object
    data = read_json_object(path, "parameter file")
    if not isinstance(data, dict):
        raise InputError(f"parameter file {path!r} must hold a JSON object of parameters")
    unknown = sorted(set(data) - set(PARAMETER_UNITS))
    if unknown:
        from mjflap.input_files import short
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise InputError(f"parameter file {path!r}: unknown parameter(s) {', '.join(short(k) for k in unknown[:5])}"
                         f"{more}; allowed: {', '.join(PARAMETER_UNITS)}")
    return replace(base or ThoraxParams(), **data)
