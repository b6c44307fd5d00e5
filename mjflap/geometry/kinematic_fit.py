"""Recover the paper's kinematic parameters from one sampled beat of (theta_f, theta_r).

The inverse of ``kinematics``: Eq. 17's harmonics, the rotation plateaus (alpha_d, alpha_u), the
flip duration and phi_r, each defined so that the flapper's own reference gives back the
parameters it was built from (tests/test_kinematic_fit.py).

Definitions, on the flapper's cycle phase s (cycles), where the fundamental of theta_f is
c_1 cos(2 pi s + pi/2) = -c_1 sin(2 pi s), i.e. mid-downstroke at s = 0:
- flips: the zero crossings of theta_r nearest s = 1/4 (downstroke -> upstroke) and s = 3/4;
- flapping phase: the middle half of the time between two flips;
- plateau theta_r^d (theta_r^u): the median of theta_r over the downstroke (upstroke) flapping phase;
  flatness: the largest departure from the plateau there;
- flip duration Delta_T / T: time for theta_r to pass from 0.9 of one plateau to 0.9 of the
  other, averaged over the two flips of the beat;
- phi_r: 360 deg times how much earlier theta_r crosses zero than the flapper's reference does at
  phi_r = 0 with the same plateaus and the nominal delta_T (the reference's own filter lag,
  ~0.075 T, is therefore part of the definition, as in Eq. 18).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjflap import records
from mjflap.errors import InputError
from mjflap.geometry.kinematics import FIRST_HARMONIC, KinematicParams, rotation_reference_grid

NOMINAL_DELTA_T = 150.0
"""delta_T of the reference that defines phi_r = 0 (the nominal flip; the lag varies little
with delta_T, docs/conventions.md)."""
FLIP_LEVEL = 0.9
"""A flip runs from FLIP_LEVEL x one plateau to FLIP_LEVEL x the other."""


@dataclass(frozen=True)
class FlapHarmonics:
    """Eq. 17 fitted to one beat: theta_f ~ c_0 + sum_n c_n cos(2 pi n t / T + theta_n).

    Attributes:
        c: (3,) rad, c_1..c_3 (c_1 = Theta_f).
        theta: (3,) rad, theta_1..theta_3, on the beat's own time origin.
        offset: rad, c_0 (0 for a symmetric stroke).
        residual_rms: rad, RMS of theta_f minus the three-harmonic fit.
    """
    c: np.ndarray
    theta: np.ndarray
    offset: float
    residual_rms: float

    def normalised(self) -> tuple:
        """((c_n / c_1, theta_n rad), n = 1..3) on the flapper's time origin, where the
        fundamental's phase is pi/2: the form ``KinematicParams.harmonics`` takes."""
        d = self.theta[0] - math.pi / 2
        out = []
        for n in range(3):
            phase = math.remainder(float(self.theta[n] - (n + 1) * d), 2 * math.pi)
            out.append((float(self.c[n] / self.c[0]), phase))
        out[0] = (1.0, math.pi / 2)
        return tuple(out)

    def record(self) -> FlapFitRecord:
        """The fit as outputs record it."""
        return FlapFitRecord(c_deg=np.degrees(self.c).tolist(), theta_n_rad=self.theta.tolist(),
                             c_over_c1=(self.c / self.c[0]).tolist(), offset_deg=math.degrees(self.offset),
                             residual_rms_deg=math.degrees(self.residual_rms))


@dataclass(frozen=True)
class FlapFitRecord:
    """Eq. 17 fitted to one beat: theta_f ~ c_0 + sum_n c_n cos(2 pi n t / T + theta_n)."""
    c_deg: list[float] = records.quantity("deg", "c_1..c_3 (c_1 = Theta_f)")
    theta_n_rad: list[float] = records.quantity("rad", "theta_1..theta_3 on the beat's own time origin")
    c_over_c1: list[float] = records.quantity("-", "c_n / c_1")
    offset_deg: float = records.quantity("deg", "c_0")
    residual_rms_deg: float = records.quantity("deg", "RMS of theta_f minus the three-harmonic fit")


