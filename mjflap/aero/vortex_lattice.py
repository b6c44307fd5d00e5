"""Unsteady vortex-lattice models of the flat-plate wing, with and without leading-edge separation.

A ring-vortex lattice (``lattice.py``) rigid in the wing frame and a free wake shed from the
trailing edge (Kutta condition); the compiled method is ``uvlm_core``, this module builds its buffer
and wraps it as an ``AeroModel``. The leading edge (``vortex-lattice:edge=...``):
- ``vortex-lattice`` (``separation="no-suction"``): the sharp edge separates, holds no suction and
  gets none back (Polhamus' vortex-lift factor K_v = 0): the plate carries its pressure jump alone,
  normal to it on every bound segment (Katz & Plotkin's pressure-jump load on a flat plate without
  the leading-edge suction; the resultant of revolving plates stays normal to the wing, Dickinson
  et al. 1999, Usherwood & Ellington 2002). On the revolving wing at Re 200 (Robofly's range is
  100-200) its C_L and C_D are within 20 % of Dickinson et al. (1999) for alpha 15-60 deg, with the
  skin friction (below); without it C_D = C_L tan(alpha) falls short of the fit's viscous
  C_D(0) = 0.39 at small angles (README). Dropping the suction on the leading segment alone left the
  share the discrete lattice spreads behind it, which falls with M (doubling M moved C_D -3.2 %);
- ``vortex-lattice-attached`` (``separation="none"``): attached flow, full leading-edge suction;
- ``edge=polhamus`` (experimental): Polhamus' leading-edge-suction analogy (NASA TN D-3767, 1966;
  for flapping and revolving wings, Nabawy & Crowther, J. R. Soc. Interface 11, 2014): the suction
  that Kutta-Joukowski puts on the leading-edge segment acts normal to the plate instead. Its C_L
  on the revolving wing was 25-72 % above Dickinson's with the fourth pass's wake (+64 % at 45 deg
  now).

Choices:
- M = 4 chordwise x N = 8 spanwise panels, uniform, quarter-panel rule, the last ring's rear on the
  trailing edge (the wake leaves from the edge itself);
- vortex cores: Scully (Vatistas n = 1) regularisation, denominator |r1 x r2|^2 + r_c^2 |r0|^2 (a core
  of radius r_c whatever the segment's length: both terms scale with |r0|^2), core radius
  r_c = ``core`` = 0.2 mean chords on every wake segment; the lattice's own influence and the
  wake's edge row (on the lattice's trailing edge) are unregularised (1e-6 segment lengths).
  The radius is set by the wake's filament spacing h (``wake_step`` = 0.5 mean chords between rows,
  about the same spanwise at N = 8), not by the physical core: a vortex sheet cut into filaments is
  unstable at the grid scale (Kelvin-Helmholtz, growth ~ k), and the regularisation damps a
  wavenumber k only for k r_c >~ 1 (Krasny, J. Comput. Phys. 65, 1986); the grid-scale mode has
  k = pi / h, so r_c >~ h / pi = 0.16 mean chords. With 0.05 (k r_c = 0.3) the wake of a short
  stroke (Theta_f = 40 deg) turns chaotic within 3 beats (shed circulation growing from ~0.4 to
  2-6 m^2/s, wake points 1-3 m out) and a filament passing within a core radius of a wake point
  trips the blow-up bound (README); 0.15 showed a late excursion, 0.2 none;
- wake clock: a wake step whenever any lattice corner has moved ``wake_step`` = 0.5 mean chords since
  the last one (about 42 per beat of the nominal flight, one per ~130 physics steps), so the wake
  panels keep their size whatever the speed; at a wake step every free wake point moves with the
  local velocity (bound + wake, explicit Euler over the interval) and a new row is released at the
  edge; until the next wake step it follows the edge at half its motion (``uvlm_core.FORMING_FRACTION``),
  halfway along the edge's path, and at the next wake step it convects for half the interval, the
  mean age of what it carries. The first row is released on the first step. With these and the last
  ring's rear on the edge,
  the impulsive start converges on Wagner's function with M (tests); the revolving wing flies a
  wake step of 0.25 (``revolve.REVOLVE_WAKE_STEP``), which its impulsive start needs;
- Kutta condition at every physics step: the wake ring between the trailing edge and the last shed
  row takes the edge rings' current circulation (its influence, recomputed every step as it
  stretches, joins the solve through a rank-N Woodbury update of the constant inverse); the next
  NEAR_ROWS - 1 = 1 row is recomputed every step too, the rest (the far wake) is evaluated at each
  wake step at the lattice's present position and one interval ahead, and interpolated in time;
- wake age: ``wake_chords`` / ``wake_step`` rows (default 24 chords of travel of the fastest corner,
  about 1.1 beats of the nominal flight); older rows are dropped (truncation). Not converged: twice
  the age moves the nominal flight's C_L, C_D and L/D by -2.0, -4.8 and +3.0 %, four times by +1.6,
  +3.2 and -1.5 % (not monotone: the aperiodic wake's scatter is of that size; README);
- blow-up bound: a wake point faster than ``blowup_factor`` = 20 times the fastest lattice-corner
  speed so far, or anything non-finite, stops the flight (SimulationError, exit 1);
- loads: Kutta-Joukowski on every bound segment with the local relative velocity (kinematic + wake
  + bound; ``vortex-lattice`` keeps its component normal to the plate, so its pressure loads have
  no F_y, F_z or M_x, and only the skin friction below adds F_z and M_x; in
  ``vortex-lattice-attached`` they need not vanish), plus the unsteady term -rho dGamma/dt A n of the
  unsteady Bernoulli pressure jump. dGamma/dt is low-passed with the time the fastest corner
  takes to travel 0.05 mean chords (stability of the explicit added-mass coupling, see uvlm_core;
  it also spreads the jump of a wake step), and is absent on the first step after a reset (the
  impulsive start's added-mass impulse is left out);
- skin friction (``friction="laminar"``, default): Blasius' laminar flat-plate shear on both faces of
  every blade element at its chordwise speed (``skin_friction``), along the chord; the lattice does
  not feel it, so ``friction="none"`` flies the inviscid lattice alone.
Cost per physics step grows with (M N)^2 (solve, loads) and with N (M N + S) for the near rows
(S ~ 2 M N segments); per wake step with (K N)^2, K the wake rows.
"""
from __future__ import annotations

