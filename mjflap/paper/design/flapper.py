"""A thorax beat as the flapper can fly it: its fitted Eq. 17-18 kinematics, and those kinematics
flown on the virtual flapper and measured as the lab measures.

Input: a ThoraxResult with a passive flip (and, for the flight, beta in deg, the air and the lab's
RunConfig keywords). Outputs: ``fitted_kinematics`` -> (KinematicParams, RMS of the theta_r fit in
deg), with delta_T within [20, FIT_DELTA_T_MAX]; ``flapper_check`` -> a ``FlapperCheck`` as JSON
data (F_v in N on the flapper's own wing, F_v/D dimensionless and comparable with the thorax's).
A beat without a flip has no Eq. 18 kinematics: InputError.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjflap import records
from mjflap.errors import InputError
from mjflap.geometry.kinematics import KinematicParams, KinematicsRecord
from mjflap.lab.sensor import MEASURABLE_DELTA_T_MAX
from mjflap.lab.tare import LabRecord
from mjflap.thorax.steady_state import ThoraxResult

FIT_DELTA_T_MAX = MEASURABLE_DELTA_T_MAX
"""Upper bound of the fitted Eq. 18 delta_T: the sharpest flip the flapper can measure
(``lab.sensor.MEASURABLE_DELTA_T_MAX``, why there): a sharper fitted flip would be checked by a
flapper that cannot measure it (docs/background/measurement-chain.md)."""


@dataclass(frozen=True)
class ForceRatio:
    """F_v and F_v/D of one flight."""
    Fv: float = records.quantity("N", "mean vertical force")
    Fv_over_D: float = records.quantity("-", "Fv / D", nullable=True)


@dataclass(frozen=True)
class FlapperCheck:
    """A design's fitted Eqs. 17-18 kinematics flown on the flapper (``flapper_check``)."""
    kinematics: KinematicsRecord = records.quantity("", "the fitted Eqs. 17-18 kinematics flown")
    theta_r_fit_rms_deg: float = records.quantity("deg", "RMS of the fit's theta_r against the thorax's beat")
    Re: float = records.quantity("-", "Reynolds number of the flight (the thorax's)")
    f: float = records.quantity("Hz", "flapping frequency of the flight")
    cycles: int = records.quantity("", "measured beats")
    seed: int = records.quantity("", "the flight's noise seed")
    lab: LabRecord = records.quantity("", "the lab's state")
    lab_config: dict = records.quantity("", "the lab's RunConfig keywords")
    measured: ForceRatio = records.quantity("", "from the simulated sensor (F_v on the flapper's larger wing)")
    model: ForceRatio = records.quantity("", "the analysis model on the encoder kinematics")
    thorax_Fv_over_D: float = records.quantity("-", "the thorax's own F_v/D")
    error: float = records.quantity("-", "measured / thorax F_v/D - 1", nullable=True)
    model_error: float = records.quantity("-", "model / thorax F_v/D - 1", nullable=True)
    note: str = records.quantity("", "how to read the numbers")


