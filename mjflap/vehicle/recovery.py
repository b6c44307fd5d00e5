"""Recovery from large kicks: the per-beat LQR (``control.beat_lqr``) with its position and velocity demand
limited during a recovery, the controller ``lqr-limited``.

The per-beat LQR is linear: a kicked vehicle far from its orbit (tens of mm, tenths of m/s) gets a drive
change in proportion, which saturates the drive's limits (``control._clipped``) and asks for tilts the
beat-averaged linear model does not describe; the vehicle can then roll over. This law reads the same
deviation e (n,) as the LQR (``control.fly_hover``). A recovery starts at a beat whose tilt (the norm of
the roll and pitch parts of e, rad) exceeds ``freeze_tilt`` and lasts until a beat whose tilt is back within
it and whose position and velocity are within the limits below. During a recovery it sets

    u = -K e' - K_i S,   e' = e with its position part (x, y, z) scaled to a norm of at most
                         ``position_limit`` m and its velocity part (vx, vy, vz) to at most ``velocity_limit`` m/s,

K and K_i the LQR's own gains (``BeatLqr``), S the sums over the beats' starts of the position fed back,
not added to while the tilt exceeds ``freeze_tilt`` (the integral does not wind up while the vehicle is
tilted). Attitude, angular velocity and the wing joints are fed back at the LQR's full gain whatever the
size of the kick, so the attitude comes first; the position loop asks for no more than the limits ask, so
it pulls the vehicle home at a bounded speed once it is upright. Outside a recovery the law is the LQR's,
term for term (the sums of the whole position error): a hover that never tilts past ``freeze_tilt`` flies
exactly as under the LQR.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mjflap.errors import InputError

from .control import BeatLqr, beat_lqr
from .stability import Stability, velocity_start
from .trim import Trim

POSITION_LIMIT = 0.01
"""m, the largest position error the limited LQR feeds back (module docstring)."""
VELOCITY_LIMIT = 0.5
"""m/s, the largest velocity error it feeds back."""
FREEZE_TILT = math.radians(10.0)
"""rad, the tilt that starts a recovery, above which its integral is held."""


def _limited(v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` scaled down to a norm of at most ``limit`` (its direction kept)."""
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


@dataclass(frozen=True)
class LimitedLqr:
    """The per-beat LQR with a limited position and velocity demand during a recovery (module docstring).

    Attributes:
        lqr: the LQR whose gains it applies (``control.beat_lqr``, with integral action).
        position_limit: m. velocity_limit: m/s. freeze_tilt: rad.
    """
    lqr: BeatLqr = field(repr=False)
    position_limit: float = POSITION_LIMIT
    velocity_limit: float = VELOCITY_LIMIT
    freeze_tilt: float = FREEZE_TILT

    @property
    def holds_heading(self) -> bool:
        """Its LQR's (``BeatLqr.holds_heading``): ``control.fly_hover`` takes the deviation as that gain reads it."""
        return self.lqr.holds_heading

    def law(self):
        """The control law of one flight (its sums start at 0): a function of the deviation e (n,)
        (``control.fly_hover``) returning the drive change (m,) rad, as the LQR's (``BeatLqr.law``)."""
        lqr = self.lqr
        sums = np.zeros(3)
        recovering = [False]

        def u(e):
            e = np.array(e, dtype=float)
            v = slice(velocity_start(e.size), velocity_start(e.size) + 3)
            tilt = float(np.linalg.norm(e[3:5]))
            if tilt > self.freeze_tilt:
                recovering[0] = True
            elif (recovering[0] and np.linalg.norm(e[0:3]) <= self.position_limit
                  and np.linalg.norm(e[v]) <= self.velocity_limit):
                recovering[0] = False
            if recovering[0]:
                e[0:3] = _limited(e[0:3], self.position_limit)
                e[v] = _limited(e[v], self.velocity_limit)
            out = -lqr.gain @ e[lqr.kept]
            if lqr.integral_gain is not None:
                out = out - lqr.integral_gain @ sums
                if tilt <= self.freeze_tilt:
                    sums[:] += e[:3]
            return out
        return u


def limited_lqr(orbit: Trim, stability: Stability, *, position_limit: float = POSITION_LIMIT,
                velocity_limit: float = VELOCITY_LIMIT, freeze_tilt: float = FREEZE_TILT) -> LimitedLqr:
    """The limited LQR of ``orbit`` (``stability`` of the same orbit): the gains of ``control.beat_lqr``'s
    defaults, ``position_limit`` m (0, 1], ``velocity_limit`` m/s (0, 10], ``freeze_tilt`` rad (0, pi]."""
    for name, v, hi, unit in (("position_limit", position_limit, 1.0, "m"),
                              ("velocity_limit", velocity_limit, 10.0, "m/s"),
                              ("freeze_tilt", freeze_tilt, math.pi, "rad")):
        if not (isinstance(v, int | float) and math.isfinite(v) and 0.0 < v <= hi):
            raise InputError(f"{name} = {v!r} {unit} is outside the allowed range (0, {hi:g}] {unit}")
    return LimitedLqr(lqr=beat_lqr(orbit, stability), position_limit=float(position_limit),
                      velocity_limit=float(velocity_limit), freeze_tilt=float(freeze_tilt))
