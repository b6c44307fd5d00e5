"""The revolving-wing experiment (Dickinson, Lehmann & Sane 1999; Usherwood & Ellington 2002).

The wing starts impulsively from rest and revolves about the flap axis at a constant rate, at a
fixed angle of attack (theta_r = 90 deg - alpha, the downstroke's sign: dtheta_f < 0). The
prescribed motion is fed to the aero model directly (the flapper's hinge is continuous and the
motion is exact: no servo, no sensor), so the coefficients are the model's own.

Normalisation: C = F / (0.25 rho S2 Omega^2), the blade-element coefficient; it is the run's
Eq. 21 normalisation 0.5 rho S2 pi^2 (f Theta_f)^2 for a sinusoidal flap with the same mean
square rate (Omega^2 = 2 pi^2 (f Theta_f)^2), so the paper's model gives C_L = C1(alpha) cos alpha
exactly. Lift is the component along the flap axis (z_1), drag the magnitude of the component
against the motion (x_1). Travel is counted in mean chords at the radius of gyration
r2 = sqrt(sum r^2 c dr / sum c dr).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.aero import AeroModel, get_model, model_label, parse_model_spec
from mjflap.errors import require_int, require_range
from mjflap.geometry.kinematics import require_angle_of_attack
from mjflap.geometry.wing import (
    AIR_DENSITY,
    AIR_VISCOSITY,
    DEFAULT_PLANFORM,
    DEFAULT_STRIPS,
    RHO_MAX,
    RHO_MIN,
    load_planform,
)
from mjflap.output.atomic import SavedAsFolder, csv_text
from mjflap.output.versions import versions

STEPS_PER_CHORD = 100
"""Time samples per mean chord of travel at r2."""
RE = 18326.0
"""Reynolds number of Eq. 20 that sets the rate by default (the paper's nominal one). Only the models with
viscous terms feel it: the vortex-lattice skin friction (coefficients ~ Re^-1/2) and mujoco-fluid's Stokes
term. It is Eq. 20's number of the sinusoidal flap with the revolve's mean-square rate: the revolving
tip's own Omega R cbar / nu is sqrt(2) pi / 4 = 1.11 times it."""
ROBOFLY_RE = (100.0, 200.0)
"""The Reynolds-number range of Robofly, where Dickinson et al. (1999) measured the fits of ``dickinson_1999``
(Sane & Dickinson, as the paper's Sec. I puts it: "a Reynolds number range of 100-200"), read as ``re``
(the definitions may differ by the 1.11 above)."""
REVOLVE_WAKE_STEP = 0.25
"""mean chords: the vortex-lattice wake clock of the revolving wing where ``physics`` sets no ``wake_step``.
The impulsive start's reading after 3 chords rests on the young wake, which the flapping default (0.5) does
not resolve; chosen from C_L against Dickinson's fit at wake steps 0.5 / 0.25 / 0.125
(docs/background/vortex-lattice.md)."""
REVOLVE_MARKER = "revolve.json"
"""The file whose presence marks a complete ``mjflap revolve --out`` folder (written last)."""


@dataclass(frozen=True)
class RevolveRecord(records.Record):
    """The revolving-wing experiment: impulsive start, constant revolution (``mjflap revolve``)."""
    SCHEMA: ClassVar[str] = "revolve"
    TITLE: ClassVar[str] = "revolve.json: the revolving-wing experiment (mjflap revolve --out/--json)"
    physics: str = records.quantity("", "the air")
    alpha_deg: float = records.quantity("deg", "angle of attack")
    travel_chords: float = records.quantity("mean chords", "travel at r2 at which CL, CD are read")
    CL: float = records.quantity("-", "lift coefficient at that travel")
    CD: float = records.quantity("-", "drag coefficient at that travel")
    omega_rad_s: float = records.quantity("rad/s", "revolution rate")
    re: float = records.quantity("-", "Reynolds number (Eq. 20) that set it")
    s_chords: list[float] = records.quantity("mean chords", "travel at r2 of each sample")
    CL_t: list[float] = records.quantity("-", "the lift coefficient's history")
    CD_t: list[float] = records.quantity("-", "the drag coefficient's history")
    wall_s: float = records.quantity("s", "wall time")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")


@dataclass(frozen=True)
class RevolveResult(SavedAsFolder):
    """Attributes:
        physics: the aero model spec flown (``revolve_physics`` of the one asked for).
        alpha_deg: deg, angle of attack.
        travel_chords: mean chords of travel at r2 at which CL, CD are read.
        CL, CD: coefficients at that travel (interpolated).
        s: (n,) mean chords of travel at r2 of each sample.
        CL_t, CD_t: (n,) the coefficient histories.
        omega: rad/s, revolution rate.
        re: Reynolds number (Eq. 20) that set it.
        wall_s: s.
    """

    MARKER: ClassVar[str] = REVOLVE_MARKER
    physics: str | AeroModel
    alpha_deg: float
    travel_chords: float
    CL: float
    CD: float
    s: np.ndarray
    CL_t: np.ndarray
    CD_t: np.ndarray
    omega: float
    re: float
    wall_s: float

    def record(self) -> RevolveRecord:
        """revolve.json, the record of ``mjflap revolve --json`` (``mjflap schema revolve``)."""
        return RevolveRecord(physics=model_label(self.physics), alpha_deg=self.alpha_deg,
                             travel_chords=self.travel_chords, CL=self.CL, CD=self.CD, omega_rad_s=self.omega,
                             re=self.re, s_chords=self.s.tolist(), CL_t=self.CL_t.tolist(), CD_t=self.CD_t.tolist(),
                             wall_s=self.wall_s, versions=versions())

    def files(self) -> dict:
        """{name: text} of the output folder: revolve.json (``record``) and revolve.csv (s chords, C_L, C_D)."""
        return {"revolve.csv": csv_text(["s_chords", "CL", "CD"], [self.s, self.CL_t, self.CD_t]),
                REVOLVE_MARKER: records.dumps(self.record())}



def revolve(*, alpha_deg: float = 45.0, chords: float = 3.0, physics: str | AeroModel = "vortex-lattice",
            strips: int = DEFAULT_STRIPS, planform: str = DEFAULT_PLANFORM, rho: float = AIR_DENSITY,
            steps_per_chord: int = STEPS_PER_CHORD, re: float = RE) -> RevolveResult:
    """Fly the revolving-wing experiment; see the module docstring. Configuration is keyword-only.

    Args:
        alpha_deg: angle of attack, deg, (0, 90).
        chords: travel at r2 at which C_L, C_D are read, mean chords, (0, 100].
        physics: aero model name (``mjflap models``; vortex-lattice options after a colon; a
            vortex-lattice spec without ``wake_step`` flies ``REVOLVE_WAKE_STEP``).
        strips: blade elements; planform: the planform table (r, c m); rho: kg/m^3.
        steps_per_chord: time samples per mean chord of travel, [10, 10000].
        re: Reynolds number (Eq. 20, 4 f Theta_f R cbar / nu, of the sinusoidal flap with the same
            mean-square rate), (0, 1e7]; it sets the rate in the rig's air (``AIR_VISCOSITY``).

    Returns:
        RevolveResult.

    Raises:
        InputError: a value outside its range, or an unknown model.
        SimulationError: the model's state (a vortex-lattice wake) blew up.
    """
    start = time.perf_counter()
    require_angle_of_attack("alpha_deg", alpha_deg)
    require_range("chords", chords, 0.0, 100.0, "mean chords", lo_open=True)
    require_int("steps_per_chord", steps_per_chord, 10, 10000)
    require_range("rho", rho, RHO_MIN, RHO_MAX, "kg/m^3")
    require_range("re", re, 0.0, 1e7, lo_open=True)
    physics = revolve_physics(physics)
    model = get_model(physics)
    st = load_planform(planform).strips(strips)
    cbar = st.mean_chord
    r2 = math.sqrt(float(np.sum(st.r**2 * st.c * st.dr)) / st.area)
    # f Theta_f of the Reynolds number, and the constant rate with the same mean square
    f_theta = re * AIR_VISCOSITY / (4.0 * st.length * cbar)
    omega = math.sqrt(2.0) * math.pi * f_theta
    n = int(math.ceil(chords * steps_per_chord)) + 1
    s = np.arange(n) / steps_per_chord                         # chords travelled at r2
    t = s * cbar / (omega * r2)
    alpha = math.radians(alpha_deg)
    theta_r = np.full(n, 0.5 * math.pi - alpha)
    w = model.wrench(st, rho, theta_r, np.full(n, -omega), np.zeros(n), np.zeros(n), np.zeros(n),
                     theta_f=-omega * t, t=t)
    F = w.force
    ct, sn = math.cos(theta_r[0]), math.sin(theta_r[0])
    L = -sn * F[:, 0] + ct * F[:, 2]
    D = ct * F[:, 0] + sn * F[:, 2]
    q = 0.5 * rho * float(np.sum(st.r**2 * st.c * st.dr)) * omega**2
    CL_t, CD_t = L / q, np.abs(D) / q
    return RevolveResult(physics=physics, alpha_deg=float(alpha_deg), travel_chords=float(chords),
                         CL=float(np.interp(chords, s, CL_t)), CD=float(np.interp(chords, s, CD_t)), s=s,
                         CL_t=CL_t, CD_t=CD_t, omega=omega, re=float(re), wall_s=time.perf_counter() - start)


def revolve_physics(physics):
    """The model spec the revolving wing flies: a vortex-lattice spec without ``wake_step`` gets
    ``REVOLVE_WAKE_STEP``; any other spec, or a model instance, is returned as given."""
    if isinstance(physics, AeroModel):
        return physics
    physics = str(physics)
    base, options = parse_model_spec(physics)      # a bad spec is refused as the user wrote it
    if base not in ("vortex-lattice", "vortex-lattice-attached") or "wake_step" in options:
        return physics
    opts = physics.partition(":")[2]
    return f"{base}:{opts + ',' if opts.strip() else ''}wake_step={REVOLVE_WAKE_STEP:g}"


def dickinson_1999(alpha_deg):
    """Dickinson, Lehmann & Sane (1999) translational fits: (C_L, C_D) at alpha (deg)."""
    a = np.asarray(alpha_deg, float)
    return (0.225 + 1.58 * np.sin(np.radians(2.13 * a - 7.20)), 1.92 - 1.55 * np.cos(np.radians(2.04 * a - 9.82)))
