"""Gymnasium environments of the free-flight vehicle: ``mjflap/Hover-v0`` and ``mjflap/Recover-v0``.

Both fly a vehicle preset (``model``) on the free-flight rig (``rig``) about its trimmed hover orbit
(``trim``), controlled at ``CONTROL_HZ``: one environment step is 2 ms of flight, the physics steps whose
end lies nearest to the environment's clock (``FreeFlightRig.timestep`` need not divide 2 ms: a step is
``round(2 ms / timestep)`` physics steps, or one more now and then, so the clock never drifts).

Both take ``actuation``: ``"servo"`` (the default: position servos on both hinges) or ``"thorax"`` (each
wing driven through the paper's thorax, ``thorax`` its design file; ``Vehicle``). The action and the
observation's last entries are that drive's.

Servo action (4,), each in [-1, 1]: the wingbeat modulation the per-beat LQR sets (``control``,
``stability.DRIVE_INPUTS``), about the orbit's drive:

    stroke amplitude     = Theta_f* + ACTION_SCALE_DEG[0] a[0]    (both wings)
    stroke offset        = offset*  + ACTION_SCALE_DEG[1] a[1]    (> 0 moves the stroke towards the tail)
    differential         =            ACTION_SCALE_DEG[2] a[2]    (left minus right amplitude)
    rotation phase diff. =            ACTION_SCALE_DEG[3] a[3]    (deg of the beat's phase: the left wing's
                                                                   rotation advance minus the right's)

each wing's amplitude (amplitude +- differential / 2) kept in [1, 90] deg, the offset in [-45, 45] deg and the
differential rotation phase in [-ROTATION_PHASE_LIMIT_DEG, ROTATION_PHASE_LIMIT_DEG] deg (``WingDrive``; a
trimmed orbit's differentials are 0). ``inputs=3`` asks for the drive's first three alone, the action (3,) as
first shipped: the differential rotation phase then stays 0. The action holds until the next step and takes effect
at once, mid-beat: the servos' references follow Eqs. 17-18 at the beat's phase with the new amplitudes, offset
and rotation advances (the position servo's command is ``Vehicle.beat_commands``'s, sample by sample).

Thorax action (4,), each in [-1, 1]: the thorax drive's inputs the per-beat LQR sets
(``stability.THORAX_DRIVE_INPUTS``), about the orbit's ``ThoraxDrive``:

    excitation amplitude = Theta_e* + THORAX_ACTION_SCALE_DEG[0] a[0]    (both wings)
    excitation bias      = bias*    + THORAX_ACTION_SCALE_DEG[1] a[1]    (> 0 towards the tail)
    differential         =            THORAX_ACTION_SCALE_DEG[2] a[2]    (left minus right amplitude)
    bias differential    =            THORAX_ACTION_SCALE_DEG[3] a[3]    (left minus right bias)

each wing's amplitude kept in [THETA_E_MIN_DEG, 90] deg and its bias in [-45, 45] deg. It takes effect at
once, mid-beat: each excitation drive's command is ``Vehicle.thorax_commands``'s at the beat's phase with
the new amplitudes and biases; the flap follows through its spring and the rotation turns passively, so
the wings' own motion answers the change over the next beats.

Observation (18,) float32 (``inputs=3``: (17,)), each in [-1, 1]: the body's state less the orbit's at the same
beat phase, the orbit turned about the vertical to the vehicle's heading (nothing in the servo vehicle's
motion depends on its heading, and its LQR leaves the heading out: ``control``; a thorax environment's orbit
keeps its own heading and the attitude error holds the yaw, as the thorax LQR holds it), world-frame parts in
that turned frame, each divided by its ``OBSERVATION_SCALES`` entry: position (3) by 0.1 m, attitude (3) by pi
rad (the rotation vector from the reference attitude to the body's, body frame), velocity (3) by 2 m/s, angular velocity
(3) by 50 rad/s (body frame), each clipped to [-1, 1]; then the beat phase (cos, sin of 2 pi f t) and the
drive in effect (the last action after its clip to [-1, 1]: its 4 inputs, or 3 with ``inputs=3``). The wings'
hinges are not observed (the servos track their beat; a thorax wing's flap and passive rotation are its
own, and an agent sees them only through the body's motion). An episode terminates when the body strays
more than ``BOX_POSITION_M`` along any axis or tilts more than ``BOX_TILT_RAD`` from the orbit, or the
flight diverges (then the last observation stands). A jump of the drive kicks the body's rates for a few
ms (the wings' inertia reacts on the body), so no rate is part of the box. Truncation: at ``seconds`` of
flight (default 2 s, 1000 steps).

Reward, in [0, 1]: exp(-((|dp| / REWARD_POSITION_M)^2 + (tilt / REWARD_TILT_RAD)^2) / 2), dp the position
error, tilt the roll-and-pitch part of the attitude error; 0 on a terminating step.

Starts (seeded by ``reset(seed=)``, uniform): Hover-v0 from the orbit's start with each position
coordinate moved by up to ``offset_mm`` and turned about each body axis by up to ``tilt_deg``;
Recover-v0 from the orbit's start tilted by up to ``tilt_deg`` about a horizontal body axis of random
direction, with an angular velocity of up to ``rate`` rad/s and a velocity of up to ``speed`` m/s, each in
a random direction. The trim is found once per process for each vehicle, air, actuation and thorax design
(``hover_orbit``).

Importing this module registers both ids with gymnasium (gymnasium 1.x has no plugin entry point:
``gymnasium.make("mjflap.vehicle.env:mjflap/Hover-v0")`` imports it by itself). Only the rig touches the
vehicle's ``MjData``.
"""
from __future__ import annotations

