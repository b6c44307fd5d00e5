"""The unsteady vortex-lattice models against analytic and published cases (none fitted).

Sources and tolerances:
- steady rectangular flat plate, lift-curve slope vs Helmbold-Diederich a = 2 pi A / (2 + sqrt(A^2 + 4))
  (exact for no planform): within 5 %; this lattice (M x N = 8 x 32, uniform) gives -5.0 % (AR 4) and
  -4.8 % (AR 8), converged in M (16 x 32 changes it by < 0.02 %);
- impulsive start of a plate at 2 deg, attached flow, vs Wagner's function, R. T. Jones' approximation
  phi(s) = 1 - 0.165 exp(-0.0455 s) - 0.335 exp(-0.3 s): within 5 % for s = 2-20 semichords at AR 1000 with
  the chord resolved (M = 32; measured -0.7 to +4.1 %), C_L(inf) the lattice's steady value. It converges
  in M (+10.3, +6.0, +5.5, +3.9 % at s = 2 for M = 4, 8, 16, 32), like the classical discrete-vortex method
  (``_discrete_vortex_2d``, Katz & Plotkin Sec. 13.7-13.8: +8.5, +5.4, +3.7, +2.7 %). What made it converge
  (measured, 2D and compiled): the wake leaves from the trailing edge itself, a row is released at the
  first step, and the row forming since the last wake step lies halfway along the edge's path, where the
  vorticity it carries was shed (``uvlm_core.FORMING_FRACTION``). Held where it was released, a quarter
  panel behind the edge, the lattice was +21 % at s = 2 on the AR 100, M = 4 plate (now +13 % there) and
  still +11 % at M = 16 (AR 100, N = 10, against 2 pi alpha). At the flight's
  M = 4 the compiled lattice matches an independent 2D version of its scheme (``_ring_scheme_2d``) within
  3 % for s = 1-20;
- harmonic plunge at k = 0.25 on the quasi-2D plate vs Theodorsen (NACA Report 496): the lattice converges on
  it as its regularised sheet is refined, to within 3 % (amplitude) and 3 deg (phase) of the classical
  discrete-vortex method at the same M, whose own error (+4.6 % at M = 4) is the lumped-vortex chord's
  (test_harmonic_plunge_*; the finite wings and PteraSoftware: docs/validation-uvlm.md, Third reference);
- Dickinson, Lehmann & Sane (1999) revolving-wing fits: see test_revolve_*.
"""
import json
import math

import numpy as np
import pytest

from mjflap.aero import get_model
from mjflap.aero import uvlm_core as core
from mjflap.aero.vortex_lattice import VortexLatticeModel, build_buffer, fly_rigid, steady_lift_slope, wake_state
from mjflap.cli import main
from mjflap.errors import InputError, SimulationError
from mjflap.geometry.wing import Strips, load_planform
from mjflap.lab.revolve import RE, ROBOFLY_RE, dickinson_1999, revolve


def _rect(aspect, n=40):
    b = float(aspect)
    return Strips(r=(np.arange(n) + 0.5) * b / n, c=np.ones(n), dr=np.full(n, b / n))


@pytest.mark.parametrize("aspect", [4, 8])
def test_steady_lift_slope_within_5_percent_of_helmbold(aspect):
    hd = 2 * math.pi * aspect / (2 + math.sqrt(aspect**2 + 4))
    a = steady_lift_slope(_rect(aspect), 8, 32)
    assert a == pytest.approx(hd, rel=0.05)
    assert a < hd          # lattice values for rectangular plates sit below the formula


@pytest.mark.parametrize("spacing, span_spacing", [("cosine", "cosine"), ("uniform", "tip"), ("uniform", "uniform")])
def test_spaced_lattice_tiles_the_planform_by_the_quarter_panel_rule(spacing, span_spacing):
    """Every spacing tiles the planform (panel areas sum to its area; edges from the root to the tip, the
    leading to the trailing edge), keeps the quarter-panel rule per panel (ring fronts a quarter, collocation
    three quarters of each panel's chord; the last ring's rear on the trailing edge) and puts each spanwise
    collocation station inside its panel (at the mid-angle of a cosine map: nearer the free end)."""
    from mjflap.aero.lattice import build_lattice, chord_fractions, span_fractions
    st = Strips(r=np.array([0.25, 0.75]), c=np.array([1.0, 0.5]), dr=np.array([0.5, 0.5]))   # tapered, R = 1
    M, N = 5, 7
    lat = build_lattice(st, M, N, spacing, span_spacing)
    assert lat.area.sum() == pytest.approx(0.5 * (lat.chord_edges[0] + lat.chord_edges[-1]), rel=1e-12)
    np.testing.assert_allclose(lat.span_edges, span_fractions(N, span_spacing), rtol=0, atol=1e-15)
    xi = chord_fractions(M, spacing)
    assert xi[0] == 0.0 and xi[-1] == 1.0 and np.all(np.diff(xi) > 0)
    frac = -lat.vertices[:, :, 2] / lat.chord_edges[None, :]
    np.testing.assert_allclose(frac, np.r_[xi[:-1] + 0.25 * np.diff(xi), 1.0][:, None] + 0 * frac, atol=1e-12)
    col = lat.collocation.reshape(M, N, 3)
    y = col[0, :, 1]
    assert np.all((lat.span_edges[:-1] < y) & (y < lat.span_edges[1:]))
    w = (y - lat.span_edges[:-1]) / np.diff(lat.span_edges)
    c_here = (1 - w) * lat.chord_edges[:-1] + w * lat.chord_edges[1:]
    np.testing.assert_allclose(-col[:, :, 2] / c_here[None, :],
                               np.repeat((xi[:-1] + 0.75 * np.diff(xi))[:, None], N, 1), atol=1e-12)
    if span_spacing == "uniform":
        np.testing.assert_allclose(w, 0.5, atol=1e-12)
    else:
        assert w[-1] > 0.5                      # the tip panel's station lies nearer the tip


def test_cosine_span_spacing_converges_the_steady_lattice_in_n():
    """The steady AR 4 plate with cosine spanwise edges (collocation at the panels' mid-angles) is converged
    in N from N = 8: N = 8, 16 and 32 agree within 0.2 %, where uniform edges move it by more than 1.5 % a
    doubling still at N = 16 (docs/background/vortex-lattice.md, Mesh and spacing)."""
    cos = [steady_lift_slope(_rect(4), 4, n, span_spacing="cosine") for n in (8, 16, 32)]
    np.testing.assert_allclose(cos, cos[-1], rtol=0.002)
    uni = [steady_lift_slope(_rect(4), 4, n) for n in (16, 32)]
    assert uni[0] / uni[1] - 1 > 0.015


def _translate(strips, M, N, alpha, wake_step, s_max, steps_per_wake=8.3, core_c=0.05):
    buf = build_buffer(strips, M, N, core_c, wake_step, 200.0, 20.0, "none")
    dt = wake_step / steps_per_wake
    t = np.arange(int(s_max / 2 / dt) + 1) * dt
    n = t.size
    V0 = np.array([-math.sin(alpha), 0.0, math.cos(alpha)])     # leading edge first, chord 1 m, 1 m/s
    w = fly_rigid(buf, np.repeat(np.eye(3)[None], n, 0), t[:, None] * V0, np.repeat(V0[None], n, 0),
                  np.zeros((n, 3)), t, 1.2)
    lift = w[:, :3] @ np.array([math.cos(alpha), 0.0, math.sin(alpha)]) / (0.5 * 1.2 * strips.area)
    return 2 * t, lift, buf


