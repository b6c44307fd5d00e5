"""Hover control: a discrete LQR on the beat-averaged linear model of a trimmed orbit, and the per-beat flight
loop every hover controller flies in (``fly_hover``).

Once per beat, at its start, the controller reads the vehicle's state s_k, takes its deviation from the
orbit's start state s* turned to the vehicle's present heading (the orbit turned about the vertical is an
orbit too; ``heading_orbit``) in the stability coordinates (``trim.periodicity_error``,
``stability.COORDINATES``) and sets that beat's drive. It reads the state exactly (``sensors=None``) or the
body's part of it from the estimator (``estimation``) fed by noisy, late sensors (``sensors``): the estimate
refers to the last IMU sample that has arrived, at t_e = t_k - latency; its deviation is taken from the orbit
at the same phase of the beat (``Trim.beat``) and carried forward to t_k at its own rates (position by the
velocity deviation times t_k - t_e, attitude by the angular-velocity deviation's). The wing joints' angles,
rates and lagged accelerations are read exactly in both cases (the servos' encoders; their noise is not
modelled). The LQR sets

    u_k = u* - K (s_k - s*),   u = (amplitude, offset, differential amplitude, differential rotation phase) rad
                               (``stability.DRIVE_INPUTS``),

each wing's amplitude kept in (0, 90] deg, the offset in [-45, 45] deg and the differential rotation phase in
[-60, 60] deg (``_clipped``; ``beat_lqr(..., inputs=3)`` designs the gain on the first three alone, the drive
as first shipped); a thorax vehicle's u is its
drive's excitation amplitude, bias and their left-minus-right differentials (``stability.THORAX_DRIVE_INPUTS``:
each wing's amplitude and bias), kept in the ``ThoraxDrive``'s ranges (``_clipped_thorax``), and its state
holds the excitation hinges too (``stability.coordinates``: 28 coordinates). K is the gain of the discrete
LQR of the linear beat map s_{k+1} - s* = Phi (s_k - s*) + B (u_k - u*) (``stability``) with the yaw angle
left out (the servo vehicle's default, ``beat_lqr(hold_heading=None)``): nothing in the map depends on it (a
neutral mode), and the heading is no hover target. The drive's differentials do turn the body about the
vertical (B's yaw-rate row: the differential amplitude's and the differential rotation phase's entries are not
0), so the vehicle's heading wanders as they act; the yaw rate stays in the state and in Q, and each beat's
deviation is taken from the orbit turned to the present heading, so a turn moves no set point. A thorax
vehicle's gain keeps the yaw angle in and holds the orbit's heading (``hold_heading``). The weights are
Q = diag(1 / scale_i^2), each coordinate in units of its scale (``state.scales``), except the position's,
weighted by Bryson's rule against ``POSITION_SCALE`` (the largest position error the robustness trials
allow, ``trials``) unless ``position_scale=None`` asks for the trim's scale (the wing length R); R = I / U^2
with U = ``INPUT_SCALE`` rad per input. With integral action (the default, ``INTEGRAL_BEATS``) the map is
augmented with the sums of the position error over the beats' starts, so that a vehicle heavier, lighter or
less symmetric than its model settles on its set point instead of beside it.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from scipy.linalg import solve_discrete_are

from mjflap.errors import InputError, named
from mjflap.thorax.params import THETA_E_MIN_DEG

from .estimation import Estimator
from .model import BIAS_LIMIT_DEG, OFFSET_LIMIT_DEG, ROTATION_PHASE_LIMIT_DEG, ThoraxDrive, WingDrive
from .rig import FreeFlightRig
from .sensors import Sensors, SensorSpec
from .stability import (
    COORDINATES,
    DRIVE_INPUTS,
    THORAX_DRIVE_INPUTS,
    Stability,
    drive_inputs,
    finite_difference_step,
    perturbed_state,
    velocity_start,
)
from .trim import Trim, periodicity_error

YAW = COORDINATES.index("yaw")
INPUT_SCALE = math.radians(60.0)
"""rad, the drive change that costs as much as one scale of state error (module docstring)."""
POSITION_SCALE = 0.05
"""m, the position error the LQR weighs as one scale (module docstring)."""
INTEGRAL_BEATS = 5.0
"""beats, the integral action's weight: each position sum counts as one scale at POSITION_SCALE x this."""
CONTROLLERS = ("lqr", "lqr-limited", "pid", "none")
"""What can hold a hover: the per-beat LQR, the same LQR with its position and velocity demand limited
(``recovery``), the cascaded PID (``pid``), or nothing (the orbit's drive)."""


