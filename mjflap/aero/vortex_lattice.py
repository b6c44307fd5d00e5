"""The unsteady vortex-lattice flat plate as an ``AeroModel``: ``vortex-lattice`` and ``vortex-lattice-attached``.

A ring-vortex lattice on the rig's planform (``lattice.py``: M x N panels, quarter-panel rule, rigid in the
wing frame) and a free wake shed from the trailing edge, with the Kutta condition at every physics step
(Katz & Plotkin, Low-Speed Aerodynamics, 2nd ed., Sec. 12.3, 13.8-13.12). The compiled step is
``uvlm_core``; this module builds its buffer, returns it to rest and wraps it.

Kernel: the state of ``base.STATE_FIELDS`` (rad, rad/s, s; API 2: the body's motion included) in, the wing's
wrench out (N, N m about the wing base B, wing frame). Stateful: the buffer holds one wing's wake, in an
inertial frame (the stroke-plane frame at the first step after ``reset()``), flown from rest.
Options (``OPTIONS``, ``EDGE_OPTION``; ``vortex-lattice:M=8,N=16``): the panels M x N and their spacing,
chordwise ``spacing`` and spanwise ``span_spacing`` (``lattice.CHORD_SPACINGS``, ``SPAN_SPACINGS``); the Scully core
``core``, a regularisation set by the wake's filament spacing (Krasny, J. Comput. Phys. 65, 1986), and
``viscous_core`` (off by default): that core growing with the age t of the segment's vorticity as a diffusing
Lamb-Oseen vortex's, r_c^2 = r_0^2 + 4 alpha delta nu t (alpha = ``uvlm_core.LAMB_OSEEN_ALPHA``, delta the option,
an effective-viscosity factor, nu ``nu``; Bhagwat & Leishman, J. Am. Helicopter Soc. 47, 2002); the
wake clock ``wake_step`` and the wake's age ``wake_chords`` (mean chords of travel of the fastest wing
corner); ``blowup_factor``; ``friction``; and, for ``vortex-lattice``, its separated leading edge ``edge``:
- ``no-suction`` (default): the sharp edge holds no suction and gets none back (Polhamus' K_v = 0), so
  the plate carries its pressure jump alone, normal to it on every bound segment (as on revolving
  plates: Dickinson, Lehmann & Sane 1999; Usherwood & Ellington 2002);
- ``polhamus`` (experimental): the leading-edge suction turned normal to the plate (Polhamus, NASA TN
  D-3767, 1966; Nabawy & Crowther, J. R. Soc. Interface 11, 2014).
``vortex-lattice-attached`` keeps the full suction (attached flow). Loads: Kutta-Joukowski on every bound
segment and the unsteady term -rho dGamma/dt A n (A the ring's own area, ``lattice.ring_areas``), plus
Blasius' laminar skin friction on the blade elements (``skin_friction``; ``friction="none"`` leaves it out),
which the lattice does not feel.
Limits: the wake is truncated after ``wake_chords``; a wake point faster than ``blowup_factor`` times the
fastest wing-corner speed, or anything non-finite, is a blow-up (``failure()``, SimulationError). Cost per
physics step ~ (M N)^2 + N (M N + S) for S bound segments, per wake step ~ (K N)^2 for K wake rows.
The choices, their measurements and the commands that reproduce them: docs/background/vortex-lattice.md.
"""
from __future__ import annotations

import math

import numpy as np

from mjflap.errors import InputError, SimulationError, require_range
from mjflap.geometry.wing import AIR_VISCOSITY

from . import uvlm_core as core
from .base import AeroModel, ModelOption
from .lattice import (
    CHORD_SPACINGS,
    SPAN_SPACINGS,
    build_lattice,
    check_sizes,
    ring_areas,
    ring_influence,
    segment_tables,
    segment_velocity,
)
from .uvlm_core import LAMB_OSEEN_ALPHA

NEAR_ROWS = 2
"""Wake rows next to the edges recomputed every physics step (the rest is interpolated between wake steps).
At least 2: the forming row (vertex row 1) moves at every step, so no held ring may use it."""
assert NEAR_ROWS >= 2
DEFAULTS = dict(M=4, N=8, core=0.2, wake_step=0.5, wake_chords=24.0, blowup_factor=20.0, spacing="uniform",
                span_spacing="tip")
