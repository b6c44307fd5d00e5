"""A finished design search and the files it writes: design.json (``DesignRecord``), history.csv
(one row per evaluation) and, through ``DesignResult.save``, the whole folder a search resumes from.

Input: what the search found (``DesignResult``'s attributes: evaluations as ``EvaluationRecord``
JSON data, candidates as ``DesignCandidate`` JSON data, the search's settings). Outputs: the
record, the CSV text, the folder (all or nothing, design.json last) and the rerun recording.
Forces are in N, powers in W, angles in deg, ratios dimensionless (``METRIC_UNITS``). The figure
and the recording are drawn by ``drawing``; nothing here flies.
"""
from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.lab.analysis import METRICS
from mjflap.output.atomic import write_dir
from mjflap.output.versions import versions
from mjflap.paper.design.candidate import id_parts
from mjflap.paper.design.config import SEARCH_FILE, search_text
from mjflap.paper.design.flapper import FlapperCheck
from mjflap.paper.optimise import OptimumRecord
from mjflap.thorax.params import ThoraxParams
from mjflap.thorax.steady_state import ThoraxResult

MARKER = "design.json"
"""The file that marks a finished search's folder (written last)."""
EVALUATIONS = "evaluations"
"""The folder of the evaluation files, gGGGG-KK.json."""


def metrics_of(d: dict) -> dict:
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
            g, k = id_parts(e["id"])
            met = metrics_of(e)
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
        from mjflap.paper.design.drawing import design_figure  # the one way into the drawing
        settings = {k: v for k, v in self.config.items() if k != "flapper_lab"}
        write_dir(directory, marker=MARKER, files={
            **{f"{EVALUATIONS}/{e['id']}.json": json.dumps(e) + "\n" for e in self.evaluations},
            SEARCH_FILE: search_text(settings),
            "history.csv": self.history_csv(),
            "design.png": design_figure(self),
            MARKER: records.dumps(self.record())})

def steady_curves(r: ThoraxResult) -> dict:
    """{t_over_T, theta_f_deg, theta_r_deg} of a steady beat, at most ~400 samples of each."""
    th = r.steady.theta
    n = th.shape[0]
    step = max(1, n // 400)
    return {"t_over_T": (np.arange(n) / n)[::step].tolist(), "theta_f_deg": np.degrees(th[::step, 0]).tolist(),
            "theta_r_deg": np.degrees(th[::step, 1]).tolist()}


def candidate_summary(r: ThoraxResult, params: ThoraxParams) -> dict:
    """{params, metrics, Re, cycles} of a ThoraxResult flown with ``params`` (a ``DesignCandidate``'s fields)."""
    rot = r.rotation
    d = {"measured": {} if r.metrics is None else records.to_json(r.metrics), "Theta_f_deg": r.theta_f_deg,
         "drive_W": r.energy.drive,
         "rotation": None if rot is None else {"alpha_d_deg": rot.alpha_d_deg, "alpha_u_deg": rot.alpha_u_deg,
                                               "phi_r_deg": rot.phi_r_deg, "flip_duration_T": rot.flip_duration}}
    return {"params": records.to_json(params), "metrics": metrics_of(d), "Re": r.Re, "cycles": r.cycles}