import math
import numbers
import os
from types import SimpleNamespace

import mujoco
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:             # an optional extra: say which
    raise ImportError("mjflap.vehicle.env needs gymnasium: install mjflap with its gym extra "
                      "(pip install '.[gym]' in a checkout)") from None

from mjflap.errors import InputError, SimulationError, require_range, shown
from mjflap.thorax.params import THETA_E_MIN_DEG

from .control import heading_change
from .model import (
    ACTUATIONS,
    BIAS_LIMIT_DEG,
    MIRROR,
    OFFSET_LIMIT_DEG,
    PRESETS,
    ROTATION_PHASE_LIMIT_DEG,
    ThoraxDrive,
    Vehicle,
    WingDrive,
    fourier_shift,
)
from .rig import FreeFlightRig
from .trim import Trim, trim

CONTROL_HZ = 500.0
"""Hz, environment steps per second of flight."""
ACTION_SCALE_DEG = np.array([15.0, 15.0, 60.0, ROTATION_PHASE_LIMIT_DEG])
"""deg, the change of stroke amplitude, stroke offset, differential amplitude and differential rotation phase (deg
of the beat's phase) at an action of 1: the last spans its whole range about a trim's 0."""
SERVO_INPUTS = (3, 4)
"""How many of the servo drive's inputs the action may set (``inputs``): the first three, or all four."""
THORAX_ACTION_SCALE_DEG = np.array([5.0, 5.0, 5.0, 5.0])
"""deg, the change of a thorax drive's excitation amplitude, bias, differential amplitude and bias differential
at an action of 1."""
OBSERVATION_SCALES = np.array([0.1] * 3 + [math.pi] * 3 + [2.0] * 3 + [50.0] * 3)
"""The body components' scales: position m, attitude rad, velocity m/s, angular velocity rad/s (module
docstring)."""
BOX_POSITION_M = 0.1
"""m, how far along any axis the body may stray from the orbit before the episode terminates."""
BOX_TILT_RAD = 0.5 * math.pi
"""rad, how far it may tilt from it."""
REWARD_POSITION_M = 0.01
"""m, the position error at which the reward has fallen by exp(-1/2) (module docstring)."""
REWARD_TILT_RAD = math.radians(10.0)
"""rad, likewise the tilt."""
OBSERVATION_SIZE = 18
"""The observation's size: 12 of the body, 2 of the phase, 4 of the drive (servo or thorax); one less with
``inputs=3``."""
AMPLITUDE_LIMITS_DEG = (1.0, 90.0)
IDS = {"mjflap/Hover-v0": "HoverEnv", "mjflap/Recover-v0": "RecoverEnv"}
"""The registered ids and their classes in this module."""

