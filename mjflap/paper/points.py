"""One point of a sweep: a flight of the virtual flapper from a plain-dict task, reduced to
the plain-dict result that point files, tables and figures read.

This is what the sweep engine runs in its workers; the engine itself knows nothing of it.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.errors import InputError
from mjflap.geometry.kinematic_table import table_from_samples
from mjflap.geometry.kinematics import KinematicsRecord
from mjflap.geometry.wing import load_planform
from mjflap.lab import sensor
from mjflap.lab.analysis import TABLE_METRICS, CycleMetrics
from mjflap.lab.belief import DEFAULT_LAB, content_label, lab_content, load_lab
from mjflap.lab.inertial import rotation_inertial_power
from mjflap.lab.runner import (
    SWEEP_REMEDY,
    RotationPhase,
    RunConfig,
    SensorDrift,
    TrackingRms,
    check_flight,
    run_flapper,
)
from mjflap.lab.tare import LabRecord
from mjflap.output.versions import digest_holds, input_hash, versions, with_digest
from mjflap.paper.experiments import kinematics

BEAT_SIGNALS = ("F_x", "F_z", "M_y", "M_z", "L", "D")
COARSE_BEAT_SAMPLES = 100
"""Samples of the coarse averaged beat every point file keeps (L, D, F_x; for recordings)."""


def fly_point(task: dict) -> dict:
    """One flight (runs in a worker): task = {id, params, re, cycles, physics, model, beats} and
    optionally seed (the point's noise seed), lab (``lab_task``: the lab's RunConfig keywords, the
    lab file as content) and table (``KinematicTable.samples()``, flown at Reynolds number ``re``
    with the point's beta_deg in place of Eqs. 17-18); no file of the driver's is read here."""
    lab_entries = task_lab(task)
    config, params, table = _flight(task, lab_entries)
    r = run_flapper(params, config=config, kinematics=table)
    # Sec. V's inertial effect on passive rotation: the wing's rotational inertial power on the
    # encoder kinematics, beside the measured aerodynamic P_rot (W, cycle means). Like a real lab it
    # uses the lab's belief of the wing (CAD, mass and COM from the tare), never the simulator's.
    p_in = float(np.mean(rotation_inertial_power(r.encoder, r.lab.mass_properties)))
    N = r.beat.t_over_T.size
    idx = np.linspace(0, N, min(N, COARSE_BEAT_SAMPLES), endpoint=False).astype(int)
    beat = None
    if task.get("beats"):
        e = r.encoder
        beat = {"t_over_T": r.beat.t_over_T.tolist(),
                "measured": {k: r.beat.measured[k].tolist() for k in BEAT_SIGNALS},
                "model": {k: r.beat.model[k].tolist() for k in BEAT_SIGNALS},
                "theta_f": sensor.beat_average(e.theta_f, N).tolist(),
                "theta_r": sensor.beat_average(e.theta_r, N).tolist(),
                "dtheta_f": sensor.beat_average(e.dtheta_f, N).tolist(),
                "dtheta_r": sensor.beat_average(e.dtheta_r, N).tolist()}
    record = PointRecord(
        id=task["id"], params=task["params"], kinematics=None if table is not None else r.params.record(),
        table=None if table is None else table.describe(),
        physics=config.physics, model_name=config.model, cycles=config.cycles, seed=config.seed, rho=config.rho,
        planform=config.planform, strips=config.strips,
        lab=r.lab.record(),
        lab_config=lab_record(lab_entries), rotation_phase=RotationPhase(**r.rotation_phase),
        f=r.f, Re=r.Re, K=r.K, tracking_rms_deg=TrackingRms(**r.tracking_rms_deg),
        measured=r.measured, model=r.model, wall_s=r.wall_s, versions=versions(), input_hash=input_hash(task),
        inertial=InertialPower(P_rot_inertial=p_in, P_rot_with_inertia=r.measured.P_rot + p_in),
        beat_coarse={"t_over_T": r.beat.t_over_T[idx].tolist(),
                     **{side: {k: getattr(r.beat, side)[k][idx].tolist() for k in ("F_x", "L", "D")}
                        for side in ("measured", "model")}},
        beat=beat, sensor_drift=r.sensor_drift())
    return with_digest(records.to_json(record))


def _flight(task: dict, lab_entries: dict) -> tuple:
    """(RunConfig, KinematicParams or None, KinematicTable or None) of a task."""
    config = RunConfig(re=task["re"], cycles=task["cycles"], physics=task["physics"], model=task["model"],
                       seed=int(task.get("seed", 0)), **run_lab(lab_entries))
    if task.get("table") is None:
        return config, kinematics(task["params"]), None
    table = table_from_samples({**task["table"], "beta_deg": float(task["params"].get("beta_deg", 0.0))})
    return config, None, table.at_reynolds(task["re"], load_planform(config.planform).strips(config.strips),
                                           config.nu)


def check_point(task: dict) -> None:
    """InputError (one line, naming the point) where ``fly_point(task)`` would be refused before it
    flies (``runner.check_flight``): checked for every point of a sweep before any flies."""
    try:
        config, params, table = _flight(task, task_lab(task))
        check_flight(params, config=config, kinematics=table, remedy=SWEEP_REMEDY)
    except InputError as e:
        raise InputError(f"point {task['id']}: {e}") from None


@dataclass(frozen=True)
class BeatSignals:
    """One side (measured or model) of a point's whole averaged beat, on its t_over_T samples."""
    F_x: list[float] = records.quantity("N", "sensor-frame force x")
    F_z: list[float] = records.quantity("N", "sensor-frame force z")
    M_y: list[float] = records.quantity("N m", "sensor-frame moment y")
    M_z: list[float] = records.quantity("N m", "sensor-frame moment z")
    L: list[float] = records.quantity("N", "lift")
    D: list[float] = records.quantity("N", "drag")


@dataclass(frozen=True)
class PointBeat:
    """A point's whole averaged beat (where its sweep keeps it: the figures of Exps. 2-3 draw it)."""
    t_over_T: list[float] = records.quantity("T", "sample times, fraction of the beat")
    measured: BeatSignals = records.quantity("", "from the simulated sensor")
    model: BeatSignals = records.quantity("", "the analysis model on the encoder kinematics")
    theta_f: list[float] = records.quantity("rad", "encoder flap angle")
    theta_r: list[float] = records.quantity("rad", "encoder rotation angle")
    dtheta_f: list[float] = records.quantity("rad/s", "flap rate")
    dtheta_r: list[float] = records.quantity("rad/s", "rotation rate")


@dataclass(frozen=True)
class CoarseSignals:
    """One side of a point's coarse averaged beat."""
    F_x: list[float] = records.quantity("N", "sensor-frame force x")
    L: list[float] = records.quantity("N", "lift")
    D: list[float] = records.quantity("N", "drag")


@dataclass(frozen=True)
class CoarseBeat:
    """A point's averaged beat at COARSE_BEAT_SAMPLES samples (every point keeps it; recordings draw it)."""
    t_over_T: list[float] = records.quantity("T", "sample times, fraction of the beat")
    measured: CoarseSignals = records.quantity("", "from the simulated sensor")
    model: CoarseSignals = records.quantity("", "the analysis model on the encoder kinematics")


@dataclass(frozen=True)
class InertialPower:
    """Sec. V's inertial effect on the passive rotation, on the lab's belief of the wing."""
    P_rot_inertial: float = records.quantity("W", "mean rotational inertial power on the encoder kinematics")
    P_rot_with_inertia: float = records.quantity("W", "measured aerodynamic P_rot plus the inertial power")


@dataclass(frozen=True)
class TablePoint:
    """What an experiment's table keeps of a point: its kinematics and metrics, without the beats."""
    id: str = records.quantity("", "the point's id in its sweep")
    params: dict = records.quantity("", "the task's kinematic parameters as the experiment file gave them")
    kinematics: KinematicsRecord | None = records.quantity("", "the Eqs. 17-18 kinematics flown; null for a "
                                                               "table's flight")
    table: dict | None = records.quantity("", "the measured beat flown (KinematicTable.describe()), or null")
    physics: str = records.quantity("", "the air")
    model_name: str = records.quantity("", "the analysis model")
    f: float = records.quantity("Hz", "flapping frequency")
    Re: float = records.quantity("-", "Reynolds number (Eq. 20)")
    K: float = records.quantity("-", "reduced frequency (Eq. 20)")
    tracking_rms_deg: TrackingRms = records.quantity("deg", "servo tracking")
    measured: CycleMetrics = records.quantity("", "metrics from the simulated sensor")
    model: CycleMetrics = records.quantity("", "metrics of the analysis model on the encoder kinematics")
    seed: int = records.quantity("", "the point's noise seed")
    rotation_phase: RotationPhase = records.quantity("", "rotation timing")
    inertial: InertialPower = records.quantity("", "the rotation's inertial power")


@dataclass(frozen=True)
class PointRecord(TablePoint, records.Record):
    """One flight of a sweep: a point file under ``points/NAME/`` of a replay or an experiment (a
    ``TablePoint`` with what the flight was flown with and its beats)."""
    SCHEMA: ClassVar[str] = "point"
    TITLE: ClassVar[str] = "a sweep's point file (points/NAME/ID.json of mjflap replay and mjflap experiment)"
    cycles: int = records.quantity("", "measured beats")
    rho: float = records.quantity("kg/m^3", "fluid density")
    planform: str | None = records.quantity("", "the planform file, or null for the paper's wing")
    strips: int = records.quantity("", "blade elements")
    lab: LabRecord = records.quantity("", "the lab's state: source, mass properties, truth, tare, inertia error")
    lab_config: dict = records.quantity("", "the lab the point was flown with")
    wall_s: float = records.quantity("s", "wall time of the flight")
    versions: dict[str, str] = records.quantity("", "the code the point was flown with")
    input_hash: str = records.quantity("", "SHA-256 of the task (what --resume checks)")
    beat_coarse: CoarseBeat = records.quantity("", f"the averaged beat at {COARSE_BEAT_SAMPLES} samples")
    beat: PointBeat | None = records.quantity("", "the whole averaged beat where the sweep keeps it, else null",
                                              default=None)
    sensor_drift: SensorDrift | None = records.quantity("", "the F/T drift expected against the air loads "
                                                        "(null in a point file of mjflap before 0.3)", default=None)
    content_sha256: str = records.quantity("", "SHA-256 of the file's other fields: --resume flies an edited file "
                                               "again", default="")


POINT_METRICS = tuple(m.name for m in TABLE_METRICS)
"""The cycle metrics every point's measured and model entries hold (the tables' columns)."""


def _number(v, maybe_none=False) -> bool:
    import math
    if v is None:
        return maybe_none
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def is_point(task: dict, d) -> bool:
    """Whether ``d``, read back from a point file, is ``fly_point(task)``'s result: a ``PointRecord`` of
    this schema version, every field of its type (only a ratio may be null, when undefined), of the
    task's own id and params, its kinematics numbers, its beat where the task keeps one, and the
    digest of its own content (``versions.content_digest``). One that is not (a field dropped or of
    another type, edited or damaged) is flown again."""
    if not digest_holds(d):
        return False                # edited since it was written (or by no mjflap): flown again
    try:
        p = records.from_json(PointRecord, d)
    except InputError:
        return False
    if p.id != task["id"] or p.params != task["params"]:
        return False
    # a table's point records the table, a parametric one its kinematics
    flown_table = task.get("table") is not None
    if (p.table is not None) != flown_table or (p.kinematics is None) != flown_table:
        return False
    # An edited description or kinematics fails the digest above; another task's the input hash
    # (the sweep engine's check).
    return not task.get("beats") or p.beat is not None


LAB_KEYS = ("lab", "tare", "inertia_id", "lab_truth", "ft_bias", "ft_noise")
"""The RunConfig keywords of the lab a task's ``lab`` entry holds."""


def lab_task(lab_config: dict | None) -> dict:
    """The lab entry of a sweep task from RunConfig keywords of the lab (``lab_config``; missing
    ones take RunConfig's defaults, so equal labs give equal tasks and equal input hashes):
    ``{"lab": {every LAB_KEYS keyword}}``, where the lab file is replaced by its content
    (``belief.lab_content``: the file and the planform table it names, read here on the driver),
    or by None for the shipped lab file (and with ``lab_truth``, which reads none): a worker
    resolves None from its own installed package, and needs no file of the driver's. The content,
    not the path, is what ``input_hash`` covers, so ``--resume`` refuses points of another lab,
    or of a lab file edited in place, and accepts a folder moved or an install path changed."""
    config = RunConfig(**(lab_config or {}))
    lab = {k: getattr(config, k) for k in LAB_KEYS}
    if config.lab_truth or _is_shipped(config.lab):
        if not config.lab_truth:
            load_lab(config.lab)     # checked as any lab file
        lab["lab"] = None
    elif isinstance(config.lab, dict):
        load_lab(config.lab)         # content already: checked, carried as it is
    else:
        lab["lab"] = lab_content(config.lab)   # a missing or malformed lab file is refused before any work
    return {"lab": lab}


def _is_shipped(lab) -> bool:
    return isinstance(lab, str) and os.path.realpath(lab) == os.path.realpath(DEFAULT_LAB)


def task_lab(task: dict) -> dict:
    """A task's lab entry, every LAB_KEYS keyword present (a task without one: RunConfig's lab)."""
    # RunConfig's class attributes are its defaults: no lab file is read for them.
    return {**{k: (None if k == "lab" else getattr(RunConfig, k)) for k in LAB_KEYS}, **task.get("lab", {})}


def run_lab(entries: dict) -> dict:
    """RunConfig keywords of a task's lab entry: None stands for this install's shipped lab file."""
    return {k: (DEFAULT_LAB if k == "lab" and v is None else v) for k, v in entries.items()}


def lab_record(entries: dict) -> dict:
    """A task's lab entry as results record it: a lab file's content (its planform table may hold a
    million rows) by its digest (``belief.content_label``), every other keyword as it is."""
    if isinstance(entries, dict) and isinstance(entries.get("lab"), dict):
        return {**entries, "lab": content_label(entries["lab"])}
    return entries


def check_point_lab(task: dict, stored: dict, path: str) -> None:
    """InputError if the point read back from ``path`` by --resume was flown with another lab or
    seed than ``task`` asks for (the sweep engine's ``check`` hook: its input hash would refuse it
    too, but without saying why)."""
    asked, seed = lab_record(task_lab(task)), int(task.get("seed", 0))
    if stored.get("lab_config") != asked or stored.get("seed") != seed:
        raise InputError(f"{path!r} was flown with lab {_lab_text(stored.get('lab_config'))} and seed "
                         f"{stored.get('seed')}; this run asks for {_lab_text(asked)} and seed {seed}: resume with "
                         "the same lab flags or use another --out")


def _lab_text(entries) -> str:
    """A lab entry for a one-line message: its lab file's content by its digest, not in full."""
    return str(lab_record(entries))