import math

import numpy as np

from mjflap.errors import InputError, SimulationError, require_range
from mjflap.geometry.wing import AIR_VISCOSITY

from . import uvlm_core as core
from .base import AeroModel, ModelOption
from .lattice import build_lattice, check_sizes, ring_influence, segment_tables, segment_velocity

NEAR_ROWS = 2
"""Wake rows next to the edges recomputed every physics step (the rest is interpolated between wake steps).
At least 2: the forming row (vertex row 1) moves at every step, so no held ring may use it."""
assert NEAR_ROWS >= 2
DEFAULTS = dict(M=4, N=8, core=0.2, wake_step=0.5, wake_chords=24.0, blowup_factor=20.0)
RANGES = dict(core=(1e-3, 1.0, "mean chords"), wake_step=(0.02, 4.0, "mean chords"),
              wake_chords=(0.5, 200.0, "mean chords"), blowup_factor=(0.01, 1e6, ""))


def check_params(M, N, core, wake_step, wake_chords, blowup_factor):
    check_sizes(M, N)
    for name, v in (("core", core), ("wake_step", wake_step), ("wake_chords", wake_chords),
                    ("blowup_factor", blowup_factor)):
        lo, hi, unit = RANGES[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            raise InputError(f"vortex-lattice {name} = {v!r} is outside the allowed range "
                             f"[{lo:g}, {hi:g}] {unit}".rstrip())
    if wake_chords / wake_step > 5000:
        raise InputError(f"vortex-lattice wake_chords / wake_step = {wake_chords / wake_step:.0f} rows is outside "
                         f"the allowed range [1, 5000]")


SEPARATION = {"none": core.EDGE_ATTACHED, "polhamus": core.EDGE_POLHAMUS, "no-suction": core.EDGE_NO_SUCTION}
"""Leading-edge treatment: attached flow, Polhamus' analogy (experimental), no suction and none given back."""


FRICTION = ("laminar", "none")
"""Viscous shear on the plate: Blasius' laminar skin friction per blade element (``skin_friction``), or none
(the inviscid lattice alone)."""


OPTIONS = (
    ModelOption("M", int, DEFAULTS["M"], 1, 50, doc="chordwise panels (M x N at most lattice.MAX_PANELS)"),
    ModelOption("N", int, DEFAULTS["N"], 1, 200, doc="spanwise panels"),
    ModelOption("core", float, DEFAULTS["core"], *RANGES["core"][:2], unit="mean chords",
                doc="Scully core radius of every wake segment"),
    ModelOption("wake_step", float, DEFAULTS["wake_step"], *RANGES["wake_step"][:2], unit="mean chords",
                doc="travel of the fastest wing corner per wake step"),
    ModelOption("wake_chords", float, DEFAULTS["wake_chords"], *RANGES["wake_chords"][:2], unit="mean chords",
                doc="length of wake kept (at most 5000 rows of wake_step)"),
    ModelOption("blowup_factor", float, DEFAULTS["blowup_factor"], *RANGES["blowup_factor"][:2],
                doc="a wake velocity above this times the fastest wing speed is a blow-up"),
    ModelOption("friction", str, "laminar", choices=FRICTION,
                doc="Blasius' laminar skin friction per blade element, or none"),
)
"""The options of both vortex-lattice specs (``vortex-lattice:M=8,N=16``)."""

EDGE_OPTION = ModelOption("edge", str, "no-suction", choices=("no-suction", "polhamus"),
                          doc="the separated leading edge of vortex-lattice (polhamus: experimental)")
"""``vortex-lattice``'s own option: how its leading edge separates."""


def buffer_length(M: int, N: int, S: int, Kmax: int, nstrips: int) -> int:
    """Floats in the buffer of an M x N lattice of S bound segments, a wake of Kmax rows and ``nstrips``
    blade elements (header and ``uvlm_core.Views``)."""
    return core.H + sum(math.prod(shape) for shape in core.shapes(M, N, S, Kmax, nstrips))


BUILD_PEAK = 3.0
"""The peak memory of building a buffer, in buffers: the influence matrices are assembled (with
numpy temporaries of their size) before they are copied in."""


def build_buffer(strips, M, N, core_c, wake_step, wake_chords, blowup_factor, separation, nu=0.0):
    """The model's flat float64 buffer (header slots ``uvlm_core.I_*``, arrays ``uvlm_core.Views``), reset
    to rest. ``nu`` m^2/s: the kinematic viscosity of the skin friction on the strips' blade elements (0: none)."""
    lat = build_lattice(strips, M, N)
    cbar = float(strips.mean_chord)
    MN = M * N
    start, end, coef = segment_tables(lat)
    S = start.shape[0]
    Kmax = max(1, int(round(wake_chords / wake_step)))
    A = ring_influence(lat, lat.collocation, 0.0)[:, 0, :]
    ainv = np.linalg.inv(A)
    mid = 0.5 * (start + end)
    B = ring_influence(lat, mid, 0.0)              # (S, 3, MN)
    buf = np.zeros(buffer_length(M, N, S, Kmax, len(strips.r)))
    buf[core.I_M], buf[core.I_N], buf[core.I_KMAX], buf[core.I_S] = M, N, Kmax, S
    buf[core.I_NSTRIP] = len(strips.r)
    buf[core.I_EDGE] = SEPARATION[separation]
    buf[core.I_CORE2] = (core_c * cbar) ** 2
    buf[core.I_DS] = wake_step * cbar
    buf[core.I_VFAC] = blowup_factor
    buf[core.I_NEAR] = NEAR_ROWS
    buf[core.I_CBAR] = cbar
    buf[core.I_NU] = nu
    v = core.views(buf)
    v.col[...], v.area[...], v.cent[...], v.verts[...] = lat.collocation, lat.area, lat.centre, lat.vertices
    v.ainv[...], v.smid[...], v.slen[...], v.scoef[...] = ainv, mid, end - start, coef
    v.bmat[...] = B.reshape(S * 3, MN)
    v.strips[...] = np.array([strips.r, strips.c, strips.dr], float)
    return buf


def reset_buffer(buf):
    """Back to rest: no circulation, no wake, status OK (the constant lattice data are kept)."""
    v = core.views(buf)
    for a in (v.gamma, v.gamma_prev, v.dgamma, v.te, v.te_gamma, v.far, v.far_next, v.work):
        a[...] = 0.0
    for i in (core.I_DTW, core.I_K, core.I_TPREV, core.I_TSHED, core.I_INIT, core.I_STATUS, core.I_VMAX, core.I_NSTEP,
              core.I_NSHED):
        buf[i] = 0.0


def buffer_status(buf) -> str | None:
    """None while the wake is sound, else the one-line reason it blew up."""
    s = int(buf[core.I_STATUS])
    if s == core.STATUS_OK:
        return None
    if s == core.STATUS_NONFINITE:
        return "the vortex-lattice wake blew up: a non-finite velocity or load"
    bound = buf[core.I_VFAC] * max(buf[core.I_VMAX], 1e-3)
    return (f"the vortex-lattice wake blew up: an induced velocity above the bound of {bound:.3g} m/s "
            f"({buf[core.I_VFAC]:g} x the fastest wing-point speed)")


def wake_state(buf) -> dict:
    """Copies of the wake: ``te`` (K+1, N+1, 3) m inertial points of the trailing-edge wake (row 0 on
    the edge), ``te_gamma`` (K, N) m^2/s its ring strengths, ``gamma`` (M, N) bound ring strengths,
    ``sheds`` wake steps and ``steps`` physics steps since the reset."""
    v = core.views(buf)
    K, M, N = int(buf[core.I_K]), int(buf[core.I_M]), int(buf[core.I_N])
    return {"te": v.te[:K + 1].copy(), "te_gamma": v.te_gamma[:K].copy(), "gamma": v.gamma.reshape(M, N).copy(),
            "sheds": int(buf[core.I_NSHED]), "steps": int(buf[core.I_NSTEP])}


class VortexLatticeModel(AeroModel):
    """Unsteady vortex-lattice flat plate (see the module docstring).

    Args:
        separation: the leading edge: ``"no-suction"`` (``vortex-lattice``: the separated sharp
            edge holds no suction; the plate carries its pressure jump alone, normal to it),
            ``"none"`` (``vortex-lattice-attached``: attached flow, with leading-edge suction)
            or ``"polhamus"`` (experimental, ``edge=polhamus``: Polhamus' analogy turns the
            leading-edge suction into normal force).
        M, N: chordwise and spanwise panels.
        core: vortex-core radius, mean chords.
        wake_step: travel of the fastest lattice corner between wake steps, mean chords.
        wake_chords: wake age kept, in the same travel, mean chords.
        blowup_factor: wake speeds above this many times the fastest wing-point speed are a blow-up.
        friction: ``"laminar"`` (Blasius' skin friction per blade element, ``skin_friction``) or ``"none"``.
        nu: m^2/s, kinematic viscosity of that friction (the rig's air, ``AIR_VISCOSITY``).
    """

    stateful = True
    coefficient_names = ("M", "N", "core_chords", "wake_step_chords", "wake_age_chords", "blowup_factor",
                         "friction_nu_m2_s")

    def __init__(self, separation="no-suction", M=DEFAULTS["M"], N=DEFAULTS["N"], core=DEFAULTS["core"],
                 wake_step=DEFAULTS["wake_step"], wake_chords=DEFAULTS["wake_chords"],
                 blowup_factor=DEFAULTS["blowup_factor"], friction="laminar", nu=AIR_VISCOSITY):
        if separation not in SEPARATION:
            raise InputError(f"vortex-lattice separation = {separation!r} must be one of {', '.join(SEPARATION)}")
        if friction not in FRICTION:
            raise InputError(f"vortex-lattice friction = {friction!r} must be one of {', '.join(FRICTION)}")
        nu = require_range("vortex-lattice nu", nu, 0.0, 1.0, "m^2/s", lo_open=True)
        check_params(M, N, core, wake_step, wake_chords, blowup_factor)
        self.friction, self.nu = friction, nu
        self.separation = separation
        self.M, self.N = int(M), int(N)
        self.core, self.wake_step, self.wake_chords = float(core), float(wake_step), float(wake_chords)
        self.blowup_factor = float(blowup_factor)
        self.name = {"no-suction": "vortex-lattice", "none": "vortex-lattice-attached",
                     "polhamus": "vortex-lattice-polhamus"}[separation]
        uvlm = "unsteady vortex-lattice method (Katz & Plotkin, Low-Speed Aerodynamics, 2nd ed., Sec. 12.3, 13.8-13.12)"
        self.source = uvlm + {
            "polhamus": "; leading-edge separation by the leading-edge-suction analogy of Polhamus "
                        "(NASA TN D-3767, 1966), as applied to flapping and revolving wings by Nabawy & Crowther "
                        "(J. R. Soc. Interface 11, 2014) (experimental)",
            "none": "; attached flow",
            "no-suction": "; leading-edge separation at the sharp edge: no suction, none given back "
                          "(Polhamus' K_v = 0), pressure-jump loads normal to the plate (Katz & Plotkin Sec. 13.8); "
                          "the resultant normal to the wing as on revolving plates (Dickinson, Lehmann & Sane, "
                          "Science 284, 1999; Usherwood & Ellington, J. Exp. Biol. 205, 2002)"}[separation] + (
            "; laminar skin friction per blade element (Blasius, Z. Math. Phys. 56, 1908)"
            if friction == "laminar" else "")
        edge = {"polhamus": "leading-edge suction turned into normal force (Polhamus, experimental)",
                "none": "attached leading edge (full suction)",
                "no-suction": "separated sharp leading edge: no suction, the plate carries its pressure "
                              "jump alone, normal to it"}[separation]
        self.notes = (f"Flat ring-vortex lattice M x N = {self.M} x {self.N} (quarter-panel rule) on the planform; "
                      f"free wake leaving the trailing edge (Kutta condition at every step; the forming row halfway "
                      f"along the edge's path, the first row released on the first step); {edge}; Scully cores of "
                      f"{self.core:g} mean chords on every "
                      f"wake segment; a wake step each {self.wake_step:g} mean chords of travel of the fastest wing "
                      f"corner, wake kept {self.wake_chords:g} mean chords; loads by Kutta-Joukowski per bound "
                      f"segment + rho dGamma/dt A (unsteady Bernoulli)"
                      + (f" + Blasius' laminar skin friction on both faces of every blade element (nu = {self.nu:g} "
                         f"m^2/s)" if friction == "laminar" else ", no skin friction")
                      + f"; stateful: flown from rest, reset per "
                      f"flight; blow-up bound {self.blowup_factor:g} x the fastest wing speed. Options: "
                      + ("vortex-lattice-attached:M=4,N=8,core=0.2,wake_step=0.5,wake_chords=24,blowup_factor=20,"
                         "friction=laminar (or friction=none)."
                         if separation == "none" else
                         "vortex-lattice:M=4,N=8,core=0.2,wake_step=0.5,wake_chords=24,blowup_factor=20,"
                         "friction=laminar (or friction=none), edge=no-suction (or edge=polhamus: experimental)."))
        self._buf = None
        self._key = None

    @property
    def friction_nu(self) -> float:
        """m^2/s, the skin friction's viscosity: ``nu``, or 0 without friction."""
        return self.nu if self.friction == "laminar" else 0.0

    def coefficients(self):
        return np.array([self.M, self.N, self.core, self.wake_step, self.wake_chords, self.blowup_factor,
                         self.friction_nu], float)

    @staticmethod
    def kernel():
        return core.vortex_lattice_kernel

    def state_bytes(self, strips) -> float:
        """B, the peak memory of this model's buffer for ``strips`` (building it included)."""
        M, N = self.M, self.N
        segments = (M + 1) * N + M * (N + 1)
        kmax = max(1, int(round(self.wake_chords / self.wake_step)))
        return 8.0 * buffer_length(M, N, segments, kmax, len(strips.r)) * BUILD_PEAK

    def kernel_data(self, strips):
        """The model's mutable buffer for these strips (built once, kept across calls so the wake
        carries on; ``reset()`` returns it to rest)."""
        key = (np.asarray(strips.r).tobytes(), np.asarray(strips.c).tobytes(), np.asarray(strips.dr).tobytes())
        if self._buf is None or key != self._key:
            self._buf = build_buffer(strips, self.M, self.N, self.core, self.wake_step, self.wake_chords,
                                     self.blowup_factor, self.separation, self.friction_nu)
            self._key = key
        return self._buf

    def reset(self):
        if self._buf is not None:
            reset_buffer(self._buf)

    def failure(self) -> str | None:
        return None if self._buf is None else buffer_status(self._buf)

    def wake(self) -> dict | None:
        return None if self._buf is None else wake_state(self._buf)


def fly_rigid(buf, R, X0, V0, om, t, rho):
    """Fly the buffer's lattice along a prescribed rigid motion from rest: R (n, 3, 3), X0 (n, 3) m,
    V0 (n, 3) m/s and om (n, 3) rad/s (wing frame), t (n,) s -> (n, 6) wrench about the origin,
    wing frame. Raises SimulationError on a blow-up."""
    reset_buffer(buf)
    out = _fly(buf, np.ascontiguousarray(R, float), np.ascontiguousarray(X0, float),
               np.ascontiguousarray(V0, float), np.ascontiguousarray(om, float), np.ascontiguousarray(t, float),
               float(rho))
    msg = buffer_status(buf)
    if msg is not None:
        raise SimulationError(msg)
    return out


def _fly_impl(buf, R, X0, V0, om, t, rho):
    out = np.zeros((t.shape[0], 6))
    for k in range(t.shape[0]):
        core.step(buf, R[k], X0[k], V0[k], om[k], t[k], rho, out[k])
    return out


_fly = core.numba.njit(cache=True)(_fly_impl)


STEADY_ALPHA = math.radians(2.0)
"""rad, the small angle of attack of ``steady_lift_slope``."""


def steady_lift_slope(strips, M, N, alpha=STEADY_ALPHA, wake_length=2000.0):
    """Steady attached-flow lift-curve slope (per rad) of the lattice at small ``alpha`` (rad):
    a flat wake of ring vortices from the trailing-edge rings, ``wake_length`` mean chords long
    along the free stream (the classical steady VLM), loads by Kutta-Joukowski on the bound
    segments. Wing area = the strips' area (one wing; the span is the strips' length)."""
    lat = build_lattice(strips, M, N)
    cbar = strips.mean_chord
    # free stream relative to the wing: along the chord (from leading to trailing edge, -z_w)
    # and through the plate along +x_w at angle alpha
    U = np.array([math.sin(alpha), 0.0, -math.cos(alpha)])
    A = ring_influence(lat, lat.collocation, 0.0)[:, 0, :]
    te = lat.vertices[M]
    far = te + wake_length * cbar * U / np.linalg.norm(U)
    wcol = np.zeros((M * N, N))
    for j in range(N):
        a, b, c, d = te[j], far[j], far[j + 1], te[j + 1]
        v = sum(segment_velocity(lat.collocation, p, q, 0.0) for p, q in ((a, b), (b, c), (c, d), (d, a)))
        wcol[:, j] = v[:, 0]
    # the wake rings carry the trailing-edge ring strengths
    A2 = A.copy()
    A2[:, (M - 1) * N:] += wcol
    g = np.linalg.solve(A2, -U[0] * np.ones(M * N))
    start, end, coef = segment_tables(lat)
    s = coef @ g
    s[M * N:M * N + N] -= g[(M - 1) * N:]          # the wake rings' leading segments on the trailing edge
    mid = 0.5 * (start + end)
    vel = U + np.einsum("pim,m->pi", ring_influence(lat, mid, 0.0), g)
    for j in range(N):
        a, b, c, d = te[j], far[j], far[j + 1], te[j + 1]
        for p, q in ((a, b), (b, c), (c, d), (d, a)):
            vel += g[(M - 1) * N + j] * segment_velocity(mid, p, q, 0.0)
    F = 1.2 * np.sum(s[:, None] * np.cross(vel, end - start), axis=0)
    lift_dir = np.array([math.cos(alpha), 0.0, math.sin(alpha)])   # normal to U in the x-z plane
    CL = float(F @ lift_dir) / (0.5 * 1.2 * 1.0 * strips.area)
    return CL / alpha