_ORBITS: dict[tuple, Trim] = {}


def orbit_key(rig: FreeFlightRig, air: str) -> tuple:
    """What a trimmed orbit depends on besides the air spec ``air``: the vehicle preset, its actuation and its
    thorax design (``ThoraxParams`` or None, compared by value: two designs that differ in any parameter,
    from files or made in memory, are two keys): the key of ``hover_orbit``'s cache."""
    v = rig.vehicle
    return v.preset.name, air, v.actuation, v.thorax


def hover_orbit(rig: FreeFlightRig, vehicle: str, air: str, *, orbit: Trim | None = None) -> Trim:
    """The trimmed hover orbit of ``vehicle`` in ``air`` flown by ``rig`` (its actuation and thorax design
    too: ``orbit_key``), trimmed by ``rig`` the first time this process asks for it and kept. ``orbit``: a
    trim of that vehicle in that air already made (``trim.trim`` on such a rig), kept instead, so the
    environments made after it fly it without trimming again; InputError if it is another vehicle's, air's or
    thorax design's (the design compared by its values, ``Trim.thorax``)."""
    if vehicle != rig.vehicle.preset.name:
        raise InputError(f"vehicle = {shown(vehicle)} is not the rig's ({rig.vehicle.preset.name!r})")
    key = orbit_key(rig, air)
    if orbit is not None:
        r, air_name = orbit.record, rig.air_label
        if (r.vehicle, r.actuation, r.air) != (key[0], key[2], air_name):
            raise InputError(f"orbit: a trim of {r.vehicle} ({r.actuation}) in {r.air} air, not of this rig's "
                             f"{key[0]} ({key[2]}) in {air_name} air")
        if orbit.thorax != rig.vehicle.thorax:       # by value: a design's file name does not change its orbit
            raise InputError(f"orbit: a trim of the thorax design {r.thorax_design}, not of this rig's "
                             f"{rig.vehicle.thorax_source} (their values differ)")
        _ORBITS[key] = orbit
    elif key not in _ORBITS:
        _ORBITS[key] = trim(rig=rig)
    return _ORBITS[key]