def _wagner(s):
    """R. T. Jones' approximation of Wagner's function, s in semichords."""
    return 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def _induced_2d(x_vortex, gamma, x):
    """Normal velocity at points x on the chord line of 2D point vortices (lift-positive gamma) at x_vortex."""
    return -np.sum(gamma[None, :] / (2 * np.pi * (x[:, None] - x_vortex[None, :])), axis=1)


def _discrete_vortex_2d(M, dt, s_max, angle=None):
    """Plain 2D reference: Katz & Plotkin's discrete-vortex sudden start of a flat plate (Sec. 13.7-13.8),
    linearised (planar wake convected with the free stream). Chord 1, U 1, alpha 1 rad (linear), M lumped
    vortices on the panels' quarter chords, collocation at three quarters, one wake vortex shed per step at
    0.25 U dt behind the trailing edge, Kelvin's theorem closing the system; lift = rho U Gamma plus the
    unsteady rho sum dx d/dt Gamma(x). ``angle(t)``: the effective angle (rad, uniform over the chord, e.g.
    -dh/dt / U of a plunge) at t = step x dt instead of 1 rad. Returns s (semichords) and C_L / (2 pi)
    (C_L / (2 pi alpha) at the fixed 1 rad)."""
    dx = 1.0 / M
    xb, xc = (np.arange(M) + 0.25) * dx, (np.arange(M) + 0.75) * dx
    A = -1.0 / (2 * np.pi * (xc[:, None] - xb[None, :]))
    n = int(round(s_max / 2 / dt))
    xw, gw = np.zeros(n), np.zeros(n)
    cum_prev, out = None, np.zeros(n)
    for k in range(n):
        xw[:k] += dt
        xw[k] = 1.0 + 0.25 * dt
        Am = np.zeros((M + 1, M + 1))
        Am[:M, :M] = A
        Am[:M, M] = -1.0 / (2 * np.pi * (xc - xw[k]))
        Am[M, :] = 1.0
        a = 1.0 if angle is None else angle((k + 1) * dt)
        rhs = np.r_[-a * np.ones(M) - _induced_2d(xw[:k], gw[:k], xc), -gw[:k].sum()]
        sol = np.linalg.solve(Am, rhs)
        gw[k] = sol[M]
        cum = np.cumsum(sol[:M])
        unsteady = 0.0 if cum_prev is None else np.sum(cum - cum_prev) * dx / dt
        cum_prev = cum
        out[k] = (sol[:M].sum() + unsteady) / np.pi
    return 2 * dt * np.arange(1, n + 1), out


def _ring_scheme_2d(M, wake_step, dt, s_max):
    """The lattice's own discretisation in 2D, linearised, written independently of uvlm_core: ring
    strengths G (front on the panel's quarter chord, the last ring's rear on the trailing edge), a row
    released at the trailing edge at t = 0 and at every wake step (the wake at rest in the air), the row
    released last lying halfway between its release point and the edge (FORMING_FRACTION), the ring
    between it and the edge taking the trailing-edge ring's strength at every step (Kutta), loads
    rho U G_{M-1} + rho sum dG/dt l over the rings' own chords l (dx, the last one 3/4 dx: the integral of
    the bound circulation over the chord, ``lattice.ring_areas``), dG/dt low-passed as in the model (time constant
    UNSTEADY_TAU_CHORDS of travel, none on the first step). Returns s (semichords) and C_L / (2 pi alpha)."""
    dx = 1.0 / M
    xv, xc = np.minimum((np.arange(M + 1) + 0.25) * dx, 1.0), (np.arange(M) + 0.75) * dx
    A = np.stack([_induced_2d(xv[m:m + 2], np.array([1.0, -1.0]), xc) for m in range(M)], axis=1)
    f = core.FORMING_FRACTION
    n = int(s_max / 2 / dt) + 1
    shed, gw, t_shed, G_prev, out = [0.0], [0.0], 0.0, None, np.zeros(n)
    a_f, gd = dt / (core.UNSTEADY_TAU_CHORDS + dt), np.zeros(M)
    for k in range(n):
        t = k * dt
        if t - t_shed >= wake_step - 1e-12:
            shed.insert(0, t)
            gw.insert(0, gw[0])
            t_shed = t
        ts = np.array(shed)
        # distance behind the edge: the forming row (1 - f) of the travel since its release, each
        # released row (1 - f) of its own interval plus the travel since that interval ended
        rows = xv[M] + (1 - f) * (t - ts)
        rows[1:] = xv[M] + (1 - f) * (ts[:-1] - ts[1:]) + (t - ts[:-1])
        Am, rhs = A.copy(), -np.ones(M)
        Am[:, M - 1] += _induced_2d(np.array([xv[M], rows[0]]), np.array([1.0, -1.0]), xc)
        for j in range(1, len(shed)):
            rhs -= _induced_2d(rows[j - 1:j + 1], np.array([gw[j], -gw[j]]), xc)
        G = np.linalg.solve(Am, rhs)
        gw[0] = G[M - 1]
        if G_prev is not None:
            gd += a_f * ((G - G_prev) / dt - gd)
        G_prev = G
        out[k] = (G[M - 1] + np.sum(gd * np.diff(xv))) / np.pi
    return 2 * dt * np.arange(n), out


def test_plain_2d_discrete_vortex_reference_follows_wagner():
    """The classical discrete-vortex method converges on Wagner's function: at M = 32 it is within 5 % for
    s = 2-20 (+2.8 % at s = 2 at this dt = 0.02, < 1 % from s = 6), so the tolerance is reachable by a
    lumped-vortex method once the chord is resolved; at M = 4 it is +8.5 % at s = 2 (the lattice's M = 4
    shares that part)."""
    s, cl = _discrete_vortex_2d(32, 0.02, 21.0)
    m = (s >= 2.0) & (s <= 20.0)
    np.testing.assert_allclose(cl[m], _wagner(s[m]), rtol=0.05)
    s4, cl4 = _discrete_vortex_2d(4, 0.02, 3.0)
    k = int(np.argmin(np.abs(s4 - 2.0)))
    assert cl4[k] / _wagner(s4[k]) - 1 == pytest.approx(0.085, abs=0.02)


@pytest.mark.slow
def test_impulsive_start_follows_wagner_from_s_2():
    """The issue's case: C_L(s) / C_L(inf) within 5 % of Wagner's function for s = 2-20 semichords, at
    small alpha (2 deg), attached flow, on a plate of AR 1000 with the chord resolved: M x N = 32 x 4, one
    panel per wake step (1/32 chord), core 0.01 chords (the README's rule r_c >~ h / pi for a filament
    spacing h = 1/32). Measured -0.7 to +4.1 % (+3.9 % at s = 2). C_L(inf) is the lattice's steady value.
    Converged in M, not tuned: at one panel per wake step the error at s = 2 is +10.3, +6.0, +5.5, +3.9 %
    at M = 4, 8, 16, 32 (the classical discrete-vortex method: +8.5, +5.4, +3.7, +2.7 %; the lattice's
    figures measured before its unsteady load moved to the rings' areas). AR 1000 rather
    than 100: early on the plate is 2D (its tips are far away) while C_L(inf) is the finite wing's, 0.972 x
    2 pi alpha at AR 100 against 0.998 here, which would put 2.9 % of finite span into the comparison."""
    alpha = math.radians(2.0)
    st = _rect(1000)
    s, CL, _ = _translate(st, 32, 4, alpha, 1 / 32, 20.5, core_c=0.01)
    CL_inf = steady_lift_slope(st, 32, 4, alpha=alpha) * alpha
    m = (s >= 2.0) & (s <= 20.0)
    np.testing.assert_allclose(CL[m] / CL_inf, _wagner(s[m]), rtol=0.05)


