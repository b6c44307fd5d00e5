"""Geometry of the vortex lattice: ring-vortex panels on the wing planform, rigid in the wing frame.

Wing frame (docs/conventions.md): x_w is the wing normal, y_w the span along the leading edge, the
chord runs from the leading edge towards -z_w. The flat plate is the plane x_w = 0.

Panels: M chordwise x N spanwise on the planform. Chordwise panel edges (``CHORD_SPACINGS``) are uniform in
chord fraction or cosine-spaced (x/c = (1 - cos(pi i / M)) / 2, fine at both edges). Spanwise edges
(``SPAN_SPACINGS``) are uniform in span, cosine-spaced (y/R = (1 - cos(pi j / N)) / 2, fine at the root
and the tip, the two free ends of the one wing, where its circulation falls to 0 as a square root) or
half-cosine-spaced towards the tip alone (y/R = sin(pi j / 2N)).
The chord at each spanwise panel edge is linearly interpolated from the strips' chords (strip
centres), extrapolated linearly to the root and tip and clipped at 0, so the lattice follows the
rig's own planform table (a rounded tip ends in a chord near 0).

Quarter-panel rule (Katz & Plotkin, Low-Speed Aerodynamics, 2nd ed., Sec. 12.3), per panel whatever
the spacing: each panel's ring vortex has its leading segment on the panel's quarter chord and its
trailing segment on the next panel's quarter chord; the collocation point is at the panel's
three-quarter chord and, spanwise, at mid-span (uniform) or at the panel's mid-angle of the same cosine
map (cosine, tip: y/R at j + 1/2), which is what makes the lattice converge in N near a free end
(docs/background/vortex-lattice.md, Mesh and spacing).
The last ring's trailing segment lies on the trailing edge itself, where the wake leaves (as the
discrete-vortex method sheds it, Sec. 13.7); in steady flow, where the wake's first rings carry the
trailing-edge rings' strength, that segment carries nothing. Ring (i, j) runs
A(i, j) -> A(i+1, j) -> A(i+1, j+1) -> A(i, j+1) over the ring-vertex grid A (M+1, N+1, 3),
so its right-hand normal is +x_w.

Segments of a grid of rings with strengths G (rows, N) (rows of vertices 0..rows):
  spanwise at vertex row p, column j -> j+1 (along +y):  G[p-1, j] - G[p, j]
  chordwise at vertex column j, row p -> p+1:             G[p, j] - G[p, j-1]
(out-of-range G are 0). The same rule describes the wake sheets.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjflap.errors import InputError

MAX_PANELS = 2000
"""Upper bound on M x N: the dense influence matrix is (M N)^2."""
CHORD_SPACINGS = ("uniform", "cosine")
"""Chordwise panel edges: uniform in chord fraction, or cosine (fine at the leading and trailing edges)."""
SPAN_SPACINGS = ("uniform", "tip", "cosine")
"""Spanwise panel edges: uniform in span, half-cosine towards the tip (y/R = sin(pi j / 2N)), or cosine (fine
at the root and the tip, y/R = (1 - cos(pi j / N)) / 2)."""


@dataclass(frozen=True)
class Lattice:
    """A ring-vortex lattice on a flat wing, wing frame.

    Attributes:
        M, N: chordwise and spanwise panel counts.
        vertices: (M+1, N+1, 3) m, ring-vortex corner grid (quarter-panel rule; last row on the trailing edge).
        panel_corners: (M+1, N+1, 3) m, the panels' own corner grid (leading to trailing edge).
        collocation: (M N, 3) m, ring (i, j) at row i * N + j.
        area: (M N,) m^2, panel areas.
        centre: (M N, 3) m, panel centroids (approximately, the mean of the corners).
        chord_edges: (N+1,) m, chord at each spanwise panel edge.
        span_edges: (N+1,) m, span station of each spanwise panel edge.
    """
    M: int
    N: int
    vertices: np.ndarray
    panel_corners: np.ndarray
    collocation: np.ndarray
    area: np.ndarray
    centre: np.ndarray
    chord_edges: np.ndarray
    span_edges: np.ndarray


def check_sizes(M, N):
    for name, v, lo, hi in (("chordwise panels M", M, 1, 50), ("spanwise panels N", N, 1, 200)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise InputError(f"{name} = {v!r} is outside the allowed range [{lo}, {hi}]")
    if M * N > MAX_PANELS:
        raise InputError(f"M x N = {M * N} panels is outside the allowed range [1, {MAX_PANELS}]")


def chord_at(strips, y: np.ndarray) -> np.ndarray:
    """m, the strips' chord interpolated at span stations ``y`` (linear, extrapolated, >= 0)."""
    r, c = np.asarray(strips.r, float), np.asarray(strips.c, float)
    if r.size == 1:
        return np.full_like(np.asarray(y, float), c[0])
    out = np.interp(y, r, c)
    lo, hi = y < r[0], y > r[-1]
    out[lo] = c[0] + (y[lo] - r[0]) * (c[1] - c[0]) / (r[1] - r[0])
    out[hi] = c[-1] + (y[hi] - r[-1]) * (c[-1] - c[-2]) / (r[-1] - r[-2])
    return np.maximum(out, 0.0)


