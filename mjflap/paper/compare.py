"""How much the choice of aerodynamics matters: fly the same kinematics with every physics model
and analyse each "measurement" with one analysis model, as the lab analysed real air with the
paper's model (``mjflap compare``).

Cases: the nominal kinematics, and the Exp. 3 alpha* sweep (Theta_f = 90 deg, alpha* 10..70 by 5,
phi_r = 0, Re = 18,326). For each physics model also the Sec. III.C calibration
(``calibration.calibrate``): the paper-model coefficients that physics would have led the lab to.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

from mjflap import records
from mjflap.aero import check_sweep_model, model_names
from mjflap.engine.sweep import EngineConfig, check_engine, finished_points, open_engine, run_points
from mjflap.errors import InputError, require_int
from mjflap.geometry.kinematics import KinematicParams
from mjflap.geometry.wing import load_planform
from mjflap.lab.imperfections import point_seed
from mjflap.lab.runner import RunConfig
from mjflap.output.atomic import SavedAsFolder, check_out_dir, claim_dir
from mjflap.output.versions import versions
from mjflap.paper.calibration import CALIBRATION_ALPHAS_DEG, Beat, CalibrationRecord, identify
from mjflap.paper.points import check_point_lab, fly_point, is_point, lab_task

EXP3_ALPHAS_DEG = tuple(float(a) for a in range(10, 75, 5))
EXP3_THETA_F_DEG = 90.0
METRICS = ("CL", "CD", "L_over_D", "P_total")
COMPARE_MARKER = "compare.json"
"""The file that marks a complete compare folder (written last)."""
POINTS_DIR = os.path.join("points", "compare")
"""Where in a compare folder each flight's point file goes (ID.json)."""


@dataclass(frozen=True)
class ComparePoint:
    """One flight.

    Attributes:
        physics: aero model acting in the rig.
        case: "nominal" or "exp3".
        alpha_deg: deg, alpha* of the kinematics.
        theta_f_deg: deg, Theta_f.
        measured: {CL, CD, L_over_D, P_total (W)} from the simulated sensor.
        model: the same from the analysis model on the encoder kinematics.
    """
    physics: str
    case: str
    alpha_deg: float
    theta_f_deg: float
    measured: dict
    model: dict

    def error(self, key: str) -> float:
        """Relative error of the analysis model against the measurement (model / measured - 1)."""
        m = self.measured[key]
        return self.model[key] / m - 1.0 if m else float("nan")


@dataclass(frozen=True)
class ComparePointRecord:
    """One flight of the comparison."""
    physics: str = records.quantity("", "the air acting in the rig")
    case: str = records.quantity("", "nominal or exp3")
    alpha_deg: float = records.quantity("deg", "alpha* of the kinematics")
    theta_f_deg: float = records.quantity("deg", "Theta_f")
    measured: dict[str, float | None] = records.quantity("", "CL, CD, L_over_D (-), P_total (W) from the sensor")
    model: dict[str, float | None] = records.quantity("", "the same from the analysis model")
    model_error: dict[str, float | None] = records.quantity("-", "model / measured - 1 (null where measured is 0)")


@dataclass(frozen=True)
class CompareRecord(records.Record):
    """Every air flown on the rig and analysed with one model (``mjflap compare``)."""
    SCHEMA: ClassVar[str] = "compare"
    TITLE: ClassVar[str] = "compare.json: every air flown and analysed with one model (mjflap compare)"
    physics: list[str] = records.quantity("", "the airs, in order")
    model_name: str = records.quantity("", "the analysis model")
    Re: float = records.quantity("-", "Reynolds number of every flight")
    cycles: int = records.quantity("", "measured beats per flight")
    points: list[ComparePointRecord] = records.quantity("", "the flights")
    calibration: list[CalibrationRecord] = records.quantity("", "Sec. III.C coefficients identified per air")
    wall_s: float = records.quantity("s", "wall time")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")


