"""Designing the thorax: a CMA-ES search over its parameters for the best passive hover.

The paper's future work (Sec. VI): find the thorax parameters whose *passive* wing flies the
optimal hovering kinematics. Each candidate is the thorax model flown to its periodic steady
state (``simulate_thorax``); its cost is evaluated on that steady beat itself, never on fitted
kinematics.

Search space: the parameters of ``SEARCH_SPACE``, each within the physical bounds stated there,
searched on a scaled variable z in [0, 1] (logarithmic for the strictly positive ones, linear for
angles and J_yz). CMA-ES is the ``cma`` package's, with its documented box-constraint handling
(option ``bounds``: the BoundTransform maps every sample into [0, 1]); ``fix`` removes any of
them from the search.

Constraints (a candidate that violates one is *infeasible*):
- it settles within the thorax's cycle limit, with valid parameters and a passive flip;
- Theta_f <= 90 deg (Eq. 23);
- |mean F_h| <= 1e-3 mean F_v for beta != 0 (beta = 0 gives F_h = 0 by symmetry);
- mean F_v >= ``min_fv`` N (default: the baseline's, so a design never buys efficiency with
  less lift; F_v > 0 always);

Carry-over (``carry_over``, default CARRY_OVER_TOLERANCE) is a selection rule, not a constraint
of the search: for every feasible candidate the analysis model is also evaluated on the beat's
fitted Eq. 17-18 kinematics, and ``best`` is the best feasible candidate whose F_v/D changes by
no more than the tolerance there (``verifiable``): one the flapper, which can only fly Eq. 17-18,
can verify. ``best_unverified`` is the best feasible candidate of all. The thorax's passive beats
mostly lie outside Eq. 17-18 (a clamp impact puts harmonics above the third into theta_f; a soft
clamp lowers alpha at mid-stroke; the flip is sharper than Eq. 18's filter allows): Fig. 4's own
fitted kinematics lose 9 % of F_v/D, the best designs' 10-27 %, and verifiable designs are a thin
set. Made a constraint (penalised like the others, below every feasible candidate), it left the
search after 80 evaluations with nothing better than F_v/D 1.13. As a selection rule alone the
search goes where the objective leads and keeps the best verifiable design it happens to pass: in
a 200-evaluation search only 7 of 102 feasible candidates were verifiable, the best of them no
better than Fig. 4. So the rule also grades the fitness told to CMA-ES (``verify_weight``,
default VERIFY_WEIGHT): a feasible candidate is told its objective plus verify_weight x |the
baseline's objective| x (|carry-over error| - tolerance) where that is positive. The penalty is
continuous (a candidate 1 % beyond the tolerance costs 5 % of the baseline's objective), so a
much better beat still ranks above a slightly less verifiable one and the search follows the
objective along the verifiable set instead of falling off it; the objective, feasibility and the
selection of ``best`` are unchanged (README: Designing the thorax).
Infeasible candidates are told to CMA-ES with a penalty (cma's ask-and-tell interface takes any
fitness; the penalty is this module's, documented here): INFEASIBLE_BASE plus the candidate's
violation, so every infeasible candidate ranks below every feasible one (CMA-ES uses ranks only:
the size of the offset does not matter), and among themselves by how far they miss (the sum of
each constraint's dimensionless excess, e.g. (Theta_f - 90 deg) / 90 deg or (min_fv - F_v) /
min_fv; larger fixed amounts for no flip, no lift, no steady state, invalid parameters), which
draws the search back to feasibility. An exact linear penalty (objective + 10 |baseline
objective| x violation) was tried and left the search in the infeasible region beyond
Theta_f = 90 deg, where the objective keeps improving. Infeasible candidates are counted, never
become the best, and never stop the search.

Every generation is evaluated on the sweep engine (``run_points``) with the module-level fly
function ``evaluate_candidate``, one point file per evaluation. The CMA-ES state is a
deterministic function of the seed and the evaluations told to it, so ``resume`` re-derives it
by replaying ask/tell over the stored evaluations (checking that every re-derived candidate
equals the stored one exactly) and continues: a resumed search equals an uninterrupted one bit
for bit.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.engine.sweep import EngineConfig, check_engine, open_engine, run_points
from mjflap.errors import InputError, SimulationError, require_int, require_range
from mjflap.geometry.kinematics import KinematicsRecord
from mjflap.geometry.wing import AIR_DENSITY
from mjflap.lab.analysis import METRICS, CycleMetrics
from mjflap.lab.sensor import MEASURABLE_DELTA_T_MAX
from mjflap.lab.tare import LabRecord
from mjflap.output.atomic import check_out_dir, claim_dir, write_dir, write_text
from mjflap.output.versions import check_same_mjflap, input_hash, versions
from mjflap.paper.optimise import OptimumRecord
from mjflap.thorax.params import ThoraxParams
from mjflap.thorax.steady_state import NO_AERO, simulate_thorax

W2_OVER_W1 = 3000.0
"""Eq. 22's weight ratio (w1 = 1 N^2), as in Exp. 4."""
FH_TOLERANCE = 1e-3
"""|mean F_h| / mean F_v allowed for beta != 0 (the hovering constraint, Eq. 26)."""
THETA_F_MAX_DEG = 90.0
"""Eq. 23's upper bound on Theta_f."""
CARRY_OVER_TOLERANCE = 0.01
"""|model F_v/D on the fitted Eq. 17-18 kinematics / the thorax's own - 1| of a verifiable design.
The flapper adds its measurement chain's ~1 % to this, within the 2 % its check asks for."""
INFEASIBLE_BASE = 1e12
"""Fitness of an infeasible candidate: this plus its violation (worse than any feasible one)."""
OBJECTIVES = ("cost", "fv-over-d", "power-per-lift")
OBJECTIVE_UNITS = {"cost": "N^-2", "fv-over-d": "-", "power-per-lift": "W/N"}
"""The unit of each objective (``_cost``): Eq. 22 with w1 = 1 N^2, -F_v/D, drive power / F_v."""
_OBJECTIVE_UNITS_SAID = ", ".join(f"{k}: {v}" for k, v in OBJECTIVE_UNITS.items())
MARKER = "design.json"
SEARCH_FILE = "search.json"
EVALUATIONS = "evaluations"
VERIFY_WEIGHT = 5.0
"""Carry-over penalty of the fitness told to CMA-ES, per unit of |carry-over error| beyond the
tolerance, in units of the baseline's |objective| (module docstring). Measured over seeds 1-5
(README: Designing the thorax): elitist, 5 met the target on three seeds and lost on none, 3 met it
on three and lost 1.7 % on one, 1 lost 13.6 % on seed 1; not elitist, 10 met it on one seed."""
ELITIST = True
"""cma's ``CMA_elitist``: the best candidate told so far joins every generation, so the search
stays near the best design it has found instead of drifting off the thin verifiable set (README:
Designing the thorax, where seeds 1-5 are measured with and without it)."""
SIGMA0 = 0.1
"""Initial CMA-ES step size on the scaled variables. The search starts from Fig. 4's parameters,
a working design on the Theta_f = 90 deg boundary, so it explores locally: a tenth of each range
(a factor of ~1.5-2 in the log-scaled stiffnesses). With 0.2 a 200-evaluation search spent its
budget on far-off candidates (a fifth of them never settling) and did not improve."""
FIT_DELTA_T_MAX = MEASURABLE_DELTA_T_MAX
"""Upper bound of the fitted Eq. 18 delta_T: the sharpest flip the flapper can measure
(``lab.sensor.MEASURABLE_DELTA_T_MAX``, why there). For the best design of a seed-3 search (README:
Designing the thorax), through a perfect lab, measured/model F_v/D was -11.9 % at delta_T = 1e5 (the
old bound), -3.4 % at 3e4, and -0.17 to -0.9 % at 1000-3000 over phi_r = -10..10 deg; the model's
F_v/D on the fit changed by 0.01 % between 3000 and 1e5."""
DESIGN_MAX_CYCLES = 150
"""Beats a candidate may take to settle (``max_cycles``). Half the thorax command's 300: in a
200-evaluation search no candidate that settled needed more than 87 beats, and each one that
never settles costs the whole limit."""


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