class DriveBasis:
    """The servos' commands of any drive at any beat phase, from four tables and the rotation commands' spectra:
    the Eqs. 17-18 references are linear in each wing's amplitude and in the offset, and a wing's rotation
    advance is the shift of its rotation command's discrete Fourier series (``Vehicle.beat_commands``, which
    this repeats sample by sample for any ``WingDrive``).

    Args:
        rig: the rig whose model's actuators the commands are for.
    """

    def __init__(self, rig: FreeFlightRig):
        v, m = rig.vehicle, rig.model
        th, dth, _ = v.beat_references(WingDrive(amplitude_deg=math.degrees(1.0)))   # 1 rad each wing
        g = v.servo_gains(m)
        self.rotation = np.zeros((th.shape[0], m.nu))       # (N, nu): the rotation servos' commands, no advance
        self.flap = np.zeros((2, th.shape[0], m.nu))        # (2, N, nu): per rad of each wing's amplitude
        self.offset = np.zeros(m.nu)                        # (nu,): per rad of offset
        N = th.shape[0]
        k = np.arange(N // 2 + 1)
        # the rotation commands' Fourier series on the grid: sample p of a wing's is Re(E[p] @ c), c its
        # coefficients with irfft's weights (the constant and Nyquist terms once, the rest twice)
        self._series = np.exp(2j * math.pi * (np.outer(np.arange(N), k) % N) / N)     # (N, N // 2 + 1)
        weight = np.full(k.size, 2.0 / N)
        weight[0] = 1.0 / N
        if N % 2 == 0:
            weight[-1] = 1.0 / N
        self._spectra = []                                  # (actuator, weighted coefficients) per rotation servo
        for j, name in enumerate(v.joint_names()):
            a = m.actuator(name).id
            col = th[:, j] + g[j, 1] * dth[:, j] / g[j, 0]
            if j % 2 == 0:
                self.flap[j // 2, :, a] = col
                self.offset[a] = MIRROR[j // 2]
            else:
                self.rotation[:, a] = col
                self._spectra.append((a, weight * np.fft.rfft(col)))

    def rotation_commands(self, phases: np.ndarray, rotation_phase_deg: float) -> np.ndarray:
        """(len(phases), nu) the rotation servos' commands at the beat samples ``phases`` with the differential
        rotation phase ``rotation_phase_deg`` (deg of the beat's phase; each wing's rotation
        +-``rotation_phase_deg`` / 2 earlier, left +, right -: ``WingDrive.rotation_advances_deg``), the rest
        0: the shift of each command's series, as ``Vehicle.beat_references`` shifts the rotation (0: the
        nominal table, bit for bit)."""
        if rotation_phase_deg == 0.0:
            return self.rotation[phases]
        out = np.zeros((len(phases), self.rotation.shape[1]))
        # the left wing's advance; the right's is its opposite
        shift = fourier_shift(self.rotation.shape[0], math.radians(0.5 * rotation_phase_deg))
        (left, c_left), (right, c_right) = self._spectra
        both = np.einsum("pk,wk->pw", self._series[phases], np.stack([c_left * shift, c_right * shift.conj()]))
        out[:, left], out[:, right] = both.real.T          # einsum: no BLAS threads for a small product
        return out

    def commands(self, phases: np.ndarray, left_deg: float, right_deg: float, offset_deg: float,
                 rotation_phase_deg: float = 0.0) -> np.ndarray:
        """(len(phases), nu) the commands at the beat samples ``phases`` (ints in [0, N)) of the drive whose
        left and right wings' amplitudes, stroke offset and differential rotation phase are ``left_deg``,
        ``right_deg``, ``offset_deg``, ``rotation_phase_deg`` (deg)."""
        return (self.rotation_commands(phases, rotation_phase_deg) + math.radians(left_deg) * self.flap[0, phases]
                + math.radians(right_deg) * self.flap[1, phases] + math.radians(offset_deg) * self.offset)


class ThoraxDriveBasis:
    """A thorax vehicle's excitation commands of any drive at any beat phase, from two tables per wing: the
    command (``Vehicle.thorax_commands``) is linear in each wing's excitation amplitude and bias, so the
    tables are that method's own commands per rad of each, and any ``ThoraxDrive`` is their sum.

    Args:
        rig: the rig of a thorax vehicle whose model's actuators the commands are for.
    """

    def __init__(self, rig: FreeFlightRig):
        v, m = rig.vehicle, rig.model
        one = math.degrees(1.0)
        per_amp = v.thorax_commands(m, ThoraxDrive(amplitude_deg=one))                 # (N, nu), 1 rad each wing
        per_bias = (v.thorax_commands(m, ThoraxDrive(amplitude_deg=one, bias_deg=45.0)) - per_amp) / math.radians(45.0)
        self.amplitude = np.zeros((2,) + per_amp.shape)     # (2, N, nu): per rad of each wing's amplitude
        self.bias = np.zeros((2, m.nu))                     # (2, nu): per rad of each wing's bias
        for w, name in enumerate(v.excitation_names()):
            a = m.actuator(name).id
            self.amplitude[w, :, a] = per_amp[:, a]
            self.bias[w, a] = per_bias[0, a]

    def commands(self, phases: np.ndarray, left_deg: float, left_bias_deg: float, right_deg: float,
                 right_bias_deg: float) -> np.ndarray:
        """(len(phases), nu) the commands at the beat samples ``phases`` (ints in [0, N)) of the drive whose
        left and right wings' excitation amplitudes and biases are the arguments, deg."""
        return (math.radians(left_deg) * self.amplitude[0, phases] + math.radians(right_deg) * self.amplitude[1, phases]
                + math.radians(left_bias_deg) * self.bias[0] + math.radians(right_bias_deg) * self.bias[1])


def _string(name: str, value, allowed=None) -> str:
    if not isinstance(value, str) or (allowed is not None and value not in allowed):
        raise InputError(f"{name} = {shown(value)} must be " + (f"one of {', '.join(allowed)}" if allowed else
                                                                  "an aero model spec (a string; '' for the "
                                                                  "preset's)"))
    return value


class FreeFlightEnv(gymnasium.Env):
    """The vehicle about its hover orbit (module docstring); ``HoverEnv`` and ``RecoverEnv`` choose the start.

    Args:
        vehicle: the preset (``model.PRESETS``).
        air: the aero model of both wings, a spec as ``mjflap hover --air`` takes ('' for the preset's);
            one of kernel API 2 (a quasi-steady one or the vortex lattice).
        actuation: ``"servo"`` or ``"thorax"`` (``model.ACTUATIONS``; thorax: paper-scale only).
        thorax: with ``"thorax"``, the design file's path (None: ``model.THORAX_DESIGN``).
        inputs: how many of the drive's inputs the action sets: None (all: 4), or with ``"servo"`` 3 (the
            first three, the differential rotation phase held at 0; ``SERVO_INPUTS``).
        seconds: s, the episode's length before truncation, (0, 600].
        render_mode: None (no rendering).
    """

    metadata = {"render_modes": []}

    def __init__(self, vehicle: str = "paper-scale", air: str = "", *, actuation: str = "servo",
                 thorax: str | None = None, inputs: int | None = None, seconds: float = 2.0, render_mode=None):
        _string("vehicle", vehicle, tuple(PRESETS))
        _string("air", air)
        _string("actuation", actuation, ACTUATIONS)
        thorax_driven = actuation == "thorax"
        allowed = (4,) if thorax_driven else SERVO_INPUTS
        if inputs is not None and (isinstance(inputs, bool) or not isinstance(inputs, numbers.Integral)
                                   or inputs not in allowed):         # 3.0 is no count of inputs
            raise InputError(f"inputs = {shown(inputs)} must be None or " + " or ".join(map(str, allowed))
                             + f" (how many of the {actuation} drive's inputs the action sets)")
        inputs = None if inputs is None else int(inputs)
        if thorax is not None and not isinstance(thorax, (str, os.PathLike)):
            raise InputError(f"thorax = {shown(thorax)} must be a thorax design file's path (a string or a path "
                             "object) or None")
        seconds = require_range("seconds", seconds, 0.0, 600.0, "s", lo_open=True)
        if render_mode is not None:
            raise InputError(f"render_mode = {shown(render_mode)} must be None (these environments do not render)")
        self.render_mode = None
        self.rig = FreeFlightRig(Vehicle(vehicle, actuation=actuation, thorax=thorax), air)
        self.actuation = actuation
        self.vehicle_name, self.air_spec = vehicle, air or self.rig.vehicle.preset.air
        self.orbit = hover_orbit(self.rig, vehicle, self.air_spec)
        self.max_steps = max(1, int(round(seconds * CONTROL_HZ)))
        self._basis = ThoraxDriveBasis(self.rig) if thorax_driven else DriveBasis(self.rig)
        self.action_scale_deg = THORAX_ACTION_SCALE_DEG if thorax_driven else ACTION_SCALE_DEG[:inputs]
        """deg per unit action of each drive input the action sets (``ACTION_SCALE_DEG``, its first three with
        ``inputs=3``, or ``THORAX_ACTION_SCALE_DEG``)."""
        self._turn_reference = not thorax_driven        # the servo LQR leaves the heading out: no target
        b = self.orbit.beat
        self._N = self.rig.vehicle.steps_per_beat
        # the orbit at each beat sample: position, attitude, velocity (world), angular velocity (body)
        self._ref = (b.qpos[:, :3].copy(), b.qpos[:, 3:7].copy(), b.qvel[:, :3].copy(), b.qvel[:, 3:6].copy())
        self._p0 = self.orbit.qpos[:3].copy()
        self._steps_per_control = 1.0 / (CONTROL_HZ * self.rig.timestep)
        m = self.action_scale_deg.size
        self.action_space = spaces.Box(-1.0, 1.0, (m,), np.float32)
        self.observation_space = spaces.Box(-1.0, 1.0, (OBSERVATION_SIZE - 4 + m,), np.float32)
        self._k = self._i = self._episode = 0
        self._action = np.zeros(m)
        self._obs = None

    # -- the start, per environment -------------------------------------------------------------------
    def _start(self, rng: np.random.Generator) -> tuple:
        """(qpos, qvel, joint_acc) of a start (``HoverEnv``, ``RecoverEnv``)."""
        raise NotImplementedError

    def _orbit_start(self, dp: np.ndarray, rot: np.ndarray, dv: np.ndarray, dw: np.ndarray) -> tuple:
        """The orbit's start state moved by dp (3,) m, turned by the rotation vector rot (3,) rad (body
        frame), its velocity changed by dv (3,) m/s (world) and its angular velocity by dw (3,) rad/s (body)."""
        o = self.orbit
        q, v = o.qpos.copy(), o.qvel.copy()
        q[:3] += dp
        mujoco.mju_quatIntegrate(q[3:7], np.asarray(rot, dtype=float).copy(), 1.0)
        v[:3] += dv
        v[3:6] += dw
        return q, v, o.joint_acc.copy()

    # -- gymnasium's API ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            raise InputError(f"options = {shown(options)}: these environments take no reset options")
        self.rig.set_state(*self._start(self.np_random))
        self._k = self._i = 0
        self._episode += 1
        self._action = np.zeros(self.action_scale_deg.size)
        body, _ = self._body_error()
        self._obs = self._observation(body)
        return self._obs.copy(), self._info(body, False)

    def step(self, action):
        if self._obs is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        m = self.action_scale_deg.size
        try:
            a = np.asarray(action, dtype=float).reshape(-1)
        except (TypeError, ValueError):             # a string, a ragged list: no action
            a = np.full(0, np.nan)
        if a.shape != (m,) or not np.all(np.isfinite(a)):
            raise InputError(f"action = {shown(action)} must be {m} finite numbers in [-1, 1]")
        self._action = np.clip(a, -1.0, 1.0)
        drive = self.drive(self._action)
        end = int(round((self._i + 1) * self._steps_per_control))
        phases = np.arange(self._k, end) % self._N
        self._i += 1
        try:
            self.rig.fly(self._basis.commands(phases, *drive), every=phases.size)
        except SimulationError:
            # the state is no longer finite: the last observation stands, and the episode ends
            self._k = end
            return self._obs.copy(), 0.0, True, False, self._info(None, True)
        self._k = end
        body, tilt = self._body_error()
        out = bool(np.any(np.abs(body[:3] * OBSERVATION_SCALES[:3]) > BOX_POSITION_M) or tilt > BOX_TILT_RAD)
        self._obs = self._observation(body)
        reward = 0.0 if out else self._reward(body, tilt)
        return self._obs.copy(), reward, out, self._i >= self.max_steps and not out, self._info(body, False)

    def render(self):
        return None

    # -- what the step reads -----------------------------------------------------------------------------
    def drive(self, action: np.ndarray) -> tuple:
        """deg, (left amplitude, right amplitude, stroke offset, differential rotation phase) of a servo
        ``action`` (m,) in [-1, 1] (m: the inputs it sets; the rest as at an action of 0); a thorax environment's
        (left excitation amplitude, left bias, right amplitude, right bias) of its (4,) (module docstring's
        mappings and clips)."""
        base = self.orbit.drive
        if self.actuation == "thorax":
            amp, bias, diff, bdiff = ((base.amplitude_deg, base.bias_deg, 0.0, 0.0)
                                      + THORAX_ACTION_SCALE_DEG * np.clip(action, -1, 1))
            out = []
            for sign in (0.5, -0.5):
                out += [min(90.0, max(THETA_E_MIN_DEG, amp + sign * diff)),
                        min(BIAS_LIMIT_DEG, max(-BIAS_LIMIT_DEG, bias + sign * bdiff))]
            return tuple(float(x) for x in out)
        a = np.zeros(ACTION_SCALE_DEG.size)
        a[:np.size(action)] = np.clip(action, -1, 1)
        amp, off, diff, phase = (base.amplitude_deg, base.offset_deg, 0.0, 0.0) + ACTION_SCALE_DEG * a
        lo, hi, lim = *AMPLITUDE_LIMITS_DEG, ROTATION_PHASE_LIMIT_DEG
        return (min(hi, max(lo, amp + 0.5 * diff)), min(hi, max(lo, amp - 0.5 * diff)),
                min(OFFSET_LIMIT_DEG, max(-OFFSET_LIMIT_DEG, off)), min(lim, max(-lim, float(phase))))

    def _body_error(self) -> tuple[np.ndarray, float]:
        """((12,) the body's scaled error from the orbit at this beat phase (module docstring), tilt rad)."""
        q, v = self.rig.state()
        j = self._k % self._N
        p_ref, q_ref, v_ref, w_ref = (r[j] for r in self._ref)
        psi = heading_change(self.orbit, q[3:7]) if self._turn_reference else 0.0
        c, s = math.cos(psi), math.sin(psi)
        turn = np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])
        ref, neg, dq, rot = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(3)
        mujoco.mju_mulQuat(ref, turn, q_ref)
        mujoco.mju_negQuat(neg, ref)
        mujoco.mju_mulQuat(dq, neg, q[3:7])
        mujoco.mju_quat2Vel(rot, dq, 1.0)
        d = q[:3] - self._p0
        dp = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]) - (p_ref - self._p0)
        dv = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]) - v_ref
        body = np.concatenate([dp, rot, dv, v[3:6] - w_ref]) / OBSERVATION_SCALES
        return body, math.hypot(rot[0], rot[1])

    def _observation(self, body: np.ndarray) -> np.ndarray:
        phase = 2.0 * math.pi * (self._k % self._N) / self._N
        obs = np.concatenate([body, [math.cos(phase), math.sin(phase)], self._action])
        return np.clip(obs, -1.0, 1.0).astype(np.float32)

    def _reward(self, body: np.ndarray, tilt: float) -> float:
        dp = float(np.linalg.norm(body[:3] * OBSERVATION_SCALES[:3]))
        return math.exp(-0.5 * ((dp / REWARD_POSITION_M) ** 2 + (tilt / REWARD_TILT_RAD) ** 2))

    def _info(self, body: np.ndarray | None, diverged: bool) -> dict:
        info = {"t": self._k * self.rig.timestep, "diverged": diverged}
        if body is not None:
            info["position_error"] = float(np.linalg.norm(body[:3] * OBSERVATION_SCALES[:3]))
            info["attitude_error"] = float(np.linalg.norm(body[3:6] * OBSERVATION_SCALES[3:6]))
        return info


