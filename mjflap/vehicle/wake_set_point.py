"""The hover set point in a stateful air's grown wake: the trimmed orbit moved by one Newton step of its
periodicity in the wake it leaves behind, and the per-beat LQR flown about it.

A stateful air's trim (the vortex lattice; ``trim``) starts every beat map from rest, so its orbit is periodic
for a wake's first beat only: flown on, the wake grows and the same beat no longer returns the state, and the
per-beat LQR about that orbit meets the difference every beat as a disturbance. ``wake_set_point`` flies the
orbit's beat ``last`` times from the orbit's start, the body put back there at every beat's start and the wake
carried on (``FreeFlightRig.wake_start``), and takes the mean periodicity error c (``trim.periodicity_error``,
the ``stability.coordinates``) of beats ``first`` to ``last``: the beats of a grown wake. Of c it keeps the
mirror-symmetric part (``mirror_symmetric``): the orbit is symmetric, and the grown wake's asymmetry is
round-off amplified from beat to beat (docs/background/vortex-lattice.md), noise about a symmetric mean. The set
point (ds, du) is the steady state of the orbit's linear beat map (``stability``: Phi, B) under that error,

    (Phi - I) ds + B du = -c,   ds = 0 for x, y, z and yaw (the yaw row left out),

one Newton step from the orbit towards an orbit of the grown wake, with the from-rest map's Jacobian
(``steady_state``); with ``iterations`` > 1 the next steps fly the beats again from the set point reached (its
start state, its drive) and add their own (ds, du). ``WakeLqr`` flies the LQR of the same map about it,
u - u* = du - K (e - ds) - K_i S, e the deviation from the orbit's start, S the integral action's sums
(``control.BeatLqr``); the position set point stays the orbit's.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mjflap.errors import InputError

from .control import BeatLqr, _clipped, _clipped_thorax
from .rig import FreeFlightRig
from .stability import Stability, coordinates
from .state import perturbed_state
from .trim import Trim, periodicity_error

FIRST_BEAT = 4
"""The first beat of the grown wake whose periodicity error ``wake_set_point`` averages (1: the first beat,
from rest, which the orbit repeats): the beats before it still carry the start from rest, their starting
vortex near the wing."""
LAST_BEAT = 16
"""The last one: the beats averaged are ``FIRST_BEAT`` to ``LAST_BEAT``."""
LATERAL = ("y", "roll", "yaw", "vy", "p", "r")
"""The body coordinates a mirror image turns over (the plane of symmetry is x-z)."""
HELD = ("x", "y", "z", "yaw")
"""The coordinates the set point keeps at the orbit's: its position and heading."""


def mirror_symmetric(e: np.ndarray, names: tuple) -> np.ndarray:
    """The mirror-symmetric part (e + mirror(e)) / 2 of a deviation ``e`` (n,) in the coordinates ``names``
    (``stability.coordinates``): the ``LATERAL`` body coordinates 0, and each right-wing coordinate minus the
    left one's (a symmetric beat moves the right wing's joints as the left's, negated: ``model.MIRROR``)."""
    e = np.asarray(e, dtype=float)
    if e.shape != (len(names),):
        raise InputError(f"mirror_symmetric: e must have one entry per coordinate ({len(names)}), not shape {e.shape}")
    out = e.copy()
    index = {name: i for i, name in enumerate(names)}
    for name in LATERAL:
        out[index[name]] = 0.0
    for name, i in index.items():
        if name.startswith("left_"):
            j = index["right_" + name[len("left_"):]]
            half = 0.5 * (e[i] - e[j])
            out[i], out[j] = half, -half
    return out


