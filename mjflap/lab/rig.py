"""The virtual robotic flapper of Sec. III.A: the flapper's MJCF on its two position servos, flown by
the lab's one step loop (mjflap/lab/step_loop.py, the only other module that touches ``MjData``).
"""
from __future__ import annotations

import math
import os

import mujoco
import numpy as np

from mjflap.aero import AeroModel
from mjflap.errors import InputError
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.mass import MassProperties, lamina_mass_properties
from mjflap.geometry.wing import DEFAULT_PLANFORM, Planform, Strips, load_planform
from mjflap.lab.step_loop import (  # noqa: F401 - the rig's constants, importable from here too
    FLAP_ACTUATOR,
    FLAP_JOINT,
    FORCE_SENSOR,
    MAX_MEMBRANE_GEOMS,
    MIN_SAMPLES_PER_CYCLE,
    PHYSICS_SUBSTEPS,
    ROTATION_ACTUATOR,
    ROTATION_JOINT,
    SAMPLE_INTERVAL,
    SENSOR_SITE,
    STROKE_PLANE_BODY,
    TORQUE_SENSOR,
    WAKE_FRAMES_PER_BEAT,
    WING_BODY,
    LoopRecord,
    MjRig,
    Recording,
    Timing,
    WakeFrame,
    is_model_wing,
    joined,
    membrane_boxes,
    timing_for,
)
from mjflap.resources import model_file

DEFAULT_MODEL = model_file("flapper", "scene.xml")


