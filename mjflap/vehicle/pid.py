"""A cascaded PID hover controller, the baseline beside the per-beat LQR (``control``).

Once per beat it reads the same deviation e from the orbit as the LQR (``control.fly_hover``: position,
attitude, velocity and angular velocity in the orbit's heading axes) and sets the drive change
u = (amplitude, offset, differential amplitude) rad (``stability.DRIVE_INPUTS``; the differential rotation
phase held at the orbit's) through three cascades:

    altitude:  u_amplitude    = -K_z . (z, v_z, sum z)
    pitch:     theta_ref      = -K_x . (x, v_x, sum x),          u_offset       = -K_th . (theta - theta_ref, q, sum)
    roll:      phi_ref        = -K_y . (y, v_y, sum y),          u_differential = -K_ph . (phi - phi_ref, p, sum)

(the sums run over the beats' starts; the tilt references are kept within +-``TILT_LIMIT``). Yaw is not
held: the heading is no hover target (the differentials change the yaw rate; ``control``).

The gains follow one rule from the orbit's linear beat map (``stability``: Phi, B), not from flights: each
loop is taken as its own axis of that map, decoupled from the rest, with an integrator,

    (a, r)_{k+1} = Phi_aa (a, r)_k + b w_k,   s_{k+1} = s_k + a_k,

Phi_aa the (2, 2) block of Phi on the loop's pair (z, v_z; pitch, q; roll, p; x, v_x; y, v_y) and b its
input column: the amplitude's (B) for altitude, the offset's for pitch, the differential's for roll, and
the tilt's (Phi's pitch and roll columns) for x and y, the attitude loop assumed to follow its reference.
Its three poles are placed together at z = exp(-2 pi / N) (Ackermann's formula), N_a for the attitude loops
and N_p = r N_a for the position and altitude loops (the outer loops slower, the usual separation of a
cascade). The axes are coupled in Phi, so the decoupled design is checked on the whole linear beat map:
``CascadedPid.closed_loop`` holds the eigenvalues of all of Phi under the law, the integrators included, and
``cascaded_pid`` takes, of the candidates N_a in ``ATTITUDE_BEATS`` and r in ``SEPARATIONS``, the pair whose
closed loop has the smallest spectral radius (a choice made on the linear model alone, no flight).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mjflap.errors import InputError

from .stability import COORDINATES, DRIVE_INPUTS, Stability
from .trim import Trim

ATTITUDE_BEATS = (3.0, 4.0, 6.0, 8.0, 12.0)
"""beats, the candidate N of the attitude loops' poles exp(-2 pi / N)."""
SEPARATIONS = (3.0, 5.0, 8.0)
"""The candidate ratios of the outer loops' N to the attitude loops'."""
TILT_LIMIT = math.radians(20.0)
"""rad, the largest tilt reference the position loops may ask for."""
_C = {name: COORDINATES.index(name) for name in ("x", "y", "z", "roll", "pitch", "vx", "vy", "vz", "p", "q")}
_U = {name: DRIVE_INPUTS.index(name) for name in DRIVE_INPUTS}


def loop_gains(block: np.ndarray, b: np.ndarray, beats: float) -> np.ndarray:
    """(3,) (k_a, k_r, k_s): the gains of w = -(k_a a + k_r r + k_s s) that put the three poles of the loop's
    beat map ``block`` (2, 2) on (a, r), with input column ``b`` (2,) and an integrator s (module docstring),
    at z = exp(-2 pi / ``beats``) (Ackermann's formula)."""
    A = np.zeros((3, 3))
    A[:2, :2] = block
    A[2, 0] = A[2, 2] = 1.0
    b = np.array([b[0], b[1], 0.0])
    C = np.column_stack([b, A @ b, A @ A @ b])
    z = math.exp(-2.0 * math.pi / beats)
    I3 = np.eye(3)
    phi = (A - z * I3) @ (A - z * I3) @ (A - z * I3)
    return np.linalg.solve(C.T, np.array([0.0, 0.0, 1.0])) @ phi