def _encode(name: str, value: float) -> float:
    b = SEARCH_SPACE[name]
    if b.log:
        return (math.log(value) - math.log(b.lo)) / (math.log(b.hi) - math.log(b.lo))
    return (value - b.lo) / (b.hi - b.lo)


def _decode(name: str, z: float) -> float:
    b = SEARCH_SPACE[name]
    z = min(max(float(z), 0.0), 1.0)
    if b.log:
        return math.exp(math.log(b.lo) + z * (math.log(b.hi) - math.log(b.lo)))
    return b.lo + z * (b.hi - b.lo)


def parse_fix(items) -> dict:
    """{name: value} from ``NAME=VALUE`` strings (ThoraxParams names; ``theta_r_star`` and
    ``theta_e`` accepted for the _deg fields). InputError on anything else."""
    out = {}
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


def _cost(fv, d, objective, drive):
    """The objective (to minimise) of a feasible candidate."""
    if objective == "cost":
        return (1.0 / fv) ** 2 + W2_OVER_W1 * (d / fv) ** 2
    if objective == "fv-over-d":
        return -fv / d
    return drive / fv


def _carry_over(result, beta_deg: float, physics: str) -> float:
    """The analysis model's F_v/D on the fitted Eq. 17-18 kinematics of a thorax beat, relative to
    the beat's own, minus 1 (nan where the fit fails)."""
    from mjflap.aero import get_model
    from mjflap.geometry.kinematics import reference_motion
    from mjflap.lab import analysis
    try:
        kin, _ = fitted_kinematics(result, beta_deg=beta_deg)
    except InputError:
        return math.nan
    motion = reference_motion(kin, result.f, 512, 1)
    s = analysis.force_series(analysis.model_wrench(get_model(physics), result.strips, AIR_DENSITY, motion), motion)
    return float(np.mean(s.Fv) / np.mean(np.abs(s.D)) / result.metrics.Fv_over_D - 1.0)


@dataclass(frozen=True)
class CandidateRotation:
    """The passive rotation of a candidate's steady beat."""
    alpha_d_deg: float = records.quantity("deg", "angle of attack on the downstroke")
    alpha_u_deg: float = records.quantity("deg", "angle of attack on the upstroke")
    phi_r_deg: float = records.quantity("deg", "Eq. 18's phase against theta_f's fundamental")
    flip_duration_T: float = records.quantity("T", "flip duration, fraction of the beat")
    flatness_deg: float = records.quantity("deg", "how flat the plateaus are")


@dataclass(frozen=True)
class EvaluationRecord(records.Record):
    """One candidate of a design search (evaluations/gGGGG-KK.json), as ``evaluate_candidate`` made it."""
    SCHEMA: ClassVar[str] = "evaluation"
    TITLE: ClassVar[str] = "a design search's candidate (evaluations/gGGGG-KK.json of mjflap design)"
    id: str = records.quantity("", "gGGGG-KK: generation and index")
    physics: str = records.quantity("", "the air")
    model_name: str = records.quantity("", "the analysis model")
    cycles: int = records.quantity("", "the cycle limit")
    params: dict[str, float] = records.quantity("", "ThoraxParams fields, in their units (mjflap schema thorax)")
    z: list[float] = records.quantity("-", "the candidate in the search's scaled space")
    measured: CycleMetrics | None = records.quantity("", "the steady beat's cycle metrics, or null")
    feasible: bool = records.quantity("", "every constraint met")
    reason: str = records.quantity("", "why it is infeasible ('' when feasible)")
    violation: float = records.quantity("-", "summed dimensionless excess over the constraints (0 when feasible)")
    objective: float | None = records.quantity(f"the objective's ({_OBJECTIVE_UNITS_SAID})",
                                               "the objective (search.json's) of a feasible candidate, else null")
    fitness: float = records.quantity(f"the objective's ({_OBJECTIVE_UNITS_SAID})",
                                      "what CMA-ES ranks: objective plus verify penalty, or "
                                      f"{INFEASIBLE_BASE:g} + violation when infeasible")
    Theta_f_deg: float | None = records.quantity("deg", "steady stroke amplitude, or null")
    rotation: CandidateRotation | None = records.quantity("", "the passive rotation, or null without a flip")
    cycles_run: int | None = records.quantity("", "cycles flown to steady state, or null")
    drive_W: float | None = records.quantity("W", "mean drive power, or null")
    Re: float | None = records.quantity("-", "Reynolds number of the steady beat, or null", default=None)
    objective_raw: float | None = records.quantity(f"the objective's ({_OBJECTIVE_UNITS_SAID})",
                                                   "the objective whether feasible or not, or null", default=None)
    carry_over_error: float | None = records.quantity(
        "-", "model F_v/D on the fitted Eqs. 17-18 kinematics / the thorax's - 1, or null", default=None)
    verifiable: bool | None = records.quantity("", "|carry_over_error| within the tolerance, or null",
                                               default=None)
    verify_penalty: float | None = records.quantity(f"the objective's ({_OBJECTIVE_UNITS_SAID})",
                                                    "the carry-over penalty added to the fitness, or null",
                                                    default=None)
    wall_s: float = records.quantity("s", "wall time of the evaluation", default=0.0)
    versions: dict[str, str] = records.quantity("", "the code that evaluated it", default_factory=dict)
    input_hash: str = records.quantity("", "SHA-256 of the task (what --resume checks)", default="")


def is_evaluation(task: dict, stored) -> bool:
    """Whether ``stored`` (a parsed evaluation file of ``task``) is an ``EvaluationRecord`` of this
    schema version; any other is evaluated again on --resume."""
    return records.parses(EvaluationRecord, stored)