def chord_fractions(M: int, spacing: str = "uniform") -> np.ndarray:
    """(M+1,) the chordwise panel edges as fractions of the local chord, 0 (leading edge) to 1
    (trailing edge), spaced as ``spacing`` (one of ``CHORD_SPACINGS``) says."""
    i = np.arange(M + 1) / M
    if spacing == "uniform":
        return i
    if spacing == "cosine":
        xi = 0.5 * (1.0 - np.cos(np.pi * i))
        xi[0], xi[-1] = 0.0, 1.0
        return xi
    raise InputError(f"chordwise spacing = {spacing!r} must be one of {', '.join(CHORD_SPACINGS)}")


def span_fractions(N: int, spacing: str = "uniform") -> np.ndarray:
    """(N+1,) the spanwise panel edges as fractions of the span, 0 (root) to 1 (tip), spaced as
    ``spacing`` (one of ``SPAN_SPACINGS``) says."""
    return _span_map(np.arange(N + 1) / N, spacing)


def _span_map(j, spacing):
    if spacing == "uniform":
        return j
    if spacing == "tip":
        eta = np.sin(0.5 * np.pi * j)
    elif spacing == "cosine":
        eta = 0.5 * (1.0 - np.cos(np.pi * j))
    else:
        raise InputError(f"spanwise spacing = {spacing!r} must be one of {', '.join(SPAN_SPACINGS)}")
    if j[0] == 0.0:
        eta[0] = 0.0
    if j[-1] == 1.0:
        eta[-1] = 1.0
    return eta



def build_lattice(strips, M: int, N: int, spacing: str = "uniform", span_spacing: str = "uniform") -> Lattice:
    """The M x N lattice on the planform of ``strips`` (span from 0 to the strips' length), chordwise
    panel edges as ``spacing`` and spanwise ones as ``span_spacing`` say (``chord_fractions``,
    ``span_fractions``)."""
    check_sizes(M, N)
    R = float(strips.length)
    y = np.linspace(0.0, R, N + 1) if span_spacing == "uniform" else R * span_fractions(N, span_spacing)
    c = chord_at(strips, y)
    if not np.all(np.isfinite(c)) or c.max() <= 0:
        raise InputError("the planform gives no positive chord for the vortex lattice")
    # A zero chord makes a degenerate ring; keep a sliver so every panel has an area.
    c = np.maximum(c, 1e-4 * c.max())
    xi = chord_fractions(M, spacing)
    # uniform: the panel length exactly 1 / M (the same round-off as the uniform lattice always had)
    dxi = np.full(M, 1.0 / M) if spacing == "uniform" else np.diff(xi)
    xr = np.concatenate([xi[:-1] + 0.25 * dxi, [1.0]])
    corners = np.zeros((M + 1, N + 1, 3))
    corners[:, :, 1] = y[None, :]
    corners[:, :, 2] = -xi[:, None] * c[None, :]
    verts = np.zeros((M + 1, N + 1, 3))
    verts[:, :, 1] = y[None, :]
    verts[:, :, 2] = -xr[:, None] * c[None, :]
    xc = (np.arange(M) + 0.75) / M if spacing == "uniform" else xi[:-1] + 0.75 * dxi
    ym = 0.5 * (y[1:] + y[:-1])
    cm = 0.5 * (c[1:] + c[:-1])
    if span_spacing != "uniform":
        # collocation at the panel's mid-angle of the same map (not its mid-span): the station that
        # converges with N where the loading falls as a square root to a free end
        ym = R * _span_map((np.arange(N) + 0.5) / N, span_spacing)
        w = (ym - y[:-1]) / np.diff(y)
        cm = (1 - w) * c[:-1] + w * c[1:]
    col = np.zeros((M, N, 3))
    col[:, :, 1] = ym[None, :]
    col[:, :, 2] = -xc[:, None] * cm[None, :]
    # Trapezoid panel (i, j): parallel sides along z of lengths dxi_i c_j and dxi_i c_{j+1}.
    area = (0.5 * (c[1:] + c[:-1]) * np.diff(y))[None, :] / M if spacing == "uniform" else \
        dxi[:, None] * (0.5 * (c[1:] + c[:-1]) * np.diff(y))[None, :]
    area = np.broadcast_to(area, (M, N))
    centre = 0.25 * (corners[:-1, :-1] + corners[1:, :-1] + corners[1:, 1:] + corners[:-1, 1:])
    return Lattice(M=int(M), N=int(N), vertices=verts, panel_corners=corners, collocation=col.reshape(-1, 3),
                   area=area.reshape(-1), centre=centre.reshape(-1, 3), chord_edges=c, span_edges=y)


