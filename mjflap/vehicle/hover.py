"""``mjflap hover``: a trimmed vehicle kicked off its hover orbit and held by the per-beat LQR (``control``) or
the cascaded PID (``pid``) for a while, measured; what ``--out`` writes.

With ``sensors="noisy"`` the controller flies from the estimate (``estimation``) of the default sensors
(``sensors.SensorSpec``) with ``latency_ms`` on both, seeded with ``seed``, carried over the latency by the
nominal vehicle's ``control.latency_map``; with ``"ideal"`` it reads the exact state.

The flight starts from the orbit's start state moved by ``offset_mm`` along x and tilted by ``tilt_deg``
in roll and in pitch, and lasts the whole beats in ``seconds``. The position error is the body's distance
from the orbit's start position at every 10th physics step (the orbit's own motion within a beat is part
of it); the tilt error is the roll-and-pitch part of the rotation from the orbit's start attitude at each
beat's start, the attitude error the whole rotation (yaw included, which no controller holds: the vehicle
keeps its heading open loop, ``control``). A thorax vehicle (``actuation="thorax"``, ``thorax`` its design)
flies the LQR on its drive's excitation amplitude, bias and their differentials (``control``); the cascaded
PID, paired with the servo drive's inputs, is refused for it. In a stateful air (the vortex lattice) the LQR
may fly about the orbit's set point in its own grown wake instead of the orbit's start (``set_point="wake"``,
``wake_set_point``); ``coupling`` picks the rig's coupling of air and vehicle (``FreeFlightRig``), its
sub-iterations counted in the record. Files: ``hover.json`` (``HoverRecord``, the
marker) and ``path.csv`` (t s, the body's x, y, z m, world frame).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.errors import InputError, named, require_bool, require_int, require_range, setting, shown
from mjflap.geometry.kinematics import KinematicsRecord
from mjflap.output.atomic import SavedAsFolder, csv_text
from mjflap.output.versions import versions

from .control import CONTROLLERS, HoverFlight, beat_lqr, fly_hover, latency_map
from .coupling import check_added_mass_coupling
from .model import Vehicle
from .pid import cascaded_pid
from .recovery import limited_lqr
from .rig import COUPLINGS, FreeFlightRig, coupling_field, split_field
from .sensors import SENSOR_MODES, SensorSpec
from .stability import perturbed_state, stability
from .trim import trim
from .wake_set_point import WakeLqr, wake_set_point

HOVER_MARKER = "hover.json"
PATH_EVERY = 10
"""Physics steps between the path's samples."""


@dataclass(frozen=True)
class HoverRecord(records.Record):
    """hover.json: a kicked hover held by a per-beat controller."""
    SCHEMA: ClassVar[str] = "hover"
    TITLE: ClassVar[str] = "hover.json: a free-flight vehicle held in hover by a per-beat controller (mjflap hover)"
    vehicle: str = records.quantity("", "the vehicle preset")
    air: str = records.quantity("", "the aero model")
    controller: str = records.quantity("", "lqr (the per-beat LQR), lqr-limited (the LQR with a limited "
                                           "position and velocity demand), pid (the cascaded PID) or none (the orbit's "
                                           "drive every beat)")
    sensors: str = records.quantity("", "ideal (the controller reads the exact state) or noisy (the estimate)")
    latency_ms: float = records.quantity("ms", "the sensors' latency (noisy sensors)")
    seed: int = records.quantity("", "the sensors' seed (noisy sensors)")
    seconds: float = records.quantity("s", "the flight's duration (whole beats)")
    beats: int = records.quantity("", "beats flown")
    offset_mm: float = records.quantity("mm", "the start's displacement along x from the orbit's start")
    tilt_deg: float = records.quantity("deg", "the start's roll and pitch from the orbit's start")
    position_rms: float = records.quantity("m", "RMS distance from the orbit's start position over the flight")
    position_max: float = records.quantity("m", "largest distance from it")
    final_position_error: float = records.quantity("m", "distance at the last beat's end")
    tilt_rms_deg: float = records.quantity("deg", "RMS roll-and-pitch error at the beats' starts")
    estimate_position_rms: float = records.quantity("m", "RMS of the estimate's position error at the beats' "
                                                    "starts, at the time it refers to (NaN: ideal sensors)",
                                                    nullable=True)
    estimate_attitude_rms_deg: float = records.quantity("deg", "likewise its attitude error (NaN: ideal sensors)",
                                                        nullable=True)
    amplitude_range_deg: list[float] = records.quantity("deg", "least and greatest stroke amplitude the controller set "
                                                               "(thorax: excitation amplitude Theta_e)")
    trim_residual: float = records.quantity("-", "the orbit's trim residual")
    wall_s: float = records.quantity("s", "wall time, trim and stability included")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")
    params: KinematicsRecord | None = records.quantity("", "the Eqs. 17-18 beat the servos track (trim.json's); null "
                                                          "for a kinematics table or thorax actuation", default=None)
    kinematics: dict | None = records.quantity("", "the measured beat the servos track (KinematicTable.describe()), "
                                                   "or null", default=None)
    actuation: str = records.quantity("", "how the wings are driven: servo or thorax", default="servo")
    thorax_design: str | None = records.quantity("", "the thorax design file, or ThoraxParams and its values' "
                                                         "digest for a design given in memory (model.thorax_design; "
                                                         "thorax actuation; null for servo)",
                                                 default=None)
    attitude_rms_deg: float = records.quantity("deg", "RMS of the whole attitude error (roll, pitch and yaw) at the "
                                                      "beats' starts (NaN: not recorded)", default=math.nan,
                                               nullable=True)
    added_inertia_split: float = split_field()
    coupling: str = coupling_field()
    sub_iterations_mean: float = records.quantity("", "the hover flight's air evaluations per physics step (1: "
                                                      "explicit), trim and stability not counted", default=1.0)
    sub_iterations_max: int = records.quantity("", "the most air evaluations of one physics step (trim and "
                                                   "stability included)", default=1)
    unconverged_steps: int = records.quantity("", "the hover flight's physics steps whose sub-iterations "
                                                  "stopped at their limit above the tolerance (rig.MAX_ITERATIONS, "
                                                  "rig.ITERATION_RTOL)", default=0)
    set_point: str = records.quantity("", "orbit (the LQR holds the orbit's start) or wake (the orbit's set point "
                                          "in its own grown wake, wake_set_point)", default="orbit")
    rotation_phase_differential_range_deg: list[float] | None = records.quantity(
        "deg", "least and greatest differential rotation phase the controller set (the left wing's rotation "
               "advance minus the right's, deg of the beat's phase; null: thorax actuation, or a file written before "
               "the servo drive had this input)", default=None)