@dataclass(frozen=True)
class BeatLqr:
    """A per-beat LQR about a hover orbit.

    Attributes:
        gain: (m, n - 1) rad per coordinate: K, the columns of the coordinates (``stability.coordinates``, n)
            less yaw, for the m drive inputs (the first m of ``stability.drive_inputs``; servo: (4, 23), or
            (3, 23) designed on three).
        kept: (n - 1,) the coordinates K reads (indices into the coordinates).
        closed_loop: (n - 1,) or (n + 2,) complex, the eigenvalues of the closed loop on those coordinates
            (and the position's sums, with integral action; all inside the unit circle).
        integral_gain: (m, 3) rad per m beat on the sums of x, y, z over the beats' starts (in the orbit's
            heading axes), or None without integral action.
        holds_heading: K reads yaw too (then ``kept`` is every coordinate) and the deviation is taken from
            the orbit at its own heading, not turned to the vehicle's (``fly_hover``).
    """
    gain: np.ndarray = field(repr=False)
    kept: np.ndarray = field(repr=False)
    closed_loop: np.ndarray = field(repr=False)
    integral_gain: np.ndarray | None = field(repr=False, default=None)
    holds_heading: bool = False

    def law(self):
        """The control law of one flight (its sums start at 0): a function of the deviation e (n,)
        (``fly_hover``) returning the drive change (m,) rad, the first m of ``stability.drive_inputs``."""
        if self.integral_gain is None:
            return lambda e: -self.gain @ e[self.kept]
        sums = np.zeros(3)

        def u(e):
            out = -self.gain @ e[self.kept] - self.integral_gain @ sums
            sums[:] += e[:3]
            return out
        return u


def beat_lqr(orbit: Trim, stability: Stability, *, input_scale: float = INPUT_SCALE,
             position_scale: float | None = POSITION_SCALE,
             integral_beats: float | None = INTEGRAL_BEATS, hold_heading: bool | None = None,
             inputs: int | None = None) -> BeatLqr:
    """The LQR of ``orbit``'s linear beat map (``stability`` of the same orbit); module docstring.
    ``integral_beats`` > 0 adds integral action (None: none): the map is augmented with the sums of x, y, z
    over the beats' starts (s_{k+1} = s_k + position_k), each weighed against the position's scale times
    ``integral_beats``. ``position_scale=None, integral_beats=None`` is the LQR as first shipped
    (docs/background/free-flight.md). ``hold_heading``: keep yaw in the model and hold the orbit's heading
    (the heading as a target); None: for a thorax vehicle only (the servo vehicle's heading is free: module
    docstring). ``inputs``: design on the first ``inputs`` drive inputs alone (columns of B), the rest held
    at the orbit's (None: all of them)."""
    m_all = stability.drive.shape[1]
    if inputs is None:
        inputs = m_all
    if not (isinstance(inputs, numbers.Integral) and not isinstance(inputs, bool) and 1 <= inputs <= m_all):
        raise InputError(f"inputs = {inputs!r} is outside the allowed range [1, {m_all}] (an integer: the first "
                         f"drive inputs the gain may use)")
    inputs = int(inputs)
    if not (math.isfinite(input_scale) and input_scale > 0):
        raise InputError(f"input_scale = {input_scale!r} rad must be a positive number")
    if position_scale is not None and not (math.isfinite(position_scale) and position_scale > 0):
        raise InputError(f"position_scale = {position_scale!r} m must be a positive number")
    if hold_heading is None:
        hold_heading = stability.record.actuation == "thorax"
    keep = np.array([i for i in range(stability.monodromy.shape[0]) if hold_heading or i != YAW])
    A = stability.monodromy[np.ix_(keep, keep)]
    B = stability.drive[np.ix_(keep, np.arange(inputs))]
    scale = orbit.scales.copy()
    if position_scale is not None:
        scale[:3] = position_scale
    Q = np.diag(1.0 / scale[keep] ** 2)
    R = np.eye(B.shape[1]) / input_scale ** 2
    if integral_beats is not None:
        if not (math.isfinite(integral_beats) and integral_beats > 0):
            raise InputError(f"integral_beats = {integral_beats!r} must be a positive number")
        n = keep.size
        A = np.block([[A, np.zeros((n, 3))], [np.eye(3, n), np.eye(3)]])   # keep[:3] are x, y, z
        B = np.vstack([B, np.zeros((3, B.shape[1]))])
        Q = np.diag(np.r_[np.diag(Q), 1.0 / (scale[:3] * integral_beats) ** 2])
    P = solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    n = keep.size
    return BeatLqr(gain=K[:, :n], kept=keep, closed_loop=np.linalg.eigvals(A - B @ K),
                   integral_gain=K[:, n:] if integral_beats is not None else None, holds_heading=bool(hold_heading))


