"""Robustness and recovery trials of a hover controller: many seeded flights of a varied or kicked vehicle,
each judged against a bound; what ``mjflap trials --out`` writes.

The controller is designed once on the nominal vehicle (its trim, stability and ``control.latency_map``)
and flies each trial from the estimate of noisy, late sensors (``sensors="noisy"``, ``latency_ms`` on both)
or from the exact state (``"ideal"``). Trial i has the seed ``seed + i``: its sensors draw from it
(``sensors.Sensors``), its variation or kick from an independent stream of it.

- ``robustness``: the vehicle flown differs from the nominal one (``FreeFlightRig.vary``): its mass times
  1 + U(-10 %, 10 %), its centre of mass moved by U(-1, 1) mm along each body axis, the left wing's wrench
  times 1 + a / 2 and the right's times 1 - a / 2 with a ~ U(-5 %, 5 %) (a wing whose chord is a times
  longer than the other's, to first order in quasi-steady air). It starts on the nominal orbit and passes
  when it stays within ``ROBUST_BOUND`` of the orbit's start position for the whole flight (default 10 s).
  A thorax vehicle (``actuation="thorax"``) is varied the same three ways: its mass and centre of mass
  (through the fuselage, as above), and the air's wrench on each wing; its thorax (springs, clamp, drive)
  stays the design's. Its
  wings answer the asymmetric wrench with their own motion (the flap rides its spring, the rotation is
  passive), where the servo vehicle's wings keep tracking their beat.
- ``recovery``: the nominal vehicle starts from the orbit's start tilted by ``RECOVERY_TILT`` about a
  horizontal body axis of random direction, with ``RECOVERY_RATE`` of angular velocity about a random
  direction and ``RECOVERY_SPEED`` of velocity in a random direction added (each direction uniform on the
  circle or the sphere). It passes when its tilt stays within ``ATTITUDE_BOUND`` from ``ATTITUDE_TIME`` on
  and its position within ``ROBUST_BOUND`` from ``POSITION_TIME`` on, to the flight's end (default 3 s).

The tilt is the angle between the body's z axis and the orbit's at the same phase of the beat (the servo
vehicle's heading is not held, ``control``; a thorax vehicle's LQR holds it); the position error the distance
from the orbit's start position; both at every ``PATH_EVERY``-th physics step. A flight that diverges
(``SimulationError``) fails. Files: ``trials.json`` (``TrialsRecord``, the marker: the actuation, the thorax
design and what was varied too) and ``trials.csv`` (one row per trial: seed, the variation, the measures).
"""
from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import ClassVar

import mujoco
import numpy as np

from mjflap import records
from mjflap.errors import InputError, SimulationError, named, require_int, require_range, shown
from mjflap.output.atomic import SavedAsFolder, csv_text
from mjflap.output.versions import versions

from .control import fly_hover, latency_map
from .coupling import check_added_mass_coupling
from .hover import CONTROLLER_DESIGNS, check_controller
from .model import Vehicle
from .rig import FreeFlightRig
from .sensors import SENSOR_MODES, SensorSpec
from .stability import perturbed_state, velocity_start
from .trim import trim

TRIALS_MARKER = "trials.json"
TRIAL_KINDS = ("robustness", "recovery")
PATH_EVERY = 10
ROBUST_BOUND = 0.05
"""m, the position bound of both kinds of trial."""
MASS_SPREAD, COM_SPREAD, WING_SPREAD = 0.10, 1e-3, 0.05
"""The robustness trials' variations: mass (-), centre of mass (m per axis), left/right wing asymmetry (-)."""
RECOVERY_TILT, RECOVERY_RATE, RECOVERY_SPEED = math.radians(30.0), 3.0, 0.2
"""The recovery trials' kick: rad of tilt, rad/s of angular velocity, m/s of velocity."""
ATTITUDE_BOUND, ATTITUDE_TIME, POSITION_TIME = math.radians(5.0), 0.5, 2.0
"""The recovery trials' criteria: rad of tilt from s on; the position bound from s on."""
KICK_COLUMNS = ("kick_tilt_x_rad", "kick_tilt_y_rad", "kick_p_rad_s", "kick_q_rad_s", "kick_r_rad_s", "kick_vx_m_s",
                "kick_vy_m_s", "kick_vz_m_s")