def evaluate_candidate(task: dict) -> dict:
    """One candidate thorax flown to steady state (runs in a sweep worker).

    task = {id, params (ThoraxParams fields), physics, model, cycles (the cycle limit), beta_deg,
    objective, min_fv (N or None), carry_over (tolerance or None), verify_scale (the carry-over
    penalty per unit excess, in the objective's unit, or None), z (scaled point)}.
    Never raises for a bad candidate: it is returned with ``feasible`` False, the ``reason`` and a ``violation`` >= 0.
    ``measured`` holds the steady beat's cycle metrics (the sweep engine's result key)."""
    t0 = time.perf_counter()
    out = {"id": task["id"], "physics": task["physics"], "model_name": task["model"], "cycles": task["cycles"],
           "params": task["params"], "z": task["z"], "measured": None, "feasible": False, "reason": "",
           "violation": 0.0, "objective": None, "fitness": None, "Theta_f_deg": None, "rotation": None,
           "cycles_run": None, "drive_W": None}
    changes = []
    try:
        params = ThoraxParams(**task["params"])
        r = simulate_thorax(params, physics=task["physics"], max_cycles=task["cycles"],
                            progress=lambda c, ch: changes.append(ch))
    except InputError as e:
        out.update(reason=f"invalid parameters: {e}", violation=100.0)
    except SimulationError as e:
        last = changes[-1] if changes and math.isfinite(changes[-1]) else 1e6
        out.update(reason=f"does not settle: {e}", violation=10.0 + math.log10(max(last / 1e-3, 1.0)))
    except (FloatingPointError, ValueError, ZeroDivisionError) as e:
        out.update(reason=f"numerical failure: {e.__class__.__name__}: {e}", violation=100.0)
    else:
        m = r.metrics
        out["Theta_f_deg"] = r.theta_f_deg
        out["cycles_run"] = r.cycles
        out["drive_W"] = r.energy.drive
        out["Re"] = r.Re
        rot = r.rotation
        if rot is not None:
            out["rotation"] = CandidateRotation(alpha_d_deg=rot.alpha_d_deg, alpha_u_deg=rot.alpha_u_deg,
                                                phi_r_deg=rot.phi_r_deg, flip_duration_T=rot.flip_duration,
                                                flatness_deg=rot.flatness_deg)
        out["measured"] = m
        violations = []
        if rot is None:
            violations.append(("no passive flip", 5.0))
        if m is None or not m.Fv > 0 or not math.isfinite(m.Fv_over_D):
            violations.append(("no vertical force", 5.0 + (0.0 if m is None else max(-m.Fv, 0.0))))
        # Each violation is measured as a dimensionless excess, so that among infeasible
        # candidates the ranking leads the search towards the feasible region.
        if r.theta_f_deg > THETA_F_MAX_DEG:
            violations.append((f"Theta_f = {r.theta_f_deg:.2f} deg > 90 deg", (r.theta_f_deg - 90.0) / 90.0))
        if m is not None and m.Fv > 0:
            if task["beta_deg"] != 0 and abs(m.Fh) > FH_TOLERANCE * m.Fv:
                violations.append((f"|F_h| / F_v = {abs(m.Fh) / m.Fv:.3g} > {FH_TOLERANCE:g}",
                                   abs(m.Fh) / m.Fv - FH_TOLERANCE))
            if task["min_fv"] is not None and m.Fv < task["min_fv"]:
                violations.append((f"F_v = {m.Fv:.4g} N < {task['min_fv']:g} N",
                                   (task["min_fv"] - m.Fv) / task["min_fv"]))
        raw = None
        if rot is not None and m is not None and m.Fv > 0 and m.D > 0:
            raw = float(_cost(m.Fv, m.D, task["objective"], r.energy.drive))
        out["objective_raw"] = raw
        if violations:
            out.update(reason="; ".join(v[0] for v in violations), violation=float(sum(v[1] for v in violations)))
        else:
            out["feasible"] = True
            out["objective"] = raw
            if task.get("carry_over") is not None:
                # a selection criterion, and (verify_scale) a graded penalty that steers the search
                # towards what the flapper can verify; never a constraint
                err = _carry_over(r, task["beta_deg"], task["physics"])
                out["carry_over_error"] = err
                out["verifiable"] = bool(abs(err) <= task["carry_over"])
                if task.get("verify_scale"):
                    excess = max(abs(err) - task["carry_over"], 0.0) if math.isfinite(err) else 1.0
                    out["verify_penalty"] = task["verify_scale"] * excess
    if out["fitness"] is None:
        out["fitness"] = out["objective"] + out.get("verify_penalty", 0.0) if out["feasible"] else \
            INFEASIBLE_BASE + out["violation"]
    out["wall_s"] = time.perf_counter() - t0
    # the sweep engine's --resume refuses an evaluation of other code or other inputs with these
    out["versions"] = versions()
    out["input_hash"] = input_hash(task)
    return records.to_json(EvaluationRecord(**out))


def eligible_as_best(e: dict, carry_over) -> bool:
    """Whether an evaluation may become design.json's ``best``: feasible, and verifiable when the
    carry-over rule is on (``carry_over`` is its tolerance, None when off)."""
    return bool(e["feasible"] and (carry_over is None or e.get("verifiable")))


def _metrics_of(d: dict) -> dict:
    """The design.json metrics of an evaluation (or a simulate_thorax result's dict)."""
    m, rot = d.get("measured") or {}, d.get("rotation") or {}
    return {"Fv": m.get("Fv"), "Fh": m.get("Fh"), "D": m.get("D"), "Fv_over_D": m.get("Fv_over_D"),
            "P_total": m.get("P_total"), "Theta_f_deg": d.get("Theta_f_deg"),
            "alpha_d_deg": rot.get("alpha_d_deg"), "alpha_u_deg": rot.get("alpha_u_deg"),
            "phi_r_deg": rot.get("phi_r_deg"), "flip_duration_T": rot.get("flip_duration_T"),
            "drive_W": d.get("drive_W")}


METRIC_UNITS = {**{m.name: m.unit for m in METRICS if m.name in ("Fv", "Fh", "D", "Fv_over_D", "P_total")},
                "Theta_f_deg": "deg", "alpha_d_deg": "deg", "alpha_u_deg": "deg", "phi_r_deg": "deg",
                "flip_duration_T": "fraction of T", "drive_W": "W (mean drive power)"}


@dataclass(frozen=True)
class DesignMetrics:
    """A candidate's steady beat as design.json reports it (null where the beat has none)."""
    Fv: float | None = records.quantity("N", "mean vertical force")
    Fh: float | None = records.quantity("N", "mean horizontal force")
    D: float | None = records.quantity("N", "mean |drag|")
    Fv_over_D: float | None = records.quantity("-", "Fv / D", nullable=True)
    P_total: float | None = records.quantity("W", "mean aerodynamic power required")
    Theta_f_deg: float | None = records.quantity("deg", "stroke amplitude")
    alpha_d_deg: float | None = records.quantity("deg", "angle of attack on the downstroke")
    alpha_u_deg: float | None = records.quantity("deg", "angle of attack on the upstroke")
    phi_r_deg: float | None = records.quantity("deg", "Eq. 18's phase of the passive rotation")
    flip_duration_T: float | None = records.quantity("T", "flip duration, fraction of the beat")
    drive_W: float | None = records.quantity("W", "mean drive power")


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


@dataclass(frozen=True)
class DesignCandidate:
    """One thorax of a search as design.json reports it: the best, the best unverified, or the baseline."""
    params: ThoraxParams = records.quantity("", "the thorax's parameters")
    metrics: DesignMetrics = records.quantity("", "its steady beat")
    Re: float = records.quantity("-", "Reynolds number of the steady beat")
    cycles: int = records.quantity("", "cycles flown to steady state")
    id: str | None = records.quantity("", "gGGGG-KK of its evaluation; null for the baseline", default=None)
    generation: int | None = records.quantity("", "its generation; null for the baseline", default=None)
    objective: float | None = records.quantity("the objective's", "its objective (search.json's); null for the "
                                               "baseline", default=None)
    carry_over_error: float | None = records.quantity("-", "model F_v/D on the fitted kinematics / its own - 1, or "
                                                      "null", default=None)
    flapper_check: FlapperCheck | None = records.quantity("", "its own flapper check (best_unverified only)",
                                                          default=None)
    note: str | None = records.quantity("", "what the baseline is", default=None)


@dataclass(frozen=True)
class DesignVsOptimum:
    """A design beside Exp. 4's optimum."""
    design: float = records.quantity("deg", "the design's")
    optimum: float = records.quantity("deg", "the optimum's")


@dataclass(frozen=True)
class GapToExp4:
    """How far the best design is from Exp. 4's optimum (``DesignResult.gap_to_exp4``)."""
    Fv_over_D: float = records.quantity("-", "best / optimum F_v/D - 1")
    alpha_deg: DesignVsOptimum = records.quantity("deg", "mean angle of attack")
    phi_r_deg: DesignVsOptimum = records.quantity("deg", "rotation phase")
    best_of_all_Fv_over_D: float | None = records.quantity("-", "F_v/D of the best feasible candidate of all")
    best_of_all_carry_over: float | None = records.quantity("-", "its carry-over error", nullable=True)
    limit: str = records.quantity("", "which limit held, computed from these numbers")


@dataclass(frozen=True)
class DesignRecord(records.Record):
    """A finished design search of the thorax (``mjflap design``); candidates are objects of id,
    generation, params (ThoraxParams fields), metrics, objective and carry_over_error."""
    SCHEMA: ClassVar[str] = "design"
    TITLE: ClassVar[str] = "design.json: a thorax design search (mjflap design --out/--json)"
    best: DesignCandidate | None = records.quantity("", "the best feasible, verifiable candidate, or null")
    best_unverified: DesignCandidate | None = records.quantity("", "the best feasible candidate of all when it is "
                                                                   "not best, or null")
    baseline: DesignCandidate = records.quantity("", "the base (Fig. 4) parameters at the same beta")
    exp4_optimum: OptimumRecord | None = records.quantity("", "Exp. 4's SQP optimum in the same air, or null")
    flapper_check: FlapperCheck | None = records.quantity("", "the best design's fitted kinematics flown on the "
                                                              "flapper, or null")
    evaluations: int = records.quantity("", "candidates evaluated")
    infeasible: int = records.quantity("", "of them infeasible")
    generations: int = records.quantity("", "CMA-ES generations")
    converged: bool = records.quantity("", "CMA-ES's own termination met before the budget")
    stop: dict = records.quantity("", "CMA-ES's stop dictionary")
    wall_s: float = records.quantity("s", "wall time of the call")
    config: dict = records.quantity("", "the search's settings")
    improvement_over_baseline: dict[str, float] | None = records.quantity("-", "best / baseline - 1 of Fv_over_D, Fv")
    gap_to_exp4: GapToExp4 | None = records.quantity("", "how far the best is from Exp. 4's optimum, or null")
    versions: dict[str, str] = records.quantity("", "the code the search ran")