@dataclass(frozen=True)
class HoverFlight:
    """A flight of whole beats about a hover orbit, sampled at each beat's start.

    Attributes:
        deviation: (beats + 1, n) the state's deviation from the orbit's start, ``stability.coordinates``
            (their units; the servo vehicle's ``COORDINATES``).
        drive: (beats, m) deg, each beat's drive inputs (``stability.drive_inputs``: the servo vehicle's
            amplitude, offset, differential amplitude and differential rotation phase).
        t: (n,) s, the times of ``qpos``: every ``every``-th physics step.
        qpos: (n, nq) the vehicle's positions then (``FlightRecord``).
        force: (n, 3) N, both wings' aerodynamic force then, world frame (``FlightRecord.force``).
        seen: (beats, n) the deviation each beat's controller read (in the orbit's heading axes, the
            ``in_orbit_axes`` of the exact one when the sensors are ideal), or None open loop.
        estimate_error: (beats, 2) with sensors, the estimate's position error (m) and attitude error
            (rad) at the time it refers to, at each beat's start; None without.
    """
    deviation: np.ndarray
    drive: np.ndarray
    t: np.ndarray = field(repr=False, default=None)
    qpos: np.ndarray = field(repr=False, default=None)
    force: np.ndarray = field(repr=False, default=None)
    seen: np.ndarray | None = field(repr=False, default=None)
    estimate_error: np.ndarray | None = field(repr=False, default=None)

    @property
    def position_error(self) -> np.ndarray:
        """(beats + 1,) m, the body's distance from the orbit's start at each beat's start."""
        return np.linalg.norm(self.deviation[:, :3], axis=1)

    @property
    def attitude_error(self) -> np.ndarray:
        """(beats + 1,) rad, the body's rotation from the orbit's start attitude at each beat's start."""
        return np.linalg.norm(self.deviation[:, 3:6], axis=1)


def _clipped(base: WingDrive, u: np.ndarray) -> WingDrive:
    """``base`` changed by u (rad, the first len(u) of ``DRIVE_INPUTS``; the rest left as they are), each wing's
    amplitude kept in (0, 90] deg, the offset in [-45, 45] deg, the differential rotation phase in
    [-ROTATION_PHASE_LIMIT_DEG, ROTATION_PHASE_LIMIT_DEG] deg. The stroke amplitude (the lift) comes first: it is
    kept in [2e-3, 90 - 1e-3] deg, and the differential is then limited to what leaves both wings within (0, 90]
    deg about it (clipping the amplitude to make room for a large differential would take the lift away in a
    hard roll)."""
    new = {n: getattr(base, n) + math.degrees(x) for n, x in zip(DRIVE_INPUTS, u)}
    amp = min(90.0 - 1e-3, max(2e-3, new["amplitude_deg"]))
    room = 2.0 * min(90.0 - amp, amp - 1e-3)
    new.update(amplitude_deg=amp, offset_deg=min(OFFSET_LIMIT_DEG, max(-OFFSET_LIMIT_DEG, new["offset_deg"])),
               differential_deg=max(-room, min(room, new["differential_deg"])))
    if "rotation_phase_differential_deg" in new:
        lim = ROTATION_PHASE_LIMIT_DEG
        new["rotation_phase_differential_deg"] = max(-lim, min(lim, new["rotation_phase_differential_deg"]))
    return replace(base, **new)