"""trials.csv's columns of a trial's ``kick``: the start's tilt about body x and y, its angular velocity (body)
and its velocity (world), added to the orbit's start (zeros in a robustness trial)."""
DEFAULT_SECONDS = {"robustness": 10.0, "recovery": 3.0}


@dataclass(frozen=True)
class Trial:
    """One trial."""
    seed: int = records.quantity("", "the trial's seed")
    mass_factor: float = records.quantity("-", "the vehicle's mass over the nominal (1: recovery)")
    com_shift_mm: list[float] = records.quantity("mm", "the centre of mass's shift, body frame")
    wing_asymmetry: float = records.quantity("-", "a: left wrench x (1 + a/2), right x (1 - a/2)")
    kick: list[float] = records.quantity("", "the start's tilt (rad, body x and y), angular velocity (rad/s, body) "
                                             "and velocity (m/s, world) added (zeros: robustness)")
    diverged: bool = records.quantity("", "the flight diverged (a failure)")
    position_max: float = records.quantity("m", "the largest distance from the orbit's start over the flight "
                                                "(NaN: diverged)", nullable=True)
    position_max_judged: float = records.quantity("m", "the largest distance over the judged stretch (robustness: "
                                                       "all; recovery: from POSITION_TIME on)", nullable=True)
    tilt_max_judged_deg: float = records.quantity("deg", "the largest tilt from the orbit's over the judged "
                                                         "stretch (robustness: all; recovery: from ATTITUDE_TIME on)",
                                                  nullable=True)
    final_position_error: float = records.quantity("m", "the distance at the flight's end", nullable=True)
    passed: bool = records.quantity("", "within the kind's bounds")


@dataclass(frozen=True)
class TrialsRecord(records.Record):
    """trials.json: robustness or recovery trials of a hover controller."""
    SCHEMA: ClassVar[str] = "trials"
    TITLE: ClassVar[str] = "trials.json: robustness or recovery trials of a hover controller (mjflap trials)"
    kind: str = records.quantity("", "robustness or recovery")
    vehicle: str = records.quantity("", "the vehicle preset")
    air: str = records.quantity("", "the aero model")
    controller: str = records.quantity("", "lqr, lqr-limited, pid or none (the orbit's drive every beat, open "
                                           "loop); a thorax vehicle: lqr or none")
    sensors: str = records.quantity("", "ideal or noisy (open loop reads no sensor: ideal)")
    latency_ms: float = records.quantity("ms", "both sensors' latency (noisy sensors)")
    seconds: float = records.quantity("s", "each flight's duration (whole beats)")
    first_seed: int = records.quantity("", "trial i's seed is first_seed + i")
    criteria: str = records.quantity("", "what a trial must do to pass")
    count: int = records.quantity("", "trials flown")
    passed: int = records.quantity("", "trials passed")
    diverged: int = records.quantity("", "trials whose flight diverged")
    pass_fraction: float = records.quantity("-", "passed / count")
    trials: list[Trial] = records.quantity("", "each trial, by seed")
    workers: int = records.quantity("", "processes the trials ran in")
    wall_s: float = records.quantity("s", "wall time, the designs included")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")
    actuation: str = records.quantity("", "how the wings are driven: servo or thorax", default="servo")
    thorax_design: str | None = records.quantity("", "the thorax design file, or ThoraxParams and its values' "
                                                         "digest for a design given in memory (model.thorax_design; "
                                                         "thorax actuation; null for servo)",
                                                 default=None)
    varied: str = records.quantity("", "what a robustness trial varies (empty for recovery)", default="")


@dataclass(frozen=True)
class TrialsResult(SavedAsFolder):
    """Trials and their record."""
    MARKER: ClassVar[str] = TRIALS_MARKER
    record: TrialsRecord

    def files(self) -> dict:
        rows = self.record.trials
        cols = [np.array([t.seed for t in rows], dtype=np.int64), [t.mass_factor for t in rows],
                *([t.com_shift_mm[i] for t in rows] for i in range(3)), [t.wing_asymmetry for t in rows],
                *([t.kick[i] for t in rows] for i in range(len(KICK_COLUMNS))),
                [bool(t.diverged) for t in rows], [t.position_max for t in rows],
                [t.position_max_judged for t in rows], [t.tilt_max_judged_deg for t in rows],
                [t.final_position_error for t in rows], [bool(t.passed) for t in rows]]
        header = ["seed", "mass_factor", "com_x_mm", "com_y_mm", "com_z_mm", "wing_asymmetry", *KICK_COLUMNS,
                  "diverged",
                  "position_max", "position_max_judged", "tilt_max_judged_deg", "final_position_error", "passed"]
        return {"trials.csv": csv_text(header, cols), TRIALS_MARKER: records.dumps(self.record)}


