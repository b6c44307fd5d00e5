"""One candidate of the design search: a thorax flown to its periodic steady state and scored.

Input: a task (``evaluate_candidate``'s docstring lists its keys: ThoraxParams fields in their
units, the air, the cycle limit, beta in deg, the objective, the least F_v in N, the carry-over
tolerance and the carry-over penalty per unit excess). Output: the candidate's
``EvaluationRecord`` as JSON data (evaluations/gGGGG-KK.json), never an exception for a bad
candidate.

Constraints (a candidate that violates one is *infeasible*): it settles within the cycle limit,
with valid parameters and a passive flip; Theta_f <= THETA_F_MAX_DEG (Eq. 23); |mean F_h| <=
FH_TOLERANCE mean F_v for beta != 0 (Eq. 26); mean F_v > 0 and >= ``min_fv`` N.

Fitness (what CMA-ES ranks; it uses ranks only): a feasible candidate's objective (``objective``:
Eq. 22, -F_v/D or drive power / F_v, minimised) plus, when ``verify_scale`` is given, verify_scale
x (|carry-over error| - tolerance) where that is positive; an infeasible candidate's
INFEASIBLE_BASE plus its violation, the sum of each missed constraint's dimensionless excess
(e.g. (Theta_f - 90 deg) / 90 deg, (min_fv - F_v) / min_fv; fixed amounts for no flip, no lift,
no steady state, invalid parameters). The carry-over error is the analysis model's F_v/D on the
beat's fitted Eq. 17-18 kinematics over the beat's own, minus 1: a candidate within the
tolerance is *verifiable* (the flapper, which flies only Eq. 17-18, can check it).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from mjflap import records
from mjflap.errors import InputError, SimulationError
from mjflap.geometry.wing import AIR_DENSITY
from mjflap.lab.analysis import CycleMetrics
from mjflap.output.versions import digest_holds, input_hash, versions, with_digest
from mjflap.paper.design.flapper import fitted_kinematics
from mjflap.thorax.params import ThoraxParams
from mjflap.thorax.steady_state import ThoraxResult, simulate_thorax

W2_OVER_W1 = 3000.0
"""Eq. 22's weight ratio (w1 = 1 N^2), as in Exp. 4."""
FH_TOLERANCE = 1e-3
"""|mean F_h| / mean F_v allowed for beta != 0 (the hovering constraint, Eq. 26)."""
THETA_F_MAX_DEG = 90.0
"""Eq. 23's upper bound on Theta_f."""
INFEASIBLE_BASE = 1e12
"""Fitness of an infeasible candidate: this plus its violation, so every infeasible candidate ranks
below every feasible one (a penalty proportional to the violation alone would let a better
objective outweigh it beyond Theta_f = 90 deg, where the objective keeps improving)."""
OBJECTIVES = ("cost", "fv-over-d", "power-per-lift")
OBJECTIVE_UNITS = {"cost": "N^-2", "fv-over-d": "-", "power-per-lift": "W/N"}
"""The unit of each objective (``objective_value``): Eq. 22 with w1 = 1 N^2, -F_v/D, drive power / F_v."""
_OBJECTIVE_UNITS_SAID = ", ".join(f"{k}: {v}" for k, v in OBJECTIVE_UNITS.items())


def evaluation_id(generation: int, index: int) -> str:
    """gGGGG-KK: the id (and file name) of the ``index``-th candidate of ``generation`` (0-based)."""
    return f"g{generation:04d}-{index:02d}"


def id_parts(pid: str) -> tuple[int, int]:
    """(generation, index) of an evaluation id gGGGG-KK."""
    g, k = pid.split("-")
    return int(g[1:]), int(k)


def objective_value(fv: float, d: float, objective: str, drive: float) -> float:
    """The objective (to minimise, in OBJECTIVE_UNITS) of a beat of mean F_v ``fv`` N, mean |D| ``d``
    N and mean drive power ``drive`` W."""
    if objective == "cost":
        return (1.0 / fv) ** 2 + W2_OVER_W1 * (d / fv) ** 2
    if objective == "fv-over-d":
        return -fv / d
    return drive / fv


def carry_over_error(result: ThoraxResult, beta_deg: float, physics: str) -> float:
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
    content_sha256: str = records.quantity("", "SHA-256 of the file's other fields: --resume evaluates an edited file "
                                               "again", default="")


def is_evaluation(task: dict, stored: Any) -> bool:
    """Whether ``stored`` (a parsed evaluation file of ``task``) is an ``EvaluationRecord`` of this
    schema version; any other is evaluated again on --resume."""
    return digest_holds(stored) and records.parses(EvaluationRecord, stored)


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
        _score(r, task, out)
    if out["fitness"] is None:
        out["fitness"] = out["objective"] + out.get("verify_penalty", 0.0) if out["feasible"] else \
            INFEASIBLE_BASE + out["violation"]
    out["wall_s"] = time.perf_counter() - t0
    # the sweep engine's --resume refuses an evaluation of other code or other inputs with these
    out["versions"] = versions()
    out["input_hash"] = input_hash(task)
    return with_digest(records.to_json(EvaluationRecord(**out)))


def _score(r: ThoraxResult, task: dict, out: dict) -> None:
    """Fill ``out`` with the steady beat ``r``'s metrics, its constraints and its objective."""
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
        raw = float(objective_value(m.Fv, m.D, task["objective"], r.energy.drive))
    out["objective_raw"] = raw
    if violations:
        out.update(reason="; ".join(v[0] for v in violations), violation=float(sum(v[1] for v in violations)))
        return
    out["feasible"] = True
    out["objective"] = raw
    if task.get("carry_over") is not None:
        # a selection criterion, and (verify_scale) a graded penalty that steers the search
        # towards what the flapper can verify; never a constraint
        err = carry_over_error(r, task["beta_deg"], task["physics"])
        out["carry_over_error"] = err
        out["verifiable"] = bool(abs(err) <= task["carry_over"])
        if task.get("verify_scale"):
            excess = max(abs(err) - task["carry_over"], 0.0) if math.isfinite(err) else 1.0
            out["verify_penalty"] = task["verify_scale"] * excess


def eligible_as_best(e: dict, carry_over: float | None) -> bool:
    """Whether an evaluation may become design.json's ``best``: feasible, and verifiable when the
    carry-over rule is on (``carry_over`` is its tolerance, None when off)."""
    return bool(e["feasible"] and (carry_over is None or e.get("verifiable")))