def ring_areas(lat: Lattice):
    """The rings' own areas and centroids, where the unsteady load -rho dGamma/dt acts.

    The bound circulation up to chord station x, Gamma(x), steps by each panel's vorticity at its
    quarter chord, so on the plate it equals ring (i, j)'s strength between that ring's front and rear
    segments and is 0 ahead of the first ring's front: the integral of Gamma over the plate is the sum of
    the ring strengths times the rings' areas (the last ring ends on the trailing edge, 3/4 of its panel),
    exact for each panel's vorticity lumped at its quarter chord. The panels' areas instead count the last
    rings' strength over a quarter panel more, an error of order 1/M in the unsteady load.

    Returns:
        area: (M N,) m^2, ring (i, j) at row i * N + j (the quadrilateral of its four vertices).
        centre: (M N, 3) m, the mean of its four vertices, wing frame.
    """
    V = lat.vertices
    a, b, c, d = V[:-1, :-1], V[1:, :-1], V[1:, 1:], V[:-1, 1:]

    def cross(p, q):                    # x_w component of p x q: the plate is the plane x_w = 0
        return p[..., 1] * q[..., 2] - p[..., 2] * q[..., 1]
    area = 0.5 * np.abs(cross(a, b) + cross(b, c) + cross(c, d) + cross(d, a))
    return area.reshape(-1), (0.25 * (a + b + c + d)).reshape(-1, 3)


def segment_tables(lat: Lattice):
    """The bound lattice's unique segments.

    Returns:
        start, end: (S, 3) m, segment end points (wing frame); spanwise segments first, row-major
            over (vertex row p = 0..M, column j = 0..N-1), then chordwise over (p = 0..M-1, j = 0..N).
        coef: (S, M N) the segment's strength as a combination of the ring strengths.
    """
    M, N = lat.M, lat.N
    V = lat.vertices
    start, end, coef = [], [], []
    for p in range(M + 1):
        for j in range(N):
            start.append(V[p, j])
            end.append(V[p, j + 1])
            row = np.zeros(M * N)
            if p >= 1:
                row[(p - 1) * N + j] += 1.0
            if p < M:
                row[p * N + j] -= 1.0
            coef.append(row)
    for p in range(M):
        for j in range(N + 1):
            start.append(V[p, j])
            end.append(V[p + 1, j])
            row = np.zeros(M * N)
            if j < N:
                row[p * N + j] += 1.0
            if j >= 1:
                row[p * N + j - 1] -= 1.0
            coef.append(row)
    return np.array(start), np.array(end), np.array(coef)


def segment_velocity(p, a, b, core2):
    """(..., 3) m/s per unit strength: Biot-Savart velocity at points p of the segments a -> b
    (numpy, broadcast), with the regularised (Scully / Vatistas n = 1) core: the denominator
    |r1 x r2|^2 + core2 |r0|^2, core2 the core radius squared (m^2)."""
    r1, r2 = p - a, p - b
    r0 = b - a
    cr = np.cross(r1, r2)
    d = np.sum(cr * cr, -1) + core2 * np.sum(r0 * r0, -1)
    n1, n2 = np.linalg.norm(r1, axis=-1), np.linalg.norm(r2, axis=-1)
    ok = (d > 1e-30) & (n1 > 1e-15) & (n2 > 1e-15)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(ok, np.sum(r0 * (r1 / n1[..., None] - r2 / n2[..., None]), -1) / (4 * np.pi * d), 0.0)
    return cr * k[..., None]


def ring_influence(lat: Lattice, points: np.ndarray, core2: float) -> np.ndarray:
    """(P, 3, M N) m/s per unit ring strength: velocity at ``points`` (P, 3) induced by each ring."""
    V = lat.vertices
    M, N = lat.M, lat.N
    out = np.zeros((points.shape[0], 3, M * N))
    pts = points[:, None, :]
    for i in range(M):
        for j in range(N):
            a, b, c, d = V[i, j], V[i + 1, j], V[i + 1, j + 1], V[i, j + 1]
            v = (segment_velocity(pts, a, b, core2) + segment_velocity(pts, b, c, core2)
                 + segment_velocity(pts, c, d, core2) + segment_velocity(pts, d, a, core2))
            out[:, :, i * N + j] = v[:, 0, :]
    return out