@dataclass(frozen=True)
class DesignResult:
    """A finished design search.

    Attributes:
        config: the search's settings (budget, popsize, seed, physics, beta_deg, objective,
            min_fv N, fixed {name: value}, searched names, verify_weight, sigma0, max_cycles, base params).
        best: {id, generation, params (ThoraxParams fields), metrics (METRIC_UNITS), objective,
            carry_over_error}: the best feasible candidate that is verifiable (module docstring;
            any feasible one when carry-over is off).
        best_unverified: the same for the best feasible candidate of all, with its own
            ``flapper_check``, when it is not ``best`` (None otherwise).
        baseline: the same for the base (Fig. 4) parameters at the same beta.
        exp4_optimum: the record (``OptimumRecord``) of the Exp. 4 optimum (SQP) computed with the physics
            model at the same beta and the best design's Re, the baseline's when there is no best
            (None when the physics is ``none`` or it was not asked for).
        flapper_check: the best design's fitted Eq. 17-18 kinematics (``kinematics``) flown on
            the flapper: ``measured`` and ``model`` F_v (N) and Fv_over_D, ``thorax_Fv_over_D`` and
            ``error`` = measured / thorax - 1 (None when skipped).
        evaluations: every evaluation (evaluate_candidate's dicts), in generation order.
        generations: generations evaluated.
        converged: cma's own termination criterion met before the budget was spent.
        stop: cma's stop dictionary at the end.
        infeasible: evaluations that were infeasible.
        wall_s: s, wall time of the call (a resumed call counts only its own time).
        best_steady, baseline_steady: {t_over_T, theta_f_deg, theta_r_deg} of the two steady beats.
    """
    config: dict
    best: dict | None
    best_unverified: dict | None
    baseline: dict
    exp4_optimum: dict | None
    flapper_check: dict | None
    evaluations: tuple
    generations: int
    converged: bool
    stop: dict
    infeasible: int
    wall_s: float
    best_steady: dict | None
    baseline_steady: dict

    def record(self) -> DesignRecord:
        """design.json, the record of ``mjflap design --json`` (``mjflap schema design``; the
        per-evaluation list is in history.csv and evaluations/)."""
        # built from the search's dicts and parsed field by field: a layout that drifts fails here
        return records.checked(DesignRecord(
            best=self.best, best_unverified=self.best_unverified, baseline=self.baseline,
            exp4_optimum=self.exp4_optimum, flapper_check=self.flapper_check, evaluations=len(self.evaluations),
            infeasible=self.infeasible, generations=self.generations, converged=self.converged, stop=self.stop,
            wall_s=self.wall_s, config=self.config, improvement_over_baseline=self.improvement(),
            gap_to_exp4=self.gap_to_exp4(), versions=versions()))

    def improvement(self) -> dict | None:
        """Fv_over_D and Fv of the best relative to the baseline (best / baseline - 1)."""
        if self.best is None or not self.baseline["metrics"].get("Fv_over_D"):
            return None
        b, o = self.best["metrics"], self.baseline["metrics"]
        return {"Fv_over_D": b["Fv_over_D"] / o["Fv_over_D"] - 1.0, "Fv": b["Fv"] / o["Fv"] - 1.0}

    def gap_to_exp4(self) -> dict | None:
        """How far the best design is from the Exp. 4 optimum, and what the search found in between.

        Returns {Fv_over_D (best / optimum - 1), alpha_deg {design, optimum}, phi_r_deg {design,
        optimum}, best_of_all_Fv_over_D, best_of_all_carry_over, limit (a sentence computed from
        these numbers)}, or None without a best design or an optimum."""
        if self.best is None or self.exp4_optimum is None:
            return None
        b, e, u = self.best["metrics"], self.exp4_optimum, self.best_unverified
        out = {"Fv_over_D": b["Fv_over_D"] / e["Fv_over_D"] - 1.0,
               "alpha_deg": {"design": 0.5 * (b["alpha_d_deg"] + b["alpha_u_deg"]),
                             "optimum": 0.5 * (e["alpha_d_deg"] + e["alpha_u_deg"])},
               "phi_r_deg": {"design": b["phi_r_deg"], "optimum": e["phi_r_deg"]},
               "best_of_all_Fv_over_D": None if u is None else u["metrics"]["Fv_over_D"],
               "best_of_all_carry_over": None if u is None else u.get("carry_over_error")}
        tol = self.config.get("carry_over")
        what = "the best design" if tol is None else "the best verifiable design"
        text = (f"{what} reaches {100 * (1 + out['Fv_over_D']):.1f} % of the optimum's F_v/D, at alpha "
                f"{out['alpha_deg']['design']:.1f} deg against {out['alpha_deg']['optimum']:.1f} deg; ")
        co, fu = out["best_of_all_carry_over"], out["best_of_all_Fv_over_D"]
        if out["Fv_over_D"] >= 0.0:
            text += "it reaches the optimum"
        elif fu is not None and co is not None and math.isfinite(co) and fu >= 1.05 * b["Fv_over_D"]:
            # the search found a much better beat, and the carry-over rule set it aside
            text += (f"the best design of all (F_v/D {fu:.3f}, {100 * (fu / e['Fv_over_D'] - 1):+.1f} % on the "
                     f"optimum) is not verifiable: its fitted Eq. 17-18 kinematics change F_v/D by {100 * co:+.1f} % "
                     f"(tolerance {100 * tol:g} %), so the limit is how close a passive beat stays to Eq. 17-18, "
                     "which the flapper can fly")
        else:
            best_all = b["Fv_over_D"] if fu is None else max(fu, b["Fv_over_D"])
            text += (f"no feasible candidate of the search did much better (best of all F_v/D {best_all:.3f}), so the "
                     "limit here is the search itself: a larger --budget (resume) or another --seed may go further")
        out["limit"] = text
        return out

    def history_csv(self) -> str:
        """history.csv: one row per evaluation."""
        names = list(records.to_json(ThoraxParams()))
        mkeys = list(METRIC_UNITS)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["id", "generation", "index", *names, "feasible", "reason", "violation", "objective", "fitness",
                    "carry_over_error", "verifiable", *mkeys, "cycles_run", "wall_s"])
        for e in self.evaluations:
            g, k = _gen_index(e["id"])
            met = _metrics_of(e)
            w.writerow([e["id"], g, k, *[repr(e["params"][n]) for n in names], int(e["feasible"]), e["reason"],
                        repr(e["violation"]), "" if e["objective"] is None else repr(e["objective"]),
                        repr(e["fitness"]),
                        "" if e.get("carry_over_error") is None else repr(float(e["carry_over_error"])),
                        "" if e.get("verifiable") is None else int(e["verifiable"]),
                        *["" if met[k2] is None else repr(float(met[k2])) for k2 in mkeys],
                        "" if e["cycles_run"] is None else e["cycles_run"], repr(e["wall_s"])])
        return buf.getvalue()

    def save(self, directory: str) -> None:
        """Write what ``mjflap design --out DIR`` writes into ``directory``: design.json,
        history.csv, design.png, the search's settings (search.json) and every evaluation
        (evaluations/gGGGG-KK.json), so the folder can be resumed (all or nothing; design.json
        last, so its presence means the set is complete).

        Raises:
            InputError: ``directory`` is not a folder mjflap may write into.
        """
        settings = {k: v for k, v in self.config.items() if k != "flapper_lab"}
        write_dir(directory, marker=MARKER, files={
            **{f"{EVALUATIONS}/{e['id']}.json": json.dumps(e) + "\n" for e in self.evaluations},
            SEARCH_FILE: _search_text(settings),
            "history.csv": self.history_csv(),
            "design.png": design_figure(self),
            MARKER: records.dumps(self.record())})

    def save_recording(self, path: str) -> None:
        """Write the rerun recording of ``mjflap design --rerun PATH``: the search on the
        ``generation`` timeline (``record_design``; a .rrd file, complete or absent).

        Raises:
            InputError: ``path`` is not a .rrd file that can be created.
        """
        from mjflap.output.recorder import save
        save(path, lambda rec: record_design(self, rec), design_blueprint())