@pytest.mark.slow
def test_impulsive_start_at_the_flight_lattice_is_the_2d_ring_scheme():
    """At the flight's M = 4 (AR 100, N = 40, a quarter chord per wake step) the compiled lattice is the
    independent 2D version of its scheme (``_ring_scheme_2d``) within 3 % for s = 1-20: the early lift is
    quasi-2D and the scheme's. Both overshoot Wagner early at this coarse chord (measured at s = 2: the
    compiled lattice +11.1 % against its C_L(inf), the 2D scheme +8.4 % against 2 pi alpha; the classical
    method is +8.5 % at M = 4, above; before this scheme the lattice was +21 %) and meet it within 5 % from
    s = 6 on (AR 100's C_L(inf) = 0.972 x 2 pi alpha puts +2.9 % of finite span into the ratio)."""
    alpha = math.radians(2.0)
    st = _rect(100)
    s, CL, _ = _translate(st, 4, 40, alpha, 0.25, 21.0)
    CL_inf = steady_lift_slope(st, 4, 40, alpha=alpha) * alpha
    s2, cl2 = _ring_scheme_2d(4, 0.25, 0.25 / 8.3, 21.0)
    np.testing.assert_allclose(s2, s, rtol=0, atol=1e-12)
    m = (s >= 1.0) & (s <= 20.0)
    np.testing.assert_allclose(CL[m] / (2 * math.pi * alpha), cl2[m], rtol=0.03)
    late = (s >= 6.0) & (s <= 20.0)
    np.testing.assert_allclose(CL[late] / CL_inf, _wagner(s[late]), rtol=0.05)
    k = int(np.argmin(np.abs(s - 2.0)))
    print(f"M = 4 at s = 2: compiled {CL[k] / CL_inf / _wagner(s[k]) - 1:+.3f}, "
          f"2D scheme {cl2[k] / _wagner(s[k]) - 1:+.3f} against Wagner")


THEODORSEN_K = 0.25
"""Reduced frequency omega c / (2 U) of the harmonic-plunge tests (wavelength of the wake 4 pi chords)."""


def _theodorsen(k):
    """Theodorsen's circulation function C(k) = H1(k) / (H1(k) + i H0(k)), Hankel functions of the second kind
    (NACA Report 496, 1935)."""
    from scipy.special import hankel2
    return hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))


def _first_harmonic(t, y, omega, t0, t1):
    """Complex Y of y ~ mean + Re(Y exp(i omega t)) over [t0, t1) (least squares on 1, cos, sin)."""
    sel = (t >= t0 - 1e-12) & (t < t1 - 1e-12)
    X = np.stack([np.ones(sel.sum()), np.cos(omega * t[sel]), np.sin(omega * t[sel])], axis=1)
    _, b, c = np.linalg.lstsq(X, y[sel], rcond=None)[0]
    return complex(b, -c)


def _plunge_response(M, wake_step, core_c, k=THEODORSEN_K, cycles=3, steps_per_chord=20):
    """C_L per rad of effective angle (complex, over the last of ``cycles`` cycles from an impulsive start) of
    the quasi-2D plate (AR 200, N = 4; chord 1 m, U 1 m/s) plunging h = h0 sin(omega t), the effective angle
    alpha_e = -dh/dt / U = -a cos(omega t) of amplitude a = 1 deg, attached flow, 24 chords of wake."""
    st = _rect(200)
    buf = build_buffer(st, M, 4, core_c, wake_step, 24.0, 20.0, "none")
    omega = 2 * k
    T = 2 * math.pi / omega
    t = np.linspace(0.0, cycles * T, int(round(cycles * T * steps_per_chord)) + 1)
    a = math.radians(1.0)
    h0 = a / omega
    n = t.size
    X0 = np.stack([h0 * np.sin(omega * t), np.zeros(n), t], axis=1)
    V0 = np.stack([h0 * omega * np.cos(omega * t), np.zeros(n), np.ones(n)], axis=1)
    w = fly_rigid(buf, np.repeat(np.eye(3)[None], n, 0), X0, V0, np.zeros((n, 3)), t, 1.2)
    cl = w[:, 0] / (0.5 * 1.2 * st.area)
    return _first_harmonic(t, cl, omega, (cycles - 1) * T, cycles * T) / -a


def _plunge_references(k=THEODORSEN_K):
    """Theodorsen's C_L / alpha_e = 2 pi C(k) + i pi k (circulation and apparent mass) and the classical 2D
    discrete-vortex method's at M = 4, one wake vortex per quarter chord (Katz & Plotkin's U dt = c / M),
    3 cycles, the last fitted."""
    omega = 2 * k
    T = 2 * math.pi / omega
    s, cl = _discrete_vortex_2d(4, 0.25, 2 * 3 * T, angle=lambda t: -math.cos(omega * t))
    return 2 * math.pi * _theodorsen(k) + 1j * math.pi * k, _first_harmonic(s / 2, 2 * math.pi * cl, omega, 2 * T,
                                                                              3 * T + 1e-9) / -1.0


def _errors(Z, ref):
    return abs(Z) / abs(ref) - 1, math.degrees(np.angle(Z / ref))


def test_plain_2d_discrete_vortex_reference_follows_theodorsen_in_plunge():
    """The classical discrete-vortex method (the plain reference above) meets Theodorsen's harmonic plunge at
    k = 0.25 within the error of a lumped-vortex chord at M = 4: measured +4.6 % in amplitude and +2.6 deg
    in phase (it converges in M: +2.3 % at M = 8 and 1/8 chord a step). So the harmonic
    fit, the phase convention and Theodorsen's function agree with an independent solution."""
    ref, dv = _plunge_references()
    e_amp, e_ph = _errors(dv, ref)
    assert 0.0 < e_amp < 0.08
    assert abs(e_ph) < 4.0


def test_harmonic_plunge_converges_on_theodorsen_as_the_sheet_is_refined():
    """The lattice's lift in harmonic plunge (k = 0.25, the quasi-2D plate, M = 4) against Theodorsen:
    halving the wake step and the core together (the regularised sheet refined at its ratio core / spacing,
    Krasny 1986) lowers the amplitude and phase errors, towards the error of the classical discrete-vortex
    method at the same M (the lumped-vortex chord's, which no refinement of the sheet removes) and not
    below it by more than 2 % (the spread of that method's error over its step, 4.6-6.1 %). Measured:
    +11.8 % and +9.6 deg at the default (wake step 0.5, core 0.2 chords), +8.2 % and +6.0 deg at half;
    the classical method +4.6 %. The default's error is mostly the regularisation's, as on the flapping
    plates (docs/validation-uvlm.md)."""
    ref, dv = _plunge_references()
    e_dv = _errors(dv, ref)[0]
    e0, p0 = _errors(_plunge_response(4, 0.5, 0.2), ref)
    e1, p1 = _errors(_plunge_response(4, 0.25, 0.1), ref)
    assert e0 > e1 > e_dv - 0.02
    assert abs(p0) > abs(p1)