@dataclass(frozen=True)
class HoverResult(SavedAsFolder):
    """A hover flight, its record and the vehicle flown (``hover`` sets it; None: the record's preset,
    servo-driven, for a servo record only: the recording refuses a thorax record without it)."""
    MARKER: ClassVar[str] = HOVER_MARKER
    record: HoverRecord
    flight: HoverFlight = field(repr=False)
    vehicle: Vehicle | None = field(repr=False, default=None)

    def files(self) -> dict:
        f = self.flight
        return {"path.csv": csv_text(["t", "x", "y", "z"], [f.t, *f.qpos[:, :3].T]),
                HOVER_MARKER: records.dumps(self.record)}


SET_POINTS = ("orbit", "wake")
"""What the LQR holds (``hover``'s ``set_point``): the orbit's start, or its set point in its own grown wake."""
CONTROLLER_DESIGNS = {
    "lqr": lambda orbit, rig: beat_lqr(orbit, stability(orbit, rig)),
    "lqr-limited": lambda orbit, rig: limited_lqr(orbit, stability(orbit, rig)),
    "pid": lambda orbit, rig: cascaded_pid(orbit, stability(orbit, rig)),
    "none": lambda orbit, rig: None,
}
"""Each controller's design (``control.CONTROLLERS``) from a trimmed orbit and the rig it was trimmed with."""
THORAX_CONTROLLERS = ("lqr", "none")
"""The controllers a thorax vehicle flies (the PID pairs its loops with the servo drive's inputs; the limited
LQR's limits were chosen on the servo vehicle's recoveries)."""


def check_controller(vehicle: Vehicle, controller: str) -> None:
    """InputError (one line) if ``vehicle`` cannot fly ``controller``: a thorax vehicle flies
    ``THORAX_CONTROLLERS`` only."""
    if vehicle.actuation == "thorax" and controller not in THORAX_CONTROLLERS:
        raise InputError(f"{named('controller')} = {controller!r} is made for the servo drive (the PID pairs its "
                         f"loops with its amplitude, offset and differential; the limited LQR's limits were "
                         f"chosen on it); a thorax vehicle flies {' or '.join(THORAX_CONTROLLERS)}")