def criteria(kind: str) -> str:
    """The pass criteria of ``kind``, in words."""
    if kind == "robustness":
        return f"within {ROBUST_BOUND * 100:g} cm of the orbit's start for the whole flight"
    return (f"tilt within {math.degrees(ATTITUDE_BOUND):g} deg from {ATTITUDE_TIME:g} s on and position within "
            f"{ROBUST_BOUND * 100:g} cm from {POSITION_TIME:g} s on")


def varied(kind: str, actuation: str = "servo") -> str:
    """What a trial of ``kind`` varies on a vehicle of ``actuation``, in words (module docstring)."""
    if kind != "robustness":
        return ""
    out = (f"whole mass x (1 + U(-{MASS_SPREAD * 100:g} %, {MASS_SPREAD * 100:g} %)) (the fuselage takes the "
           f"change), centre of mass moved U(-{COM_SPREAD * 1e3:g}, {COM_SPREAD * 1e3:g}) mm per body axis (the "
           f"fuselage's moved to make it so), left wing's aerodynamic wrench x (1 + a/2) and right's x (1 - a/2), "
           f"a ~ U(-{WING_SPREAD * 100:g} %, {WING_SPREAD * 100:g} %)")
    if actuation == "thorax":
        out += "; the thorax's springs, clamp and drive as designed"
    return out


@dataclass(frozen=True)
class _Setup:
    vehicle: str
    air: str | None
    controller: str
    sensors: str
    latency_ms: float
    kind: str
    seconds: float
    actuation: str = "servo"
    thorax: object = None           # a design file's path or a ThoraxParams (both hashable), or None


def _vehicle(setup: _Setup) -> Vehicle:
    return Vehicle(setup.vehicle, actuation=setup.actuation, thorax=setup.thorax)


_DESIGN = {}


def _design(setup: _Setup) -> tuple:
    """(orbit, controller, latency map or None, sensor spec or None, air name, thorax design source or None),
    designed once per process; open loop (``none``) reads no sensor."""
    if setup not in _DESIGN:
        rig = FreeFlightRig(_vehicle(setup), setup.air)
        # before the trim (which then finds it measured): its refusal would offer the iterated coupling,
        # which trials do not fly
        check_added_mass_coupling(rig, iterated_remedy=False)
        orbit = trim(rig=rig)
        law = CONTROLLER_DESIGNS[setup.controller](orbit, rig)
        spec = (SensorSpec.with_latency(1e-3 * setup.latency_ms) if setup.sensors == "noisy" and law is not None
                else None)
        carry = latency_map(orbit, rig, spec.imu.latency, 1.0 / spec.imu.rate) if spec is not None else None
        _DESIGN.clear()
        _DESIGN[setup] = (orbit, law, carry, spec, rig.air_label, rig.vehicle.thorax_source)
    return _DESIGN[setup]


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _tilts(orbit, qpos: np.ndarray, every: int) -> np.ndarray:
    """(n,) rad, the angle between the body's z axis and the orbit's at the same phase, for path rows taken
    every ``every`` steps from t = 0."""
    n = orbit.beat.t.size
    R, Ro = np.zeros(9), np.zeros(9)
    out = np.empty(qpos.shape[0])
    for k in range(qpos.shape[0]):
        mujoco.mju_quat2Mat(R, qpos[k, 3:7])
        mujoco.mju_quat2Mat(Ro, orbit.beat.qpos[(k * every) % n, 3:7])
        out[k] = math.acos(min(1.0, max(-1.0, R[2] * Ro[2] + R[5] * Ro[5] + R[8] * Ro[8])))
    return out


