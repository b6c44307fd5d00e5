"""The rerun recording of a free flight (``mjflap hover --rerun``): the vehicle's body and wings in 3D,
the body's path, the wings' aerodynamic force, the hinges' angles, and the controller's inputs, beat by beat;
for the servo vehicle or a thorax vehicle (each wing driven through the paper's thorax).

Entities (world frame z up, SI units, angles in deg in the plots):
    world/start                   static: the orbit's start position (the hover target)
    world/path                    static: the body's whole path (a line strip)
    world/body                    the body's pose (Transform3D per recorded step)
    world/body/fuselage           static: an ellipsoid of the fuselage's size
    world/{left,right}_wing       each wing's pose (Transform3D per recorded step)
    world/{left,right}_wing/planform   static: the wing's planform mesh, wing frame (leading edge y_w,
                                  chord along -z_w)
    world/body/aero_force         both wings' aerodynamic force at the body's origin (an arrow, world
                                  directions, ARROW_LENGTH m for the flight's largest)
    plots/position_error          m, the body's distance from the start position, sim_time
    plots/{x,y,z}                 m, the body's position less the start's, sim_time
    plots/tilt                    deg, the roll-and-pitch error at each beat's start, sim_time
    plots/hinges/JOINT            deg, each hinge's angle at every recorded step, sim_time: the servo
                                  vehicle's {left,right}_{flap,rotation}; a thorax vehicle's
                                  {left,right}_{excitation,flap,rotation} (the rotation passive)
    plots/drive/INPUT             deg, each beat's inputs, at the beat's start, sim_time
                                  (``stability.drive_inputs``): the servo vehicle's amplitude, offset,
                                  differential, rotation_phase_differential; a thorax vehicle's
                                  excitation amplitude, bias, differential, bias_differential
Timeline: ``sim_time`` (duration, s of simulated time, as in path.csv).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from mjflap.errors import InputError
from mjflap.output.recorder import SIM_TIME, scalars
from mjflap.present.drawing import planform_mesh

if TYPE_CHECKING:
    from mjflap.vehicle.hover import HoverResult

ARROW_LENGTH = 0.05
"""m, drawn length of the largest aerodynamic force of a flight."""
FRAMES_PER_BEAT = 40
"""3D frames per beat at most (the plots keep every recorded step)."""


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions w, x, y, z (MuJoCo's) as x, y, z, w (rerun's)."""
    return np.concatenate([wxyz[:, 1:], wxyz[:, :1]], axis=1)