@pytest.mark.slow
def test_harmonic_plunge_with_the_sheet_refined_meets_the_classical_method():
    """With the sheet refined twice (wake step 0.125, core 0.05 chords, M = 4), the lattice's lift in
    harmonic plunge (k = 0.25, the quasi-2D plate) is within 3 % in amplitude and 3 deg in phase of the
    classical discrete-vortex method at the same M (measured +0.7 % and +0.7 deg; against Theodorsen
    +5.3 % and +3.3 deg, the method's +4.6 % and +2.6 deg): what is left of its error is the lumped-vortex
    chord's. 3 % is the tolerance of the impulsive start's match to the 2D scheme above."""
    ref, dv = _plunge_references()
    Z = _plunge_response(4, 0.125, 0.05)
    e, p = _errors(Z, dv)
    assert abs(e) < 0.03
    assert abs(p) < 3.0


def test_kelvin_the_wake_holds_the_bound_circulation_history():
    """Each wake ring carries the trailing-edge bound circulation of the step before it was shed,
    so bound + wake circulation stays zero through a flapping flight. (With closed ring vortices
    the sum over every spanwise segment is zero by construction; the history is what can fail.)"""
    st = load_planform().strips(40)
    m = VortexLatticeModel(wake_chords=200.0)
    buf = m.kernel_data(st)
    m.reset()
    T = 0.27
    t = np.arange(2000) * (T / 1000)
    thf = 1.2 * np.cos(2 * math.pi * t / T)
    dthf = -1.2 * 2 * math.pi / T * np.sin(2 * math.pi * t / T)
    thr = math.radians(55) * np.tanh(4 * np.sin(2 * math.pi * t / T))
    dthr = np.gradient(thr, t)
    out = np.zeros(6)
    M = m.M
    shed_from = []
    state = np.zeros(13)                  # kernel API 2: the body-motion fields stay 0 (a fixed wing)
    for k in range(t.size):
        sheds = buf[core.I_NSHED]
        state[:7] = thr[k], dthf[k], dthr[k], 0.0, 0.0, thf[k], t[k]
        before = wake_state(buf)["gamma"][M - 1].copy()
        core.vortex_lattice_kernel(state, st.r, st.c, st.dr, 1.2, buf, out)
        if buf[core.I_NSHED] > sheds:
            shed_from.append(before)
    w = wake_state(buf)
    K = w["te_gamma"].shape[0]
    assert K == len(shed_from) > 50
    # ring 0 (edge to the last shed row) carries the edge's circulation now (Kutta at every step),
    # the older rings the edge's circulation at the step before each wake step
    np.testing.assert_array_equal(w["te_gamma"][0], w["gamma"][M - 1])
    np.testing.assert_allclose(w["te_gamma"][1:], np.array(shed_from[::-1][:K - 1]), rtol=0, atol=1e-15)
    # so the wake's spanwise vorticity, starting vortex included, is minus the bound circulation
    shed = np.sum(w["te_gamma"][:-1] - w["te_gamma"][1:], axis=0) + w["te_gamma"][-1]
    np.testing.assert_allclose(shed, w["gamma"][M - 1], rtol=0, atol=1e-14)


def _grid_induce_by_segments(X, G, N, a, b, pts, core2, out, skip_front=False):
    """Plain reference of ``uvlm_core.grid_induce``: ``_seg`` on each of the grid's segments in turn (the
    segment rule of lattice.py), spanwise rows first, then chordwise, added to ``out``."""
    for p in range(a + 1 if skip_front else a, b + 1):
        for j in range(N):
            s = (G[p - 1, j] if p - 1 >= a else 0.0) - (G[p, j] if p < b else 0.0)
            if s != 0.0:
                core._seg(*X[p, j], *X[p, j + 1], s, pts, len(pts), core2, out)
    for p in range(a, b):
        for j in range(N + 1):
            s = (G[p, j] if j < N else 0.0) - (G[p, j - 1] if j >= 1 else 0.0)
            if s != 0.0:
                core._seg(*X[p, j], *X[p + 1, j], s, pts, len(pts), core2, out)
    return out


@pytest.mark.parametrize("a, b, skip_front", [(0, 5, False), (1, 4, True), (2, 3, False), (3, 3, False)])
def test_grid_induce_is_the_segment_by_segment_sum_bit_for_bit(a, b, skip_front):
    """The compiled grid sum (a point's vertex distances shared by the segments that meet there) adds the
    same terms in the same order as ``_seg`` segment by segment: equal to the last bit, also with rings of
    zero strength, a segment of no length and points on a vertex and on a segment."""
    rng = np.random.default_rng(7)
    N = 4
    X = rng.normal(size=(6, N + 1, 3))
    X[2, 1] = X[2, 2]                          # a spanwise segment of no length
    G = rng.normal(size=(5, N))
    G[1, 2] = G[0, 2]                          # a spanwise segment of zero strength
    G[3, :] = 0.0
    pts = np.concatenate([rng.normal(size=(20, 3)), X[3, 1:2], 0.5 * (X[1, 0:1] + X[1, 1:2])])
    out = np.full((len(pts), 3), 0.25)         # it adds to what is there
    core.grid_induce(X, G, N, a, b, pts, len(pts), 0.01, out, skip_front)
    ref = _grid_induce_by_segments(X, G, N, a, b, pts, 0.01, np.full((len(pts), 3), 0.25), skip_front)
    np.testing.assert_array_equal(out, ref)
    assert np.abs(ref - 0.25).max() > 0.01 if b > a else np.all(ref == 0.25)


def test_buffer_views_tile_the_buffer_in_order():
    """``uvlm_core.views``: the ``Views`` arrays follow the header in their order, with ``shapes``' shapes,
    without gap or overlap, and end with the buffer; reset zeroes the state and keeps the lattice."""
    st = load_planform().strips(40)
    buf = build_buffer(st, 3, 5, 0.2, 0.5, 24.0, 20.0, "polhamus", 1.5e-5)
    v = core.views(buf)
    assert v._fields == core.Views._fields and int(buf[core.I_EDGE]) == core.EDGE_POLHAMUS
    sh = core.shapes(3, 5, int(buf[core.I_S]), int(buf[core.I_KMAX]), 40)
    start = buf.__array_interface__["data"][0]
    at = core.H
    for name, a, shape in zip(v._fields, v, sh):
        assert a.shape == tuple(shape) and a.flags.c_contiguous, name
        assert (a.__array_interface__["data"][0] - start) // 8 == at, name
        at += a.size
    assert at == buf.size
    np.testing.assert_array_equal(v.strips, [st.r, st.c, st.dr])
    m = VortexLatticeModel(M=3, N=5, separation="polhamus")
    b = m.kernel_data(st)
    fly_rigid(b, np.repeat(np.eye(3)[None], 20, 0), np.zeros((20, 3)), np.tile([1.0, 0.0, 2.0], (20, 1)),
              np.zeros((20, 3)), np.arange(20) * 1e-3, 1.2)
    w = core.views(b)
    assert np.any(w.gamma != 0) and np.any(w.te != 0) and b[core.I_K] > 0
    lattice = w.ainv.copy()
    m.reset()
    for name in ("gamma", "gamma_prev", "dgamma", "te", "te_gamma", "far", "far_next", "work"):
        assert not np.any(getattr(w, name)), name
    assert b[core.I_K] == 0 and np.array_equal(w.ainv, lattice)