def trial_start(kind: str, orbit, seed: int) -> tuple:
    """(start state (qpos, qvel, joint_acc), mass factor, COM shift (3,) m, wing asymmetry a, kick (8,)) of the
    trial of ``kind`` with ``seed`` about ``orbit`` (module docstring; the kick: tilt rad about body x and y,
    angular velocity rad/s body frame, velocity m/s world frame), in the orbit's own coordinates (a thorax
    vehicle's 28: ``stability.coordinates``)."""
    rng = np.random.default_rng([seed, 1])          # the variation's stream, apart from the sensors'
    mass, com, asym, kick = 1.0, np.zeros(3), 0.0, np.zeros(8)
    d = np.zeros(orbit.scales.size)
    iv = velocity_start(d.size)
    if kind == "robustness":
        mass = 1.0 + rng.uniform(-MASS_SPREAD, MASS_SPREAD)
        com = rng.uniform(-COM_SPREAD, COM_SPREAD, 3)
        asym = rng.uniform(-WING_SPREAD, WING_SPREAD)
    else:
        a = rng.uniform(0.0, 2.0 * math.pi)
        kick[:2] = RECOVERY_TILT * math.cos(a), RECOVERY_TILT * math.sin(a)
        kick[2:5] = RECOVERY_RATE * _unit(rng)
        kick[5:8] = RECOVERY_SPEED * _unit(rng)
        d[3:5] = kick[:2]
        d[iv + 3:iv + 6] = kick[2:5]
        d[iv:iv + 3] = kick[5:8]
    return perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d), float(mass), com, float(asym), kick


def run_trial(setup: _Setup, seed: int) -> Trial:
    """One trial of ``setup`` with ``seed`` (module docstring)."""
    orbit, law, carry, spec, _, _ = _design(setup)
    rig = FreeFlightRig(_vehicle(setup), setup.air)
    start, mass, com, asym, kick = trial_start(setup.kind, orbit, seed)
    if setup.kind == "robustness":
        rig.vary(mass_factor=mass, com_shift=com, wing_gains=(1.0 + 0.5 * asym, 1.0 - 0.5 * asym))
    beats = max(1, int(round(setup.seconds * rig.vehicle.f)))
    common = dict(seed=int(seed), mass_factor=float(mass), com_shift_mm=(1e3 * com).tolist(),
                  wing_asymmetry=float(asym), kick=kick.tolist())
    try:
        f = fly_hover(orbit, rig, start, beats, law, every=PATH_EVERY, sensors=spec, seed=int(seed), carry=carry)
    except SimulationError:
        return Trial(**common, diverged=True, position_max=math.nan, position_max_judged=math.nan,
                     tilt_max_judged_deg=math.nan, final_position_error=math.nan, passed=False)
    dist = np.linalg.norm(f.qpos[:, :3] - orbit.qpos[:3], axis=1)
    tilt = _tilts(orbit, f.qpos, PATH_EVERY)
    if setup.kind == "robustness":
        pos_j, tilt_j = float(dist.max()), float(tilt.max())
        passed = pos_j <= ROBUST_BOUND
    else:
        pos_j = float(dist[f.t >= POSITION_TIME - 1e-12].max(initial=0.0))
        tilt_j = float(tilt[f.t >= ATTITUDE_TIME - 1e-12].max(initial=0.0))
        passed = pos_j <= ROBUST_BOUND and tilt_j <= ATTITUDE_BOUND
    return Trial(**common, diverged=False, position_max=float(dist.max()), position_max_judged=pos_j,
                 tilt_max_judged_deg=math.degrees(tilt_j), final_position_error=float(f.position_error[-1]),
                 passed=bool(passed))


def _run_many(setup: _Setup, seeds: list) -> list:
    return [run_trial(setup, s) for s in seeds]


def check_trials(kind: str = "robustness", vehicle: str = "paper-scale", air: str | None = "", *, count: int = 100,
                 seed: int = 0, seconds: float | None = None, controller: str = "lqr", sensors: str = "noisy",
                 latency_ms: float = 5.0, workers: int = 1, actuation: str = "servo", thorax=None) -> None:
    """Every check ``trials`` makes of its arguments (the same) before any work: InputError (one line) for a
    bad value, a vehicle or design that cannot be built, or an air the free-flight rig cannot fly, its added
    mass included (``coupling.check_added_mass_coupling``, which flies single steps); a command makes them
    before it takes its ``--out``. Nothing is trimmed and no beat is flown."""
    check_added_mass_coupling(_checked(kind, vehicle, air, count=count, seed=seed, seconds=seconds,
                                       controller=controller, sensors=sensors, latency_ms=latency_ms,
                                       workers=workers, actuation=actuation, thorax=thorax),
                               iterated_remedy=False)        # trials fly the explicit coupling only


