"""The free-flight vehicle: its MJCF (``models/vehicle``), its wings' planform and the servo drive.

A vehicle is a free body carrying two rigid wings, each on a flap and a rotation hinge turned by a
position servo that tracks the paper's Eqs. 17-18 (``mjflap.geometry.kinematics``). The left wing
spans +y of the body, the right wing -y; each wing's joints follow the flapper's conventions inside
its own stroke-plane frame, and the right stroke plane is the left one turned by pi about z, so a
mirror-symmetric beat commands the right wing the negated joint angles of the left.

A ``WingDrive`` modulates the beat: the stroke amplitude Theta_f, a stroke offset added to both flap
angles, a differential amplitude (left minus right) and a differential rotation phase (the left wing's
rotation flown earlier in the beat and the right's later, or the reverse: each wing's flips move as Eq. 18's
phi_r moves them; a table's rotation is moved the same way). ``Vehicle.beat_commands`` turns one into the
servos' ctrl for one beat. This module builds the model (``MjSpec``); only the rig flies it.

The servos track the preset's Eqs. 17-18 beat unless ``Vehicle(kinematics=)`` gives another: Eqs. 17-18
parameters of one's own (``KinematicParams``), or a measured beat (``KinematicTable``, e.g. ``mjflap thorax
--write-kinematics``). A table gives the beat's shape only: it is flown at the vehicle's frequency, its
rotation as it is, its flap scaled about its mean so that the first harmonic's amplitude (the table's
``amplitude``, Eq. 17's c_1) is the drive's Theta_f; the offset is added as to Eqs. 17-18.

``thorax`` actuation (``Vehicle(actuation="thorax")``) drives each wing instead through the paper's
thorax (Sec. II.B, ``models/thorax``): an excitation hinge on the stroke plane, turned by a position
drive, pulls the flap hinge through the nonlinear flapping spring; the rotation hinge has no actuator
and turns passively against its spring, damper and stiffness clamp. Every constant of those parts is a
thorax design's (``ThoraxParams``, default ``models/thorax/designed.json``) or ``models/thorax/thorax.xml``'s
(the drive's gains and inertia, the clamp wall's impedance), read from those files; the wing's planform,
inertia, frequency and physics step follow the design too. A ``ThoraxDrive`` (each wing's excitation
amplitude Theta_e and bias) is what a beat modulates.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from mjflap.errors import InputError, named, setting, shown
from mjflap.geometry.kinematic_table import KinematicTable
from mjflap.geometry.kinematics import FIRST_HARMONIC, KinematicParams, WingMotion, beat_reference
from mjflap.geometry.wing import DEFAULT_PLANFORM, DEFAULT_STRIPS, Planform, Strips, load_planform
from mjflap.lab.step_loop import MEMBRANE_HALF_THICKNESS, ROTATION_JOINT, membrane_boxes
from mjflap.resources import model_file
from mjflap.thorax.params import THETA_E_MIN_DEG, ThoraxParams, load_thorax_params

SIDES = ("left", "right")
"""The wings, in the order every (2, ...) array of the vehicle holds them."""
MIRROR = (1.0, -1.0)
"""The sign of each wing's joint commands in a symmetric beat (the right stroke plane is turned by pi)."""
BODY, FREE_JOINT, MEMBRANE_CLASS = "body", "root", "wing_membrane"
ACTUATIONS = ("servo", "thorax")
"""How the wings are driven: position servos on both hinges, or the paper's thorax (module docstring)."""
THORAX_DESIGN = model_file("thorax", "designed.json")
"""The thorax design a ``thorax`` vehicle flies unless told otherwise: the shipped one (``mjflap design``)."""
ROTATION_PHASE_LIMIT_DEG = 60.0
"""deg of the beat's phase, the largest left-minus-right rotation advance (``WingDrive``): each wing's within
30 deg, the span of Eqs. 17-18's phi_r."""
OFFSET_LIMIT_DEG = 45.0
"""deg, the largest stroke offset of a servo drive (``WingDrive``)."""
BIAS_LIMIT_DEG = OFFSET_LIMIT_DEG
"""deg, the largest excitation bias of either wing of a thorax drive (``ThoraxDrive``), as the servo drive's
stroke offset."""
THORAX_PRESETS = ("paper-scale",)
"""The presets a thorax drives: the paper-scale vehicle's wing is the designed thorax's; the hummingbird's
70 mm wing is no thorax design's."""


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
    if not isinstance(name, str) or name not in PRESETS:
        raise InputError(f"{named('vehicle')} = {shown(name)} must be one of {', '.join(PRESETS)}")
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
        rotation_phase_differential_deg: deg of the beat's phase (360 a beat), the left wing's rotation
            advance minus the right's: each wing's whole rotation theta_r(t) is flown +-
            rotation_phase_differential_deg / 2 of phase earlier (left +, right -), its flips moved as
            Eq. 18's phi_r moves them (> 0: the left wing flips earlier, the right later);
            [-ROTATION_PHASE_LIMIT_DEG, ROTATION_PHASE_LIMIT_DEG], so each wing's advance stays within
            30 deg, the span of Eqs. 17-18's phi_r.
    """
    amplitude_deg: float
    offset_deg: float = 0.0
    differential_deg: float = 0.0
    rotation_phase_differential_deg: float = 0.0

    def __post_init__(self):
        for name, lo, hi in (("amplitude_deg", 0.0, 90.0), ("offset_deg", -OFFSET_LIMIT_DEG, OFFSET_LIMIT_DEG),
                             ("differential_deg", -90.0, 90.0),
                             ("rotation_phase_differential_deg", -ROTATION_PHASE_LIMIT_DEG,
                              ROTATION_PHASE_LIMIT_DEG)):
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

    def rotation_advances_deg(self) -> tuple:
        """(left, right) deg of the beat's phase, how much earlier each wing's rotation is flown."""
        h = 0.5 * self.rotation_phase_differential_deg
        return (h, -h)


@dataclass(frozen=True)
class ThoraxDrive:
    """How one beat drives the thorax's excitation hinges: each wing's excitation follows
    theta_e = bias + Theta_e cos(omega_e t) in its own stroke plane (the right wing's mirrored,
    ``MIRROR``), omega_e the design's.

    Attributes:
        amplitude_deg: deg, Theta_e of both wings; [THETA_E_MIN_DEG, 90].
        bias_deg: deg, added to both excitation angles (> 0 towards the tail, as ``WingDrive.offset_deg``);
            [-45, 45].
        differential_deg: deg, left Theta_e minus right Theta_e (each wing's is amplitude_deg +-
            differential_deg / 2, and each must stay in [THETA_E_MIN_DEG, 90]).
        bias_differential_deg: deg, left bias minus right bias (each wing's within [-45, 45]).
    """
    amplitude_deg: float
    bias_deg: float = 0.0
    differential_deg: float = 0.0
    bias_differential_deg: float = 0.0

    def __post_init__(self):
        for name, lo, hi in (("amplitude_deg", THETA_E_MIN_DEG, 90.0), ("bias_deg", -BIAS_LIMIT_DEG, BIAS_LIMIT_DEG),
                             ("differential_deg", -90.0, 90.0), ("bias_differential_deg", -90.0, 90.0)):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < lo or v > hi:
                raise InputError(f"thorax drive {name.replace('_deg', '')} = {v!r} deg is outside the allowed "
                                 f"range [{lo:g}, {hi:g}] deg")
            object.__setattr__(self, name, v)
        for (a, b) in self.per_wing_deg():
            if not THETA_E_MIN_DEG <= a <= 90.0:
                raise InputError(f"a wing's excitation amplitude (amplitude +- differential / 2) = {a:g} deg is "
                                 f"outside the allowed range [{THETA_E_MIN_DEG:g}, 90] deg")
            if not -BIAS_LIMIT_DEG <= b <= BIAS_LIMIT_DEG:
                raise InputError(f"a wing's excitation bias (bias +- bias_differential / 2) = {b:g} deg is "
                                 f"outside the allowed range [{-BIAS_LIMIT_DEG:g}, {BIAS_LIMIT_DEG:g}] deg")

    def per_wing_deg(self) -> tuple:
        """((left Theta_e, left bias), (right Theta_e, right bias)) deg, each in its own stroke plane's sense
        before the mirror."""
        a, da, b, db = self.amplitude_deg, self.differential_deg, self.bias_deg, self.bias_differential_deg
        return ((a + 0.5 * da, b + 0.5 * db), (a - 0.5 * da, b - 0.5 * db))


def _advanced(signals: tuple, phase: float) -> tuple:
    """Periodic samples over one beat, each (N,), flown ``phase`` rad of the beat earlier: x(t + phase / (2 pi f)),
    by the shift of their discrete Fourier series: exact for a series the N samples hold (the rotation angle
    and rate, smooth); a signal with kinks (Eq. 18's acceleration) is interpolated band-limited between its
    samples."""
    return tuple(np.fft.irfft(np.fft.rfft(x) * fourier_shift(x.size, phase), n=x.size) for x in signals)


def fourier_shift(n: int, phase: float) -> np.ndarray:
    """(n // 2 + 1,) complex, the factors that fly the real discrete Fourier series (``np.fft.rfft``) of n
    periodic samples ``phase`` rad of the period earlier: exp(i k phase), the Nyquist term's real part alone
    for an even n (it is real on the grid)."""
    k = np.arange(n // 2 + 1)
    shift = np.exp(1j * k * phase)
    if n % 2 == 0:
        shift[-1] = math.cos(n // 2 * phase)
    return shift


def thorax_design(thorax: str | os.PathLike | ThoraxParams | None) -> tuple[ThoraxParams, str]:
    """(parameters, source) of a thorax design: a ``ThoraxParams``, the path of a design file (a JSON object
    of ``ThoraxParams`` fields, as ``models/thorax/designed.json``; the rest keep the Fig. 4 defaults), or
    None for ``THORAX_DESIGN``. The source names the file, or for a ``ThoraxParams`` its values' digest
    (``params_digest``), so two designs held in memory that differ are told apart in every record.
    InputError (one line) on a file that cannot be read or holds a value outside its range, and on a
    ``thorax`` that is none of these."""
    if isinstance(thorax, ThoraxParams):
        return thorax, f"ThoraxParams {params_digest(thorax)}"
    if thorax is not None and not isinstance(thorax, (str, os.PathLike)):
        raise InputError(f"thorax = {shown(thorax)} must be a thorax design file's path, a ThoraxParams or None")
    path = THORAX_DESIGN if thorax is None else os.fspath(thorax)
    source = "models/thorax/designed.json" if thorax is None else path
    try:
        return load_thorax_params(path), source
    except TypeError as e:          # a value of the wrong type reaches a range check
        raise InputError(f"thorax design {path!r}: {e}".splitlines()[0]) from None
    except InputError as e:         # a value's refusal names the file it came from ("kf1 = True is not a number")
        said = str(e)
        raise InputError(said if path in said else f"thorax design {path!r}: {said}") from None


def params_digest(params: ThoraxParams) -> str:
    """``sha256:`` and the first 12 hex digits of the SHA-256 of ``params``' fields as JSON (keys sorted,
    floats by repr): equal for equal values, different for any change of one."""
    import dataclasses
    import hashlib
    import json
    text = json.dumps(dataclasses.asdict(params), sort_keys=True)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()[:12]


def scaled_planform(span: float, mean_chord: float, shape: str = DEFAULT_PLANFORM) -> Planform:
    """The planform table ``shape`` (default: the flapper's wing.csv) scaled to wing length ``span`` m
    and mean chord ``mean_chord`` m (span stations and chords scaled separately)."""
    p = load_planform(shape)
    strips = p.strips(4000)
    kr, kc = span / p.length, mean_chord / strips.mean_chord
    return Planform(r=p.r * kr, c=p.c * kc, source=f"{p.source} scaled to R {span:g} m, mean chord {mean_chord:g} m")


class Vehicle:
    """A vehicle ready to fly: its compiled-to-be MJCF (``spec``), its wings' planform and strips, and
    the commands of a beat (servo or thorax drive).

    Args:
        name: a preset (``PRESETS``).
        strips: blade elements per wing.
        actuation: ``"servo"`` (both hinges on position servos) or ``"thorax"`` (module docstring; the
            ``THORAX_PRESETS`` only).
        thorax: with ``thorax`` actuation, the design (``thorax_design``: a ``ThoraxParams`` or a design
            file's path; default ``THORAX_DESIGN``).
        kinematics: with ``servo`` actuation, the beat the servos track (module docstring): a
            ``KinematicParams`` (its theta_f_deg starts the trim) or a ``KinematicTable``; None: the
            preset's. Its stroke plane is the body's, so its beta must be 0.
    """

    def __init__(self, name: str = "paper-scale", *, strips: int = DEFAULT_STRIPS, actuation: str = "servo",
                 thorax: str | ThoraxParams | None = None,
                 kinematics: KinematicParams | KinematicTable | None = None):
        self.preset = preset(name)
        p = self.preset
        if actuation not in ACTUATIONS:
            raise InputError(f"{named('actuation')} = {actuation!r} must be one of {', '.join(ACTUATIONS)}")
        if actuation == "servo" and thorax is not None:
            raise InputError(f"a thorax design is given ({named('thorax')}) but {named('actuation')} = 'servo': the "
                             f"design drives only {setting('actuation', 'thorax')}")
        self.kinematics = self._servo_kinematics(kinematics, actuation)
        self._table_beat: WingMotion | None = None
        if actuation == "thorax" and name not in THORAX_PRESETS:
            raise InputError(f"{named('actuation')} = 'thorax' drives the {', '.join(THORAX_PRESETS)} vehicle only, "
                             f"not {name!r} (its wing is no thorax design's)")
        self.actuation = actuation
        self.thorax: ThoraxParams | None = None
        self.thorax_source: str | None = None
        if actuation == "thorax":
            self.thorax, self.thorax_source = thorax_design(thorax)
            self._build_thorax_vehicle(strips)
            return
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

    def _build_thorax_vehicle(self, strips: int) -> None:
        """The preset's body with each wing on the thorax's parts (module docstring), through MjSpec."""
        from mjflap.thorax.rig import (
            EXCITATION_ACTUATOR,
            EXCITATION_JOINT,
            FLAPPING_SPRING,
            ROTATION_CLAMP,
            thorax_planform,
        )
        t, p = self.thorax, self.preset
        self.planform = thorax_planform(t)
        self.strips = self.planform.strips(strips)
        source = mujoco.MjSpec.from_file(model_file("thorax", "thorax.xml"))
        drive = source.actuator(EXCITATION_ACTUATOR)
        rotor = source.body(EXCITATION_JOINT)
        wall = source.tendon(ROTATION_CLAMP)
        spec = mujoco.MjSpec.from_file(model_file("vehicle", p.model))
        # the thorax's integrator, for its reason: Euler with eulerdamp off applies mu_r explicitly
        spec.option.timestep = t.timestep
        spec.option.integrator = source.option.integrator
        spec.option.disableflags |= source.option.disableflags & int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
        b = math.radians(t.beta_deg)
        tilt = np.array([math.cos(b / 2), 0.0, math.sin(b / 2), 0.0])
        star = math.radians(t.theta_r_star_deg)
        # the drive's rotor: thorax.xml's inertia about the excitation axis, as a thin disc (half of it
        # about the other two axes) with the flap link's negligible mass, so it adds inertia, not weight
        j_axis = float(rotor.inertia[2])
        self._drive_inertia = j_axis
        self._drive_gains = (float(drive.gainprm[0]), float(-drive.biasprm[2]))
        for side in SIDES:
            plane = spec.body(f"{side}_stroke_plane")
            turn = np.zeros(4)
            mujoco.mju_mulQuat(turn, tilt, np.asarray(plane.quat, dtype=float))   # tilt about the body's y
            plane.quat = turn
            link = spec.body(f"{side}_flap")
            exc = plane.add_body(name=f"{side}_{EXCITATION_JOINT}", mass=float(link.mass),
                                 inertia=[0.5 * j_axis, 0.5 * j_axis, j_axis], explicitinertial=True)
            exc.add_joint(name=f"{side}_{EXCITATION_JOINT}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
            spec.body(f"{side}_wing").fullinertia = [t.jx, t.jy, t.jz, 0.0, 0.0, t.jyz]
            rot = spec.joint(f"{side}_{ROTATION_JOINT}")
            rot.stiffness = [t.kr1, 0.0, t.kr2]
            rot.damping = [t.mu_r, 0.0, 0.0]
            spring = spec.add_tendon(name=f"{side}_{FLAPPING_SPRING}", stiffness=[t.kf1, 0.0, t.kf2],
                                     springlength=[0.0, 0.0])
            spring.wrap_joint(f"{side}_{EXCITATION_JOINT}", 1.0)
            spring.wrap_joint(f"{side}_flap", -1.0)
            clamp = spec.add_tendon(name=f"{side}_{ROTATION_CLAMP}", stiffness=[t.kr3, 0.0, 0.0],
                                    springlength=[-star, star], range=[-star, star])
            clamp.wrap_joint(f"{side}_{ROTATION_JOINT}", 1.0)
            if t.clamp_timeconst > 0:
                clamp.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                clamp.solref_limit = [t.clamp_timeconst, 1.0]
                clamp.solimp_limit = wall.solimp_limit
            else:
                clamp.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            for joint in ("flap", ROTATION_JOINT):      # no servo: the thorax drives the flap, nothing the rotation
                spec.delete(spec.actuator(f"{side}_{joint}"))
        for side in SIDES:
            a = spec.add_actuator(name=f"{side}_{EXCITATION_ACTUATOR}", target=f"{side}_{EXCITATION_JOINT}",
                                  trntype=mujoco.mjtTrn.mjTRN_JOINT, ctrlrange=drive.ctrlrange,
                                  ctrllimited=drive.ctrllimited)
            a.gaintype, a.biastype = drive.gaintype, drive.biastype
            a.gainprm, a.biasprm = drive.gainprm, drive.biasprm
        rest = spec.key("rest")
        # rest: the body as the preset rests, every hinge at 0 (both springs relaxed, the clamp slack)
        rest.qpos = list(rest.qpos)[:7] + [0.0] * (3 * len(SIDES))
        rest.ctrl = [0.0] * len(SIDES)
        membrane = spec.find_default(MEMBRANE_CLASS)
        for side in SIDES:
            wing = spec.body(f"{side}_wing")
            for k, (r0, r1, chord) in enumerate(membrane_boxes(self.planform)):
                half = 0.5 * (r1 - r0)
                wing.add_geom(default=membrane, name=f"{side}_membrane_{k}",
                              size=[MEMBRANE_HALF_THICKNESS, half, 0.5 * chord], pos=[0.0, r0 + half, -0.5 * chord])
        self.spec = spec

    def _servo_kinematics(self, kinematics, actuation: str) -> KinematicParams | KinematicTable:
        """The beat the servos track: ``kinematics`` checked (``__init__``), or the preset's."""
        if kinematics is None:
            return self.preset.kinematics
        if actuation != "servo":
            raise InputError(f"{named('kinematics')} is given but {named('actuation')} = 'thorax': the thorax's "
                             f"passive beat is its own; kinematics drive only {setting('actuation', 'servo')}")
        if not isinstance(kinematics, (KinematicParams, KinematicTable)):
            raise InputError(f"kinematics must be a KinematicParams or a KinematicTable, not a "
                             f"{type(kinematics).__name__}")
        if kinematics.beta_deg != 0.0:
            raise InputError(f"kinematics beta = {kinematics.beta_deg:g} deg must be 0: the vehicle's stroke plane "
                             f"is its body's (tilt the body instead)")
        if isinstance(kinematics, KinematicTable):
            fitted, n = kinematics.describe()["harmonics"], self.preset.steps_per_beat
            if fitted >= n:       # the flap is scaled about its samples' mean, the series' constant for H < N
                raise InputError(f"kinematics table {kinematics.source}: {named('harmonics')} = {fitted} is outside "
                                 f"the allowed range [1, {n - 1}] for the {n} steps of the vehicle's beat")
        if isinstance(kinematics, KinematicTable) and not 0.0 < math.degrees(kinematics.amplitude) <= 90.0:
            raise InputError(f"kinematics table {kinematics.source}: its flap's first-harmonic amplitude "
                             f"{math.degrees(kinematics.amplitude):.3g} deg is outside the allowed range (0, 90] deg")
        return kinematics

    def kinematics_record(self) -> dict:
        """{"params": KinematicsRecord or None, "kinematics": KinematicTable.describe() at the vehicle's
        frequency, or None}: what the servos track, as run.json records it; both None for a thorax vehicle."""
        if self.thorax is not None:
            return {"params": None, "kinematics": None}
        if isinstance(self.kinematics, KinematicTable):     # described at the frequency it is flown at
            return {"params": None, "kinematics": replace(self.kinematics, frequency=self.f).describe()}
        return {"params": self.kinematics.record(), "kinematics": None}

    @property
    def f(self) -> float:
        """Hz, flapping frequency (a thorax vehicle's: its design's omega_e / 2 pi)."""
        return self.thorax.f if self.thorax is not None else self.preset.f

    @property
    def steps_per_beat(self) -> int:
        """Physics steps per beat (a thorax vehicle's: its design's steps_per_cycle)."""
        return self.thorax.steps_per_cycle if self.thorax is not None else self.preset.steps_per_beat

    def nominal_drive(self) -> WingDrive | ThoraxDrive:
        """The preset's nominal beat: its kinematics' Theta_f, no offset, no differential; a thorax
        vehicle's: its design's Theta_e, no bias."""
        if self.thorax is not None:
            return ThoraxDrive(amplitude_deg=self.thorax.theta_e_deg)
        if isinstance(self.kinematics, KinematicTable):
            return WingDrive(amplitude_deg=math.degrees(self.kinematics.amplitude))
        return WingDrive(amplitude_deg=self.kinematics.theta_f_deg)

    @staticmethod
    def excitation_names() -> tuple:
        """A thorax vehicle's excitation hinges (and their drives), left then right."""
        return tuple(f"{s}_excitation" for s in SIDES)

    def thorax_commands(self, model: mujoco.MjModel, drive: ThoraxDrive) -> np.ndarray:
        """(N, nu) ctrl for one beat of a thorax vehicle: each excitation drive (force kp (ctrl - q) - kv dq)
        gets ctrl = theta_e + (kv dtheta_e + J ddtheta_e) / kp, theta_e = MIRROR (bias + Theta_e
        cos(omega_e t_k)) on t_k = k / (f N): the rate and the rotor's inertia J fed forward, as the fixed
        thorax rig does, so only the spring's reaction is left to the drive's stiffness."""
        if self.thorax is None:
            raise InputError("a thorax drive needs a vehicle with actuation = 'thorax'")
        if not isinstance(drive, ThoraxDrive):
            raise InputError(f"a thorax vehicle's beat needs a ThoraxDrive, not a {type(drive).__name__}")
        N, w = self.steps_per_beat, self.thorax.omega_e
        t = np.arange(N) / (self.f * N)
        kp, kv = self._drive_gains
        cmd = np.zeros((N, model.nu))
        for name, sign, (amp, bias) in zip(self.excitation_names(), MIRROR, drive.per_wing_deg()):
            a, b = math.radians(amp), math.radians(bias)
            th = b + a * np.cos(w * t)
            dth = -a * w * np.sin(w * t)
            ddth = -a * w * w * np.cos(w * t)
            cmd[:, model.actuator(name).id] = sign * (th + (kv * dth + self._drive_inertia * ddth) / kp)
        return cmd

    def beat_references(self, drive: WingDrive) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One beat of joint references on the physics grid t_k = k / (f N), k = 0..N-1: (angles, rates,
        accelerations), each (N, 4) rad, rad/s, rad/s^2 in the order left flap, left rotation, right flap,
        right rotation (the right wing's mirrored: ``MIRROR``)."""
        N = self.steps_per_beat
        th, dth, ddth = np.empty((N, 4)), np.empty((N, 4)), np.empty((N, 4))
        for w, (side_sign, amp, advance) in enumerate(zip(MIRROR, drive.amplitudes_deg(),
                                                          drive.rotation_advances_deg())):
            m = self._wing_motion(amp)
            rot = (m.theta_r, m.dtheta_r, m.ddtheta_r)
            if advance != 0.0:                  # 0: the nominal rotation bit for bit
                rot = _advanced(rot, math.radians(advance))
            th[:, 2 * w] = side_sign * (m.theta_f + math.radians(drive.offset_deg))
            th[:, 2 * w + 1] = side_sign * rot[0]
            dth[:, 2 * w] = side_sign * m.dtheta_f
            dth[:, 2 * w + 1] = side_sign * rot[1]
            ddth[:, 2 * w] = side_sign * m.ddtheta_f
            ddth[:, 2 * w + 1] = side_sign * rot[2]
        return th, dth, ddth

    def _wing_motion(self, amplitude_deg: float) -> WingMotion:
        """One wing's beat on the physics grid at Theta_f = ``amplitude_deg``, before the offset, the rotation's
        advance and the mirror: Eqs. 17-18, or the table's beat scaled (module docstring)."""
        N, k = self.steps_per_beat, self.kinematics
        if not isinstance(k, KinematicTable):
            return beat_reference(replace(k, theta_f_deg=amplitude_deg), self.f, N, 0)
        if self._table_beat is None:
            self._table_beat = replace(k, frequency=self.f).beat(N)
        b = self._table_beat
        # on a uniform grid of N > H samples the samples' mean is the series' constant term (``_servo_kinematics``)
        mean, s = float(np.mean(b.theta_f)), math.radians(amplitude_deg) / k.amplitude
        return replace(b, theta_f=mean + s * (b.theta_f - mean), dtheta_f=s * b.dtheta_f, ddtheta_f=s * b.ddtheta_f)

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
        the same array flies every beat. A ``ThoraxDrive`` gives ``thorax_commands``."""
        if isinstance(drive, ThoraxDrive) or self.thorax is not None:
            return self.thorax_commands(model, drive)
        th, dth, _ = self.beat_references(drive)
        g = self.servo_gains(model)
        cmd = np.zeros((th.shape[0], model.nu))
        for j, name in enumerate(self.joint_names()):
            cmd[:, model.actuator(name).id] = th[:, j] + g[j, 1] * dth[:, j] / g[j, 0]
        return cmd