def test_stateful_model_is_deterministic_and_reset_per_flight():
    st = load_planform().strips(40)
    m = get_model("vortex-lattice")
    assert m.stateful
    t = np.arange(400) * 2e-4
    args = dict(theta_f=0.5 * np.sin(20 * t), t=t)
    a = m.wrench(st, 1.2, np.full(400, 0.6), 10 * np.cos(20 * t), np.zeros(400), **args)
    b = m.wrench(st, 1.2, np.full(400, 0.6), 10 * np.cos(20 * t), np.zeros(400), **args)
    np.testing.assert_array_equal(a.force, b.force)
    with pytest.raises(ValueError, match="stateful"):
        m.wrench(st, 1.2, [0.6], [1.0], [0.0])


def test_compiled_loop_equals_the_python_reference_with_a_wake():
    """Equal to 1e-4 of each signal's scale (measured: 1e-5): the loops differ in the last bits of
    the applied wrench (the order of the frame rotation's sums), and a wake step falls on the first
    physics step at which a lattice corner has travelled ``wake_step``, so round-off can move one
    wake step by a physics step."""
    from tests.test_rig import _setup
    rig, ref, s, tm = _setup(cycles=1)
    a = rig.run(ref, get_model("vortex-lattice"), s, 1.2, substeps=tm.substeps, loop="compiled")
    b = rig.run(ref, get_model("vortex-lattice"), s, 1.2, substeps=tm.substeps, loop="python")
    for name in ("theta", "dtheta", "sensor_force", "sensor_torque", "aero_force", "aero_moment"):
        x = getattr(a, name)
        np.testing.assert_allclose(x, getattr(b, name), rtol=0, atol=1e-4 * np.abs(x).max(), err_msg=name)
    assert np.max(np.abs(a.aero_force[:, 0])) > 0.05


@pytest.mark.slow
def test_a_flight_cut_into_beats_is_one_flight_bit_for_bit_with_a_wake():
    """run_beats (the run's settling beats flown unrecorded) calls the step loop once per beat; the
    wake must see the clock of one call, bit for bit (the step loop counts whole steps: with
    MjData.time, a running sum, the free wake amplified its last bits to 12 % of the force), and
    run_beats must start the wake from rest (flown twice, the same numbers)."""
    from mjflap.geometry.kinematics import KinematicParams, beat_reference, reference_motion
    from mjflap.lab.rig import FlapperRig, timing_for
    f = 8.0
    tm = timing_for(f)
    rig = FlapperRig(timestep=tm.timestep)
    M = tm.samples_per_cycle * tm.substeps
    p = KinematicParams()
    strips = rig.planform.strips(10)
    model = get_model("vortex-lattice-attached")
    whole = rig.run(reference_motion(p, f, M, 2), model, strips, 1.2, substeps=tm.substeps)
    for _ in range(2):
        cut = rig.run_beats(reference_motion(p, f, M, 1), 2, 1, model, strips, 1.2, substeps=tm.substeps,
                            beat_at=lambda k: beat_reference(p, f, M, k))
        keep = slice(tm.samples_per_cycle, None)
        for name in ("theta", "sensor_force", "aero_force", "aero_moment"):
            assert np.array_equal(getattr(cut, name), getattr(whole, name)[keep]), name
    assert np.max(np.abs(whole.aero_force[:, 0])) > 0.01


def test_revolve_paper_gives_c1_cos_alpha_exactly():
    for alpha in (15.0, 45.0):
        r = revolve(alpha_deg=alpha, chords=3.0, physics="paper")
        a = math.radians(alpha)
        assert r.CL == pytest.approx(6 / math.pi * a * math.cos(a), rel=1e-12)
        assert r.CD == pytest.approx(6 / math.pi * a * math.sin(a), rel=1e-12)


@pytest.fixture(scope="module")
def revolve_sweep():
    """alpha 15-60 deg: the rig's air at the paper's Re (the CLI's default), Robofly's Re 100 and 200
    (``ROBOFLY_RE``, where Dickinson's fits were measured), and the rig's Re without friction."""
    alphas = np.arange(15.0, 61.0, 5.0)
    runs = {key: [revolve(alpha_deg=float(a), chords=3.0, physics=phys, re=re) for a in alphas]
            for key, phys, re in (("rig", "vortex-lattice", RE), ("re100", "vortex-lattice", ROBOFLY_RE[0]),
                                  ("re200", "vortex-lattice", ROBOFLY_RE[1]),
                                  ("inviscid", "vortex-lattice:friction=none", RE))}
    return alphas, runs


@pytest.mark.slow
def test_revolve_lift_peaks_between_35_and_55_deg(revolve_sweep):
    alphas, runs = revolve_sweep
    for key in ("rig", "re100", "re200"):
        assert 35.0 <= alphas[int(np.argmax([r.CL for r in runs[key]]))] <= 55.0, key


@pytest.mark.slow
def test_revolve_within_20_percent_of_dickinson_at_robofly_re_200(revolve_sweep):
    """``vortex-lattice`` (the separated sharp edge: pressure normal to the plate, plus Blasius' laminar
    skin friction) after 3 chords (its wake clock, ``REVOLVE_WAKE_STEP`` = 0.25 mean chords) at Re 200,
    the top of Robofly's range, against Dickinson, Lehmann & Sane (1999): C_L and C_D within 20 % at
    every alpha = 15-60 deg (measured: C_L +0.0 % at 15 deg to -14.7 % at 60 deg, C_D -0.5 to +15.2 %).
    Not a blind validation: the leading-edge closure was chosen between two after both were compared
    with this fit, and the friction's velocity (the chordwise component, not the full speed) after a
    hand estimate put C_L at 60 deg below the band with the full speed (README: vortex-lattice)."""
    alphas, runs = revolve_sweep
    cl, cd = dickinson_1999(alphas)
    np.testing.assert_allclose([r.CL for r in runs["re200"]], cl, rtol=0.2)
    np.testing.assert_allclose([r.CD for r in runs["re200"]], cd, rtol=0.2)


@pytest.mark.slow
def test_revolve_lift_within_20_percent_of_dickinson_at_re_100_and_the_rigs(revolve_sweep):
    """C_L within 20 % at every alpha at the paper's Re 18,326 and at Re 100 up to 55 deg (60 deg at Re 100:
    the next test); C_D at the paper's Re from 25 deg up."""
    alphas, runs = revolve_sweep
    cl, cd = dickinson_1999(alphas)
    np.testing.assert_allclose([r.CL for r in runs["rig"]], cl, rtol=0.2, err_msg="rig")
    upto55 = alphas <= 55.0
    np.testing.assert_allclose(np.array([r.CL for r in runs["re100"]])[upto55], cl[upto55], rtol=0.2,
                               err_msg="re100")
    high = alphas >= 25.0
    np.testing.assert_allclose(np.array([r.CD for r in runs["rig"]])[high], cd[high], rtol=0.2)


@pytest.mark.xfail(strict=True, reason="at Re 100 and 60 deg the default lattice's C_L is 20.1 % below Dickinson's "
                                       "fit (16.6 % at the former, less converged uniform spanwise edges)")
@pytest.mark.slow
def test_revolve_lift_within_20_percent_of_dickinson_at_re_100_and_60_deg(revolve_sweep):
    alphas, runs = revolve_sweep
    cl, _ = dickinson_1999(alphas)
    k = int(np.argmin(np.abs(alphas - 60.0)))
    assert runs["re100"][k].CL == pytest.approx(cl[k], rel=0.2)


@pytest.mark.xfail(strict=True, reason="at Re 100, the bottom of Robofly's range, C_D is 20.1-23.5 % above "
                                       "Dickinson's fit at alpha 20-35 deg (the friction assumes attached-flow "
                                       "shear on both faces; README: vortex-lattice)")