def _gen_index(pid: str) -> tuple:
    g, k = pid.split("-")
    return int(g[1:]), int(k)


def _steady_dict(r) -> dict:
    th = r.steady.theta
    n = th.shape[0]
    step = max(1, n // 400)
    return {"t_over_T": (np.arange(n) / n)[::step].tolist(), "theta_f_deg": np.degrees(th[::step, 0]).tolist(),
            "theta_r_deg": np.degrees(th[::step, 1]).tolist()}


def _summary(r, params: ThoraxParams) -> dict:
    """{params, metrics, Re} of a ThoraxResult."""
    rot = r.rotation
    d = {"measured": {} if r.metrics is None else records.to_json(r.metrics), "Theta_f_deg": r.theta_f_deg,
         "drive_W": r.energy.drive,
         "rotation": None if rot is None else {"alpha_d_deg": rot.alpha_d_deg, "alpha_u_deg": rot.alpha_u_deg,
                                               "phi_r_deg": rot.phi_r_deg, "flip_duration_T": rot.flip_duration}}
    return {"params": records.to_json(params), "metrics": _metrics_of(d), "Re": r.Re, "cycles": r.cycles}


# ----------------------------------------------------------------------------- flapper check
def fitted_kinematics(result, *, beta_deg: float = 0.0):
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
    from mjflap.geometry.kinematics import KinematicParams, rotation_reference_grid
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


def flapper_check(result, *, beta_deg: float = 0.0, physics: str = "paper", cycles: int = 4,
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
        {Fv N, Fv_over_D}, thorax_Fv_over_D, error = measured / thorax - 1, model_error, note}.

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


# ----------------------------------------------------------------------------- the search
def _generation_progress(progress, g, G, pop, best_text):
    if progress is None:
        return None
    return lambda done, total, text: progress(g, G, done, pop, best_text())


@dataclass(frozen=True)
class SearchBound:
    """One searched parameter's box (SEARCH_SPACE), in its ThoraxParams unit."""
    lo: float = records.quantity("", "lower bound, in the parameter's unit")
    hi: float = records.quantity("", "upper bound, in the parameter's unit")
    log: bool = records.quantity("", "searched on a log scale")


@dataclass(frozen=True)
class SearchRecord(records.Record):
    """search.json: a design search's settings, which --resume holds a continued search to."""
    SCHEMA: ClassVar[str] = "search"
    TITLE: ClassVar[str] = "search.json: the settings of a thorax design search (mjflap design --out)"
    budget: int = records.quantity("", "candidates to evaluate")
    popsize: int = records.quantity("", "candidates per generation")
    seed: int = records.quantity("", "CMA-ES seed")
    physics: str = records.quantity("", "the air")
    beta_deg: float = records.quantity("deg", "stroke-plane inclination")
    objective: str = records.quantity("", "the objective minimised (" + ", ".join(OBJECTIVES) + ")")
    min_fv: float | None = records.quantity("N", "the least mean vertical force of a feasible candidate, or null")
    carry_over: float | None = records.quantity("-", "the carry-over tolerance of a verifiable design, or null")
    fixed: dict[str, float] = records.quantity("", "parameters held fixed, in their ThoraxParams units")
    searched: list[str] = records.quantity("", "the parameters searched")
    verify_weight: float | None = records.quantity("-", "weight of the carry-over penalty, or null")
    elitist: bool = records.quantity("", "CMA-ES keeps its best")
    sigma0: float = records.quantity("-", "CMA-ES's initial step in the scaled space")
    max_cycles: int = records.quantity("", "cycle limit of a candidate's flight to steady state")
    base: ThoraxParams = records.quantity("", "the parameters the search starts from")
    cma: str = records.quantity("", "the cma package's version")
    bounds: dict[str, SearchBound] = records.quantity("", "each searched parameter's box")
    versions: dict[str, str] = records.quantity("", "the code of the search")


def _search_text(config: dict) -> str:
    """search.json's text for the settings ``config``, checked against ``SearchRecord``."""
    return records.dumps(records.from_json(SearchRecord, {"schema_version": records.SCHEMA_VERSION, **config,
                                                          "versions": versions()}))


def _stored_search(directory: str, resume: bool) -> dict | None:
    """The settings of the search stored in ``directory`` (None when it holds none). InputError
    (one line) if it holds one and ``resume`` is off, if its settings file is unreadable, or if
    another mjflap version made it: a search is never continued by other code."""
    path = os.path.join(directory, SEARCH_FILE)
    if not os.path.isfile(path):
        return None
    if not resume:
        raise InputError(f"{directory!r} already holds a design search; use --resume to continue it, or another --out")
    try:
        with open(path, encoding="utf-8") as fh:
            stored = json.load(fh)
    except (OSError, ValueError):
        stored = None
    if not isinstance(stored, dict):
        raise InputError(f"{path!r} is not a design search's settings file; use another --out")
    check_same_mjflap(stored, path)
    try:
        records.from_json(SearchRecord, stored)
    except InputError as e:
        raise InputError(f"{path!r} is not a design search's settings file this mjflap wrote ({e}); use another "
                         "--out") from None
    return stored


def _search_config(*, budget, popsize, seed, physics, beta_deg, objective, min_fv, carry_over, fix, names,
                   verify_weight, elitist, sigma0, max_cycles, base, cma) -> dict:
    """search.json's settings (without versions)."""
    return {"budget": budget, "popsize": popsize, "seed": seed, "physics": physics, "beta_deg": float(beta_deg),
            "objective": objective, "min_fv": min_fv, "carry_over": carry_over, "fixed": fix, "searched": names,
            "verify_weight": verify_weight, "elitist": elitist, "sigma0": sigma0,
            "max_cycles": max_cycles, "base": records.to_json(base), "cma": cma.__version__,
            "bounds": {k: {"lo": SEARCH_SPACE[k].lo, "hi": SEARCH_SPACE[k].hi, "log": SEARCH_SPACE[k].log}
                       for k in names}}


def _check_same_search(stored: dict, config: dict, directory: str, skip=()) -> None:
    """InputError (one line) unless the stored search has these settings. The budget may grow on
    resume (the generations before it are the same search), never shrink: a resume continues a
    search and never drops evaluations it holds."""
    ignore = {"budget", "versions", "schema_version", *skip}
    diff = sorted(k for k in {*config, *stored} if k not in ignore and stored.get(k) != config.get(k))
    if diff:
        raise InputError(f"{directory!r} holds a search with other settings ({', '.join(diff)}); resume with the "
                         "same settings or use another --out")
    held = stored.get("budget")
    if isinstance(held, int) and config["budget"] < held:
        raise InputError(f"--budget {config['budget']} is smaller than the {held} of the search stored in "
                         f"{directory!r}: a resume continues a search, it never shortens one; give --budget {held} or "
                         "more, or another --out")


def design(*, budget: int = 200, popsize: int | None = None, seed: int = 1, workers: int | None = None,
           physics: str = "paper", beta_deg: float = 0.0, fix: dict | None = None, objective: str = "cost",
           min_fv: float | str | None = "baseline", carry_over: float | None = CARRY_OVER_TOLERANCE,
           verify_weight: float | None = VERIFY_WEIGHT, elitist: bool = ELITIST, sigma0: float = SIGMA0,
           base: ThoraxParams | None = None,
           max_cycles: int = DESIGN_MAX_CYCLES, lab_config: dict | None = None, directory: str | None = None,
           resume: bool = False, progress: Callable[..., None] | None = None, check_flapper: bool = True,
           exp4: bool = True, engine: str | EngineConfig | None = None,
           notice: Callable[[str], None] | None = None) -> DesignResult:
    """Search the thorax's parameters with CMA-ES for the best passive hover (module docstring).

    Args:
        budget: evaluations (rounded down to whole generations, at least one).
        popsize: candidates per generation (default cma's 4 + 3 ln n).
        seed: CMA-ES seed (> 0); the search is a deterministic function of it.
        workers: parallel evaluations per generation (sweep engine; default all cores).
        physics: aero model acting on the wing.
        beta_deg: stroke-plane inclination, deg.
        fix: {name: value} parameters held fixed (SEARCH_SPACE names), in ThoraxParams units.
        objective: ``cost`` (Eq. 22, w2/w1 = 3000, w1 = 1 N^2), ``fv-over-d`` (maximise mean F_v /
            mean |D|) or ``power-per-lift`` (mean drive power / mean F_v, W/N).
        min_fv: N, lower bound on mean F_v; ``"baseline"`` (default): the baseline's F_v; None:
            none.
        carry_over: tolerance of the carry-over selection (module docstring); None: ``best`` is
            the best feasible candidate, verifiable or not.
        verify_weight: carry-over penalty of the fitness told to CMA-ES, per unit of carry-over
            error beyond ``carry_over``, in units of the baseline's |objective| (module docstring);
            None or 0: the carry-over rule only selects. Never changes ``objective`` or ``best``'s rule.
        elitist: cma's ``CMA_elitist`` (ELITIST): the best candidate told so far joins every generation.
        sigma0: initial step size on the scaled [0, 1] variables.
        base: parameters of everything not searched, the start point and the baseline
            (default: Fig. 4's).
        max_cycles: the thorax's cycle limit for settling.
        lab_config: RunConfig keywords of the lab that flies the flapper check (``paper.points.LAB_KEYS``;
            default the honest lab: the lab file's CAD belief, the tare, F/T offset, drift and noise).
            It never changes the search; design.json's ``config.flapper_lab`` and
            ``flapper_check.lab`` say which lab it was.
        directory: the search's folder: every evaluation is written there as it finishes
            (DIR/evaluations/gGGGG-KK.json) with the search's settings (DIR/search.json), and the
            result (``DesignResult.save``: design.json, history.csv, design.png) at the end. The
            folder is claimed for the search (``.mjflap-output``, made for design.json) and locked
            for the whole run: a second search of it is refused at once (one line), and a refused
            search leaves no folder behind. Default: a temporary folder, removed afterwards.
        resume: continue the search stored in ``directory``.
        progress: ``progress(generation, generations, done, popsize, best_text, finished=False)``
            after each evaluation of a generation (0-based), and with ``finished=True`` once the
            generation has been told to CMA-ES.
        check_flapper, exp4: compute ``flapper_check`` and ``exp4_optimum``.
        engine: where the evaluations run ("local", "dask" or an EngineConfig; default local
            processes, ``workers`` of them); one pool or cluster for the whole search. The search does
            not depend on it.
        notice: ``notice(text)`` receives the engine's one-line messages (the Dask dashboard).

    Returns:
        DesignResult.

    Raises:
        InputError: a setting outside its range; ``directory`` holds a search and ``resume`` is
            off, or holds one of other settings, of another mjflap version, or evaluations that
            do not belong to it; ``resume`` with a smaller ``budget`` than the stored search's.
        OutputError: another mjflap process is writing ``directory``, or a write failed.
        SimulationError: the baseline or a flapper check diverges.
    """
    settings = {k: v for k, v in locals().items() if k != "directory"}    # first: the arguments only
    if directory is None:
        return _search(directory=None, **settings)
    from mjflap.output.locking import folder_lock
    path = check_out_dir(directory, MARKER)
    created = not os.path.isdir(path)
    os.makedirs(path, exist_ok=True)
    try:
        with folder_lock(path, wait_s=0.0):
            result = _search(directory=path, **settings)
            result.save(path)
            return result
    except BaseException:
        if created and os.path.isdir(path) and not os.listdir(path):
            os.rmdir(path)              # refused or failed before writing anything: leave no empty folder
        raise


def _search(*, budget: int = 200, popsize: int | None = None, seed: int = 1, workers: int | None = None,
           physics: str = "paper", beta_deg: float = 0.0, fix: dict | None = None, objective: str = "cost",
           min_fv: float | str | None = "baseline", carry_over: float | None = CARRY_OVER_TOLERANCE,
           verify_weight: float | None = VERIFY_WEIGHT, elitist: bool = ELITIST, sigma0: float = SIGMA0,
           base: ThoraxParams | None = None,
           max_cycles: int = DESIGN_MAX_CYCLES, lab_config: dict | None = None, directory: str | None = None,
           resume: bool = False, progress=None, check_flapper: bool = True, exp4: bool = True,
           engine=None, notice=None) -> DesignResult:
    """``design`` itself, into ``directory`` as given (``design`` claims and locks it)."""
    from mjflap.paper.figures import without_mplbackend
    with without_mplbackend():
        import cma
    t0 = time.perf_counter()
    require_int("budget", budget, 1, 100000)
    if objective not in OBJECTIVES:
        raise InputError(f"objective = {objective!r} is unknown; choose one of {', '.join(OBJECTIVES)}")
    require_int("seed", seed, 1, 2**31 - 1)
    require_range("beta", beta_deg, 0.0, 90.0, "deg")
    if math.tan(math.radians(beta_deg)) > FH_TOLERANCE:
        # One theta_r* for both half-strokes makes every beat symmetric: its mean force is normal
        # to the stroke plane, so |F_h| / F_v = tan(beta) for every candidate (tested).
        raise InputError(f"beta = {beta_deg:g} deg: the thorax's beat is symmetric, so |F_h| / F_v = tan(beta) = "
                         f"{math.tan(math.radians(beta_deg)):.3g} > {FH_TOLERANCE:g} for every design and none can "
                         f"hover; the allowed range is [0, {math.degrees(math.atan(FH_TOLERANCE)):.3g}] deg (balancing "
                         "F_h needs an asymmetric clamp, which the thorax does not have)")
    require_range("sigma0", sigma0, 0.0, 1.0, lo_open=True)
    if not isinstance(elitist, bool):
        raise InputError(f"elitist = {elitist!r} must be True or False")
    if min_fv is not None and min_fv != "baseline":
        require_range("min_fv", min_fv, 0.0, 1e6, "N", lo_open=True)
    if carry_over is not None:
        require_range("carry_over", carry_over, 0.0, 1.0, lo_open=True)
    if verify_weight is not None:
        require_range("verify_weight", verify_weight, 0.0, 1e6)
    from mjflap.aero import check_sweep_model
    if physics != NO_AERO:
        check_sweep_model(physics, "physics")
    from mjflap.paper.points import lab_task
    flapper_lab = lab_task(lab_config)      # validates the lab keywords before any work
    engine = check_engine(engine, workers)  # and the engine (Dask installed where asked for)
    fix = dict(fix or {})
    base = (base or ThoraxParams()).with_(beta_deg=float(beta_deg), **fix)   # validates the fixed values
    names = [n for n in SEARCH_SPACE if n not in fix]
    if not names:
        raise InputError("every searched parameter is fixed; leave at least one free")
    n = len(names)
    if popsize is None:
        popsize = 4 + int(3 * math.log(n))
    require_int("popsize", popsize, 2, 1000)
    generations = max(1, budget // popsize)
    # The output folder is judged before any work (a stored search of other code is refused at once).
    stored = None
    if directory is not None:
        directory = check_out_dir(directory, MARKER)
        stored = _stored_search(directory, resume)
    config = _search_config(budget=budget, popsize=popsize, seed=seed, physics=physics, beta_deg=beta_deg,
                            objective=objective, min_fv=min_fv, carry_over=carry_over, fix=fix, names=names,
                            verify_weight=verify_weight, elitist=elitist, sigma0=sigma0, max_cycles=max_cycles,
                            base=base, cma=cma)
    if stored is not None:   # judged before the baseline flies; min_fv is judged again once known
        _check_same_search(stored, config, directory, skip=("min_fv",) if min_fv == "baseline" else ())
    try:
        base_run = simulate_thorax(base, physics=physics, max_cycles=max_cycles)
    except SimulationError as e:
        raise SimulationError(f"the baseline ({baseline_label(config)} parameters, physics {physics}) "
                              f"failed, so there is nothing to design against: {e}") from None
    if min_fv == "baseline":
        if base_run.metrics is None or not base_run.metrics.Fv > 0:
            raise InputError("the baseline has no vertical force to require of the design; give --min-fv N or none")
        min_fv = float(base_run.metrics.Fv)
    # The carry-over penalty per unit excess, in the objective's own unit: verify_weight times the
    # baseline's objective (so the same weight means the same thing for every objective).
    bm = base_run.metrics
    verify_scale = None
    if carry_over is not None and verify_weight and bm is not None and bm.Fv > 0 and bm.D > 0:
        verify_scale = float(verify_weight * abs(_cost(bm.Fv, bm.D, objective, base_run.energy.drive)))
    z0 = [min(max(_encode(k, getattr(base, k)), 0.0), 1.0) for k in names]
    if n == 1:
        z0.append(0.5)   # cma samples in two or more dimensions: one free parameter gets an inert partner
    config["min_fv"] = min_fv
    own_tmp = directory is None
    directory = tempfile.mkdtemp(prefix="mjflap-design-") if own_tmp else directory
    evdir = os.path.join(directory, EVALUATIONS)
    search_path = os.path.join(directory, SEARCH_FILE)
    if stored is not None:
        _check_same_search(stored, config, directory)
        if config["budget"] > stored.get("budget", 0):      # a longer search from here on
            write_text(search_path, _search_text(config))
    else:
        if not own_tmp:
            claim_dir(directory, MARKER)   # marks the folder as mjflap's design folder
        write_text(search_path, _search_text(config))

    rng = np.random.default_rng(seed)
    opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed, "CMA_elitist": elitist, "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0, "verb_filenameprefix": os.path.join(directory, ".cma-"),
            "randn": lambda *shape: rng.standard_normal(shape), "maxfevals": generations * popsize}
    es = cma.CMAEvolutionStrategy(z0, sigma0, opts)
    evaluations, best, best_any = [], None, None

    def best_text():   # reads the search's current best at each call
        if best is None:
            return "no feasible design yet" if best_any is None else \
                f"best {objective} {best_any['objective']:.6g}, none verifiable"
        return f"best {objective} {best['objective']:.6g}" + (" (verifiable)" if carry_over else "")

    try:
        # One pool or cluster for every generation (a Dask cluster starts once, not per generation).
        with open_engine(engine, workers, notice=notice) as eng:
            for g in range(generations):
                Z = es.ask()
                tasks = []
                for k, z in enumerate(Z):
                    p = base.with_(**{name: _decode(name, zi) for name, zi in zip(names, z)})
                    tasks.append({"id": f"g{g:04d}-{k:02d}", "params": records.to_json(p), "physics": physics,
                                  "model": physics, "cycles": max_cycles, "beta_deg": float(beta_deg),
                                  "objective": objective, "min_fv": min_fv, "carry_over": carry_over,
                                  "verify_scale": verify_scale,
                                  "z": [float(v) for v in z]})

                res = run_points(tasks, evdir, evaluate_candidate, resume=True, valid=is_evaluation,
                                 progress=_generation_progress(progress, g, generations, popsize, best_text),
                                 label=f"generation {g}", engine=eng)
                gen = [res[t["id"]] for t in tasks]
                for t, e in zip(tasks, gen):
                    if e.get("z") != t["z"] or e.get("params") != t["params"]:
                        raise InputError(f"{os.path.join(evdir, t['id'] + '.json')!r} does not belong to this "
                                         "search (its candidate differs from the one re-derived from the seed); "
                                         "use another --out")
                es.tell(Z, [e["fitness"] for e in gen])
                evaluations += gen
                for e in gen:
                    if e["feasible"] and (best_any is None or e["objective"] < best_any["objective"]):
                        best_any = e
                    if eligible_as_best(e, carry_over) and (best is None or e["objective"] < best["objective"]):
                        best = e
                if progress is not None:
                    progress(g, generations, popsize, popsize, best_text(), finished=True)
                stop = {k: v for k, v in es.stop().items() if k not in ("maxfevals", "maxiter")}
                if stop:
                    break
    finally:
        for f in os.listdir(directory):
            if f.startswith(".cma-"):
                os.unlink(os.path.join(directory, f))
    stop_all = {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in es.stop().items()}
    converged = any(k not in ("maxfevals", "maxiter") for k in es.stop())

    baseline = {**_summary(base_run, base), "note": "the base parameters (default: Fig. 4's) at the same beta"}
    best_out, best_steady, fc, e4 = None, None, None, None
    if best is not None:
        bp = ThoraxParams(**best["params"])
        br = simulate_thorax(bp, physics=physics, max_cycles=max_cycles)
        g, k = _gen_index(best["id"])
        best_out = {"id": best["id"], "generation": g, "objective": best["objective"], **_summary(br, bp),
                    "carry_over_error": best.get("carry_over_error")}
        best_steady = _steady_dict(br)
        if check_flapper and physics != NO_AERO:
            fc = flapper_check(br, beta_deg=beta_deg, physics=physics, lab_config=lab_config, key=best["id"])
    if exp4 and physics != NO_AERO:
        # at the best design's Reynolds number (the baseline's when there is no best)
        from mjflap.paper.optimise import ModelEvaluator, optimise_beta
        re = base_run.Re if best_out is None else best_out["Re"]
        e4 = records.to_json(optimise_beta(ModelEvaluator(model=physics, re=re), beta_deg).record(re=re))
    unverified = None
    if best_any is not None and best_any is not best:
        up = ThoraxParams(**best_any["params"])
        ur = simulate_thorax(up, physics=physics, max_cycles=max_cycles)
        g, k = _gen_index(best_any["id"])
        unverified = {"id": best_any["id"], "generation": g, "objective": best_any["objective"], **_summary(ur, up),
                      "carry_over_error": best_any.get("carry_over_error")}
        if check_flapper and physics != NO_AERO:
            unverified["flapper_check"] = flapper_check(ur, beta_deg=beta_deg, physics=physics,
                                                        lab_config=lab_config, key=best_any["id"])
    if own_tmp:
        shutil.rmtree(directory, ignore_errors=True)
    config = {**config, "flapper_lab": flapper_lab["lab"]}
    return DesignResult(config=config, best=best_out, best_unverified=unverified, baseline=baseline,
                        exp4_optimum=e4, flapper_check=fc,
                        evaluations=tuple(evaluations), generations=len(evaluations) // popsize,
                        converged=converged, stop=stop_all, infeasible=sum(not e["feasible"] for e in evaluations),
                        wall_s=time.perf_counter() - t0, best_steady=best_steady,
                        baseline_steady=_steady_dict(base_run))


def stderr_progress():
    """A bar per generation with the best so far: redrawn on a terminal, one line per finished
    generation otherwise."""
    tty = sys.stderr.isatty()
    start = time.perf_counter()

    def report(g, G, done, pop, best_text, finished=False):
        el = time.perf_counter() - start
        if tty:
            bar = "#" * int(20 * done / max(pop, 1))
            print(f"\r  generation {g + 1}/{G} [{bar:<20}] {done}/{pop} {el:6.1f} s {best_text[:40]:<40}",
                  end="", file=sys.stderr, flush=True)
            if finished:
                print(file=sys.stderr)
        elif finished:
            print(f"  generation {g + 1}/{G} {el:.1f} s {best_text}", file=sys.stderr, flush=True)
    return report


# ----------------------------------------------------------------------------- figure
def baseline_label(config: dict) -> str:
    """What the baseline is: Fig. 4's parameters, or the base with the search's fixed values."""
    return "baseline (Fig. 4 with --fix)" if config.get("fixed") else "Fig. 4"


def design_figure(result: DesignResult) -> bytes:
    """design.png: convergence; the best steady beat against the baseline's (Fig. 4); the best's
    fitted kinematics against the Exp. 4 optimum's."""
    from mjflap.paper.figures import png, subplots
    fig, axes = subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    ev = result.evaluations
    obj = result.config["objective"]
    feas = [(i, e["objective"]) for i, e in enumerate(ev) if e["feasible"]]
    if feas:
        i, v = zip(*feas)
        ax.plot(i, v, ".", ms=4, color="0.6", label="feasible candidates")
        ax.plot(i, np.minimum.accumulate(v), "-", color="C0", label="best so far, any feasible")
    carry = result.config.get("carry_over")
    ver = [(i, e["objective"]) for i, e in enumerate(ev) if eligible_as_best(e, carry)]
    if ver and carry is not None:
        i2, v2 = zip(*ver)
        ax.plot(i2, np.minimum.accumulate(v2), "-", color="C2", label="best so far, verifiable (design.json best)")
    bad = [i for i, e in enumerate(ev) if not e["feasible"]]
    if bad and feas:
        ax.plot(bad, [max(v)] * len(bad), "x", ms=4, color="C3", label=f"infeasible ({len(bad)})")
    if obj == "cost":
        ax.set_yscale("log")
    ax.set_xlabel("evaluation")
    ax.set_ylabel({"cost": "Eq. 22 cost J", "fv-over-d": r"$-\bar F_v/\bar D$", "power-per-lift": "P / F_v (W/N)"}[obj])
    ax.set_title("convergence")
    if ax.get_legend_handles_labels()[0]:   # nothing to label when no candidate was feasible
        ax.legend(fontsize=7)
    ax = axes[1]
    b = result.baseline_steady
    base = baseline_label(result.config)
    ax.plot(b["t_over_T"], b["theta_f_deg"], "--", color="C0", label=base + r" $\theta_f$")
    ax.plot(b["t_over_T"], b["theta_r_deg"], "--", color="C1", label=base + r" $\theta_r$")
    if result.best_steady is not None:
        s = result.best_steady
        ax.plot(s["t_over_T"], s["theta_f_deg"], "-", color="C0", label=r"design $\theta_f$")
        ax.plot(s["t_over_T"], s["theta_r_deg"], "-", color="C1", label=r"design $\theta_r$")
    ax.set_xlabel("t / T")
    ax.set_ylabel("deg")
    title = "steady beat"
    if result.best is not None:
        title += (f": design F_v/D {result.best['metrics']['Fv_over_D']:.3f}, "
                  f"{base} {result.baseline['metrics']['Fv_over_D']:.3f}")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax = axes[2]
    from mjflap.geometry.kinematics import KinematicParams, flap_reference, rotation_reference_grid
    s_ = np.arange(256) / 256
    if result.flapper_check is not None:
        k = result.flapper_check["kinematics"]
        kp = KinematicParams(theta_f_deg=k["theta_f_deg"], alpha_d_deg=k["alpha_d_deg"], alpha_u_deg=k["alpha_u_deg"],
                             phi_r_deg=k["phi_r_deg"], delta_t=k["delta_t"], beta_deg=k["beta_deg"],
                             harmonics=[(h["c_over_c1"], h["theta_n_rad"]) for h in k["harmonics"]])
        ax.plot(s_, np.degrees(flap_reference(s_, 1.0, kp)[0]), "-", color="C0", label=r"design (fitted) $\theta_f$")
        ax.plot(s_, np.degrees(rotation_reference_grid(1.0, kp, 256)[0]), "-", color="C1",
                label=r"design (fitted) $\theta_r$")
    if result.exp4_optimum is not None:
        o = result.exp4_optimum
        kp = KinematicParams(theta_f_deg=o["Theta_f_deg"], alpha_d_deg=o["alpha_d_deg"], alpha_u_deg=o["alpha_u_deg"],
                             phi_r_deg=o["phi_r_deg"], beta_deg=o["beta_deg"])
        ax.plot(s_, np.degrees(flap_reference(s_, 1.0, kp)[0]), ":", color="C0", label=r"Exp. 4 optimum $\theta_f$")
        ax.plot(s_, np.degrees(rotation_reference_grid(1.0, kp, 256)[0]), ":", color="C1",
                label=r"Exp. 4 optimum $\theta_r$")
        ax.set_title(f"kinematics (flapper time origin): Exp. 4 optimum F_v/D {o['Fv_over_D']:.3f}", fontsize=9)
    ax.set_xlabel("t / T")
    ax.set_ylabel("deg")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"mjflap design: {len(ev)} evaluations, {result.generations} generations, "
                 f"physics {result.config['physics']}, beta {result.config['beta_deg']:g} deg", fontsize=10)
    fig.tight_layout()    # keeps each panel's axis labels clear of its neighbour
    return png(fig)


