import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mjflap.errors import InputError
from mjflap.geometry.kinematics import (
    FIRST_HARMONIC,
    KinematicParams,
    flap_reference,
    reference_motion,
    rotation_forcing_deg,
    rotation_forcing_spectrum,
    rotation_reference_grid,
)


@pytest.mark.parametrize("delta_t, phi_r", [(150, 0.0), (90, 10.0), (3000, -20.0)])
def test_rotation_reference_is_the_periodic_steady_state_of_eq18(delta_t, phi_r):
    """Frequency-domain solution vs plain time integration of Eq. 18 from rest."""
    p = KinematicParams(delta_t=delta_t, phi_r_deg=phi_r, alpha_d_deg=30, alpha_u_deg=40)
    f, N = 2.0, 400
    th, dth, ddth = rotation_reference_grid(f, p, N)

    def rhs(t, y):
        F = math.radians(float(rotation_forcing_deg(f * t, p)))
        return [y[1], 400 * f**2 * (F - y[0]) - 30 * f * y[1]]

    cycles = 3  # the transient decays as e^{-15 f t}: after 2 beats it is ~1e-13 rad
    t_eval = (cycles - 1 + np.arange(N) / N) / f
    sol = solve_ivp(rhs, (0, cycles / f), [0, 0], t_eval=t_eval, rtol=1e-10, atol=1e-12, max_step=1 / (f * 2000))
    assert np.max(np.abs(sol.y[0] - th)) < 2e-5          # rad
    assert np.max(np.abs(sol.y[1] - dth)) < 2e-5 * 2 * math.pi * f * 40
    acc = np.array([rhs(t, y)[1] for t, y in zip(sol.t, sol.y.T)])
    assert np.max(np.abs(acc - ddth)) < 1e-4 * np.max(np.abs(acc))   # (a truncated series: 4e-4 to 1.4e-3)


def test_forcing_is_in_degrees_and_sets_the_flip_duration():
    """delta_T = 90/150/3000 give forcing flips of ~0.21 T, 0.12 T, ~0.01 T (docs/conventions.md)."""
    x = np.arange(100000) / 100000
    spans = {}
    for dt in (90, 150, 3000):
        F = rotation_forcing_deg(x, KinematicParams(delta_t=dt))
        moving = (F > -55 + 1e-9) & (F < 55 - 1e-9)
        spans[dt] = moving.mean() / 2  # two flips per beat
    assert spans[90] == pytest.approx(0.21, abs=0.01)
    assert spans[150] == pytest.approx(0.12, abs=0.01)
    assert spans[3000] < 0.01


def test_nominal_phasing_puts_forcing_zeros_on_stroke_reversals_and_downstroke_positive():
    # The convention is on the fundamental; the fitted shape's higher harmonics move the actual
    # reversals slightly (test_default_flap_shape_*).
    p = KinematicParams(harmonics=FIRST_HARMONIC)
    f, N = 1.0, 1000
    t = np.arange(N) / N
    thf, dthf, _ = flap_reference(t, f, p)
    F = rotation_forcing_deg(t, p)
    # Reversals (dtheta_f = 0) at t = 0.25 T and 0.75 T, where F crosses zero.
    assert abs(dthf[250]) < 1e-9 and abs(dthf[750]) < 1e-9
    assert abs(F[250]) < 1e-9 and abs(F[750]) < 1e-9
    down = dthf < -1e-6
    assert np.all(F[down] >= 0) and np.all(F[dthf > 1e-6] <= 0)
    assert thf.max() == pytest.approx(p.theta_f, rel=1e-6)


def test_filter_lags_the_forcing_and_phi_r_advances_the_flip():
    f, N = 1.0, 2000
    def zero_crossing(p):
        th, _, _ = rotation_reference_grid(f, p, N)
        k = np.where((th[:-1] > 0) & (th[1:] <= 0))[0][0]
        return k / N
    lag = zero_crossing(KinematicParams()) - 0.25
    assert lag == pytest.approx(0.075, abs=0.01)  # ~0.075 T behind the forcing
    assert zero_crossing(KinematicParams(phi_r_deg=10)) == pytest.approx(0.25 + lag - 10 / 360, abs=0.005)


def test_reference_motion_holds_whole_beats():
    m = reference_motion(KinematicParams(), 3.0, 200, 3)
    assert m.t.size == 600 and m.samples_per_cycle == 200
    assert np.allclose(m.theta_r[:200], m.theta_r[400:])


@pytest.mark.parametrize("kw, match", [
    ({"theta_f_deg": 0}, "theta_f"), ({"theta_f_deg": 90.5}, "theta_f"), ({"alpha_d_deg": 0}, "alpha_d"),
    ({"alpha_u_deg": 90}, "alpha_u"), ({"phi_r_deg": 31}, "phi_r"), ({"delta_t": 0}, "delta_t"),
    ({"beta_deg": -1}, "beta"), ({"theta_f_deg": float("nan")}, "finite"), ({"phi_r_deg": float("inf")}, "finite"),
])
def test_out_of_range_kinematics_are_refused(kw, match):
    with pytest.raises(InputError, match=match):
        KinematicParams(**kw)


@pytest.mark.parametrize("delta_t, phi_r, alpha_d, alpha_u", [(150, 0.0, 35, 35), (90, 10.0, 30, 40),
                                                               (3000, -20.0, 35, 35), (30, 5.0, 80, 5)])
def test_forcing_spectrum_is_the_transform_of_the_clipped_cosine(delta_t, phi_r, alpha_d, alpha_u):
    """The closed-form Fourier coefficients of Eq. 18's clipped forcing equal the discrete transform of
    the clip sampled 2^17 times per beat (whose own aliasing is ~1e-9 rad at the sharpest flip), the
    unclipped case (delta_T = 30 < 85 deg) included."""
    p = KinematicParams(delta_t=delta_t, phi_r_deg=phi_r, alpha_d_deg=alpha_d, alpha_u_deg=alpha_u)
    M = 1 << 17
    sampled = np.fft.rfft(np.deg2rad(rotation_forcing_deg(np.arange(M) / M, p)))[:65] / M
    assert np.max(np.abs(rotation_forcing_spectrum(p, 64) - sampled)) < 3e-9


def test_rotation_reference_is_smooth_in_phi_r():
    """A transform of the sampled clip has a kink wherever a sample crosses a clip level; the closed-form
    spectrum has none: second differences of mean theta_r^2 along phi_r follow a smooth curve."""
    f, N = 1.0, 64
    phis = np.arange(41) * 0.01
    y = [np.mean(rotation_reference_grid(f, KinematicParams(phi_r_deg=phi, delta_t=3000), N)[0] ** 2) for phi in phis]
    d2 = np.diff(y, 2)
    assert np.max(np.abs(np.diff(d2, 2))) <= 0.05 * np.max(np.abs(d2))