@pytest.mark.slow
def test_revolve_drag_within_20_percent_of_dickinson_at_robofly_re_100(revolve_sweep):
    alphas, runs = revolve_sweep
    np.testing.assert_allclose([r.CD for r in runs["re100"]], dickinson_1999(alphas)[1], rtol=0.2)


@pytest.mark.slow
def test_revolve_low_alpha_drag_is_viscous(revolve_sweep):
    """Without friction the force is the pressure jump, normal to the plate, so C_D = C_L tan(alpha)
    to round-off (a property of the closure, checked here): with C_L within 20 % of Dickinson's, the
    drag at 15 deg could reach at most 1.2 x 0.886 x tan 15 deg = 0.285, below the 0.377 that the
    20 % band needs. The missing drag is the fit's viscous C_D(0) = 0.39 at Robofly's Reynolds
    number: the friction supplies it there, and at the paper's Re (a hundred times higher) it is
    small, so C_D at 15 deg stays below the band (measured -41.5 %)."""
    alphas, runs = revolve_sweep
    for a, r in zip(alphas, runs["inviscid"]):
        assert r.CD == pytest.approx(r.CL * math.tan(math.radians(a)), rel=1e-9), a
    cl, cd = dickinson_1999(alphas)
    assert 1.2 * cl[0] * math.tan(math.radians(15.0)) < 0.8 * cd[0]
    assert runs["rig"][0].CD < 0.8 * cd[0] < runs["re200"][0].CD
    # friction adds drag and takes lift (it lies along the chord), more at the lower Re
    for k in range(len(alphas)):
        inv, rig, r200, r100 = (runs[key][k] for key in ("inviscid", "rig", "re200", "re100"))
        assert inv.CD < rig.CD < r200.CD < r100.CD and inv.CL > rig.CL > r200.CL > r100.CL