def _clipped_thorax(base: ThoraxDrive, u: np.ndarray) -> ThoraxDrive:
    """A thorax vehicle's ``_clipped``: ``base`` changed by u (rad, the first len(u) of
    ``stability.THORAX_DRIVE_INPUTS``; the rest left as they are), the excitation amplitude kept 1e-3 deg
    inside [THETA_E_MIN_DEG, 90] and the bias in [-45, 45] deg first, then each differential limited to what
    leaves both wings' within those ranges."""
    full = np.zeros(len(THORAX_DRIVE_INPUTS))
    full[:len(u)] = u                       # an LQR designed on fewer inputs (beat_lqr(inputs=)) holds the rest
    amp, bias, diff, bdiff = (getattr(base, n) + math.degrees(x) for n, x in zip(THORAX_DRIVE_INPUTS, full))
    lo = THETA_E_MIN_DEG + 1e-3
    amp = min(90.0 - 1e-3, max(lo, amp))
    bias = min(BIAS_LIMIT_DEG - 1e-3, max(-BIAS_LIMIT_DEG + 1e-3, bias))
    room, broom = 2.0 * min(90.0 - 1e-3 - amp, amp - lo), 2.0 * (BIAS_LIMIT_DEG - 1e-3 - abs(bias))
    return replace(base, amplitude_deg=amp, bias_deg=bias, differential_deg=max(-room, min(room, diff)),
                   bias_differential_deg=max(-broom, min(broom, bdiff)))


def _heading(quat: np.ndarray) -> float:
    """rad, the heading of the body's x axis in the horizontal plane."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return math.atan2(R[3], R[0])


def heading_change(orbit: Trim, quat: np.ndarray) -> float:
    """rad, the heading of the attitude ``quat`` less the orbit's."""
    return _heading(quat) - _heading(orbit.qpos[3:7])


def in_orbit_axes(e: np.ndarray, psi: float) -> np.ndarray:
    """``periodicity_error`` ``e`` with its world-frame parts (position, linear velocity) turned by
    -``psi`` about the vertical: the axes of the orbit's own heading, which the gain was built in
    (orientation and rates are body-frame already)."""
    e = e.copy()
    c, s = math.cos(psi), math.sin(psi)
    for i in (0, velocity_start(e.size)):
        e[i], e[i + 1] = c * e[i] + s * e[i + 1], -s * e[i] + c * e[i + 1]
    return e


def _turned(orbit: Trim, qpos: np.ndarray, qvel: np.ndarray, psi: float) -> tuple:
    """The orbit's state (qpos, qvel) turned by ``psi`` about the vertical through the orbit's start."""
    turn = np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])
    q, v = qpos.copy(), qvel.copy()
    mujoco.mju_mulQuat(q[3:7], turn, qpos[3:7].copy())
    c, s = math.cos(psi), math.sin(psi)
    dx, dy = qpos[0] - orbit.qpos[0], qpos[1] - orbit.qpos[1]
    q[0], q[1] = orbit.qpos[0] + c * dx - s * dy, orbit.qpos[1] + s * dx + c * dy
    v[0], v[1] = c * qvel[0] - s * qvel[1], s * qvel[0] + c * qvel[1]
    return q, v


def heading_orbit(orbit: Trim, quat: np.ndarray) -> tuple:
    """The orbit's start state (qpos, qvel, joint_acc) turned about the vertical through its start position to
    the heading of the attitude ``quat``: the same hover, facing where the vehicle faces."""
    q, v = _turned(orbit, orbit.qpos, orbit.qvel, heading_change(orbit, quat))
    return q, v, orbit.joint_acc.copy()


def joint_parts(n: int) -> np.ndarray:
    """The hinges' entries of a deviation of ``n`` coordinates (angles, rates, lagged accelerations): read
    exactly."""
    iv = velocity_start(n)
    return np.r_[6:iv, iv + 6:n]


JOINT_PARTS = joint_parts(len(COORDINATES))
"""The servo vehicle's ``joint_parts``."""


@dataclass(frozen=True)
class LatencyMap:
    """The linear model of the last steps of a beat about the orbit, which carries an estimate that is
    ``steps`` physics steps old forward to the beat's start: e(end) = maps[steps] @ e(phase N - steps) +
    drives[steps] @ (u - u*), e in the coordinates (from the orbit at the same phase), u the beat's drive
    (rad, ``DRIVE_INPUTS``).

    Attributes:
        maps: {steps: (n, n)}. drives: {steps: (n, m)} (``stability.coordinates``, ``stability.drive_inputs``).
    """
    maps: dict = field(repr=False)
    drives: dict = field(repr=False)