class FlapperRig(MjRig):
    """The robotic flapper of Sec. III.A as a MuJoCo model.

    Args:
        beta: rad, stroke-plane inclination (rotation of ``stroke_plane`` about y_o).
        timestep: s, physics step.
        planform: the wing planform table (default ``models/flapper/wing.csv``); its segments
            become the membrane geoms. A planform with other numbers than the model's
            wing.csv (compared by content, not path) replaces the wing's inertial by its own
            uniform lamina (mjflap.geometry.mass), keeping the model's wing mass.
        model_path: the MJCF scene to load.
    """

    def __init__(self, beta: float = 0.0, *, timestep: float = SAMPLE_INTERVAL / PHYSICS_SUBSTEPS,
                 planform: Planform | None = None, model_path: str = DEFAULT_MODEL):
        if not os.path.isfile(model_path):
            raise InputError(f"model file {model_path!r} does not exist")
        planform = planform if planform is not None else load_planform(DEFAULT_PLANFORM)
        spec = mujoco.MjSpec.from_file(model_path)
        spec.body(STROKE_PLANE_BODY).quat = [math.cos(beta / 2), 0.0, math.sin(beta / 2), 0.0]
        spec.option.timestep = float(timestep)
        wing = spec.body(WING_BODY)
        # The model states the inertia of its own wing (wing.csv's lamina, to 7 digits). A planform
        # is the model's wing by content (the same r, c numbers), never by path: a copy of
        # wing.csv anywhere flies exactly as the default. Any other planform flies its own lamina.
        if not is_model_wing(planform):
            lamina = lamina_mass_properties(planform, float(wing.mass))
            I = lamina.inertia
            wing.ipos = lamina.com
            wing.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        super().__init__(spec, planform)
        self.beta = float(beta)
        m = self.model
        self._act = (m.actuator(FLAP_ACTUATOR).id, m.actuator(ROTATION_ACTUATOR).id)

    def wing_mass_properties(self) -> MassProperties:
        """The wing's nominal mass properties as stated in the model, wing frame."""
        b = self.model.body(WING_BODY)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, b.iquat)
        R = R.reshape(3, 3)
        return MassProperties(mass=float(b.mass[0]), com=b.ipos.copy(), inertia=R @ np.diag(b.inertia) @ R.T)

    def sensor_mount(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,) m, rotation (3, 3) site-to-wing) of the F/T sensor site in the wing frame."""
        s = self.model.site(SENSOR_SITE)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, s.quat)
        return s.pos.copy(), R.reshape(3, 3)

    def servo_gains(self) -> dict:
        """{actuator: (kp N m/rad, kv N m s/rad)} read from the model."""
        out = {}
        for name in (FLAP_ACTUATOR, ROTATION_ACTUATOR):
            a = self.model.actuator(name)
            out[name] = (float(a.gainprm[0]), float(-a.biasprm[2]))
        return out

    def servo_commands(self, ref: WingMotion) -> np.ndarray:
        """(n, nu) position commands that turn each position servo into PD + feedforward:
        ctrl = theta_ref + (kv dtheta_ref + tau_ff) / kp, with tau_ff the rigid-body inverse
        dynamics of the reference (gravity, inertia, coupling; no aerodynamics)."""
        m = self.model
        tau = self.inverse_dynamics(np.stack([ref.theta_f, ref.theta_r], 1), np.stack([ref.dtheta_f, ref.dtheta_r], 1),
                                    np.stack([ref.ddtheta_f, ref.ddtheta_r], 1))
        g = self.servo_gains()
        cmd = np.zeros((ref.t.size, m.nu))
        for j, (name, th, dth) in enumerate(((FLAP_ACTUATOR, ref.theta_f, ref.dtheta_f),
                                             (ROTATION_ACTUATOR, ref.theta_r, ref.dtheta_r))):
            kp, kv = g[name]
            cmd[:, self._act[j]] = th + (kv * dth + tau[:, j]) / kp
        return cmd

    def run(self, ref: WingMotion, aero: AeroModel | None, strips: Strips, rho: float, *,
            substeps: int = PHYSICS_SUBSTEPS, loop: str = "compiled") -> Recording:
        """Fly the reference ``ref`` (sampled at this rig's physics timestep), starting on it,
        and record every ``substeps``-th step. ``aero=None`` flies in vacuum.

        Raises SimulationError on a non-finite state or any MuJoCo warning."""
        self._start_flight(ref, aero, substeps)
        rec = self._step(self.servo_commands(ref), aero, strips, rho, substeps, loop)
        return self._recording(rec, ref.t[::substeps].copy(), np.stack([ref.theta_f, ref.theta_r], axis=1)[::substeps],
                               ref, substeps)

    def _start_flight(self, ref: WingMotion, aero: AeroModel | None, substeps: int) -> None:
        """Check a reference (sampled at the physics timestep, whole DAQ samples) and put the rig at
        rest on its first state, the air (a wake) back to rest: how every flight starts."""
        dt = self.timestep
        if abs((ref.t[1] - ref.t[0]) - dt) > 1e-9 * dt:
            raise ValueError("the reference must be sampled at the rig's physics timestep")
        if ref.t.size % substeps:
            raise ValueError("the reference must hold a whole number of DAQ samples")
        mujoco.mj_resetData(self.model, self.data)
        self._set_wing_state((ref.theta_f[0], ref.theta_r[0]), (ref.dtheta_f[0], ref.dtheta_r[0]))
        mujoco.mj_forward(self.model, self.data)
        if aero is not None:
            aero.reset()

    def _recording(self, rec: LoopRecord, t: np.ndarray, reference: np.ndarray, ref: WingMotion,
                   substeps: int) -> Recording:
        """The ``Recording`` of a flight's loop record ``rec`` at DAQ times ``t`` with its
        ``reference`` angles; ``ref`` gives f and the samples per beat."""
        return Recording(t=t, theta=rec.theta, dtheta=rec.dtheta, reference=reference,
                         sensor_force=self.sensor(rec, FORCE_SENSOR), sensor_torque=self.sensor(rec, TORQUE_SENSOR),
                         aero_force=rec.aero[:, :3], aero_moment=rec.aero[:, 3:],
                         actuator_force=rec.actuator_force[:, list(self._act)], timestep=self.timestep * substeps,
                         substeps=int(substeps), f=ref.f, beta=self.beta,
                         samples_per_cycle=ref.samples_per_cycle // substeps, wake=rec.wake)

    def run_beats(self, beat: WingMotion, beats: int, keep_from: int, aero: AeroModel | None, strips: Strips,
                  rho: float, *, substeps: int = PHYSICS_SUBSTEPS, loop: str = "compiled",
                  beat_at=None, wake_frames: int = 0) -> Recording:
        """Fly ``beats`` repetitions of the one-beat reference ``beat`` (sampled at this rig's
        physics timestep, as for ``run``), starting on it, and record every ``substeps``-th step
        of beats ``keep_from`` .. ``beats - 1`` only. The same flight as ``run`` on the tiled
        reference (the references are periodic), but its memory holds one beat of commands and
        only the kept beats' samples: the settling beats and long horizons cost time, not
        memory. ``Recording.t`` counts from the start of the flight.

        ``beat_at(k)``: beat k's reference sampled at its own times (``kinematics.beat_reference``),
        flown instead of ``beat`` repeated: the flight of ``run`` on ``reference_motion`` of all
        the beats bit for bit (a cosine of k T + t and of t differ in their last bits), at the cost
        of one beat's servo commands per beat.

        ``wake_frames``: snapshots of a stateful air's wake per recorded beat (``Recording.wake``)."""
        if not 0 <= keep_from < beats:
            raise ValueError("keep_from must name one of the beats flown")
        self._start_flight(beat, aero, substeps)     # once: the wake carries on across the beats' loop calls
        cmd = self.servo_commands(beat) if beat_at is None else None
        kept, refs = [], []
        for k in range(beats):
            ref_k = beat if beat_at is None else beat_at(k)
            rec = self._step(cmd if beat_at is None else self.servo_commands(ref_k), aero, strips, rho, substeps,
                             loop, wake_frames if k >= keep_from else 0)
            if k >= keep_from:
                kept.append(rec)
                refs.append(np.stack([ref_k.theta_f, ref_k.theta_r], axis=1)[::substeps])
        rec = joined(kept)
        del kept
        n = rec.theta.shape[0]
        # The times of ``run`` on the tiled reference, bit for bit (reference_motion's t = k / (f N)):
        # the F/T drift is a function of t, so the measured numbers must not depend on how t is formed.
        t = np.arange(keep_from * beat.t.size, beats * beat.t.size, substeps)[:n] / (beat.f * beat.t.size)
        return self._recording(rec, t, np.concatenate(refs)[:n], beat, substeps)