@dataclass(frozen=True)
class CompareResult(SavedAsFolder):
    """Every physics model flown and analysed.

    Attributes:
        physics: physics model names, in order.
        model: analysis model name.
        re: Reynolds number of every flight.
        cycles: measured beats per flight.
        points: the flights.
        calibrations: Sec. III.C coefficients identified per physics model (may be empty).
        wall_s: s, wall time.
    """

    MARKER: ClassVar[str] = COMPARE_MARKER
    physics: tuple
    model: str
    re: float
    cycles: int
    points: tuple
    calibrations: tuple = field(default=())
    wall_s: float = 0.0

    def record(self) -> CompareRecord:
        """compare.json, the record of ``mjflap compare --json`` (``mjflap schema compare``)."""
        return CompareRecord(
            physics=list(self.physics), model_name=self.model, Re=self.re, cycles=self.cycles,
            points=[ComparePointRecord(physics=p.physics, case=p.case, alpha_deg=p.alpha_deg, theta_f_deg=p.theta_f_deg,
                                       measured=p.measured, model=p.model,
                                       model_error={k: p.error(k) for k in METRICS}) for p in self.points],
            calibration=[c.record() for c in self.calibrations], wall_s=self.wall_s, versions=versions())

    def files(self) -> dict:
        """{name: text or PNG bytes} of the output folder: compare.json (``record``), compare.csv
        (one row per flight), compare.png, and calibration.csv when calibrations were made."""
        from mjflap.paper.figures import compare_figure
        files = {"compare.json": records.dumps(self.record()),
                 "compare.csv": rows_text(*compare_rows(self)),
                 "compare.png": compare_figure(self)}
        if self.calibrations:
            files["calibration.csv"] = rows_text(*calibration_rows(self.calibrations))
        return files



def _metrics(d: dict) -> dict:
    return {k: (float("nan") if d[k] is None else d[k]) for k in METRICS}


def _params(p: KinematicParams) -> dict:
    return {"theta_f_deg": p.theta_f_deg, "alpha_d_deg": p.alpha_d_deg, "alpha_u_deg": p.alpha_u_deg,
            "phi_r_deg": p.phi_r_deg, "delta_t": p.delta_t, "beta_deg": p.beta_deg}