def check_hover(vehicle: str | Vehicle = "paper-scale", air: str | None = "", *, seconds: float = 10.0,
                offset_mm: float = 3.0, tilt_deg: float = 3.0, controller: str = "lqr", sensors: str = "ideal",
                latency_ms: float = 5.0, seed: int = 0, actuation: str = "servo", thorax=None,
                split_added_inertia: bool = False, coupling: str = "explicit",
                set_point: str | None = None) -> FreeFlightRig:
    """Every check ``hover`` makes of its arguments (the same ones) before any work, its rig's air, split,
    coupling and set point included; returns the rig it would fly (built, nothing flown). InputError (one
    line) for a bad one, an air whose added mass the rig's loop cannot carry included
    (``coupling.check_added_mass_coupling``, which flies single steps; ``trim`` makes it too); a command makes
    them before it takes its ``--out``."""
    rig = _checked(vehicle, air, seconds=seconds, offset_mm=offset_mm, tilt_deg=tilt_deg, controller=controller,
                    sensors=sensors, latency_ms=latency_ms, seed=seed, actuation=actuation, thorax=thorax,
                   split_added_inertia=split_added_inertia, coupling=coupling, set_point=set_point)[0]
    check_added_mass_coupling(rig)
    return rig


def _checked(vehicle, air, *, seconds, offset_mm, tilt_deg, controller, sensors, latency_ms, seed, actuation,
             thorax, split_added_inertia, coupling, set_point) -> tuple[FreeFlightRig, str]:
    """``check_hover``'s checks but the added mass's (``trim`` makes that one); (the rig, the set point
    resolved: "orbit" or "wake")."""
    require_range("seconds", seconds, 0.0, 600.0, "s", lo_open=True)
    require_range("offset_mm", offset_mm, 0.0, 50.0, "mm")
    require_range("tilt_deg", tilt_deg, 0.0, 30.0, "deg")
    allowed = tuple(c for c in CONTROLLERS if c in CONTROLLER_DESIGNS)
    if not isinstance(controller, str) or controller not in allowed:
        raise InputError(f"{named('controller')} = {shown(controller)} must be one of {', '.join(allowed)}")
    if not isinstance(sensors, str) or sensors not in SENSOR_MODES:
        raise InputError(f"{named('sensors')} = {shown(sensors)} must be one of {', '.join(SENSOR_MODES)}")
    require_range("latency_ms", latency_ms, 0.0, 50.0, "ms")
    SensorSpec.with_latency(1e-3 * latency_ms)
    require_int("seed", seed, 0, 2 ** 63 - 1)
    split_added_inertia = require_bool("split_added_inertia", split_added_inertia)
    if isinstance(vehicle, Vehicle):
        if actuation != "servo" or thorax is not None:
            raise InputError("actuation and thorax build a vehicle from a preset's name; a Vehicle given keeps "
                             "its own")
        vehicle_built = vehicle
    else:
        vehicle_built = Vehicle(vehicle, actuation=actuation, thorax=thorax)
    if not isinstance(coupling, str) or coupling not in COUPLINGS:
        raise InputError(f"{named('coupling')} = {shown(coupling)} must be one of {', '.join(COUPLINGS)}")
    if set_point is not None and (not isinstance(set_point, str) or set_point not in SET_POINTS):
        raise InputError(f"{named('set_point')} = {shown(set_point)} must be one of {', '.join(SET_POINTS)}")
    if set_point == "wake" and controller != "lqr":
        raise InputError(f"{named('set_point')} = 'wake' is designed for {named('controller')} = 'lqr' only; "
                         f"{named('controller')} = {controller!r} flies about the orbit "
                         f"(give {setting('controller', 'lqr')}, or {setting('set_point', 'orbit')})")
    check_controller(vehicle_built, controller)
    rig = FreeFlightRig(vehicle_built, air, split_added_inertia=split_added_inertia, coupling=coupling)
    if set_point is None:
        set_point = "wake" if controller == "lqr" and rig.air is not None and rig.air.stateful else "orbit"
    if set_point == "wake" and (rig.air is None or not rig.air.stateful):
        name = "vacuum" if rig.air is None else rig.air.name
        raise InputError(f"{named('set_point')} = 'wake' is the set point in a stateful air's grown wake; "
                         f"{named('air')} = {name!r} keeps no wake (its orbit is its set point): fly "
                         f"{setting('set_point', 'orbit')}")
    return rig, set_point