def latency_map(orbit: Trim, rig: FreeFlightRig, latency: float, sample_period: float) -> LatencyMap:
    """The ``LatencyMap`` of ``orbit`` flown by ``rig`` (the nominal vehicle: it is the controller's model)
    for every age an estimate may have at a beat's start: ``latency`` s plus up to one ``sample_period`` s
    (the IMU's), by central differences of the partial beat (``stability.finite_difference_step`` of each
    coordinate's scale)."""
    dt, n = rig.timestep, rig.vehicle.steps_per_beat
    nc, inputs, step = orbit.scales.size, drive_inputs(rig.vehicle), finite_difference_step(rig.vehicle)
    cmd = rig.vehicle.beat_commands(rig.model, orbit.drive)
    lo, hi = int(math.floor(latency / dt + 1e-9)), int(math.ceil((latency + sample_period) / dt - 1e-9))
    if hi > n - 1:
        # an estimate older than a beat would be carried across the beat's start it is needed at
        limit = (n - 1) * dt - sample_period
        raise InputError(f"{named('latency')} = {1e3 * latency:g} ms is outside the allowed range "
                         f"[0, {1e3 * limit:.4g}] ms "
                         f"for the {rig.vehicle.preset.name} vehicle (with the IMU's {1e3 * sample_period:g} ms "
                         f"sample period it must stay within one beat, {1e3 * n * dt:.4g} ms)")
    maps, drives = {}, {}
    for steps in range(max(lo, 1), min(hi, n - 1) + 1):
        rig.set_state(orbit.qpos, orbit.qvel, orbit.joint_acc)
        rig.fly(cmd[:n - steps])
        s0 = rig.flight_state()

        def rest(state, c=cmd, steps=steps):
            rig.set_state(*state)
            rig.fly(c[n - steps:])
            return rig.flight_state()
        end = rest(s0)
        M = np.empty((nc, nc))
        for k in range(nc):
            d = np.zeros(nc)
            d[k] = step * orbit.scales[k]
            ep = periodicity_error(end, rest(perturbed_state(s0, d)))
            em = periodicity_error(end, rest(perturbed_state(s0, -d)))
            M[:, k] = (ep - em) / (2.0 * d[k])
        G = np.empty((nc, len(inputs)))
        for k, name in enumerate(inputs):
            cols = []
            for sign in (1.0, -1.0):
                drv = replace(orbit.drive, **{name: getattr(orbit.drive, name) + sign * math.degrees(step)})
                cols.append(periodicity_error(end, rest(s0, rig.vehicle.beat_commands(rig.model, drv))))
            G[:, k] = (cols[0] - cols[1]) / (2.0 * step)
        maps[steps], drives[steps] = M, G
    return LatencyMap(maps=maps, drives=drives)


def _estimate_error(estimate: tuple, t: np.ndarray, qpos: np.ndarray, dt: float) -> tuple:
    """(position m, attitude rad) error of the estimate (t_e, p, q) against the truth at t_e, from the
    positions ``qpos`` (n, nq) at the times ``t`` (n,) s every physics step (the last beat; the start state
    before the first)."""
    t_e, p, q = estimate
    j = min(max(int(round((t_e - t[0]) / dt)), 0), t.size - 1)
    dq, neg, err = np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_negQuat(neg, qpos[j, 3:7])
    mujoco.mju_mulQuat(dq, neg, q)
    mujoco.mju_quat2Vel(err, dq, 1.0)
    return float(np.linalg.norm(p - qpos[j, :3])), float(np.linalg.norm(err))


def _seen(orbit: Trim, here: tuple, estimator: Estimator | None, now: float, dt: float, last: tuple | None,
          carry: LatencyMap | None, heading: bool = False) -> tuple:
    """(the deviation the controller reads (n,), in the orbit's heading axes; the estimate (t_e s, position,
    quaternion) or None) at the beat's start ``now`` s, the true state being ``here`` (module docstring).
    ``last``: the previous beat's (record every step, drive change u - u* rad), or None at the start.
    ``heading``: the controller holds the orbit's heading, so the deviation is from the orbit itself, not
    the orbit turned to the vehicle's heading."""
    quat = here[0][3:7]
    if heading:
        exact = periodicity_error((orbit.qpos, orbit.qvel, orbit.joint_acc), here)
    else:
        exact = in_orbit_axes(periodicity_error(heading_orbit(orbit, quat), here), heading_change(orbit, quat))
    if estimator is None:
        return exact, None
    estimator.update(now)
    t_e, p, v, q, w = estimator.state()
    n = orbit.beat.t.size
    age = int(round((now - t_e) / dt))
    j = (n - age) % n
    psi = 0.0 if heading else heading_change(orbit, q)
    ref_q, ref_v = _turned(orbit, orbit.beat.qpos[j], orbit.beat.qvel[j], psi)
    est_q, est_v = ref_q.copy(), ref_v.copy()
    est_q[:3], est_q[3:7], est_v[:3], est_v[3:6] = p, q, v, w
    if last is not None and age > 0:
        rec = last[0]
        r = min(max(rec.t.size - age, 0), rec.t.size - 1)
        est_q[7:], est_v[6:] = rec.qpos[r, 7:], rec.qvel[r, 6:]      # the encoders at t_e
    acc = orbit.joint_acc
    e = in_orbit_axes(periodicity_error((ref_q, ref_v, acc), (est_q, est_v, acc)), psi)
    if age > 0 and last is not None and carry is not None and age in carry.maps:
        e = carry.maps[age] @ e + carry.drives[age] @ last[1]
    elif age > 0:
        iv = velocity_start(e.size)
        e[0:3] += e[iv:iv + 3] * (now - t_e)
        e[3:6] += e[iv + 3:iv + 6] * (now - t_e)
    joints = joint_parts(e.size)
    e[joints] = exact[joints]
    return e, (t_e, p, q)


