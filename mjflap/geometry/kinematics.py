"""Kinematic parameters and the robotic flapper's reference trajectories (Eqs. 17-18).

Angles in the parameter set are in degrees (as the paper states them); every array is in rad.
Conventions (docs/conventions.md): the downstroke is dtheta_f/dt < 0 with theta_r = theta_r^d > 0;
F(t) of Eq. 18 is in degrees; phi_r is the phase of the clipped forcing F(t); with phi_r = 0
the zero crossings of F fall on the stroke reversals.
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field, replace

import numpy as np

from mjflap import records
from mjflap.errors import InputError, require_range
from mjflap.resources import model_file

FIRST_HARMONIC = ((1.0, math.pi / 2), (0.0, 0.0), (0.0, 0.0))
"""A pure sinusoidal flap, theta_f = -Theta_f sin(2 pi f t), as (c_n / c_1, theta_n rad). The
fundamental's phase pi/2 puts mid-downstroke at t = 0, which makes the zero crossings of F(t)
fall on the stroke reversals for phi_r = 0. Every flap shape uses this time origin."""
HARMONICS_FILE = model_file("flapper", "flap_harmonics.json")
"""The default flap shape: the thorax model's steady state fitted with Eq. 17 (Sec. III.A),
written by ``make harmonics`` (``mjflap thorax --write-harmonics FILE``); read-only when installed."""


@functools.cache
def load_harmonics(path: str = HARMONICS_FILE) -> tuple:
    """((c_n / c_1, theta_n rad), n = 1..3) from a flap-harmonics JSON file."""
    regenerate = "regenerate it with `make harmonics` in a checkout"
    try:
        with open(path, encoding="utf-8") as fh:
            rows = json.load(fh)["harmonics"]
        h = tuple((float(r["c_over_c1"]), float(r["theta_n_rad"])) for r in rows)
    except FileNotFoundError:
        raise InputError(f"flap-harmonics file {path!r} does not exist; {regenerate}") from None
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise InputError(f"flap-harmonics file {path!r} is malformed ({e.__class__.__name__}); {regenerate}") from None
    if len(h) != 3 or h[0] != (1.0, math.pi / 2) or not all(math.isfinite(a) and math.isfinite(p) for a, p in h):
        raise InputError(f"flap-harmonics file {path!r} must hold 3 finite harmonics with the first (1, pi/2); "
                         f"{regenerate}")
    return h


def default_harmonics() -> tuple:
    """The flapper's default flap shape (HARMONICS_FILE)."""
    return load_harmonics(HARMONICS_FILE)

FORCING_GRID = 8192
"""Samples per cycle of the grid on which Eq. 18's steady state is synthesised: the forcing's
harmonics up to half this many (they fall as 1/n^2, and the filter's response as 1/n^2 too)."""


def require_angle_of_attack(name: str, value) -> float:
    """Return ``float(value)`` after checking it is an angle of attack the wing can be held at: deg, in the open
    interval (0, 90) (at 0 or 90 the rotation's plateau is edge-on or flat to the stroke); else InputError."""
    return require_range(name, value, 0.0, 90.0, "deg", lo_open=True, hi_open=True)