class HoverEnv(FreeFlightEnv):
    """``mjflap/Hover-v0``: hold the hover from a small offset (module docstring).

    Args:
        offset_mm: mm, the largest start offset along each axis, [0, 50].
        tilt_deg: deg, the largest start turn about each body axis, [0, 30].
        (the rest: ``FreeFlightEnv``)
    """

    def __init__(self, vehicle: str = "paper-scale", air: str = "", *, offset_mm: float = 3.0, tilt_deg: float = 3.0,
                 actuation: str = "servo", thorax: str | None = None, inputs: int | None = None, seconds: float = 2.0,
                 render_mode=None):
        self.offset_mm = require_range("offset_mm", offset_mm, 0.0, 50.0, "mm")
        self.tilt_deg = require_range("tilt_deg", tilt_deg, 0.0, 30.0, "deg")
        super().__init__(vehicle, air, actuation=actuation, thorax=thorax, inputs=inputs, seconds=seconds,
                         render_mode=render_mode)

    def _start(self, rng):
        dp = 1e-3 * self.offset_mm * rng.uniform(-1.0, 1.0, 3)
        rot = math.radians(self.tilt_deg) * rng.uniform(-1.0, 1.0, 3)
        return self._orbit_start(dp, rot, np.zeros(3), np.zeros(3))