def fitted_kinematics(result: ThoraxResult, *, beta_deg: float = 0.0) -> tuple[KinematicParams, float]:
    """The Eq. 17-18 kinematics that best reproduce a thorax steady beat: Eq. 17's three fitted
    harmonics, and (phi_r, delta_T, alpha_d, alpha_u) by least squares of Eq. 18's reference
    against the beat's theta_r on the flapper's cycle phase, weighted by |dtheta_f|, from the
    measured plateaus and three delta_T starts (Eq. 18's filter overshoots a clipped forcing, so
    the best plateau parameters sit a little off the thorax's own plateaus). delta_T stays within
    [20, FIT_DELTA_T_MAX], the flips the flapper can measure.

    Args:
        result: a ThoraxResult with a passive flip.
        beta_deg: stroke-plane inclination of the kinematics, deg.

    Returns:
        (KinematicParams, rms_deg): the fitted kinematics and the RMS (deg) of the theta_r fit.

    Raises:
        InputError: the beat has no flip.
    """
    from scipy.optimize import least_squares

    from mjflap.geometry.kinematic_fit import on_phase
    from mjflap.geometry.kinematics import rotation_reference_grid
    rot = result.rotation
    if rot is None:
        raise InputError("the thorax beat has no flip; there are no Eq. 18 kinematics to fit")
    n = 256
    th = result.steady.theta
    idx = np.linspace(0, th.shape[0], n, endpoint=False).astype(int)
    _, target = on_phase(th[idx, 0], np.degrees(th[idx, 1]))
    # Forces go with the dynamic pressure, so the rotation matters where the wing moves fast:
    # residuals weighted by |dtheta_f| (squared: by dtheta_f^2), on the same phase grid.
    _, rate = on_phase(th[idx, 0], np.gradient(th[idx, 0]))
    weight = np.abs(rate) / np.max(np.abs(rate))
    clip = lambda a: min(max(a, 0.5), 89.5)   # noqa: E731
    base = KinematicParams(theta_f_deg=min(result.theta_f_deg, 90.0), alpha_d_deg=clip(rot.alpha_d_deg),
                           alpha_u_deg=clip(rot.alpha_u_deg), phi_r_deg=0.0, delta_t=150.0, beta_deg=beta_deg,
                           harmonics=result.harmonics.normalised())

    def kin(x):
        return base.with_(phi_r_deg=float(np.clip(x[0], -30.0, 30.0)), delta_t=float(math.exp(x[1])),
                          alpha_d_deg=clip(float(x[2])), alpha_u_deg=clip(float(x[3])))

    def resid(x):
        return weight * (np.degrees(rotation_reference_grid(1.0, kin(x), n)[0]) - target)

    best = None
    for dt0 in (90.0, 300.0, 0.9 * FIT_DELTA_T_MAX):
        sol = least_squares(resid, [min(max(rot.phi_r_deg, -29.0), 29.0), math.log(dt0), base.alpha_d_deg,
                                    base.alpha_u_deg],
                            bounds=([-30.0, math.log(20.0), 0.5, 0.5], [30.0, math.log(FIT_DELTA_T_MAX), 89.5, 89.5]))
        if best is None or sol.cost < best.cost:
            best = sol
    x = kin(best.x)
    return x, float(np.sqrt(np.mean((np.degrees(rotation_reference_grid(1.0, x, n)[0]) - target) ** 2)))


def flapper_check(result: ThoraxResult, *, beta_deg: float = 0.0, physics: str = "paper", cycles: int = 4,
                  lab_config: dict | None = None, key: str = "best") -> dict:
    """The best design's fitted Eq. 17-18 kinematics flown on the virtual flapper at the thorax's
    Reynolds number (same K: the planforms have the same aspect ratio), measured as the lab does.

    Args:
        result: the design's ThoraxResult.
        beta_deg: stroke-plane inclination, deg.
        physics: aero model acting on the flapper's wing and analysing it.
        cycles: measured beats.
        lab_config: RunConfig keywords of the lab (``paper.points.LAB_KEYS``); default the honest
            lab (the lab file's CAD belief, the tare, F/T offset, drift and noise).
        key: names the flight's noise seed (``lab.imperfections.point_seed("design/flapper_check/KEY")``).

    Returns:
        {kinematics, theta_r_fit_rms_deg, Re, f, cycles, seed, lab (the lab's state: source, the
        mass properties it subtracted, the truth, the tare), lab_config, measured and model
        {Fv N, Fv_over_D}, thorax_Fv_over_D, error = measured / thorax - 1, model_error, note}
        (the fields of ``FlapperCheck``).

    Raises:
        InputError: the beat has no flip, or a lab keyword is invalid.
    """
    from mjflap.lab.imperfections import point_seed
    from mjflap.lab.runner import RunConfig, run_flapper
    from mjflap.paper.points import LAB_KEYS
    kin, rms = fitted_kinematics(result, beta_deg=beta_deg)
    config = RunConfig(re=result.Re, cycles=cycles, physics=physics, model=physics,
                       seed=point_seed(f"design/flapper_check/{key}"), **(lab_config or {}))
    r = run_flapper(kin, config=config)
    own = result.metrics.Fv_over_D
    return {"kinematics": records.to_json(kin.record()), "theta_r_fit_rms_deg": rms, "Re": r.Re, "f": r.f,
            "cycles": cycles, "seed": config.seed, "lab": records.to_json(r.lab.record()),
            "lab_config": {k: getattr(config, k) for k in LAB_KEYS},
            "measured": {"Fv": r.measured.Fv, "Fv_over_D": r.measured.Fv_over_D},
            "model": {"Fv": r.model.Fv, "Fv_over_D": r.model.Fv_over_D},
            "thorax_Fv_over_D": own, "error": r.measured.Fv_over_D / own - 1.0,
            "model_error": r.model.Fv_over_D / own - 1.0,
            "note": "F_v in N on the flapper's own (larger) wing; Fv_over_D is dimensionless and comparable"}