__all__ = ["SEARCH_SPACE", "OBJECTIVES", "DesignResult", "design", "evaluate_candidate", "fitted_kinematics",
           "record_design", "design_blueprint",
           "flapper_check", "parse_fix", "design_figure", "stderr_progress"]


# ----------------------------------------------------------------------------- rerun recording
GENERATION = "generation"
"""The rerun timeline of a design search (sequence: one step per generation)."""


def record_design(result: DesignResult, rec) -> None:
    """The search on the ``generation`` timeline: design/objective/{best_so_far, generation_best}
    (the objective of the best candidate chosen as design.json's ``best`` is: verifiable when the
    carry-over rule is on), design/feasible (feasible candidates per generation), design/params/NAME
    (the best-so-far design's searched parameters, scaled to [0, 1] within their bounds) and
    design/candidates/K/objective (each candidate's objective, feasible ones only)."""
    import rerun as rr

    def send(path, index, values):
        rec.send_columns(path, indexes=[rr.TimeColumn(GENERATION, sequence=np.asarray(index, dtype=np.int64))],
                         columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)), strict=True)

    by_gen = {}
    for e in result.evaluations:
        by_gen.setdefault(_gen_index(e["id"])[0], []).append(e)
    gens = sorted(by_gen)
    names = result.config["searched"]
    best, rows = None, []
    carry = result.config.get("carry_over")
    for g in gens:
        feas = [e for e in by_gen[g] if e["feasible"]]
        pick = [e for e in feas if eligible_as_best(e, carry)]   # chosen as design.json's best is
        gbest = min(pick, key=lambda e: e["objective"]) if pick else None
        if gbest is not None and (best is None or gbest["objective"] < best["objective"]):
            best = gbest
        rows.append((g, len(feas), gbest, best))
    send("design/feasible", gens, [r[1] for r in rows])
    have = [r for r in rows if r[3] is not None]
    if have:
        send("design/objective/best_so_far", [r[0] for r in have], [r[3]["objective"] for r in have])
        for name in names:
            send(f"design/params/{name}", [r[0] for r in have],
                 [_encode(name, r[3]["params"][name]) for r in have])
    gb = [r for r in rows if r[2] is not None]
    if gb:
        send("design/objective/generation_best", [r[0] for r in gb], [r[2]["objective"] for r in gb])
    for k in range(result.config["popsize"]):
        pts = [(g, e["objective"]) for g in gens for e in by_gen[g] if _gen_index(e["id"])[1] == k and e["feasible"]]
        if pts:
            send(f"design/candidates/{k}/objective", [p[0] for p in pts], [p[1] for p in pts])


def design_blueprint():
    import rerun.blueprint as rrb
    return rrb.Blueprint(rrb.Vertical(rrb.TimeSeriesView(origin="/design/objective", name="objective"),
                                      rrb.TimeSeriesView(origin="/design/params",
                                                         name="best design, scaled parameters"),
                                      rrb.TimeSeriesView(origin="/design/feasible", name="feasible candidates")))