def _direction(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    """A unit vector of random direction, uniform on the sphere (n = 3) or the circle (n = 2)."""
    while True:
        x = rng.normal(size=n)
        r = float(np.linalg.norm(x))
        if r > 1e-9:
            return x / r


class RecoverEnv(FreeFlightEnv):
    """``mjflap/Recover-v0``: return to the hover from a disturbed start (module docstring).

    Args:
        tilt_deg: deg, the largest start tilt, [0, 60].
        rate: rad/s, the largest start angular velocity, [0, 10].
        speed: m/s, the largest start velocity, [0, 0.5].
        (the rest: ``FreeFlightEnv``)
    """

    def __init__(self, vehicle: str = "paper-scale", air: str = "", *, tilt_deg: float = 30.0, rate: float = 3.0,
                 speed: float = 0.2, actuation: str = "servo", thorax: str | None = None, inputs: int | None = None,
                 seconds: float = 2.0, render_mode=None):
        self.tilt_deg = require_range("tilt_deg", tilt_deg, 0.0, 60.0, "deg")
        self.rate = require_range("rate", rate, 0.0, 10.0, "rad/s")
        self.speed = require_range("speed", speed, 0.0, 0.5, "m/s")
        super().__init__(vehicle, air, actuation=actuation, thorax=thorax, inputs=inputs, seconds=seconds,
                         render_mode=render_mode)

    def _start(self, rng):
        axis = np.append(_direction(rng, 2), 0.0)
        rot = math.radians(self.tilt_deg) * rng.uniform() * axis
        dw = self.rate * rng.uniform() * _direction(rng)
        dv = self.speed * rng.uniform() * _direction(rng)
        return self._orbit_start(np.zeros(3), rot, dv, dw)


class BeatLqrPolicy:
    """The per-beat LQR as first shipped (``control.beat_lqr(..., position_scale=None, integral_beats=None)``:
    proportional, no integral action, which a policy that keeps no sums between beats could not carry) as a
    policy on an environment's action space: a baseline that
    reads the whole state from the environment's rig (privileged: more than the observation holds). At
    the first step of each beat it takes the state's deviation from the orbit at that phase (joint
    accelerations included), turned to the vehicle's heading as ``control.fly_hover`` does, and holds the
    drive the gain sets, as an action clipped to [-1, 1], for the beat.

    Args:
        env: the environment (``FreeFlightEnv``, or one made by ``gymnasium.make``; servo or thorax). Building
            the gain flies the orbit's stability analysis (``stability.stability``) and one beat on its rig. A
            thorax environment's gain holds the orbit's heading (``control.beat_lqr``'s default for it), so its
            deviation is taken from the orbit at its own heading.
    """

    def __init__(self, env):
        from .control import beat_lqr
        from .stability import stability
        self.env = env = env.unwrapped
        rig, orbit = env.rig, env.orbit
        self.gain = beat_lqr(orbit, stability(orbit, rig), position_scale=None, integral_beats=None,
                             inputs=env.action_scale_deg.size)      # the action's inputs only
        rig.set_state(orbit.qpos, orbit.qvel, orbit.joint_acc)
        cmd = rig.vehicle.beat_commands(rig.model, orbit.drive)
        self._states = []               # the orbit's whole state at each beat sample
        for k in range(cmd.shape[0]):
            self._states.append(rig.flight_state())
            rig.fly(cmd[k:k + 1])
        env._obs = None                 # the rig was moved: the environment needs a reset
        self._beat, self._action = None, np.zeros(env.action_scale_deg.size)

    def __call__(self) -> np.ndarray:
        """(m,) float32, the action for the environment's next step (m: the environment's drive inputs)."""
        from .control import heading_orbit, in_orbit_axes
        from .trim import periodicity_error
        env = self.env
        beat = (env._episode, env._k // env._N)
        if beat != self._beat:
            here = env.rig.flight_state()
            q, v, a = self._states[env._k % env._N]
            quat = here[0][3:7]
            # the orbit at this sample read as an orbit: its heading is the start's (a symmetric beat does not yaw)
            if self.gain.holds_heading:
                e = periodicity_error((q, v, a), here)
            else:
                ref = heading_orbit(SimpleNamespace(qpos=q, qvel=v, joint_acc=a), quat)
                e = in_orbit_axes(periodicity_error(ref, here), heading_change(env.orbit, quat))
            du = -self.gain.gain @ e[self.gain.kept]
            self._beat, self._action = beat, np.clip(np.degrees(du) / env.action_scale_deg, -1.0, 1.0)
        return self._action.astype(np.float32)


def register() -> None:
    """Register ``IDS`` with gymnasium (again: harmless)."""
    for env_id, cls in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=f"{__name__}:{cls}")


register()