"""The default lattice: 4 x 8 panels, spanwise edges fine towards the tip (the one loaded free end of a
flapping wing; the root turns on the stroke axis), the mesh chosen for its convergence at a 10-beat
flight's cost (docs/background/vortex-lattice.md, Mesh and spacing)."""
RANGES = dict(core=(1e-3, 1.0, "mean chords"), wake_step=(0.02, 4.0, "mean chords"),
              wake_chords=(0.5, 200.0, "mean chords"), blowup_factor=(0.01, 1e6, ""), viscous_core=(0.0, 1e5, ""))
VISCOUS_CORE_OFF = 0.0
"""``viscous_core``'s default: every wake segment keeps the core ``core``."""


def check_params(M, N, core, wake_step, wake_chords, blowup_factor, viscous_core=VISCOUS_CORE_OFF):
    check_sizes(M, N)
    for name, v in (("core", core), ("wake_step", wake_step), ("wake_chords", wake_chords),
                    ("blowup_factor", blowup_factor), ("viscous_core", viscous_core)):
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
    ModelOption("viscous_core", float, VISCOUS_CORE_OFF, *RANGES["viscous_core"][:2],
                doc="delta: the wake's cores grow with age, r_c^2 = core^2 + 4 x 1.25643 delta nu t (0: off)"),
    ModelOption("blowup_factor", float, DEFAULTS["blowup_factor"], *RANGES["blowup_factor"][:2],
                doc="a wake velocity above this times the fastest wing speed is a blow-up"),
    ModelOption("friction", str, "laminar", choices=FRICTION,
                doc="Blasius' laminar skin friction per blade element, or none"),
    ModelOption("spacing", str, DEFAULTS["spacing"], choices=CHORD_SPACINGS,
                doc="chordwise panel edges: uniform in chord fraction, or cosine (fine at both edges)"),
    ModelOption("span_spacing", str, DEFAULTS["span_spacing"], choices=SPAN_SPACINGS,
                doc="spanwise panel edges: half-cosine towards the tip, uniform, or cosine (fine at root and tip)"),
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


def build_buffer(strips, M, N, core_c, wake_step, wake_chords, blowup_factor, separation, nu=0.0,
                 spacing="uniform", span_spacing="uniform", core_growth=0.0):
    """The model's flat float64 buffer (header slots ``uvlm_core.I_*``, arrays ``uvlm_core.Views``), reset
    to rest. ``nu`` m^2/s: the kinematic viscosity of the skin friction on the strips' blade elements (0: none);
    ``spacing``, ``span_spacing``: the panel edges (``lattice.build_lattice``); ``core_growth`` m^2/s: the rate
    at which the wake cores' radius^2 grows with the age of their vorticity (``uvlm_core.I_GROW``; 0: fixed)."""
    lat = build_lattice(strips, M, N, spacing, span_spacing)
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
    buf[core.I_GROW] = core_growth
    v = core.views(buf)
    ring_area, ring_centre = ring_areas(lat)     # where -rho dGamma/dt acts (lattice.ring_areas)
    v.col[...], v.area[...], v.cent[...], v.verts[...] = lat.collocation, ring_area, ring_centre, lat.vertices
    v.ainv[...], v.smid[...], v.slen[...], v.scoef[...] = ainv, mid, end - start, coef
    v.bmat[...] = B.reshape(S * 3, MN)
    v.strips[...] = np.array([strips.r, strips.c, strips.dr], float)
    reset_buffer(buf)
    return buf


def reset_buffer(buf):
    """Back to rest: no circulation, no wake, status OK (the constant lattice data are kept)."""
    v = core.views(buf)
    for a in (v.gamma, v.gamma_prev, v.dgamma, v.te, v.te_gamma, v.far, v.far_next, v.work, v.age):
        a[...] = 0.0
    for i in (core.I_DTW, core.I_K, core.I_TPREV, core.I_TSHED, core.I_INIT, core.I_STATUS, core.I_VMAX, core.I_NSTEP,
              core.I_NSHED, core.I_MOVED):
        buf[i] = 0.0
    # the body at the origin of the air's inertial frame, unturned (uvlm_core.vortex_lattice_kernel)
    buf[core.I_BODY:core.I_BODY + 12] = 0.0
    buf[core.I_BODY:core.I_BODY + 9:4] = 1.0


