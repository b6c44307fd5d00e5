"""The free-flight vehicle: its MJCF (``models/vehicle``), its wings' planform and the servo drive.

A vehicle is a free body carrying two rigid wings, each on a flap and a rotation hinge turned by a
position servo that tracks the paper's Eqs. 17-18 (``mjflap.geometry.kinematics``). The left wing
spans +y of the body, the right wing -y; each wing's joints follow the flapper's conventions inside
its own stroke-plane frame, and the right stroke plane is the left one turned by pi about z, so a
mirror-symmetric beat commands the right wing the negated joint angles of the left.

A ``WingDrive`` modulates the beat: the stroke amplitude Theta_f, a stroke offset added to both flap
angles, and a differential amplitude (left minus right). ``Vehicle.beat_commands`` turns one into the
servos' ctrl for one beat. This module builds the model (``MjSpec``); only the rig flies it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from mjflap.errors import InputError
from mjflap.geometry.kinematics import FIRST_HARMONIC, KinematicParams, beat_reference
from mjflap.geometry.wing import DEFAULT_PLANFORM, DEFAULT_STRIPS, Planform, Strips, load_planform
from mjflap.lab.step_loop import MEMBRANE_HALF_THICKNESS, membrane_boxes
from mjflap.resources import model_file

SIDES = ("left", "right")
"""The wings, in the order every (2, ...) array of the vehicle holds them."""
MIRROR = (1.0, -1.0)
"""The sign of each wing's joint commands in a symmetric beat (the right stroke plane is turned by pi)."""
BODY, FREE_JOINT, MEMBRANE_CLASS = "body", "root", "wing_membrane"


@dataclass(frozen=True)
class VehiclePreset:
    """One vehicle as shipped (``models/vehicle/README.md`` gives each constant's source).

    Attributes:
        name: the preset's name (``PRESETS``).
        model: the MJCF scene, a file in ``models/vehicle``.
        f: Hz, flapping frequency.
        span: m, wing length R (base to tip).
        mean_chord: m, the wing's mean chord (area / R).
        steps_per_beat: physics steps in one beat (the timestep is 1 / (f steps_per_beat)).
        air: the aero model spec the vehicle flies in unless told otherwise.
        kinematics: the nominal Eqs. 17-18 beat (its Theta_f is the starting amplitude of a trim); the
            presets flap a pure cosine (Eq. 17's first harmonic) with equal angles of attack on both
            strokes, so the second half of a beat is the fore-aft mirror of the first.
        description: one line.
    """
    name: str
    model: str
    f: float
    span: float
    mean_chord: float
    steps_per_beat: int
    air: str
    kinematics: KinematicParams = field(default_factory=lambda: KinematicParams(harmonics=FIRST_HARMONIC))
    description: str = ""


PRESETS = {
    "paper-scale": VehiclePreset(
        name="paper-scale", model="scene.xml", f=117.83652708271035 / (2.0 * math.pi), span=0.18,
        mean_chord=0.18 * 0.06047504385200003 / 0.25, steps_per_beat=400, air="paper",
        description="the designed thorax's wings and frequency (models/thorax/designed.json), 54.8 g"),
    "hummingbird": VehiclePreset(
        name="hummingbird", model="scene_hummingbird.xml", f=34.0, span=0.070, mean_chord=0.0212,
        steps_per_beat=400, air="whitney-wood",
        description="a Purdue-hummingbird-like vehicle: 12.45 g, 70 mm wing, 21.2 mm mean chord, 34 Hz"),
}
"""The shipped vehicles by name."""


def preset(name: str) -> VehiclePreset:
    """The preset called ``name``; InputError (one line) naming the allowed ones otherwise."""
    if name not in PRESETS:
        raise InputError(f"vehicle = {name!r} must be one of {', '.join(PRESETS)}")
    return PRESETS[name]


@dataclass(frozen=True)
class WingDrive:
    """How one beat modulates the nominal Eqs. 17-18 kinematics.

    Attributes:
        amplitude_deg: deg, Theta_f of both wings (Eq. 17's c_1); (0, 90].
        offset_deg: deg, added to both flap angles (> 0 moves the stroke towards the tail, -x of the
            body: theta_f > 0 turns each wing aft); [-45, 45].
        differential_deg: deg, left Theta_f minus right Theta_f (each wing's amplitude is
            amplitude_deg +- differential_deg / 2, and each must stay in (0, 90]).
    """
    amplitude_deg: float
    offset_deg: float = 0.0
    differential_deg: float = 0.0

    def __post_init__(self):
        for name, lo, hi in (("amplitude_deg", 0.0, 90.0), ("offset_deg", -45.0, 45.0),
                             ("differential_deg", -90.0, 90.0)):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < lo or v > hi or (name == "amplitude_deg" and v == lo):
                raise InputError(f"{name.replace('_deg', '')} = {v!r} deg is outside the allowed range "
                                 f"{'(' if name == 'amplitude_deg' else '['}{lo:g}, {hi:g}] deg")
            object.__setattr__(self, name, v)
        for a in self.amplitudes_deg():
            if not 0.0 < a <= 90.0:
                raise InputError(f"a wing's amplitude (amplitude +- differential / 2) = {a:g} deg is outside "
                                 f"the allowed range (0, 90] deg")

    def amplitudes_deg(self) -> tuple:
        """(left, right) deg, each wing's Theta_f."""
        return (self.amplitude_deg + 0.5 * self.differential_deg, self.amplitude_deg - 0.5 * self.differential_deg)