@dataclass(frozen=True)
class CascadedPid:
    """The cascaded PID of an orbit (module docstring).

    Attributes:
        altitude, x, y, pitch, roll: (3,) each loop's gains (k_a, k_r, k_s) in the coordinates' units per
            rad of input (the attitude loops') or rad of tilt reference per unit (the x and y loops).
        closed_loop: (28,) complex, the eigenvalues of the linear beat map under the law (yaw left out;
            the five integrators included).
        beats: (N_a, N_p), the poles' beats (module docstring).
    """
    altitude: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    pitch: np.ndarray = field(repr=False)
    roll: np.ndarray = field(repr=False)
    closed_loop: np.ndarray = field(repr=False, default=None)
    beats: tuple = (math.nan, math.nan)

    def law(self):
        """The control law of one flight (its integrators start at 0): a function of the deviation e (24,)
        returning u (m,) rad, ``DRIVE_INPUTS``."""
        sums = np.zeros(5)             # x, y, z, pitch error, roll error

        def u(e: np.ndarray) -> np.ndarray:
            out, nxt = self._step(e, sums)
            sums[:] = nxt
            return out
        return u

    def _step(self, e: np.ndarray, sums: np.ndarray) -> tuple:
        """(u (m,) rad, ``DRIVE_INPUTS``, the next sums (5,)) for the deviation e and the sums so far (linear
        but for the tilt references' limit)."""
        c = _C
        theta_ref = -float(self.x @ (e[c["x"]], e[c["vx"]], sums[0]))
        phi_ref = -float(self.y @ (e[c["y"]], e[c["vy"]], sums[1]))
        theta_ref = min(TILT_LIMIT, max(-TILT_LIMIT, theta_ref))
        phi_ref = min(TILT_LIMIT, max(-TILT_LIMIT, phi_ref))
        d_theta, d_phi = e[c["pitch"]] - theta_ref, e[c["roll"]] - phi_ref
        u = np.zeros(len(DRIVE_INPUTS))         # the differential rotation phase is no loop's: held at 0
        u[_U["amplitude_deg"]] = -self.altitude @ (e[c["z"]], e[c["vz"]], sums[2])
        u[_U["offset_deg"]] = -self.pitch @ (d_theta, e[c["q"]], sums[3])
        u[_U["differential_deg"]] = -self.roll @ (d_phi, e[c["p"]], sums[4])
        nxt = sums + np.array([e[c["x"]], e[c["y"]], e[c["z"]], d_theta, d_phi])
        return u, nxt


def cascaded_pid(orbit: Trim, stability: Stability, *, attitude_beats: float | None = None,
                 position_beats: float | None = None) -> CascadedPid:
    """The cascaded PID of ``orbit`` tuned on its linear beat map (``stability`` of the same orbit) by the
    module docstring's rule; ``attitude_beats`` and ``position_beats`` (N_a, N_p, both or neither) set the
    poles instead of the choice among the candidates. A thorax vehicle's orbit is refused (InputError): its
    loops are paired with the servo drive's amplitude, offset and differential."""
    if stability.record.actuation != "servo":
        raise InputError(f"the cascaded PID pairs its loops with the servo drive's amplitude, offset and "
                         f"differential, not a {stability.record.actuation!r} vehicle's drive; fly it with the LQR "
                         f"(controller = 'lqr')")
    if attitude_beats is None or position_beats is None:
        designs = [_design(orbit, stability, a, r * a) for a in ATTITUDE_BEATS for r in SEPARATIONS]
        return min(designs, key=lambda d: float(np.abs(d.closed_loop).max()))
    return _design(orbit, stability, float(attitude_beats), float(position_beats))


def _design(orbit: Trim, stability: Stability, attitude_beats: float, position_beats: float) -> CascadedPid:
    Phi, B = stability.monodromy, stability.drive
    c, u = _C, _U

    def loop(a, r, column, beats):
        i = [c[a], c[r]]
        return loop_gains(Phi[np.ix_(i, i)], column[i], beats)
    gains = dict(
        altitude=loop("z", "vz", B[:, u["amplitude_deg"]], position_beats),
        pitch=loop("pitch", "q", B[:, u["offset_deg"]], attitude_beats),
        roll=loop("roll", "p", B[:, u["differential_deg"]], attitude_beats),
        x=loop("x", "vx", Phi[:, c["pitch"]], position_beats),
        y=loop("y", "vy", Phi[:, c["roll"]], position_beats))
    pid = CascadedPid(**gains)
    # the closed loop of the whole linear map: state (the coordinates less yaw, the five sums)
    keep = np.array([i for i in range(len(COORDINATES)) if i != COORDINATES.index("yaw")])
    n, m = keep.size, 5
    A = np.zeros((n + m, n + m))
    A[:n, :n] = Phi[np.ix_(keep, keep)]
    h = 1e-9                              # small: inside the tilt limit, where the law is linear
    for j in range(n + m):
        e, s = np.zeros(len(COORDINATES)), np.zeros(m)
        if j < n:
            e[keep[j]] = h
        else:
            s[j - n] = h
        du, nxt = pid._step(e, s)
        A[:n, j] += B[keep] @ du / h
        A[n:, j] = nxt / h
    return CascadedPid(**gains, closed_loop=np.linalg.eigvals(A), beats=(attitude_beats, position_beats))
