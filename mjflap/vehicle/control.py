"""Hover control: a discrete LQR on the beat-averaged linear model of a trimmed orbit.

Once per beat, at its start, the controller reads the vehicle's whole state s_k (exactly: no sensor model
yet), takes its deviation from the orbit's start state s* turned to the vehicle's present heading (the
orbit turned about the vertical is an orbit too; ``heading_orbit``) in the stability coordinates
(``trim.periodicity_error``, ``stability.COORDINATES``) and sets that beat's drive

    u_k = u* - K (s_k - s*),   u = (amplitude, offset, differential amplitude) rad (``stability.DRIVE_INPUTS``),

each wing's amplitude kept in (0, 90] deg and the offset in [-45, 45] deg. K is the gain of the discrete
LQR of the linear beat map s_{k+1} - s* = Phi (s_k - s*) + B (u_k - u*) (``stability``) with the yaw angle
left out: nothing in the map depends on it, and no input of this drive turns the body about the vertical,
so it is a neutral mode no gain could stabilise (the vehicle keeps its heading open loop). The weights are
Q = diag(1 / scale_i^2), each coordinate in units of its scale (``trim.scales``), and R = I / U^2 with
U = ``INPUT_SCALE`` rad per input.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from scipy.linalg import solve_discrete_are

from mjflap.errors import InputError

from .model import WingDrive
from .rig import FreeFlightRig
from .stability import COORDINATES, DRIVE_INPUTS, Stability
from .trim import Trim, periodicity_error

YAW = COORDINATES.index("yaw")
INPUT_SCALE = math.radians(60.0)
"""rad, the drive change that costs as much as one scale of state error (module docstring)."""


@dataclass(frozen=True)
class BeatLqr:
    """A per-beat LQR about a hover orbit.

    Attributes:
        gain: (3, 23) rad per coordinate: K, the columns ``COORDINATES`` less yaw.
        kept: (23,) the coordinates K reads (indices into ``COORDINATES``).
        closed_loop: (23,) complex, the eigenvalues of Phi - B K on those coordinates (all inside the unit
            circle).
    """
    gain: np.ndarray = field(repr=False)
    kept: np.ndarray = field(repr=False)
    closed_loop: np.ndarray = field(repr=False)


def beat_lqr(orbit: Trim, stability: Stability, *, input_scale: float = INPUT_SCALE) -> BeatLqr:
    """The LQR of ``orbit``'s linear beat map (``stability`` of the same orbit); module docstring."""
    if not (math.isfinite(input_scale) and input_scale > 0):
        raise InputError(f"input_scale = {input_scale!r} rad must be a positive number")
    keep = np.array([i for i in range(len(COORDINATES)) if i != YAW])
    A = stability.monodromy[np.ix_(keep, keep)]
    B = stability.drive[keep]
    Q = np.diag(1.0 / orbit.scales[keep] ** 2)
    R = np.eye(B.shape[1]) / input_scale ** 2
    P = solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return BeatLqr(gain=K, kept=keep, closed_loop=np.linalg.eigvals(A - B @ K))


@dataclass(frozen=True)
class HoverFlight:
    """A flight of whole beats about a hover orbit, sampled at each beat's start.

    Attributes:
        deviation: (beats + 1, 24) the state's deviation from the orbit's start, ``COORDINATES`` (their units).
        drive: (beats, 3) deg, each beat's amplitude, offset and differential amplitude.
        t: (n,) s, the times of ``qpos``: every ``every``-th physics step.
        qpos: (n, nq) the vehicle's positions then (``FlightRecord``).
    """
    deviation: np.ndarray
    drive: np.ndarray
    t: np.ndarray = field(repr=False, default=None)
    qpos: np.ndarray = field(repr=False, default=None)

    @property
    def position_error(self) -> np.ndarray:
        """(beats + 1,) m, the body's distance from the orbit's start at each beat's start."""
        return np.linalg.norm(self.deviation[:, :3], axis=1)

    @property
    def attitude_error(self) -> np.ndarray:
        """(beats + 1,) rad, the body's rotation from the orbit's start attitude at each beat's start."""
        return np.linalg.norm(self.deviation[:, 3:6], axis=1)


def _clipped(base: WingDrive, u: np.ndarray) -> WingDrive:
    """``base`` changed by u (rad, ``DRIVE_INPUTS``), each wing's amplitude kept in (0, 90] deg, the offset in
    [-45, 45] deg."""
    amp, off, diff = (getattr(base, n) + math.degrees(x) for n, x in zip(DRIVE_INPUTS, u))
    off = min(45.0, max(-45.0, off))
    # below 90 deg, so that the amplitude's bounds below never cross (each wing keeps > 0 deg)
    diff = max(-90.0 + 2e-3, min(90.0 - 2e-3, diff))
    amp = min(90.0 - 0.5 * abs(diff), max(1e-3 + 0.5 * abs(diff), amp))
    return replace(base, amplitude_deg=amp, offset_deg=off, differential_deg=diff)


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
    for i in (0, 10):
        e[i], e[i + 1] = c * e[i] + s * e[i + 1], -s * e[i] + c * e[i + 1]
    return e


def heading_orbit(orbit: Trim, quat: np.ndarray) -> tuple:
    """The orbit's start state (qpos, qvel, joint_acc) turned about the vertical through its start position to
    the heading of the attitude ``quat``: the same hover, facing where the vehicle faces."""
    psi = heading_change(orbit, quat)
    turn = np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])
    q, v = orbit.qpos.copy(), orbit.qvel.copy()
    mujoco.mju_mulQuat(q[3:7], turn, orbit.qpos[3:7].copy())
    c, s = math.cos(psi), math.sin(psi)
    v[0], v[1] = c * orbit.qvel[0] - s * orbit.qvel[1], s * orbit.qvel[0] + c * orbit.qvel[1]
    return q, v, orbit.joint_acc.copy()


def fly_hover(orbit: Trim, rig: FreeFlightRig, start: tuple, beats: int, controller: BeatLqr | None, *,
              every: int = 0) -> HoverFlight:
    """Fly ``beats`` beats from the state ``start`` ((qpos, qvel, joint_acc), ``FreeFlightRig.set_state``)
    with ``controller`` setting each beat's drive (None: the orbit's drive every beat, open loop). The
    deviations recorded are from the orbit at the orbit's own heading. ``every`` > 0 also records the
    positions every ``every``-th physics step (``HoverFlight.qpos``)."""
    if not (isinstance(beats, int) and 1 <= beats <= 100000):
        raise InputError(f"beats = {beats!r} is outside the allowed range [1, 100000] (an integer)")
    s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    rig.set_state(*start)
    dev, drives, ts, qs = [periodicity_error(s_star, rig.flight_state())], [], [], []
    n = rig.vehicle.steps_per_beat
    every = int(every) if every else n
    for _ in range(beats):
        drive = orbit.drive
        if controller is not None:
            here = rig.flight_state()
            quat = here[0][3:7]
            e = in_orbit_axes(periodicity_error(heading_orbit(orbit, quat), here), heading_change(orbit, quat))
            drive = _clipped(orbit.drive, -controller.gain @ e[controller.kept])
        drives.append([drive.amplitude_deg, drive.offset_deg, drive.differential_deg])
        rec = rig.fly(rig.vehicle.beat_commands(rig.model, drive), every=every)
        ts.append(rec.t)
        qs.append(rec.qpos)
        dev.append(periodicity_error(s_star, rig.flight_state()))
    return HoverFlight(deviation=np.array(dev), drive=np.array(drives), t=np.concatenate(ts), qpos=np.concatenate(qs))