def hover(vehicle: str | Vehicle = "paper-scale", air: str | None = "", *, seconds: float = 10.0,
          offset_mm: float = 3.0, tilt_deg: float = 3.0, controller: str = "lqr", sensors: str = "ideal",
          latency_ms: float = 5.0, seed: int = 0, actuation: str = "servo", thorax=None,
          split_added_inertia: bool = False, coupling: str = "explicit", set_point: str | None = None) -> HoverResult:
    """Trim ``vehicle`` (a preset name, or a ``Vehicle``: e.g. one tracking a kinematics table) in ``air``
    (default the preset's), kick it (module docstring) and fly it for ``seconds`` ((0, 600] s) under
    ``controller`` ("lqr", "lqr-limited", "pid" or "none") reading ``sensors`` ("ideal" or "noisy", with
    ``latency_ms`` in [0, 50] ms and ``seed`` >= 0). ``offset_mm`` in [0, 50] mm,
    ``tilt_deg`` in [0, 30] deg. ``actuation`` and ``thorax`` build the vehicle from a preset's name
    (``Vehicle``). ``split_added_inertia``: the rig's coupling (``FreeFlightRig``), for the trim and the
    flight alike; ``coupling`` ("explicit" or "iterated") likewise. ``set_point``: "orbit" (the orbit's start)
    or "wake" (the LQR about the orbit's set point in its own grown wake: a stateful air and
    ``controller="lqr"`` only); None (default): "wake" for the LQR in a stateful air, else "orbit"
    (docs/background/free-flight.md, "In the vortex lattice", has the kicks that chose it)."""
    wall = time.perf_counter()
    rig, set_point = _checked(vehicle, air, seconds=seconds, offset_mm=offset_mm, tilt_deg=tilt_deg,
                              controller=controller, sensors=sensors, latency_ms=latency_ms, seed=seed,
                              actuation=actuation, thorax=thorax, split_added_inertia=split_added_inertia,
                              coupling=coupling, set_point=set_point)
    seconds, offset_mm, tilt_deg, latency_ms, seed = (float(seconds), float(offset_mm), float(tilt_deg),
                                                      float(latency_ms), int(seed))
    spec = SensorSpec.with_latency(1e-3 * latency_ms)
    orbit = trim(rig=rig)
    if set_point == "wake":
        st = stability(orbit, rig)
        law = WakeLqr(beat_lqr(orbit, st), wake_set_point(orbit, rig, st))
    else:
        law = CONTROLLER_DESIGNS[controller](orbit, rig)
    noisy = sensors == "noisy" and law is not None
    carry = latency_map(orbit, rig, spec.imu.latency, 1.0 / spec.imu.rate) if noisy else None
    beats = max(1, int(round(seconds * rig.vehicle.f)))
    d = np.zeros(orbit.scales.size)
    d[0] = 1e-3 * offset_mm
    d[3] = d[4] = math.radians(tilt_deg)
    start = perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d)
    before = rig.coupling_counts()
    flight = fly_hover(orbit, rig, start, beats, law, every=PATH_EVERY, sensors=spec if noisy else None, seed=seed,
                       carry=carry)
    counts = rig.coupling_counts().since(before)
    est = flight.estimate_error
    dist = np.linalg.norm(flight.qpos[:, :3] - orbit.qpos[:3], axis=1)
    tilt = np.degrees(np.linalg.norm(flight.deviation[:, 3:5], axis=1))
    attitude = np.degrees(flight.attitude_error)
    rec = HoverRecord(
        vehicle=rig.vehicle.preset.name, air=rig.air_label, controller=controller,
        sensors="noisy" if noisy else "ideal",       # open loop ("none"), no sensor is read
        latency_ms=float(latency_ms), seed=int(seed), seconds=beats / rig.vehicle.f,
        beats=beats, offset_mm=float(offset_mm), tilt_deg=float(tilt_deg),
        position_rms=float(np.sqrt(np.mean(dist ** 2))), position_max=float(dist.max()),
        final_position_error=float(flight.position_error[-1]), tilt_rms_deg=float(np.sqrt(np.mean(tilt ** 2))),
        estimate_position_rms=float(np.sqrt(np.mean(est[:, 0] ** 2))) if est is not None else math.nan,
        estimate_attitude_rms_deg=float(np.degrees(np.sqrt(np.mean(est[:, 1] ** 2)))) if est is not None else math.nan,
        amplitude_range_deg=[float(flight.drive[:, 0].min()), float(flight.drive[:, 0].max())],
        trim_residual=orbit.record.residual, wall_s=time.perf_counter() - wall, versions=versions(),
        params=orbit.record.params, kinematics=orbit.record.kinematics,
        actuation=rig.vehicle.actuation, thorax_design=rig.vehicle.thorax_source,
        attitude_rms_deg=float(np.sqrt(np.mean(attitude ** 2))), added_inertia_split=rig.split,
        coupling=rig.coupling, sub_iterations_mean=counts.mean, sub_iterations_max=counts.most,
        unconverged_steps=counts.unconverged, set_point=set_point,
        rotation_phase_differential_range_deg=None if rig.vehicle.actuation == "thorax" else
        [float(flight.drive[:, 3].min()), float(flight.drive[:, 3].max())])
    return HoverResult(record=rec, flight=flight, vehicle=rig.vehicle)