@dataclass(frozen=True)
class KinematicParams:
    """One kinematic set {Theta_f, alpha_u, alpha_d, phi_r, Delta_T, beta} (Sec. II.C, III.A).

    Attributes:
        theta_f_deg: Theta_f, deg, stroke amplitude = c_1 of Eq. 17; (0, 90].
        alpha_d_deg: alpha_d = 90 - theta_r^d, deg, downstroke angle of attack; (0, 90).
        alpha_u_deg: alpha_u = 90 + theta_r^u, deg, upstroke angle of attack; (0, 90).
        phi_r_deg: phi_r, deg, phase of the rotation forcing (> 0: advanced flip); [-30, 30].
        delta_t: delta_T of Eq. 18 (dimensionless; 90 slow, 150 nominal, 3000 fast); > 0.
        beta_deg: beta, deg, stroke-plane inclination; [0, 90].
        harmonics: ((c_n / c_1, theta_n rad), n = 1..3), the flap shape of Eq. 17; default: the
            thorax model's fitted shape (HARMONICS_FILE).
    """
    theta_f_deg: float = 70.0
    alpha_d_deg: float = 35.0
    alpha_u_deg: float = 35.0
    phi_r_deg: float = 0.0
    delta_t: float = 150.0
    beta_deg: float = 0.0
    harmonics: tuple = field(default_factory=default_harmonics)

    def __post_init__(self):
        # Bounds of Eqs. 23-25. Theta_f = 90 deg and phi_r = +-30 deg are included because the
        # paper's own experiments use them; the angles of attack stay strictly inside (0, 90).
        require_range("theta_f", self.theta_f_deg, 0.0, 90.0, "deg", lo_open=True)
        require_angle_of_attack("alpha_d", self.alpha_d_deg)
        require_angle_of_attack("alpha_u", self.alpha_u_deg)
        require_range("phi_r", self.phi_r_deg, -30.0, 30.0, "deg")
        require_range("delta_t", self.delta_t, 0.0, 1e6, lo_open=True)
        require_range("beta", self.beta_deg, 0.0, 90.0, "deg")
        h = tuple((float(a), float(p)) for a, p in self.harmonics)
        if len(h) != 3 or h[0][0] != 1.0 or not all(math.isfinite(a) and math.isfinite(p) for a, p in h):
            raise InputError(f"harmonics = {self.harmonics!r} must be three finite (c_n/c_1, theta_n) pairs "
                             "with c_1/c_1 = 1")
        object.__setattr__(self, "harmonics", h)
        for name in ("theta_f_deg", "alpha_d_deg", "alpha_u_deg", "phi_r_deg", "delta_t", "beta_deg"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def theta_f(self) -> float:
        """Theta_f, rad."""
        return math.radians(self.theta_f_deg)

    @property
    def beta(self) -> float:
        """beta, rad."""
        return math.radians(self.beta_deg)

    @property
    def theta_r_down_deg(self) -> float:
        """theta_r^d = 90 - alpha_d, deg (> 0)."""
        return 90.0 - self.alpha_d_deg

    @property
    def theta_r_up_deg(self) -> float:
        """theta_r^u = alpha_u - 90, deg (< 0)."""
        return self.alpha_u_deg - 90.0

    def with_(self, **changes: float) -> KinematicParams:
        return replace(self, **changes)

    def record(self) -> KinematicsRecord:
        """The parameters as outputs record them."""
        return KinematicsRecord(theta_f_deg=self.theta_f_deg, alpha_d_deg=self.alpha_d_deg,
                                alpha_u_deg=self.alpha_u_deg, phi_r_deg=self.phi_r_deg, delta_t=self.delta_t,
                                beta_deg=self.beta_deg, harmonics=flap_terms(self.harmonics))


@dataclass(frozen=True)
class FlapTerm:
    """One term of Eq. 17's flap series."""
    n: int = records.quantity("", "harmonic number")
    c_over_c1: float = records.quantity("-", "amplitude relative to the first, c_n / c_1")
    theta_n_rad: float = records.quantity("rad", "phase theta_n")


def flap_terms(harmonics) -> list[FlapTerm]:
    """((c_n / c_1, theta_n rad), ...) -> [FlapTerm(n = 1, ...), ...]."""
    return [FlapTerm(n=n + 1, c_over_c1=float(a), theta_n_rad=float(p)) for n, (a, p) in enumerate(harmonics)]


@dataclass(frozen=True)
class KinematicsRecord:
    """Eqs. 17-18's kinematic parameters as outputs record them (``KinematicParams``)."""
    theta_f_deg: float = records.quantity("deg", "stroke amplitude Theta_f")
    alpha_d_deg: float = records.quantity("deg", "downstroke angle of attack")
    alpha_u_deg: float = records.quantity("deg", "upstroke angle of attack")
    phi_r_deg: float = records.quantity("deg", "phase of the rotation forcing (> 0 advanced)")
    delta_t: float = records.quantity("-", "delta_T of Eq. 18 (flip sharpness)")
    beta_deg: float = records.quantity("deg", "stroke-plane inclination")
    harmonics: list[FlapTerm] = records.quantity("", "Eq. 17's flap shape")


@dataclass(frozen=True)
class WingMotion:
    """Sampled wing kinematics, uniform in time.

    Attributes:
        t: (n,) s.
        theta_f, dtheta_f, ddtheta_f: (n,) rad, rad/s, rad/s^2, flap angle about z_s.
        theta_r, dtheta_r, ddtheta_r: (n,) rad, rad/s, rad/s^2, rotation angle about y_1.
        f: Hz, flapping frequency.
        beta: rad, stroke-plane inclination.
    """
    t: np.ndarray
    theta_f: np.ndarray
    dtheta_f: np.ndarray
    ddtheta_f: np.ndarray
    theta_r: np.ndarray
    dtheta_r: np.ndarray
    ddtheta_r: np.ndarray
    f: float
    beta: float

    @property
    def samples_per_cycle(self) -> int:
        """Samples in one beat; the motion must hold whole beats on a uniform grid."""
        return int(round(1.0 / (self.f * (self.t[1] - self.t[0]))))

    def slice(self, start: int, stop: int) -> WingMotion:
        s = slice(start, stop)
        return replace(self, t=self.t[s], theta_f=self.theta_f[s], dtheta_f=self.dtheta_f[s],
                       ddtheta_f=self.ddtheta_f[s], theta_r=self.theta_r[s],
                       dtheta_r=self.dtheta_r[s], ddtheta_r=self.ddtheta_r[s])


def flap_reference(t, f, params: KinematicParams):
    """Eq. 17: (theta_f, dtheta_f, ddtheta_f), each shaped like ``t`` (s); rad, rad/s, rad/s^2."""
    t = np.asarray(t, dtype=float)
    th, dth, ddth = (np.zeros_like(t) for _ in range(3))
    for n, (ratio, phase) in enumerate(params.harmonics, start=1):
        if ratio == 0.0:
            continue
        w = 2.0 * math.pi * n * f
        c = params.theta_f * ratio
        arg = w * t + phase
        th += c * np.cos(arg)
        dth -= c * w * np.sin(arg)
        ddth -= c * w * w * np.cos(arg)
    return th, dth, ddth


def rotation_forcing_deg(phase, params: KinematicParams):
    """F of Eq. 18 in degrees at cycle phase ``phase`` = f t (cycles): the clipped cosine."""
    raw = params.delta_t * np.cos(2.0 * math.pi * np.asarray(phase) + math.radians(params.phi_r_deg))
    return np.clip(raw, params.theta_r_up_deg, params.theta_r_down_deg)


def rotation_filter_response(n):
    """Eq. 18's transfer function at harmonic n of f (dimensionless; f cancels out):
    400 / (400 - (2 pi n)^2 + i 30 (2 pi n)). Natural frequency 20 f, damping ratio 0.75."""
    w = 2.0 * math.pi * np.asarray(n, dtype=float)
    return 400.0 / (400.0 - w * w + 1j * 30.0 * w)


def rotation_forcing_spectrum(params: KinematicParams, harmonics: int) -> np.ndarray:
    """(harmonics + 1,) complex c_n, rad, of Eq. 18's forcing F(t) = sum_n c_n e^(2 pi i n f t) (n >= 0;
    c_-n = conj(c_n)), from the clipped cosine's Fourier integrals in closed form.

    Exact, unlike a transform of sampled values, so the rotation reference is a smooth function
    of alpha_d, alpha_u, phi_r and delta_T (a sampled clip has a kink wherever a sample crosses a
    clip level, which the optimiser of Exp. 4 would see)."""
    A = float(params.delta_t)
    hi, lo = params.theta_r_down_deg, params.theta_r_up_deg
    u1 = math.acos(min(1.0, hi / A))          # A cos u >= hi on [0, u1]: F = hi
    u2 = math.acos(max(-1.0, lo / A))         # A cos u <= lo on [u2, pi]: F = lo
    n = np.arange(harmonics + 1, dtype=float)
    a = np.empty(harmonics + 1)
    a[0] = hi * u1 + A * (math.sin(u2) - math.sin(u1)) + lo * (math.pi - u2)
    k = n[1:]
    # integral of A cos u cos(n u) over [u1, u2]: (A/2) [sin((n-1) u)/(n-1) + sin((n+1) u)/(n+1)],
    # with u for n = 1 in the first term
    def prod(u):
        first = np.where(k == 1.0, u, np.sin((k - 1.0) * u) / np.where(k == 1.0, 1.0, k - 1.0))
        return 0.5 * A * (first + np.sin((k + 1.0) * u) / (k + 1.0))
    a[1:] = (hi * np.sin(k * u1) - lo * np.sin(k * u2)) / k + prod(u2) - prod(u1)
    a *= 2.0 / math.pi                         # G(u) = a_0 / 2 + sum a_n cos(n u), u = 2 pi f t + phi_r
    c = 0.5 * a * np.exp(1j * n * math.radians(params.phi_r_deg))
    c[0] = 0.5 * a[0]
    return c * (math.pi / 180.0)


def rotation_reference_grid(f, params: KinematicParams, samples_per_cycle: int):
    """Periodic steady state of Eq. 18 on the grid t_k = k / (f N), k = 0..N-1.

    Solved in the frequency domain from the forcing's exact spectrum (``rotation_forcing_spectrum``):
    exactly periodic, no start-up transient, smooth in the parameters, which the optimiser needs.
    Returns (theta_r, dtheta_r, ddtheta_r), each (N,), rad, rad/s, rad/s^2.
    """
    N = int(samples_per_cycle)
    q = max(1, -(-FORCING_GRID // N))
    M = N * q
    X = M * rotation_forcing_spectrum(params, M // 2) * rotation_filter_response(np.arange(M // 2 + 1))
    if M % 2 == 0:
        X[-1] = 0.0                            # the Nyquist bin of a real signal holds no phase
    w = 2.0 * math.pi * f * np.arange(M // 2 + 1)
    th = np.fft.irfft(X, M)[::q]
    dth = np.fft.irfft(1j * w * X, M)[::q]
    # The acceleration from Eq. 18 itself, with the forcing's exact values at the samples: its own
    # series converges slowly (the clipped forcing has kinks, so theta_r'' does), and truncated at
    # M / 2 harmonics it would err most at a sharp flip.
    F = np.deg2rad(rotation_forcing_deg(np.arange(N) / N, params))
    ddth = 400.0 * f * f * (F - th) - 30.0 * f * dth
    return th, dth, ddth


def reference_motion(params: KinematicParams, f: float, samples_per_cycle: int, cycles: int) -> WingMotion:
    """The Eq. 17-18 references sampled on ``cycles`` whole beats of ``samples_per_cycle`` samples."""
    N = int(samples_per_cycle)
    t = np.arange(N * cycles) / (f * N)
    thf, dthf, ddthf = flap_reference(t, f, params)
    thr, dthr, ddthr = (np.tile(a, cycles) for a in rotation_reference_grid(f, params, N))
    return WingMotion(t=t, theta_f=thf, dtheta_f=dthf, ddtheta_f=ddthf, theta_r=thr,
                      dtheta_r=dthr, ddtheta_r=ddthr, f=float(f), beta=params.beta)


def beat_reference(params: KinematicParams, f: float, samples_per_cycle: int, k: int, rotation=None) -> WingMotion:
    """Beat ``k`` (from 0) of ``reference_motion(params, f, samples_per_cycle, cycles)``, bit for bit, for
    any cycles > k, on its own: t = (k N + i) / (f N). ``rotation``: ``rotation_reference_grid(f,
    params, N)`` computed once by the caller (the rotation reference is the same every beat)."""
    N = int(samples_per_cycle)
    t = np.arange(k * N, (k + 1) * N) / (f * N)
    thf, dthf, ddthf = flap_reference(t, f, params)
    thr, dthr, ddthr = rotation if rotation is not None else rotation_reference_grid(f, params, N)
    return WingMotion(t=t, theta_f=thf, dtheta_f=dthf, ddtheta_f=ddthf, theta_r=thr,
                      dtheta_r=dthr, ddtheta_r=ddthr, f=float(f), beta=params.beta)


def fundamental(x, cycles: int):
    """(amplitude, phase rad) of the first harmonic of a record holding ``cycles`` whole beats:
    x ~ amplitude cos(2 pi f t + phase) with t from the first sample."""
    x = np.asarray(x, dtype=float)
    X = np.fft.rfft(x)
    return 2.0 * abs(X[cycles]) / x.size, float(np.angle(X[cycles]))
