"""Wing planform: the strip table of the blade-element model and the dynamic-scaling numbers.

One table (span station r, chord c, metres) describes the wing. It is read both for the
MJCF geometry (see ``rig.py``) and for the aerodynamic strips, so the two cannot drift.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjflap.errors import InputError, named
from mjflap.resources import model_file

DEFAULT_PLANFORM = model_file("flapper", "wing.csv")
DEFAULT_STRIPS = 40
"""Default strip count: S2 and cbar change by < 0.05 % from 40 to 400 strips (tests/test_wing.py)."""

AIR_DENSITY = 1.2        # kg/m^3, docs/conventions.md "Units"
AIR_VISCOSITY = 1.5e-5   # m^2/s, kinematic
RHO_MIN, RHO_MAX = 1e-3, 1e4
"""kg/m^3, the fluid densities a run accepts: from air at ~50 km altitude (below it the wing's
loads sink under the sensor's resolution and the coefficients are noise divided by ~0) to
denser than any liquid."""


@dataclass(frozen=True)
class Strips:
    """Blade elements of a wing.

    Attributes:
        r: (N,) m, span station of each strip centre, from the wing base B.
        c: (N,) m, chord of each strip.
        dr: (N,) m, width of each strip.
    """
    r: np.ndarray
    c: np.ndarray
    dr: np.ndarray

    @property
    def n(self) -> int:
        return int(self.r.size)

    @property
    def length(self) -> float:
        """R, m: wing length from the base to the tip."""
        return float(np.sum(self.dr))

    @property
    def area(self) -> float:
        """m^2, one wing's planform area."""
        return float(np.sum(self.c * self.dr))

    @property
    def mean_chord(self) -> float:
        """cbar, m: sum(c dr) / R (Sec. III.B)."""
        return self.area / self.length

    @property
    def S2(self) -> float:
        """m^4, second moment of area as defined under Eq. 21: 2 sum(r^2 c dr)."""
        return float(2.0 * np.sum(self.r**2 * self.c * self.dr))



@dataclass(frozen=True)
class Planform:
    """A planform table.

    Attributes:
        r: (M,) m, increasing span stations from 0 (wing base) to R (tip).
        c: (M,) m, chord at each station (>= 0).
        source: where the table came from.
    """
    r: np.ndarray
    c: np.ndarray
    source: str = ""

    @property
    def length(self) -> float:
        return float(self.r[-1])

    def strips(self, n: int = DEFAULT_STRIPS) -> Strips:
        """N equal-width strips; each strip's chord is the table's mean chord over the strip
        (the exact area of the piecewise-linear outline), which converges much faster near the
        rounded tip than sampling the chord at the strip centre."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1 or n > 10000:
            raise InputError(f"{named('strips')} = {n!r} is outside the allowed range [1, 10000]")
        edges = np.linspace(0.0, self.length, int(n) + 1)
        centres = 0.5 * (edges[1:] + edges[:-1])
        area = np.concatenate([[0.0], np.cumsum(0.5 * (self.c[1:] + self.c[:-1]) * np.diff(self.r))])
        # Area under the piecewise-linear chord from the root to each edge (exact: quadratic in r).
        k = np.clip(np.searchsorted(self.r, edges, side="right") - 1, 0, self.r.size - 2)
        x = edges - self.r[k]
        slope = (self.c[k + 1] - self.c[k]) / (self.r[k + 1] - self.r[k])
        cum = area[k] + self.c[k] * x + 0.5 * slope * x * x
        dr = np.diff(edges)
        return Strips(r=centres, c=np.diff(cum) / dr, dr=dr)


MAX_ASPECT_RATIO = 1000.0
"""Largest R / cbar of a planform: a thinner wing is a rod, whose lamina inertia sits on the
triangle inequality (and whose blade elements carry no load)."""
MAX_PLANFORM_ROWS = 1_000_000
"""Most rows of a planform table: preparing one is linear in its rows, a few seconds at this bound
(docs/reliability.md)."""
MAX_PLANFORM_BYTES = 64 * MAX_PLANFORM_ROWS
"""B, the largest planform file (64 B for each row allowed), judged before it is read."""


def load_planform(path: str = DEFAULT_PLANFORM) -> Planform:
    """Read a planform CSV with header ``r,c`` and rows of r, c (m); blank lines and lines
    starting with '#' are skipped; UTF-8 with or without a byte-order mark."""
    from mjflap.input_files import read_numeric_csv
    header, a = read_numeric_csv(path, "planform file", MAX_PLANFORM_BYTES)
    if header != ["r", "c"]:
        raise InputError(f"planform file {path!r} must start with the header 'r,c'")
    return planform_from_table(a[:, 0].copy(), a[:, 1].copy(), f"planform file {path!r}", source=path)


def planform_from_table(r, c, what: str, source: str = "") -> Planform:
    """A Planform from span stations ``r`` (M,) m and chords ``c`` (M,) m, checked as a planform
    file is (``what`` names the table in the one-line InputError, e.g. "planform file 'x.csv'")."""
    try:
        r, c = np.array(r, dtype=float).ravel(), np.array(c, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{what}: r and c must be numbers") from None
    if r.shape != c.shape or not (np.all(np.isfinite(r)) and np.all(np.isfinite(c))):
        raise InputError(f"{what}: r and c must be finite numbers of equal length")
    if r.size < 2:
        raise InputError(f"{what} needs at least 2 rows of r, c")
    if r.size > MAX_PLANFORM_ROWS:
        raise InputError(f"{what} has {r.size} rows; at most {MAX_PLANFORM_ROWS} are allowed")
    if r[0] != 0.0 or np.any(np.diff(r) <= 0) or np.any(c < 0):
        raise InputError(f"{what}: r must start at 0 and increase, c must be >= 0")
    if not np.any(c > 0):
        raise InputError(f"{what}: every chord is 0; the wing needs an area > 0")
    if not 1e-3 <= r[-1] <= 10.0 or not np.max(c) <= 10.0:
        raise InputError(f"{what}: wing length R = {r[-1]:g} m and chords up to {np.max(c):g} m "
                         "must lie in [0.001, 10] m and (0, 10] m")
    area = float(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(r)))
    if area / r[-1] < r[-1] / MAX_ASPECT_RATIO:
        raise InputError(f"{what}: mean chord {area / r[-1]:.3g} m is below R / "
                         f"{MAX_ASPECT_RATIO:g} = {r[-1] / MAX_ASPECT_RATIO:.3g} m (aspect ratio R / cbar must be "
                         f"at most {MAX_ASPECT_RATIO:g})")
    return Planform(r=r, c=c, source=source)


def reynolds(f: float, theta_f: float, strips: Strips, nu: float = AIR_VISCOSITY) -> float:
    """Re = 4 f Theta_f R cbar / nu (Eq. 20); f in Hz, theta_f in rad, nu in m^2/s."""
    return 4.0 * f * theta_f * strips.length * strips.mean_chord / nu


def reduced_frequency(theta_f: float, strips: Strips) -> float:
    """K = cbar / (4 Theta_f R) (Eq. 20), theta_f in rad."""
    return strips.mean_chord / (4.0 * theta_f * strips.length)


def frequency_for_reynolds(re: float, theta_f: float, strips: Strips, nu: float = AIR_VISCOSITY) -> float:
    """The flapping frequency f (Hz) that gives Reynolds number ``re`` at amplitude theta_f (rad)."""
    return re * nu / (4.0 * theta_f * strips.length * strips.mean_chord)