def compare_models(physics: Sequence[str] | None = None, *, model: str = "paper", cycles: int = 3,
                   with_calibration: bool = True, alphas_deg: Sequence[float] = EXP3_ALPHAS_DEG,
                   progress: Callable[[int, int, str], None] | None = None,
                   lab_config: dict | None = None, workers: int | None = None, engine: str | EngineConfig | None = None,
                   notice: Callable[[str], None] | None = None, out: str | None = None,
                   resume: bool = False) -> CompareResult:
    """Fly the nominal case and the Exp. 3 sweep with each physics model (default: all) and
    analyse every flight with ``model``. ``progress(done, total, label)`` after each flight.
    ``lab_config``: RunConfig keywords of the lab (lab, tare, lab_truth, ft_bias, ft_noise).
    The flights (and the calibration's) run on ``engine`` ("local", "dask" or an EngineConfig)
    with ``workers`` processes; results do not depend on either (every flight's seed comes from
    its name, never from the worker). ``notice(text)``: the engine's one-line messages.

    ``out``: the output folder of ``mjflap compare --out`` (``CompareResult.save`` writes its
    files): each flight's point file goes to ``OUT/points/compare/ID.json`` as it finishes, and
    ``resume`` reads the finished ones back instead of flying them, with the replay's checks
    (same settings, mjflap version, input hash, lab and seed), all made before anything flies or
    is written. Without ``resume`` a folder holding finished points is refused.

    Returns:
        every flight's measured and model metrics, and the calibrations.

    Raises:
        InputError: an unknown model name, ``cycles`` outside [1, 100], a bad lab configuration, worker
            count, engine or ``out``, an engine whose packages are missing, or finished points in ``out``
            that this run may not reuse (or any, without ``resume``).
        OutputError: another mjflap process is writing ``out``.
        SimulationError: a flight diverged.
    """
    lab = lab_task(lab_config)          # a bad lab is refused before any engine starts
    start = time.perf_counter()
    require_int("cycles", cycles, 1, 100)
    names = tuple(physics) if physics else tuple(model_names())
    for n in names + (model,):
        check_sweep_model(n)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"physics {twice[0]!r} is named twice; name each model once")
    engine = check_engine(engine, workers)
    base = RunConfig()
    cases = [("nominal", KinematicParams())] + [
        ("exp3", KinematicParams(theta_f_deg=EXP3_THETA_F_DEG, alpha_d_deg=a, alpha_u_deg=a)) for a in alphas_deg]
    tasks = []
    for name in names:
        for i, (case, params) in enumerate(cases):
            # each flight its own noise seed, from its name (as the replay's sweep points)
            seed = point_seed(f"compare/{name}/{case}/a{params.alpha_d_deg:g}")
            tasks.append({"id": f"{name}_{case}_{i}", "params": _params(params), "re": base.re,
                          "cycles": int(cycles), "physics": name, "model": model, "beats": False, "case": case,
                          "seed": seed, **lab})
        if with_calibration:     # calibration.calibrate's flights (and seeds): the paper model analyses them
            for a in CALIBRATION_ALPHAS_DEG:
                tasks.append({"id": f"{name}_calibration_a{a:g}", "params": _params(KinematicParams(
                    alpha_d_deg=a, alpha_u_deg=a)), "re": base.re, "cycles": int(cycles), "physics": name,
                    "model": "paper", "beats": True, "case": "calibration",
                    "seed": point_seed(f"calibration/{name}/a{a:g}"), **lab})
    if out is None:
        with open_engine(engine, notice=notice) as eng:
            res = run_points(tasks, None, fly_point, valid=is_point, progress=progress, label="compare", engine=eng)
    else:
        res = _fly_into(out, tasks, resume, progress, engine, notice)
    points, calibrations = [], []
    strips = load_planform(base.planform).strips(base.strips)
    for name in names:
        mine = [t for t in tasks if t["physics"] == name]
        for t in mine:
            if t["case"] != "calibration":
                r = res[t["id"]]
                points.append(ComparePoint(physics=name, case=t["case"], alpha_deg=r["kinematics"]["alpha_d_deg"],
                                           theta_f_deg=r["kinematics"]["theta_f_deg"], measured=_metrics(r["measured"]),
                                           model=_metrics(r["model"])))
        if with_calibration:
            beats = [Beat.from_point(res[t["id"]]) for t in mine if t["case"] == "calibration"]
            calibrations.append(identify(beats, name, strips, base.rho, int(cycles)))
    return CompareResult(physics=names, model=model, re=base.re, cycles=int(cycles), points=tuple(points),
                         calibrations=tuple(calibrations), wall_s=time.perf_counter() - start)


def _fly_into(out: str, tasks: list, resume: bool, progress, engine, notice) -> dict:
    """The flights of ``tasks`` with their point files in ``out``/points/compare (see compare_models)."""
    from mjflap.output.locking import folder_lock
    out = check_out_dir(out, COMPARE_MARKER)
    directory = os.path.join(out, POINTS_DIR)
    # every refusal before any write
    finished_points(tasks, directory, resume=resume, check=check_point_lab, valid=is_point)
    claim_dir(out, COMPARE_MARKER)       # an mjflap folder from now on (resume may write into it)
    with folder_lock(out, wait_s=0.0), open_engine(engine, notice=notice) as eng:
        return run_points(tasks, directory, fly_point, valid=is_point, resume=resume, progress=progress,
                          label="compare", check=check_point_lab, engine=eng)


def compare_rows(result: CompareResult) -> tuple[list, list]:
    """(header, rows) of compare.csv: one row per flight."""
    header = ["physics", "case", "alpha_deg", "theta_f_deg"]
    for k in METRICS:
        header += [f"measured_{k}", f"model_{k}", f"error_{k}"]
    rows = []
    for p in result.points:
        row = [p.physics, p.case, repr(p.alpha_deg), repr(p.theta_f_deg)]
        for k in METRICS:
            row += [repr(p.measured[k]), repr(p.model[k]), repr(p.error(k))]
        rows.append(row)
    return header, rows


def calibration_rows(calibrations) -> tuple[list, list]:
    header = ["physics", "dC1_dalpha_per_rad", "C2", "C_my", "fx_residual_rms_N"]
    return header, [[c.physics, repr(c.dC1_dalpha), repr(c.C2), repr(c.C_my), repr(c.fx_residual_rms)]
                    for c in calibrations]


def rows_text(header, rows) -> str:
    return "\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n"