def record_hover(result: HoverResult, rec: rr.RecordingStream) -> None:
    """A hover flight into ``rec`` (module docstring), drawn on the vehicle the result flew (``HoverResult.vehicle``;
    None: the record's preset, servo-driven, which only a servo record may leave out: InputError for a thorax
    record without its vehicle, whose design the record names but does not hold)."""
    from mjflap.vehicle.model import SIDES, Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    from mjflap.vehicle.stability import drive_inputs
    f, r = result.flight, result.record
    if f.t is None or f.qpos is None:
        raise ValueError("the hover flight holds no path to record (fly it with every > 0)")
    if result.vehicle is None and r.actuation != "servo":
        raise InputError(f"record: this HoverResult's vehicle is None, but its record is of a {r.actuation} vehicle "
                         f"({r.thorax_design}): give the result hover() returned, which holds the vehicle it flew")
    vehicle = result.vehicle if result.vehicle is not None else Vehicle(r.vehicle)
    rig = FreeFlightRig(vehicle, None)                      # poses only: no air is flown
    m = rig.model
    if f.qpos.shape[1] != m.nq or f.drive.shape[1] != len(drive_inputs(vehicle)):
        raise ValueError(f"the hover flight's state ({f.qpos.shape[1]} positions, {f.drive.shape[1]} drive inputs) "
                         f"is not the {vehicle.actuation} vehicle's ({m.nq}, {len(drive_inputs(vehicle))})")
    t = np.asarray(f.t, dtype=float)
    beats = max(1, f.drive.shape[0])
    k = np.arange(0, t.size, max(1, t.size // (beats * FRAMES_PER_BEAT)))
    poses = rig.poses(f.qpos[k])
    start = f.qpos[0, :3] - f.deviation[0, :3]             # the orbit's start position (deviation: world frame)
    rec.log("world/start", rr.Points3D([start], radii=0.003, colors=[[40, 160, 40]]), static=True, strict=True)
    rec.log("world/path", rr.LineStrips3D([f.qpos[:, :3]], colors=[[90, 90, 90]], radii=0.0005), static=True,
            strict=True)
    rec.log("world/body/fuselage", rr.Ellipsoids3D(half_sizes=[rig.model.geom("fuselage").size],
                                                   colors=[[80, 80, 90]]), static=True, strict=True)
    mesh = planform_mesh(rig.vehicle.planform)
    for name in ("body", *(f"{s}_wing" for s in SIDES)):
        if name != "body":
            rec.log(f"world/{name}/planform", mesh, static=True, strict=True)
        pos, quat = poses[name]
        rec.send_columns(f"world/{name}", indexes=[rr.TimeColumn(SIM_TIME, duration=t[k])],
                         columns=rr.Transform3D.columns(translation=pos, quaternion=_xyzw(quat)), strict=True)
    if f.force is not None:
        F = np.asarray(f.force, dtype=float)[k]
        scale = ARROW_LENGTH / max(float(np.max(np.linalg.norm(F, axis=1))), 1e-12)
        # the arrow hangs on world/body, whose rotation would turn it: its vectors are the world force
        # turned into the body frame, so it points along the world force
        R = Rotation.from_quat(_xyzw(poses["body"][1])).as_matrix()     # body to world
        local = np.einsum("nji,nj->ni", R, F * scale)
        cols = rr.Arrows3D.columns(origins=np.zeros((k.size, 3)), vectors=local,
                                   colors=np.tile([200, 0, 0], (k.size, 1))).partition([1] * k.size)
        rec.send_columns("world/body/aero_force", indexes=[rr.TimeColumn(SIM_TIME, duration=t[k])], columns=cols,
                         strict=True)
        rec.log("world/legend", rr.TextDocument(f"Aerodynamic force arrow: {scale:.3g} m per N (both wings, at "
                                                f"the body's origin)."), static=True, strict=True)
    d = f.qpos[:, :3] - start
    scalars(rec, "plots/position_error", SIM_TIME, t, np.linalg.norm(d, axis=1))
    for j, axis in enumerate("xyz"):
        scalars(rec, f"plots/{axis}", SIM_TIME, t, d[:, j])
    T = 1.0 / rig.vehicle.f
    tb = np.arange(f.deviation.shape[0]) * T
    scalars(rec, "plots/tilt", SIM_TIME, tb, np.degrees(np.linalg.norm(f.deviation[:, 3:5], axis=1)))
    hinges = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    for j in sorted(hinges, key=lambda j: m.jnt_qposadr[j]):
        scalars(rec, f"plots/hinges/{m.joint(j).name}", SIM_TIME, t, np.degrees(f.qpos[:, m.jnt_qposadr[j]]))
    for j, name in enumerate(drive_inputs(vehicle)):
        scalars(rec, f"plots/drive/{name.removesuffix('_deg')}", SIM_TIME, tb[:f.drive.shape[0]], f.drive[:, j])


def hover_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="/world", name="vehicle"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/position_error", name="distance from the start (m)"),
                     rrb.TimeSeriesView(origin="/plots/tilt", name="tilt at each beat's start (deg)"),
                     rrb.TimeSeriesView(origin="/plots/hinges", name="the hinges' angles (deg)"),
                     rrb.TimeSeriesView(origin="/plots/drive", name="the controller's inputs (deg)")),
        column_shares=[1, 1]))