def rebase_wake(buf, t_end: float) -> np.ndarray:
    """A copy of ``buf`` for a flight that starts where this one ends: its wake (points, the far wake's
    velocities, the corners of the wake clock) re-expressed in the frame the body occupies now, so that the
    body starts that flight at the origin unturned, and its clock moved back by ``t_end`` (s, the time the
    next flight's first step would have on this flight's clock), so that clock starts at 0. Restored with
    ``buf[:] = copy``: the flight then carries on this wake (``FreeFlightRig.wake_start``)."""
    out = buf.copy()
    Q = buf[core.I_BODY:core.I_BODY + 9].reshape(3, 3)
    P = buf[core.I_BODY + 9:core.I_BODY + 12]
    v = core.views(out)
    K = int(buf[core.I_K])
    v.te[:K + 1] = (v.te[:K + 1] - P) @ Q
    corners = out[core.I_CORN:core.I_CORN + 12].reshape(4, 3)
    corners[...] = (corners - P) @ Q
    v.far[...] = v.far @ Q
    v.far_next[...] = v.far_next @ Q
    out[core.I_BODY:core.I_BODY + 12] = 0.0
    out[core.I_BODY:core.I_BODY + 9:4] = 1.0
    for i in (core.I_TPREV, core.I_TSHED):
        out[i] -= t_end
    return out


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
        spacing, span_spacing: their edges, chordwise (``"uniform"`` or ``"cosine"``) and spanwise
            (``"tip"``: fine towards the tip, ``"uniform"`` or ``"cosine"``: fine at root and tip);
            ``lattice.build_lattice``.
        core: vortex-core radius, mean chords.
        wake_step: travel of the fastest lattice corner between wake steps, mean chords.
        wake_chords: wake age kept, in the same travel, mean chords.
        blowup_factor: wake speeds above this many times the fastest wing-point speed are a blow-up.
        viscous_core: delta, the effective-viscosity factor of wake cores that grow with the age t of their
            vorticity, r_c^2 = (core cbar)^2 + 4 alpha delta nu t (``core_growth``); 0 (default): fixed cores.
        friction: ``"laminar"`` (Blasius' skin friction per blade element, ``skin_friction``) or ``"none"``.
        nu: m^2/s, kinematic viscosity of that friction (the rig's air, ``AIR_VISCOSITY``).
    """

    stateful = True
    kernel_api = 2
    """It reads the body's motion (aero.base ``FREE_FLIGHT_API``): its wake lives in an inertial frame, the
    stroke-plane frame's at the flight's first step, through which the kernel carries the body
    (``uvlm_core.vortex_lattice_kernel``). One instance holds one wing's wake: a free body flies one per wing."""
    coefficient_names = ("M", "N", "core_chords", "wake_step_chords", "wake_age_chords", "blowup_factor",
                         "friction_nu_m2_s")

    def __init__(self, separation="no-suction", M=DEFAULTS["M"], N=DEFAULTS["N"], core=DEFAULTS["core"],
                 wake_step=DEFAULTS["wake_step"], wake_chords=DEFAULTS["wake_chords"],
                 blowup_factor=DEFAULTS["blowup_factor"], friction="laminar", nu=AIR_VISCOSITY,
                 spacing=DEFAULTS["spacing"], span_spacing=DEFAULTS["span_spacing"],
                 viscous_core=VISCOUS_CORE_OFF):
        if separation not in SEPARATION:
            raise InputError(f"vortex-lattice separation = {separation!r} must be one of {', '.join(SEPARATION)}")
        if friction not in FRICTION:
            raise InputError(f"vortex-lattice friction = {friction!r} must be one of {', '.join(FRICTION)}")
        for name, v, allowed in (("spacing", spacing, CHORD_SPACINGS), ("span_spacing", span_spacing, SPAN_SPACINGS)):
            if v not in allowed:
                raise InputError(f"vortex-lattice {name} = {v!r} must be one of {', '.join(allowed)}")
        self.spacing, self.span_spacing = spacing, span_spacing
        nu = require_range("vortex-lattice nu", nu, 0.0, 1.0, "m^2/s", lo_open=True)
        check_params(M, N, core, wake_step, wake_chords, blowup_factor, viscous_core)
        self.viscous_core = float(viscous_core)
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
        self.notes = (f"Flat ring-vortex lattice M x N = {self.M} x {self.N} (quarter-panel rule) on the planform, "
                      f"{self.spacing} chordwise and {self.span_spacing} spanwise panel edges; "
                      f"free wake leaving the trailing edge (Kutta condition at every step; the forming row halfway "
                      f"along the edge's path, the first row released on the first step); {edge}; Scully cores of "
                      f"{self.core:g} mean chords on every "
                      f"wake segment"
                      + (f", growing with the age t of their vorticity, r_c^2 = r_0^2 + 4 alpha delta nu t "
                         f"(Lamb-Oseen alpha {LAMB_OSEEN_ALPHA}, delta {self.viscous_core:g}, nu {self.nu:g} "
                         f"m^2/s)" if self.viscous_core > 0.0 else "")
                      + f"; a wake step each {self.wake_step:g} mean chords of travel of the fastest wing "
                      f"corner, wake kept {self.wake_chords:g} mean chords; loads by Kutta-Joukowski per bound "
                      f"segment + rho dGamma/dt A (unsteady Bernoulli)"
                      + (f" + Blasius' laminar skin friction on both faces of every blade element (nu = {self.nu:g} "
                         f"m^2/s)" if friction == "laminar" else ", no skin friction")
                      + f"; stateful: flown from rest, reset per "
                      f"flight; blow-up bound {self.blowup_factor:g} x the fastest wing speed. Options: "
                      + ("vortex-lattice-attached:" if separation == "none" else "vortex-lattice:")
                      + ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in DEFAULTS.items())
                      + ",friction=laminar (or friction=none; spacing: " + " or ".join(CHORD_SPACINGS)
                      + ", span_spacing: " + " or ".join(SPAN_SPACINGS) + ")"
                      + ("." if separation == "none" else
                         ", edge=no-suction (or edge=polhamus: experimental)."))
        self._buf = None
        self._key = None

    @property
    def core_growth(self) -> float:
        """m^2/s, d(r_c^2)/dt of the wake's cores: 4 alpha delta nu (``viscous_core`` = delta; 0: off)."""
        return 4.0 * LAMB_OSEEN_ALPHA * self.viscous_core * self.nu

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
                                     self.blowup_factor, self.separation, self.friction_nu, self.spacing,
                                     self.span_spacing, self.core_growth)
            self._key = key
        return self._buf

    def reset(self):
        if self._buf is not None:
            reset_buffer(self._buf)

    def failure(self) -> str | None:
        return None if self._buf is None else buffer_status(self._buf)

    def wake(self) -> dict | None:
        return None if self._buf is None else wake_state(self._buf)

    def rebased(self, t_end: float) -> np.ndarray:
        """(k,) this wing's state for a flight that starts where the last one ended (``rebase_wake``)."""
        if self._buf is None:
            raise ValueError("the vortex lattice has flown nothing yet: there is no wake to carry on")
        return rebase_wake(self._buf, t_end)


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


def steady_lift_slope(strips, M, N, alpha=STEADY_ALPHA, wake_length=2000.0, spacing="uniform",
                      span_spacing="uniform"):
    """Steady attached-flow lift-curve slope (per rad) of the lattice at small ``alpha`` (rad):
    a flat wake of ring vortices from the trailing-edge rings, ``wake_length`` mean chords long
    along the free stream (the classical steady VLM), loads by Kutta-Joukowski on the bound
    segments; panel edges as ``spacing`` and ``span_spacing`` say (``lattice.build_lattice``).
    Wing area = the strips' area (one wing; the span is the strips' length)."""
    lat = build_lattice(strips, M, N, spacing, span_spacing)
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