def steady_state(stability: Stability, error: np.ndarray, names: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(ds (n,), du (m,) rad): the solution of (Phi - I) ds + B du = -``error`` with ds = 0 for ``HELD``, the
    yaw row left out (``stability``'s Phi and B; module docstring). Of the m drive inputs the first
    n - 1 - (n - len(HELD)) = 3 are solved for and the rest held at 0 (the servo vehicle's differential
    rotation phase, the thorax's bias differential), which keeps the system square. Raises InputError if that
    system is singular."""
    Phi, B = stability.monodromy, stability.drive
    n, m = B.shape
    held = [names.index(h) for h in HELD]
    free = [i for i in range(n) if i not in held]
    rows = [i for i in range(n) if i != names.index("yaw")]
    solved = len(rows) - len(free)
    if not 0 < solved <= m:
        raise InputError(f"steady_state: {m} drive inputs cannot balance {len(rows)} rows with {len(free)} free "
                         f"coordinates")
    M = np.hstack([(Phi - np.eye(n))[np.ix_(rows, free)], B[np.ix_(rows, range(solved))]])
    try:
        z = np.linalg.solve(M, -np.asarray(error, dtype=float)[rows])
    except np.linalg.LinAlgError as exc:
        raise InputError("steady_state: the beat map's steady-state system is singular") from exc
    ds, du = np.zeros(n), np.zeros(m)
    ds[free] = z[:len(free)]
    du[:solved] = z[len(free):]
    return ds, du


@dataclass(frozen=True)
class WakeSetPoint:
    """The set point of a hover orbit in its own grown wake (module docstring).

    Attributes:
        state: (n,) ds, the set point's deviation from the orbit's start (``stability.coordinates``, their units).
        drive: (m,) rad, du, its drive change (``stability.drive_inputs``).
        error: (n,) c, the mirror-symmetric mean periodicity error of the grown wake's beats.
        errors: (last, n) each beat's periodicity error, from the first beat (from rest) on.
        beats: (first, last), the beats averaged.
    """
    state: np.ndarray = field(repr=False)
    drive: np.ndarray = field(repr=False)
    error: np.ndarray = field(repr=False)
    errors: np.ndarray = field(repr=False)
    beats: tuple = (FIRST_BEAT, LAST_BEAT)


def wake_set_point(orbit: Trim, rig: FreeFlightRig, stability: Stability, *, first: int = FIRST_BEAT,
                   last: int = LAST_BEAT, iterations: int = 1) -> WakeSetPoint:
    """The ``WakeSetPoint`` of ``orbit`` flown by ``rig`` (the rig it was trimmed with, its air stateful) with
    ``stability`` the orbit's (module docstring): beats ``first`` to ``last`` (2 <= first <= last <= 200) of
    the grown wake averaged, ``iterations`` (1 to 20) Newton steps. ``errors`` and ``error`` are those of the
    last step's beats (flown from the set point before it). ``rig.wake_start`` is left as it was."""
    if rig.air is None or not rig.air.stateful:
        raise InputError("wake_set_point needs a stateful air (the vortex lattice): a stateless air's beat "
                         "repeats, and its orbit is its set point")
    if not (isinstance(first, int) and isinstance(last, int) and 2 <= first <= last <= 200):
        raise InputError(f"first = {first!r}, last = {last!r}: the beats averaged must satisfy 2 <= first <= last "
                         f"<= 200 (integers; beat 1 starts from rest)")
    if not (isinstance(iterations, int) and 1 <= iterations <= 20):
        raise InputError(f"iterations = {iterations!r} is outside the allowed range [1, 20] (an integer)")
    clipped = _clipped_thorax if rig.vehicle.actuation == "thorax" else _clipped
    names = coordinates(rig.model)
    s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    ds, du = np.zeros(len(names)), np.zeros(stability.drive.shape[1])
    kept = rig.wake_start
    try:
        for _ in range(iterations):
            start = perturbed_state(s_star, ds)
            cmd = rig.vehicle.beat_commands(rig.model, clipped(orbit.drive, du))
            rig.wake_start = None
            errors = []
            for _ in range(last):
                rig.set_state(*start)
                rig.fly(cmd)
                errors.append(periodicity_error(start, rig.flight_state()))
                rig.wake_start = rig.wake_here()
            errors = np.array(errors)
            c = mirror_symmetric(errors[first - 1:].mean(axis=0), names)
            step_s, step_u = steady_state(stability, c, names)
            ds, du = ds + step_s, du + step_u
    finally:
        rig.wake_start = kept
    return WakeSetPoint(state=ds, drive=du, error=c, errors=errors, beats=(first, last))


@dataclass(frozen=True)
class WakeLqr:
    """The per-beat LQR ``lqr`` flown about ``set_point`` (module docstring): a controller for
    ``control.fly_hover``."""
    lqr: BeatLqr
    set_point: WakeSetPoint

    @property
    def holds_heading(self) -> bool:
        return self.lqr.holds_heading

    def law(self):
        """The control law of one flight: the deviation e (n,) from the orbit's start in, the drive change
        u - u* (m,) rad out, m the set point's drive inputs (an LQR designed on fewer, ``beat_lqr(inputs=)``,
        leaves the rest at the set point's)."""
        inner = self.lqr.law()
        ds, du = self.set_point.state, self.set_point.drive

        def u(e):
            out = du.copy()
            k = self.lqr.gain.shape[0]
            out[:k] += inner(e - ds)
            return out
        return u