def scaled_planform(span: float, mean_chord: float, shape: str = DEFAULT_PLANFORM) -> Planform:
    """The planform table ``shape`` (default: the flapper's wing.csv) scaled to wing length ``span`` m
    and mean chord ``mean_chord`` m (span stations and chords scaled separately)."""
    p = load_planform(shape)
    strips = p.strips(4000)
    kr, kc = span / p.length, mean_chord / strips.mean_chord
    return Planform(r=p.r * kr, c=p.c * kc, source=f"{p.source} scaled to R {span:g} m, mean chord {mean_chord:g} m")


class Vehicle:
    """A vehicle ready to fly: its compiled-to-be MJCF (``spec``), its wings' planform and strips, and
    the servo commands of a beat.

    Args:
        name: a preset (``PRESETS``).
        strips: blade elements per wing.
    """

    def __init__(self, name: str = "paper-scale", *, strips: int = DEFAULT_STRIPS):
        self.preset = preset(name)
        p = self.preset
        self.planform = scaled_planform(p.span, p.mean_chord)
        self.strips: Strips = self.planform.strips(strips)
        spec = mujoco.MjSpec.from_file(model_file("vehicle", p.model))
        spec.option.timestep = 1.0 / (p.f * p.steps_per_beat)
        membrane = spec.find_default(MEMBRANE_CLASS)
        boxes = membrane_boxes(self.planform)
        for side in SIDES:
            wing = spec.body(f"{side}_wing")
            for k, (r0, r1, chord) in enumerate(boxes):
                half = 0.5 * (r1 - r0)
                wing.add_geom(default=membrane, name=f"{side}_membrane_{k}",
                              size=[MEMBRANE_HALF_THICKNESS, half, 0.5 * chord], pos=[0.0, r0 + half, -0.5 * chord])
        self.spec = spec

    @property
    def f(self) -> float:
        """Hz, flapping frequency."""
        return self.preset.f

    @property
    def steps_per_beat(self) -> int:
        return self.preset.steps_per_beat

    def nominal_drive(self) -> WingDrive:
        """The preset's nominal beat: its kinematics' Theta_f, no offset, no differential."""
        return WingDrive(amplitude_deg=self.preset.kinematics.theta_f_deg)

    def beat_references(self, drive: WingDrive) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One beat of joint references on the physics grid t_k = k / (f N), k = 0..N-1: (angles, rates,
        accelerations), each (N, 4) rad, rad/s, rad/s^2 in the order left flap, left rotation, right flap,
        right rotation (the right wing's mirrored: ``MIRROR``)."""
        N, k = self.steps_per_beat, self.preset.kinematics
        th, dth, ddth = np.empty((N, 4)), np.empty((N, 4)), np.empty((N, 4))
        for w, (side_sign, amp) in enumerate(zip(MIRROR, drive.amplitudes_deg())):
            m = beat_reference(replace(k, theta_f_deg=amp), self.f, N, 0)
            th[:, 2 * w] = side_sign * (m.theta_f + math.radians(drive.offset_deg))
            th[:, 2 * w + 1] = side_sign * m.theta_r
            dth[:, 2 * w] = side_sign * m.dtheta_f
            dth[:, 2 * w + 1] = side_sign * m.dtheta_r
            ddth[:, 2 * w] = side_sign * m.ddtheta_f
            ddth[:, 2 * w + 1] = side_sign * m.ddtheta_r
        return th, dth, ddth

    def servo_gains(self, model: mujoco.MjModel) -> np.ndarray:
        """(4, 2) (kp N m/rad, kv N m s/rad) of each joint's servo, read from ``model``."""
        return np.array([[model.actuator(n).gainprm[0], -model.actuator(n).biasprm[2]] for n in self.joint_names()])

    @staticmethod
    def joint_names() -> tuple:
        """The wing joints (and their servos), in the order of every (..., 4) array."""
        return tuple(f"{s}_{j}" for s in SIDES for j in ("flap", "rotation"))

    def beat_commands(self, model: mujoco.MjModel, drive: WingDrive) -> np.ndarray:
        """(N, nu) ctrl for one beat: each position servo (force kp (ctrl - q) - kv dq) gets
        ctrl = theta_ref + kv dtheta_ref / kp, so it acts as PD on the tracking error. Beats repeat:
        the same array flies every beat."""
        th, dth, _ = self.beat_references(drive)
        g = self.servo_gains(model)
        cmd = np.zeros((th.shape[0], model.nu))
        for j, name in enumerate(self.joint_names()):
            cmd[:, model.actuator(name).id] = th[:, j] + g[j, 1] * dth[:, j] / g[j, 0]
        return cmd