def fly_hover(orbit: Trim, rig: FreeFlightRig, start: tuple, beats: int, controller=None, *, every: int = 0,
              sensors: SensorSpec | None = None, seed: int = 0, carry: LatencyMap | None = None) -> HoverFlight:
    """Fly ``beats`` beats from the state ``start`` ((qpos, qvel, joint_acc), ``FreeFlightRig.set_state``)
    with ``controller`` (a ``BeatLqr``, a ``pid.CascadedPid``: anything with ``law()``) setting each beat's
    drive (None: the orbit's drive every beat, open loop). ``sensors``: None, the controller reads the exact
    state; a ``SensorSpec``, it reads the estimate (module docstring) from sensors seeded with ``seed``, carried
    over the latency by ``carry`` (``latency_map``; None: at the deviation's own rates, to first order). The
    deviations recorded are the true ones, from the orbit at the orbit's own heading. ``every`` > 0 also
    records the positions every ``every``-th physics step (``HoverFlight.qpos``)."""
    if not (isinstance(beats, int) and 1 <= beats <= 100000):
        raise InputError(f"beats = {beats!r} is outside the allowed range [1, 100000] (an integer)")
    if not (isinstance(seed, int | np.integer) and 0 <= seed < 2 ** 63):
        raise InputError(f"seed = {seed!r} is outside the allowed range [0, 2^63) (an integer)")
    s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    rig.set_state(*start)
    dev, drives, ts, qs, fs, seen, est_err = [periodicity_error(s_star, rig.flight_state())], [], [], [], [], [], []
    n = rig.vehicle.steps_per_beat
    every = int(every) if every else n
    dt = rig.timestep
    law = controller.law() if controller is not None else None
    heading = bool(getattr(controller, "holds_heading", False))
    inputs = drive_inputs(rig.vehicle)
    clipped = _clipped_thorax if rig.vehicle.actuation == "thorax" else _clipped
    sense = estimator = last = None
    if sensors is not None and law is not None:
        sense = Sensors(sensors, rig.model, int(seed))
        estimator = Estimator(0.0, start[0], start[1], rig.model.opt.gravity, sensors.mocap.rate)
    for b in range(beats):
        drive = orbit.drive
        if law is not None:
            e, err = _seen(orbit, rig.flight_state(), estimator, b * n * dt, dt, last, carry, heading)
            seen.append(e)
            if err is not None:
                truth = (last[0].t, last[0].qpos) if last is not None else (np.zeros(1), start[0][None, :])
                est_err.append(_estimate_error(err, *truth, dt))
            drive = clipped(orbit.drive, law(e))
        drives.append([getattr(drive, k) for k in inputs])
        change = np.radians([getattr(drive, k) - getattr(orbit.drive, k) for k in inputs])
        cmd = rig.vehicle.beat_commands(rig.model, drive)
        if sense is None:
            rec = rig.fly(cmd, every=every)
            ts.append(rec.t)
            qs.append(rec.qpos)
            fs.append(rec.force)
        else:
            rec = rig.fly(cmd, every=1)
            estimator.add(*sense.sample(rec.t, rec.qpos, rec.qvel, rec.sensordata, dt))
            ts.append(rec.t[::every])
            qs.append(rec.qpos[::every])
            fs.append(rec.force[::every])
            last = (rec, change)
        dev.append(periodicity_error(s_star, rig.flight_state()))
    return HoverFlight(deviation=np.array(dev), drive=np.array(drives), t=np.concatenate(ts), qpos=np.concatenate(qs),
                       force=np.concatenate(fs), seen=np.array(seen) if seen else None,
                       estimate_error=np.array(est_err) if est_err else None)