def _checked(kind, vehicle, air, *, count, seed, seconds, controller, sensors, latency_ms, workers, actuation,
             thorax) -> FreeFlightRig:
    """``check_trials``' checks but the added mass's (the trim makes that one): the rig they build."""
    if not isinstance(kind, str) or kind not in TRIAL_KINDS:
        raise InputError(f"{named('kind')} = {shown(kind)} must be one of {', '.join(TRIAL_KINDS)}")
    controllers = tuple(CONTROLLER_DESIGNS)
    if not isinstance(controller, str) or controller not in controllers:
        raise InputError(f"{named('controller')} = {shown(controller)} must be one of {', '.join(controllers)}")
    built = Vehicle(vehicle, actuation=actuation, thorax=thorax)     # refuses a bad vehicle or design here
    check_controller(built, controller)
    if not isinstance(sensors, str) or sensors not in SENSOR_MODES:
        raise InputError(f"{named('sensors')} = {shown(sensors)} must be one of {', '.join(SENSOR_MODES)}")
    require_range("seconds", DEFAULT_SECONDS[kind] if seconds is None else seconds,
                  POSITION_TIME if kind == "recovery" else 0.0, 600.0, "s", lo_open=True)
    require_range("latency_ms", latency_ms, 0.0, 50.0, "ms")
    require_int("count", count, 1, 10000)
    require_int("workers", workers, 1, 64)
    require_int("seed", seed, 0, 2 ** 62)
    return FreeFlightRig(built, air)       # the air spec: an unknown or unflyable one refused (no beat flown)


def trials(kind: str = "robustness", vehicle: str = "paper-scale", air: str | None = "", *, count: int = 100,
           seed: int = 0, seconds: float | None = None, controller: str = "lqr", sensors: str = "noisy",
           latency_ms: float = 5.0, workers: int = 1, actuation: str = "servo",
           thorax=None) -> TrialsResult:
    """``count`` ([1, 10000]) trials of ``kind`` ("robustness" or "recovery"; module docstring) of
    ``vehicle`` in ``air`` (default the preset's) under ``controller`` ("lqr", "lqr-limited", "pid" or "none",
    the orbit's drive every beat) reading ``sensors``
    ("noisy" or "ideal", ``latency_ms`` in [0, 50] ms), seeds ``seed`` ... ``seed + count - 1``, each
    ``seconds`` ((0, 600] s; default 10 s for robustness, 3 s for recovery, which must exceed 2 s), in
    ``workers`` ([1, 64]) processes. ``actuation`` ("servo" or "thorax") and ``thorax`` (a design file's
    path or a ``ThoraxParams``; None for the shipped design) build the vehicle (``Vehicle``); a thorax vehicle flies
    ``hover.THORAX_CONTROLLERS``. The same arguments give the same trials, whatever ``workers``."""
    built = _checked(kind, vehicle, air, count=count, seed=seed, seconds=seconds, controller=controller,
                     sensors=sensors, latency_ms=latency_ms, workers=workers, actuation=actuation,
                     thorax=thorax).vehicle
    seconds = float(DEFAULT_SECONDS[kind] if seconds is None else seconds)
    latency_ms, count, workers, seed = float(latency_ms), int(count), int(workers), int(seed)
    wall = time.perf_counter()
    setup = _Setup(vehicle, air, controller, sensors, float(latency_ms), kind, float(seconds), actuation, thorax)
    orbit, law, _, _, air_name, design = _design(setup)     # refuses an air its loop cannot carry
    seeds = list(range(seed, seed + count))
    if workers == 1:
        out = _run_many(setup, seeds)
    else:
        chunks = [seeds[i::workers] for i in range(workers)]
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            parts = list(pool.map(_run_many, [setup] * workers, chunks))
        out = sorted((t for p in parts for t in p), key=lambda t: t.seed)
    passed = sum(t.passed for t in out)
    beats = max(1, int(round(seconds * orbit.record.f)))
    rec = TrialsRecord(
        kind=kind, vehicle=orbit.record.vehicle, air=air_name, controller=controller,
        sensors=sensors if law is not None else "ideal",
        latency_ms=float(latency_ms), seconds=beats / orbit.record.f, first_seed=seed, criteria=criteria(kind),
        count=count, passed=int(passed), diverged=int(sum(t.diverged for t in out)), pass_fraction=passed / count,
        trials=out, workers=workers, wall_s=time.perf_counter() - wall, versions=versions(),
        actuation=built.actuation, thorax_design=design, varied=varied(kind, built.actuation))
    return TrialsResult(record=rec)