@dataclass(frozen=True)
class RotationFeatures:
    """The rotation of one beat, by the module's definitions.

    Attributes:
        theta_r_down_deg: theta_r^d, deg, downstroke plateau (> 0 in the paper's convention).
        theta_r_up_deg: theta_r^u, deg, upstroke plateau (< 0).
        alpha_d_deg: 90 - theta_r^d, deg.
        alpha_u_deg: 90 + theta_r^u, deg.
        flatness_deg: deg, largest departure of theta_r from its plateau in the flapping phases.
        flip_duration: Delta_T / T, fraction of the beat one flip takes.
        phi_r_deg: deg, rotation phase (> 0: advanced flip).
    """
    theta_r_down_deg: float
    theta_r_up_deg: float
    alpha_d_deg: float
    alpha_u_deg: float
    flatness_deg: float
    flip_duration: float
    phi_r_deg: float


def fit_flap_harmonics(theta_f) -> FlapHarmonics:
    """Fit Eq. 17 to one beat of theta_f (N,) rad, uniformly sampled over exactly one period
    (the FFT is then the least-squares fit)."""
    x = np.asarray(theta_f, dtype=float)
    N = x.size
    if N < 16:
        raise InputError(f"a beat of {N} samples is too short to fit three harmonics (need >= 16)")
    X = np.fft.rfft(x)
    c = 2.0 * np.abs(X[1:4]) / N
    theta = np.angle(X[1:4])
    t = np.arange(N) / N
    fit = X[0].real / N + sum(c[n] * np.cos(2 * math.pi * (n + 1) * t + theta[n]) for n in range(3))
    return FlapHarmonics(c=c, theta=theta, offset=float(X[0].real / N),
                         residual_rms=float(np.sqrt(np.mean((x - fit) ** 2))))


def on_phase(theta_f, theta_r):
    """theta_r resampled on the flapper's cycle phase s = k / N (s = 0 mid-downstroke)."""
    h = fit_flap_harmonics(theta_f)
    # t / T = s - delta with delta = (theta_1 - pi/2) / (2 pi)
    delta = (h.theta[0] - math.pi / 2) / (2 * math.pi)
    N = theta_r.size
    s = np.arange(N) / N
    src = np.arange(N) / N
    return s, np.interp((s - delta) % 1.0, src, theta_r, period=1.0)


def _crossing(s, y, near, rising):
    """The zero crossing of the periodic y(s) closest to s = near, interpolated; rising means
    from - to +."""
    y1 = np.roll(y, -1)
    idx = np.nonzero((y < 0) & (y1 >= 0) if rising else (y > 0) & (y1 <= 0))[0]
    if idx.size == 0:
        raise InputError("theta_r does not change sign within the beat: there is no flip")
    cross = (s[idx] + y[idx] / (y[idx] - y1[idx]) / s.size) % 1.0
    dist = np.abs((cross - near + 0.5) % 1.0 - 0.5)
    return float(cross[np.argmin(dist)])


def _window(s, lo, hi):
    """Mask of the periodic interval [lo, hi] (cycles, hi - lo < 1)."""
    return ((s - lo) % 1.0) <= (hi - lo)


def _flip_time(s, y, at, start_level, end_level, falling):
    """Time (cycles) from the last pass of start_level before the crossing ``at`` to the first
    pass of end_level after it."""
    N = s.size
    k0 = int(math.floor(at * N)) % N
    k = k0
    for _ in range(N):
        if (y[k] >= start_level) if falling else (y[k] <= start_level):
            break
        k = (k - 1) % N
    start = ((at * N - k) % N) / N
    k = (k0 + 1) % N
    for _ in range(N):
        if (y[k] <= end_level) if falling else (y[k] >= end_level):
            break
        k = (k + 1) % N
    end = ((k - at * N) % N) / N
    return start + end


