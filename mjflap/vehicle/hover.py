"""``mjflap hover``: a trimmed vehicle kicked off its hover orbit and held by the per-beat LQR (``control``)
for a while, measured; what ``--out`` writes.

The flight starts from the orbit's start state moved by ``offset_mm`` along x and tilted by ``tilt_deg``
in roll and in pitch, and lasts the whole beats in ``seconds``. The position error is the body's distance
from the orbit's start position at every 10th physics step (the orbit's own motion within a beat is part
of it); the tilt error is the roll-and-pitch part of the rotation from the orbit's start attitude at each
beat's start. Files: ``hover.json`` (``HoverRecord``, the marker) and ``path.csv`` (t s, the body's x, y,
z m, world frame).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.errors import InputError
from mjflap.output.atomic import SavedAsFolder, csv_text
from mjflap.output.versions import versions

from .control import HoverFlight, beat_lqr, fly_hover
from .model import Vehicle
from .rig import FreeFlightRig
from .stability import COORDINATES, perturbed_state, stability
from .trim import trim

HOVER_MARKER = "hover.json"
PATH_EVERY = 10
"""Physics steps between the path's samples."""


@dataclass(frozen=True)
class HoverRecord(records.Record):
    """hover.json: a kicked hover held by the per-beat LQR."""
    SCHEMA: ClassVar[str] = "hover"
    TITLE: ClassVar[str] = "hover.json: a free-flight vehicle held in hover by the per-beat LQR (mjflap hover)"
    vehicle: str = records.quantity("", "the vehicle preset")
    air: str = records.quantity("", "the aero model")
    controller: str = records.quantity("", "lqr, or none (the orbit's drive every beat)")
    seconds: float = records.quantity("s", "the flight's duration (whole beats)")
    beats: int = records.quantity("", "beats flown")
    offset_mm: float = records.quantity("mm", "the start's displacement along x from the orbit's start")
    tilt_deg: float = records.quantity("deg", "the start's roll and pitch from the orbit's start")
    position_rms: float = records.quantity("m", "RMS distance from the orbit's start position over the flight")
    position_max: float = records.quantity("m", "largest distance from it")
    final_position_error: float = records.quantity("m", "distance at the last beat's end")
    tilt_rms_deg: float = records.quantity("deg", "RMS roll-and-pitch error at the beats' starts")
    amplitude_range_deg: list[float] = records.quantity("deg", "least and greatest stroke amplitude the controller set")
    trim_residual: float = records.quantity("-", "the orbit's trim residual")
    wall_s: float = records.quantity("s", "wall time, trim and stability included")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")


@dataclass(frozen=True)
class HoverResult(SavedAsFolder):
    """A hover flight and its record."""
    MARKER: ClassVar[str] = HOVER_MARKER
    record: HoverRecord
    flight: HoverFlight = field(repr=False)

    def files(self) -> dict:
        f = self.flight
        return {"path.csv": csv_text(["t", "x", "y", "z"], [f.t, *f.qpos[:, :3].T]),
                HOVER_MARKER: records.dumps(self.record)}


def hover(vehicle: str = "paper-scale", air: str | None = "", *, seconds: float = 10.0, offset_mm: float = 3.0,
          tilt_deg: float = 3.0, controller: str = "lqr") -> HoverResult:
    """Trim ``vehicle`` in ``air`` (default the preset's), kick it (module docstring) and fly it for
    ``seconds`` ((0, 600] s) under ``controller`` ("lqr" or "none"). ``offset_mm`` in [0, 50] mm,
    ``tilt_deg`` in [0, 30] deg."""
    for name, v, lo, hi, unit in (("seconds", seconds, 0.0, 600.0, "s"), ("offset", offset_mm, 0.0, 50.0, "mm"),
                                  ("tilt", tilt_deg, 0.0, 30.0, "deg")):
        if not (math.isfinite(v) and lo <= v <= hi) or (name == "seconds" and v == 0.0):
            raise InputError(f"{name} = {v!r} {unit} is outside the allowed range "
                             f"{'(' if name == 'seconds' else '['}{lo:g}, {hi:g}] {unit}")
    if controller not in ("lqr", "none"):
        raise InputError(f"controller = {controller!r} must be one of lqr, none")
    wall = time.perf_counter()
    rig = FreeFlightRig(Vehicle(vehicle), air)
    orbit = trim(rig=rig)
    lqr = beat_lqr(orbit, stability(orbit, rig)) if controller == "lqr" else None
    beats = max(1, int(round(seconds * rig.vehicle.f)))
    d = np.zeros(len(COORDINATES))
    d[0] = 1e-3 * offset_mm
    d[3] = d[4] = math.radians(tilt_deg)
    start = perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d)
    flight = fly_hover(orbit, rig, start, beats, lqr, every=PATH_EVERY)
    dist = np.linalg.norm(flight.qpos[:, :3] - orbit.qpos[:3], axis=1)
    tilt = np.degrees(np.linalg.norm(flight.deviation[:, 3:5], axis=1))
    rec = HoverRecord(
        vehicle=rig.vehicle.preset.name, air=rig.air.name, controller=controller, seconds=beats / rig.vehicle.f,
        beats=beats, offset_mm=float(offset_mm), tilt_deg=float(tilt_deg),
        position_rms=float(np.sqrt(np.mean(dist ** 2))), position_max=float(dist.max()),
        final_position_error=float(flight.position_error[-1]), tilt_rms_deg=float(np.sqrt(np.mean(tilt ** 2))),
        amplitude_range_deg=[float(flight.drive[:, 0].min()), float(flight.drive[:, 0].max())],
        trim_residual=orbit.record.residual, wall_s=time.perf_counter() - wall, versions=versions())
    return HoverResult(record=rec, flight=flight)