def test_skin_friction_equals_a_plain_reference_on_a_flapping_flight():
    """The compiled friction against a numpy transcription of Blasius' law per blade element
    (``skin_friction``: 1.328 rho sqrt(nu c) |u|^1.5 dr along z_w, u the chordwise air speed). It does
    not feed back on the lattice, so the laminar and frictionless flights differ by it alone, at
    every sample: F_z and M_x (= sum r dF); the other four components are equal bit for bit. This
    checks the kernel's plumbing (units, signs, strips); the physics is checked against Dickinson's
    fits above."""
    from mjflap.geometry.wing import AIR_VISCOSITY
    st = load_planform().strips(20)
    f, n = 3.72, 600                                   # the nominal flight's frequency, Hz
    t = np.arange(n) / (n / 2) / f                     # two beats
    thf = math.radians(70) * np.cos(2 * math.pi * f * t)
    dthf = -2 * math.pi * f * math.radians(70) * np.sin(2 * math.pi * f * t)
    thr = math.radians(55) * np.tanh(4 * np.sin(2 * math.pi * f * t))
    dthr = np.gradient(thr, t)
    rho = 1.2
    on = get_model("vortex-lattice").wrench(st, rho, thr, dthf, dthr, theta_f=thf, t=t)
    off = get_model("vortex-lattice:friction=none").wrench(st, rho, thr, dthf, dthr, theta_f=thf, t=t)
    # om_x = -dtheta_f sin(theta_r) in the wing frame; the plate's chordwise speed at r is om_x r
    u = (dthf * np.sin(thr))[:, None] * st.r[None, :]
    dF = 1.328 * rho * np.sqrt(AIR_VISCOSITY * st.c)[None, :] * np.abs(u) ** 1.5 * np.sign(u) * st.dr[None, :]
    np.testing.assert_allclose(on.force[:, 2] - off.force[:, 2], dF.sum(axis=1), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(on.moment[:, 0] - off.moment[:, 0], (dF * st.r[None, :]).sum(axis=1),
                               rtol=1e-9, atol=1e-12)
    for F_on, F_off in ((on.force[:, :2], off.force[:, :2]), (on.moment[:, 1:], off.moment[:, 1:])):
        assert np.array_equal(F_on, F_off)
    assert np.max(np.abs(dF.sum(axis=1))) > 1e-3 * np.max(np.abs(on.force[:, 0]))


def test_revolve_polhamus_edge_overshoots_dickinson():
    """The experimental ``edge=polhamus`` (leading-edge suction turned into normal force) overshoots
    Dickinson's C_L at 45 deg by more than 20 % (measured +64 %): why it is not the default."""
    r = revolve(alpha_deg=45.0, chords=3.0, physics="vortex-lattice:edge=polhamus")
    assert r.CL > 1.2 * float(dickinson_1999(45.0)[0])


def test_bad_lattice_and_revolve_input_exit_2(capsys, tmp_path):
    for argv in (["revolve", "--alpha", "90"], ["revolve", "--chords", "0"], ["revolve", "--alpha", "nan"],
                 ["revolve", "--physics", "vortex-lattice:M=0"], ["revolve", "--physics", "vortex-lattice:N=500"],
                 ["revolve", "--physics", "vortex-lattice:core=0"],
                 ["revolve", "--physics", "vortex-lattice:wake_chords=0.1"],
                 ["revolve", "--physics", "vortex-lattice:wake_step=x"], ["revolve", "--physics", "paper:M=4"],
                 ["run", "--physics", "vortex-lattice:colour=red"],
                 ["revolve", "--physics", "vortex-lattice:edge=sharp"],
                 ["revolve", "--physics", "vortex-lattice-attached:edge=polhamus"],
                 ["revolve", "--physics", "vortex-lattice:edge=sheet"],
                 ["revolve", "--physics", "vortex-lattice:edge=no-suction,edge=polhamus"],
                 ["revolve", "--physics", "vortex-lattice:M=4,M=8"],
                 ["revolve", "--physics", "vortex-lattice:friction=turbulent"],
                 ["revolve", "--physics", "vortex-lattice:spacing=sine"],
                 ["revolve", "--physics", "vortex-lattice-attached:span_spacing=root"], ["revolve", "--re", "0"],
                 ["revolve", "--re", "-5"], ["revolve", "--re", "inf"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("mjflap: error:"), (argv, err)
    with pytest.raises(InputError):
        VortexLatticeModel(M=50, N=50)
    with pytest.raises(InputError):
        VortexLatticeModel(spacing="tip")


def test_a_blown_up_wake_exits_1_with_one_line(capsys):
    assert main(["revolve", "--physics", "vortex-lattice:blowup_factor=0.1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "wake blew up" in err
    with pytest.raises(SimulationError, match="wake blew up"):
        revolve(physics="vortex-lattice:blowup_factor=0.1")


def test_revolve_cli_writes_json_and_csv(tmp_path, capsys):
    out = tmp_path / "rv"
    assert main(["revolve", "--alpha", "30", "--chords", "2", "--out", str(out), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert {"CL", "CD", "CL_t", "CD_t", "travel_chords", "alpha_deg", "physics"} <= set(obj)
    assert obj == json.loads((out / "revolve.json").read_text())
    from test_schemas import validate
    validate("revolve", obj)
    assert (out / "revolve.csv").read_text().splitlines()[0] == "s_chords,CL,CD"
    assert obj["physics"] == "vortex-lattice:wake_step=0.25"      # the spec flown, with the revolve's clock
    assert obj["re"] == RE
    # --re sets the rate (omega ~ Re in the rig's air) and the friction feels it (more drag at low Re)
    assert main(["revolve", "--alpha", "30", "--chords", "2", "--re", "200", "--json"]) == 0
    low = json.loads(capsys.readouterr().out)
    assert low["re"] == 200.0 and low["omega_rad_s"] == pytest.approx(obj["omega_rad_s"] * 200.0 / RE, rel=1e-12)
    assert low["CD"] > 1.1 * obj["CD"]


def test_revolve_flies_its_own_wake_clock_unless_the_spec_sets_one():
    """A vortex-lattice spec without wake_step gets REVOLVE_WAKE_STEP (the impulsive start's reading is
    not converged at the flapping default: README); a spec with one, and every other model, is flown
    as given, and the wake clock really changes the answer."""
    from mjflap.lab.revolve import REVOLVE_WAKE_STEP, revolve_physics
    assert REVOLVE_WAKE_STEP == 0.25
    assert revolve_physics("vortex-lattice") == "vortex-lattice:wake_step=0.25"
    assert revolve_physics("vortex-lattice-attached:M=8") == "vortex-lattice-attached:M=8,wake_step=0.25"
    assert revolve_physics("vortex-lattice:wake_step=0.5,M=8") == "vortex-lattice:wake_step=0.5,M=8"
    assert revolve_physics("paper") == "paper"
    assert revolve_physics("vortex-lattice:") == "vortex-lattice:wake_step=0.25"
    with pytest.raises(InputError, match=r"given twice in 'vortex-lattice:M=8,M=9'$"):
        revolve_physics("vortex-lattice:M=8,M=9")             # refused as the user wrote it
    a = revolve(alpha_deg=60.0, chords=3.0, physics="vortex-lattice")
    b = revolve(alpha_deg=60.0, chords=3.0, physics="vortex-lattice:wake_step=0.25")
    c = revolve(alpha_deg=60.0, chords=3.0, physics="vortex-lattice:wake_step=0.5")
    assert a.CL == b.CL and a.physics == b.physics
    assert abs(c.CL / a.CL - 1) > 0.05


def test_evaluate_flies_a_stateful_model_from_rest_and_skips_the_first_beat(tmp_path, capsys):
    n, beats, f = 200, 3, 3.0
    t = np.arange(n * beats) / (n * f)
    thf = -1.2 * np.sin(2 * math.pi * f * t)
    thr = math.radians(55) * np.tanh(4 * np.cos(2 * math.pi * f * t))
    path = tmp_path / "log.csv"
    path.write_text("t,theta_f,theta_r\n" + "".join(f"{a:.17g},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, thf, thr)))
    assert main(["evaluate", str(path), "--model", "vortex-lattice", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["skipped_beats"] == 1 and obj["model"]["CL"] > 0.5
    assert main(["evaluate", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["skipped_beats"] == 0


def _nominal_coefficients(physics):
    """Mean C_L, C_D, L/D of the model along the nominal reference motion (3 beats after 2 warm-up
    beats, at the DAQ rate; the flapper's flight adds its servo's sub-0.1 deg tracking error)."""
    from mjflap import KinematicParams
    from mjflap.geometry.kinematics import reference_motion
    from mjflap.geometry.wing import AIR_DENSITY, DEFAULT_STRIPS, frequency_for_reynolds
    from mjflap.lab.analysis import cycle_metrics, force_series, model_wrench
    from mjflap.lab.revolve import RE
    from mjflap.lab.rig import timing_for
    st, p = load_planform().strips(DEFAULT_STRIPS), KinematicParams()
    f = frequency_for_reynolds(RE, p.theta_f, st)
    motion = reference_motion(p, f, timing_for(f).samples_per_cycle, 3)
    w = model_wrench(get_model(physics), st, AIR_DENSITY, motion, warmup_beats=2)
    m = cycle_metrics(force_series(w, motion), st, AIR_DENSITY, f, p.theta_f)
    return np.array([m.CL, m.CD, m.L_over_D])


@pytest.mark.slow
def test_nominal_flight_converged_in_m_and_wake_step():
    """Issue 11's convergence study: doubling M and halving the wake step each move the nominal flight's
    mean C_L, C_D and L/D by less than 3 % (measured at the default lattice: M x 2 +0.5, +1.4, -0.8 %;
    wake step / 2 +0.4, +1.1, -0.7 %)."""
    base = _nominal_coefficients("vortex-lattice")
    for opts in (":M=8", ":wake_step=0.25"):
        np.testing.assert_allclose(_nominal_coefficients("vortex-lattice" + opts), base, rtol=0.03, err_msg=opts)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="N x 2 moves this 3-beat flight's C_L and C_D by +3.4 and +3.5 % at the "
                                       "default lattice (the rig's 10-beat flight: M, N x 2 +0.9, +1.1 %)")
def test_nominal_flight_converged_in_n():
    """The same study's N doubled, within 3 %: a known miss of the default lattice on this short flight (docs/
    background/vortex-lattice.md, Convergence); strict, so that a lattice that meets it says so."""
    np.testing.assert_allclose(_nominal_coefficients("vortex-lattice:N=16"), _nominal_coefficients("vortex-lattice"),
                               rtol=0.03)


def _flap_plate(aspect, sweep_deg, pitch_deg, spec, beats=3, samples=1000, period=0.1, chord=0.05):
    """Mean lift and mean |D| (N) over the last beat of a rectangular plate of ``aspect`` (chord 0.05 m, root on
    the axis) flown from rest about its leading edge, climbing at 0.05 m/s: theta_f = -sweep sin wt, theta_r =
    pitch cos wt (the PteraSoftware cross-check's family, docs/validation-uvlm.md, its slow freestream too)."""
    span = aspect * chord
    st = Strips(r=(np.arange(40) + 0.5) * span / 40, c=np.full(40, chord), dr=np.full(40, span / 40))
    t = np.linspace(0.0, beats * period, beats * samples + 1)
    w = 2 * math.pi / period
    S, Q = math.radians(sweep_deg), math.radians(pitch_deg)
    tf, dtf = -S * np.sin(w * t), -S * w * np.cos(w * t)
    tr, dtr = Q * np.cos(w * t), -Q * w * np.sin(w * t)
    R = np.zeros((t.size, 3, 3))
    for k in range(t.size):
        core.flapper_pose(tf[k], tr[k], R[k])
    om = np.einsum("nji,nj->ni", R, np.stack([-dtr * np.sin(tf), dtr * np.cos(tf), dtf], axis=1))
    climb = np.array([0.0, 0.0, 0.05])                       # m/s, the plate's origin through still air
    X0, V0 = t[:, None] * climb, np.einsum("nji,j->ni", R, climb)
    wr = fly_rigid(get_model(spec).kernel_data(st), R, X0, V0, om, t, 1.2)
    F = np.einsum("nij,nj->ni", R, wr[:, :3])
    D = F[:, 0] * np.cos(tf) + F[:, 1] * np.sin(tf)          # along x_1 = R_z(theta_f) x
    last = t >= (beats - 1) * period
    return np.array([F[last, 2].mean(), np.abs(D[last]).mean()])


@pytest.mark.slow
@pytest.mark.parametrize("aspect, sweep_deg, pitch_deg", [(2, 60, 45), (4, 30, 20)])
def test_default_mesh_converged_within_2_percent_on_flapping_plates(aspect, sweep_deg, pitch_deg):
    """Issue 27's criterion on the cross-check family's two hardest cases (B: AR 2; E: 30 deg sweep, 70 deg
    angle of attack at mid-stroke): doubling M and N from the default lattice moves mean lift and mean |D|
    by at most 2 % (the whole family and the rig: docs/background/vortex-lattice.md, Mesh and spacing)."""
    base = _flap_plate(aspect, sweep_deg, pitch_deg, "vortex-lattice-attached:friction=none")
    fine = _flap_plate(aspect, sweep_deg, pitch_deg, "vortex-lattice-attached:friction=none,M=8,N=16")
    print(f"AR {aspect}, {sweep_deg}/{pitch_deg} deg: L, |D| {base} N; M, N x 2: {100 * (fine / base - 1)} %")
    np.testing.assert_allclose(fine, base, rtol=0.02)


def test_ring_areas_tile_the_plate_behind_the_first_vortex():
    """The rings' own areas (where the unsteady load acts) cover the plate from the first panel's quarter
    chord to the trailing edge: each ring spans its panel shifted a quarter panel aft, the last one 3/4 of it,
    and their centroids lie at the panels' span stations."""
    from mjflap.aero.lattice import build_lattice, ring_areas
    for spacing, span in (("uniform", "tip"), ("cosine", "uniform"), ("uniform", "cosine")):
        lat = build_lattice(_rect(4), 4, 8, spacing, span)
        area, centre = ring_areas(lat)
        panel = lat.area.reshape(4, 8)
        dxi = np.diff(lat.panel_corners[:, 0, 2]) / lat.panel_corners[-1, 0, 2]     # chord fractions
        ring = area.reshape(4, 8)
        want = panel * (0.75 * dxi + 0.25 * np.r_[dxi[1:], 0.0])[:, None] / dxi[:, None]
        np.testing.assert_allclose(ring, want, rtol=1e-12)
        assert area.sum() == pytest.approx(lat.area.sum() * (1 - 0.25 * dxi[0]), rel=1e-12)
        np.testing.assert_allclose(centre[:, 1], lat.centre[:, 1], rtol=1e-12)


def test_the_lattices_state_estimate_bounds_its_measured_peak():
    """``state_bytes`` (what memory estimates add for the air) bounds the peak of building and
    holding the buffer, within a factor of BUILD_PEAK (measured with tracemalloc, which sees numpy's
    allocations)."""
    import tracemalloc

    from mjflap.aero.vortex_lattice import BUILD_PEAK
    from mjflap.geometry.wing import DEFAULT_STRIPS
    st = load_planform().strips(DEFAULT_STRIPS)
    model = get_model("vortex-lattice:M=6,N=12,wake_chords=20")
    est = model.state_bytes(st)
    tracemalloc.start()
    try:
        buf = model.kernel_data(st)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert buf.nbytes <= peak <= est and est < 2 * BUILD_PEAK * buf.nbytes, (buf.nbytes, peak, est)


def test_aged_grid_sum_without_growth_is_the_fixed_core_sum_bit_for_bit():
    """``viscous_core`` off (grow = 0): ``grid_induce_aged`` is ``grid_induce`` to the last bit whatever the
    ages hold (they are not read), so the default lattice is unchanged by the option's code."""
    rng = np.random.default_rng(11)
    N = 4
    X, G, pts = rng.normal(size=(6, N + 1, 3)), rng.normal(size=(5, N)), rng.normal(size=(15, 3))
    a = np.zeros((len(pts), 3))
    b = np.zeros((len(pts), 3))
    core.grid_induce(X, G, N, 0, 5, pts, len(pts), 0.01, a, True)
    core.grid_induce_aged(X, G, N, 0, 5, pts, len(pts), 0.01, b, True, rng.uniform(1, 2, 6), 0.0)
    np.testing.assert_array_equal(a, b)


def test_aged_grid_sum_gives_each_segment_the_core_of_its_mean_age():
    """Plain reference: ``_seg`` on each segment in turn with the core radius^2 core2 + grow (age_p + age_q) / 2
    of its end rows p, q (spanwise segments: p = q), equal to the last bit; and the ages change the result."""
    rng = np.random.default_rng(12)
    N = 3
    X, G, pts = rng.normal(size=(5, N + 1, 3)), rng.normal(size=(4, N)), rng.normal(size=(10, 3))
    age, grow, core2 = np.array([0.0, 0.1, 0.3, 0.7, 1.2]), 0.05, 0.01
    out = np.zeros((len(pts), 3))
    core.grid_induce_aged(X, G, N, 0, 4, pts, len(pts), core2, out, False, age, grow)
    ref = np.zeros((len(pts), 3))
    for p in range(5):
        for j in range(N):
            s = (G[p - 1, j] if p >= 1 else 0.0) - (G[p, j] if p < 4 else 0.0)
            core._seg(*X[p, j], *X[p, j + 1], s, pts, len(pts), core2 + grow * 0.5 * (age[p] + age[p]), ref)
    for p in range(4):
        for j in range(N + 1):
            s = (G[p, j] if j < N else 0.0) - (G[p, j - 1] if j >= 1 else 0.0)
            core._seg(*X[p, j], *X[p + 1, j], s, pts, len(pts), core2 + grow * 0.5 * (age[p] + age[p + 1]), ref)
    np.testing.assert_array_equal(out, ref)
    fixed = np.zeros((len(pts), 3))
    core.grid_induce(X, G, N, 0, 4, pts, len(pts), core2, fixed)
    assert np.abs(out - fixed).max() > 1e-3 * np.abs(fixed).max()


def test_viscous_core_grows_with_the_age_of_each_wake_row():
    """On: d(r_c^2)/dt = 4 alpha delta nu (Lamb-Oseen alpha 1.25643; Bhagwat & Leishman 2002) and each wake
    vertex row's age is the time since its vorticity was shed, counted at wake steps: the forming row's
    (1 - FORMING_FRACTION) of the interval it was released in, then every later interval in full (plain
    reference: the wake-step intervals logged from the buffer). Off (the default): no growth, no ages."""
    st = load_planform().strips(40)
    on = VortexLatticeModel(viscous_core=30.0)
    assert on.core_growth == pytest.approx(4 * 1.25643 * 30.0 * on.nu, rel=1e-15)
    assert VortexLatticeModel().core_growth == 0.0 == VortexLatticeModel().kernel_data(st)[core.I_GROW]
    buf = on.kernel_data(st)
    assert buf[core.I_GROW] == on.core_growth
    T = 0.05
    t = np.arange(500) * (T / 250)
    state, out = np.zeros(13), np.zeros(6)
    intervals = []
    for k in range(t.size):
        sheds = buf[core.I_NSHED]
        w = 2 * math.pi / T
        state[:7] = 0.6, -1.2 * w * math.sin(w * t[k]), 0.0, 0.0, 0.0, 1.2 * math.cos(w * t[k]), t[k]
        core.vortex_lattice_kernel(state, st.r, st.c, st.dr, 1.2, buf, out)
        if buf[core.I_NSHED] > sheds:
            intervals.append(buf[core.I_DTW])
    K = int(buf[core.I_K])
    age = core.views(buf).age
    n = len(intervals)
    assert 10 < K <= n and intervals[0] == 0.0 and age[0] == age[1] == 0.0
    f = core.FORMING_FRACTION
    for p in range(2, K + 1):
        # vertex row p was released at wake step n - p (the first is step 0), formed over the next interval
        released = n - p
        expect = (1 - f) * intervals[released + 1] + sum(intervals[released + 2:])
        assert age[p] == pytest.approx(expect, rel=1e-12, abs=1e-15), p
    on.reset()
    assert np.all(core.views(buf).age == 0.0)
    with pytest.raises(InputError, match="viscous_core"):
        VortexLatticeModel(viscous_core=-1.0)