def rotation_features(theta_f, theta_r) -> RotationFeatures:
    """Rotation plateaus, flatness, flip duration and phi_r of one beat; theta_f, theta_r (N,)
    rad, uniformly sampled over exactly one period."""
    theta_f, theta_r = np.asarray(theta_f, float), np.asarray(theta_r, float)
    if theta_f.shape != theta_r.shape:
        raise InputError("theta_f and theta_r must have the same length")
    s, y = on_phase(theta_f, np.degrees(theta_r))
    downstroke = _window(s, -0.25, 0.25)
    if not np.median(y[downstroke]) > 0 > np.median(y[~downstroke]):
        raise InputError("theta_r does not have the paper's signs (theta_r > 0 on the downstroke, where "
                         "dtheta_f < 0, and < 0 on the upstroke)")
    s_down = _crossing(s, y, 0.25, rising=False)   # end of downstroke: theta_r^d -> theta_r^u
    s_up = _crossing(s, y, 0.75, rising=True)
    up_len = (s_up - s_down) % 1.0                  # upstroke plateau between the two flips
    down_len = 1.0 - up_len
    up = _window(s, s_down + up_len / 4, s_down + 3 * up_len / 4)
    down = _window(s, s_up + down_len / 4, s_up + 3 * down_len / 4)
    th_d, th_u = float(np.median(y[down])), float(np.median(y[up]))
    if not (th_d > 0 > th_u):
        raise InputError(f"theta_r plateaus {th_d:.3g} deg (downstroke) and {th_u:.3g} deg (upstroke) do not have "
                         "the paper's signs (theta_r^d > 0 > theta_r^u)")
    flat = max(float(np.max(np.abs(y[down] - th_d))), float(np.max(np.abs(y[up] - th_u))))
    flip = 0.5 * (_flip_time(s, y, s_down, FLIP_LEVEL * th_d, FLIP_LEVEL * th_u, falling=True)
                  + _flip_time(s, y, s_up, FLIP_LEVEL * th_u, FLIP_LEVEL * th_d, falling=False))
    alpha_d, alpha_u = 90.0 - th_d, 90.0 + th_u
    ref = KinematicParams(theta_f_deg=45.0, alpha_d_deg=min(max(alpha_d, 1e-3), 90 - 1e-3),
                          alpha_u_deg=min(max(alpha_u, 1e-3), 90 - 1e-3), phi_r_deg=0.0,
                          delta_t=NOMINAL_DELTA_T, harmonics=FIRST_HARMONIC)
    r_ref = np.degrees(rotation_reference_grid(1.0, ref, s.size)[0])
    lead = 0.5 * (math.remainder(_crossing(s, r_ref, 0.25, rising=False) - s_down, 1.0)
                  + math.remainder(_crossing(s, r_ref, 0.75, rising=True) - s_up, 1.0))
    return RotationFeatures(theta_r_down_deg=th_d, theta_r_up_deg=th_u, alpha_d_deg=alpha_d,
                            alpha_u_deg=alpha_u, flatness_deg=flat, flip_duration=flip,
                            phi_r_deg=360.0 * lead)


def reversal_phase_deg(theta_f, theta_r) -> float:
    """deg, by how much the rotation's zero crossing precedes the actual stroke reversal (> 0: an
    early flip), averaged over the beat's two reversals; theta_f, theta_r (N,) rad over exactly one
    period, uniformly sampled.

    The reversals are the zero crossings of dtheta_f (differentiated spectrally), so with Eq. 17's
    higher harmonics they are the real ones, not the fundamental's; this is the phase a claim about
    the flip "at reversal" must use. phi_r (``rotation_features``) is instead the forcing's phase
    against the fundamental, and includes the rotation reference's own filter lag."""
    theta_f, theta_r = np.asarray(theta_f, float), np.asarray(theta_r, float)
    if theta_f.shape != theta_r.shape or theta_f.size < 16:
        raise InputError("theta_f and theta_r must be one beat of the same length (>= 16 samples)")
    N = theta_f.size
    k = np.fft.rfftfreq(N, 1.0 / N)
    ik = 2j * math.pi * k
    if N % 2 == 0:
        ik[-1] = 0.0
    rate = np.fft.irfft(ik * np.fft.rfft(theta_f), N)
    s = np.arange(N) / N
    idx_up = np.nonzero((rate < 0) & (np.roll(rate, -1) >= 0))[0]     # downstroke ends (dtheta_f - -> +)
    idx_down = np.nonzero((rate > 0) & (np.roll(rate, -1) <= 0))[0]   # upstroke ends
    if idx_up.size == 0 or idx_down.size == 0:
        raise InputError("theta_f has no stroke reversal within the beat")
    lead = []
    for rising_rate, rising_rot in ((True, False), (False, True)):
        rev = _crossing(s, rate, 0.25 if rising_rate else 0.75, rising=rising_rate)
        cross = _crossing(s, theta_r, rev, rising=rising_rot)
        lead.append(math.remainder(rev - cross, 1.0))
    return 360.0 * float(np.mean(lead))
