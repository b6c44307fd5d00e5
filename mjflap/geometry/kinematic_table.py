"""Measured wing kinematics: one beat of a table of theta_f(t), theta_r(t), made periodic and
smooth by a Fourier series, flown on the rig in place of Eqs. 17-18 (``run_flapper(kinematics=)``,
``mjflap run --kinematics FILE``) and evaluated by the analysis model (``evaluate``).

A table holds one whole beat with both ends: its first and last rows are the same instant of the
beat (t_last - t_0 = T, the period), so the ends must meet. The series is fitted to the rows but
the last, by least squares; on a uniform grid with ``harmonics=None`` it is the trigonometric
interpolation of the rows (exact at them). Its derivatives give the rates and accelerations the
servos' feed-forward and the analysis need; logged rates, if the table has them, are held to the
series' own within ``RATE_TOLERANCE``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from mjflap.errors import InputError, named, require_range
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.wing import AIR_VISCOSITY, Strips, frequency_for_reynolds

DEFAULT_HARMONICS = 24
"""Harmonics of the series by default: smooth enough for the servos' feed-forward (a measured table's
noise is not interpolated); the fit error it leaves is reported (``fit_error_deg``)."""
MAX_HARMONICS = 5000
END_TOLERANCE_DEG = 0.5
"""deg, the most the last row's angles may differ from the first's (the same instant of the beat)."""
ANGLE_LIMIT_DEG = 180.0
"""deg, the range of both angles on the rig: half a turn either way (the hinges have no stops; a table
beyond it is almost surely in degrees, not rad)."""
ROTATION_LIMIT_DEG = 90.0
"""deg, the most |theta_r| may reach: the analysis models' range (Eq. 24, alpha = 90 deg - |theta_r|
stays an angle of attack), the same bound an encoder log is held to."""
MIN_AMPLITUDE_DEG = 1e-3
"""deg, the least Theta_f a table may flap with: below it no Reynolds number sets a frequency the rig
can fly."""
FREQUENCY_MAX_HZ = 1e4
"""Hz, the highest frequency a table may be flown at, given or set by a Reynolds number (the rig's own range,
``runner.F_MAX_HZ``, is checked where it flies)."""
MAX_PERIOD_S = 1e4
"""s, the longest beat a table may span (the rig flies at most 1e4 s a beat at any frequency asked)."""
RATE_TOLERANCE = 0.05
"""Logged rates may differ from the rows' own rate (periodic central differences) by this fraction of
its RMS (RMS over the beat): a rate in deg/s, of the other sign, or empty is refused."""
MAX_TABLE_BYTES = 64e6
"""B, the largest table file read (one beat: 10^6 rows of five numbers fit)."""
UNIFORM_TOLERANCE = 1e-6
"""Relative spread of the time steps under which a table counts as uniform (the FFT path)."""


@dataclass(frozen=True)
class KinematicTable:
    """One beat of measured kinematics (module docstring).

    Attributes:
        t: (n,) s, increasing; t[-1] - t[0] is the period T.
        theta_f, theta_r: (n,) rad, the flap angle about z_s and the rotation angle about y_1 (the
            rig's frame, docs/conventions.md); the last row repeats the first's instant.
        beta_deg: deg, the stroke-plane inclination it is flown at.
        harmonics: terms of the Fourier series; None: every one the rows hold (interpolation).
        frequency: Hz to fly it at (the time axis scaled); None: 1 / T.
        source: where the table came from (a file name), as outputs record it.
        dtheta_f, dtheta_r: (n,) rad/s, logged rates, or None; checked against the series.
    """
    t: np.ndarray
    theta_f: np.ndarray
    theta_r: np.ndarray
    beta_deg: float = 0.0
    harmonics: int | None = DEFAULT_HARMONICS
    frequency: float | None = None
    source: str = "<arrays>"
    dtheta_f: np.ndarray | None = None
    dtheta_r: np.ndarray | None = None
    _fit: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        t = _column("t", self.t)
        n = t.size
        cols = {name: _column(name, getattr(self, name), n) for name in ("theta_f", "theta_r")}
        if n < 4:
            raise InputError(f"a kinematics table needs at least 4 rows (one beat, both ends); {self.source} has {n}")
        steps = np.diff(t)
        if not np.all(steps > 0):
            i = int(np.argmax(steps <= 0))
            raise InputError(f"kinematics table {self.source}: t must increase; row {i + 2} "
                             f"(t = {float(t[i + 1])!r} s) does not follow row {i + 1} (t = {float(t[i])!r} s)")
        span = float(t[-1]) - float(t[0])
        if not math.isfinite(span) or span > MAX_PERIOD_S:
            raise InputError(f"kinematics table {self.source}: its rows span {span:.4g} s; a beat may span at most "
                             f"{MAX_PERIOD_S:g} s (t is in s)")
        require_range("beta", self.beta_deg, 0.0, 90.0, "deg")
        for name, x in cols.items():
            worst = float(np.max(np.abs(np.degrees(x))))
            if worst > ANGLE_LIMIT_DEG:
                raise InputError(f"kinematics table {self.source}: {name} reaches {worst:.4g} deg, outside the rig's "
                                 f"range [-{ANGLE_LIMIT_DEG:g}, {ANGLE_LIMIT_DEG:g}] deg (the angles are in rad)")
            if name == "theta_r" and worst >= ROTATION_LIMIT_DEG:
                raise InputError(f"kinematics table {self.source}: |theta_r| reaches {worst:.4g} deg; the allowed "
                                 f"range is (-{ROTATION_LIMIT_DEG:g}, {ROTATION_LIMIT_DEG:g}) deg (Eq. 24)")
            gap = abs(math.degrees(x[-1] - x[0]))
            if gap > END_TOLERANCE_DEG:
                raise InputError(f"kinematics table {self.source}: the ends of {name} do not meet "
                                 f"({gap:.3g} deg apart, at most {END_TOLERANCE_DEG:g}): the table must hold one "
                                 "whole beat, its last row the same instant as its first")
        rows, uniform = n - 1, _uniform(t)
        most = rows // 2 if uniform else min((rows - 1) // 2, 50)
        H = most if self.harmonics is None else self.harmonics
        if isinstance(H, bool) or not isinstance(H, (int, np.integer)) or not 1 <= H <= MAX_HARMONICS:
            raise InputError(f"{named('harmonics')} = {self.harmonics!r} is outside the allowed range "
                             f"[1, {MAX_HARMONICS}] (an integer, or None for all the table holds)")
        if H > most:
            raise InputError(f"kinematics table {self.source}: {rows} distinct rows hold at most {most} harmonics "
                             f"({'a uniform' if uniform else 'a non-uniform'} grid), fewer than the {H} asked: "
                             f"give more rows or fewer harmonics")
        if self.frequency is not None:
            require_range("frequency", self.frequency, 0.0, FREQUENCY_MAX_HZ, "Hz", lo_open=True)
        T = float(t[-1] - t[0])
        fit = {name: _fourier(t[:-1] - t[0], x[:-1], T, int(H), uniform=uniform) for name, x in cols.items()}
        object.__setattr__(self, "_fit", (T, fit))
        for name in ("dtheta_f", "dtheta_r"):
            logged = getattr(self, name)
            if logged is None:
                continue
            logged = _column(name, logged, n)
            series = _periodic_rate(t, cols[name[1:]])
            scale = float(np.sqrt(np.mean(series**2)))
            err = float(np.sqrt(np.mean((logged - series) ** 2)))
            if scale > 0 and err > RATE_TOLERANCE * scale:
                raise InputError(f"kinematics table {self.source}: logged {name} differs from the rate of "
                                 f"{name[1:]} by {100 * err / scale:.3g} % RMS (at most {100 * RATE_TOLERANCE:g} %): "
                                 "rates in rad/s of the same angles, or leave the column out")

    @property
    def period(self) -> float:
        """s, the table's own period T."""
        return self._fit[0]

    @property
    def flight_frequency(self) -> float:
        """Hz, the frequency it is flown at."""
        return float(self.frequency) if self.frequency is not None else 1.0 / self.period

    @property
    def amplitude(self) -> float:
        """rad, Theta_f: the amplitude of theta_f's first harmonic (c1 of Eq. 17, which scales the metrics
        and the Reynolds number as for a parametric flight)."""
        _, a, b = self._fit[1]["theta_f"]
        return float(math.hypot(a[0], b[0]))

    def at_reynolds(self, re: float, strips: Strips, nu: float = AIR_VISCOSITY) -> KinematicTable:
        """This table flown at the frequency that gives Reynolds number ``re`` (Eq. 20) at its
        amplitude, on the wing of ``strips``, in a fluid of kinematic viscosity ``nu`` (m^2/s).
        Raises InputError for ``re`` outside (0, 1e7]."""
        require_range("re", re, 0.0, 1e7, lo_open=True)
        if not math.degrees(self.amplitude) >= MIN_AMPLITUDE_DEG:
            raise InputError(f"kinematics table {self.source} flaps with Theta_f = {math.degrees(self.amplitude):.3g} "
                             f"deg, below the {MIN_AMPLITUDE_DEG:g} deg a frequency for re = {re:g} needs")
        f = frequency_for_reynolds(re, self.amplitude, strips, nu)
        if not 0.0 < f <= FREQUENCY_MAX_HZ:     # named as the re it comes from, not as a frequency given
            raise InputError(f"{named('re')} = {re:g} needs f = {f:.4g} Hz on this wing, outside the allowed range "
                             f"(0, {FREQUENCY_MAX_HZ:g}] Hz")
        return dataclasses.replace(self, frequency=f)

    def samples(self) -> dict:
        """JSON-plain: the table's rows and settings, which ``table_from_samples`` turns back into
        this table (a sweep sends it so to its workers, which read no file of the driver's)."""
        cols = {k: np.asarray(getattr(self, k), float).tolist() for k in ("t", "theta_f", "theta_r")}
        rates = {k: np.asarray(getattr(self, k), float).tolist() for k in ("dtheta_f", "dtheta_r")
                 if getattr(self, k) is not None}
        return {**cols, **rates, "beta_deg": float(self.beta_deg), "harmonics": self.harmonics,
                "frequency": self.frequency, "source": self.source}

    def fit_error_deg(self) -> dict:
        """{"theta_f": deg, "theta_r": deg}: RMS of the series minus the rows (0 for an interpolation)."""
        T, _ = self._fit
        t = np.asarray(self.t, float)[:-1] - float(self.t[0])
        return {name: float(np.degrees(np.sqrt(np.mean((self._series(name, t, 0, 1.0 / T)
                                                          - np.asarray(getattr(self, name), float)[:-1]) ** 2))))
                for name in ("theta_f", "theta_r")}

    def _series(self, name: str, t: np.ndarray, order: int, f: float) -> np.ndarray:
        """The ``order``-th time derivative of angle ``name``'s series at times ``t`` (s from the
        beat's start) of a beat flown at ``f`` Hz; rad (/s^order)."""
        mean, a, b = self._fit[1][name]
        w = 2.0 * math.pi * f * np.arange(1, a.size + 1)
        ph = np.outer(t, w)
        c, s = np.cos(ph), np.sin(ph)
        # d/dt of cos is -w sin, of sin w cos: the series' derivatives in closed form
        if order == 0:
            return mean + c @ a + s @ b
        if order == 1:
            return s @ (-w * a) + c @ (w * b)
        return c @ (-w**2 * a) + s @ (-w**2 * b)

    def _on_grid(self, name: str, N: int, order: int, f: float) -> np.ndarray:
        """``_series`` at the N uniform samples t = i / (f N) of one beat, by an inverse FFT (the same
        values, to rounding, in O(N log N)) when N holds the harmonics (N >= 2 H), else directly."""
        mean, a, b = self._fit[1][name]
        H = a.size
        if N < 2 * H:
            return self._series(name, np.arange(N) / (f * N), order, f)
        X = np.zeros(N // 2 + 1, dtype=complex)
        X[0] = mean * N if order == 0 else 0.0
        X[1:H + 1] = 0.5 * N * (a - 1j * b) * (1j * 2.0 * math.pi * f * np.arange(1, H + 1)) ** order
        if 2 * H == N:           # the Nyquist term is counted once: its cosine alone is seen on the grid
            X[H] = (N * a[-1] * (1j * 2.0 * math.pi * f * H) ** order).real
        return np.fft.irfft(X, n=N)

    def beat(self, samples_per_cycle: int, k: int = 0) -> WingMotion:
        """Beat ``k`` (from 0) sampled at ``samples_per_cycle`` points: t = (k N + i) / (f N), f the
        flight frequency; the series is periodic, so every beat holds the same values."""
        N = int(samples_per_cycle)
        f = self.flight_frequency
        t = np.arange(k * N, (k + 1) * N) / (f * N)
        th = {name: [self._on_grid(name, N, d, f) for d in (0, 1, 2)] for name in ("theta_f", "theta_r")}
        return WingMotion(t=t, theta_f=th["theta_f"][0], dtheta_f=th["theta_f"][1], ddtheta_f=th["theta_f"][2],
                          theta_r=th["theta_r"][0], dtheta_r=th["theta_r"][1], ddtheta_r=th["theta_r"][2],
                          f=f, beta=math.radians(self.beta_deg))

    def describe(self) -> dict:
        """JSON-plain: what outputs record of the table."""
        return {"source": self.source, "rows": int(np.asarray(self.t).size), "period_s": self.period,
                "frequency_hz": self.flight_frequency, "harmonics": int(self._fit[1]["theta_f"][1].size),
                "beta_deg": float(self.beta_deg), "theta_f_amplitude_deg": math.degrees(self.amplitude),
                "fit_rms_deg": self.fit_error_deg()}


def _column(name: str, x, n: int | None = None) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"kinematics {name} must be numbers") from None
    if a.ndim != 1 or (n is not None and a.size != n):
        raise InputError(f"kinematics {name} must be a 1-D array" + (f" of {n} values like t" if n is not None else "")
                         + f"; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"kinematics {name} holds a non-finite value")
    return a


def _periodic_rate(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(n,) the rate of the rows ``x`` at times ``t`` (one beat, the last row the first's instant) by
    central differences that wrap around the beat; rad/s."""
    T = t[-1] - t[0]
    tt, xx = t[:-1], x[:-1]
    prev_t, next_t = np.roll(tt, 1), np.roll(tt, -1)
    prev_t[0] -= T
    next_t[-1] += T
    rate = (np.roll(xx, -1) - np.roll(xx, 1)) / (next_t - prev_t)
    return np.append(rate, rate[0])


def _uniform(t: np.ndarray) -> bool:
    steps = np.diff(t)
    return bool(np.ptp(steps) <= UNIFORM_TOLERANCE * np.mean(steps))


def _fourier(t: np.ndarray, x: np.ndarray, T: float, H: int, uniform: bool) -> tuple:
    """(mean, a (H,), b (H,)): x(t) ~ mean + sum a_k cos(2 pi k t / T) + b_k sin(2 pi k t / T), fitted to
    the samples (t from 0, the closing row left out): from the FFT on a uniform grid, else by least squares."""
    n = x.size
    if uniform:
        X = np.fft.rfft(x) / n
        a, b = 2.0 * X.real[1:H + 1], -2.0 * X.imag[1:H + 1]
        if 2 * H == n:           # the Nyquist term is real and counted once
            a[-1] *= 0.5
        return float(X.real[0]), a, b
    w = 2.0 * math.pi * np.arange(1, H + 1) / T
    A = np.hstack([np.ones((n, 1)), np.cos(np.outer(t, w)), np.sin(np.outer(t, w))])
    coef = np.linalg.lstsq(A, x, rcond=None)[0]
    return float(coef[0]), coef[1:H + 1], coef[H + 1:]


def table_from_samples(samples: dict) -> KinematicTable:
    """The table of ``KinematicTable.samples()``."""
    return KinematicTable(**{k: (np.asarray(v, float) if k in ("t", "theta_f", "theta_r", "dtheta_f", "dtheta_r")
                                 else v) for k, v in samples.items()})


def read_kinematics_table(path: str, *, beta_deg: float = 0.0, harmonics: int | None = DEFAULT_HARMONICS,
                          frequency: float | None = None) -> KinematicTable:
    """The table in the CSV file ``path``: a header naming t (s), theta_f and theta_r (rad), and
    optionally dtheta_f, dtheta_r (rad/s); then one beat of rows (module docstring)."""
    from mjflap.input_files import read_csv_columns
    cols = read_csv_columns(path, "kinematics table", MAX_TABLE_BYTES, ("t", "theta_f", "theta_r"))
    return KinematicTable(t=cols["t"], theta_f=cols["theta_f"], theta_r=cols["theta_r"], beta_deg=beta_deg,
                          harmonics=harmonics, frequency=frequency, source=str(path),
                          dtheta_f=cols.get("dtheta_f"), dtheta_r=cols.get("dtheta_r"))
