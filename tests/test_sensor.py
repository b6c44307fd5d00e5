"""The measurement pipeline: each pure function alone, then the chain recovering a known
wrench applied through the rig while the wing moves."""
import math

import numba
import numpy as np
import pytest

from mjflap.aero import AeroModel
from mjflap.geometry.kinematics import KinematicParams, reference_motion
from mjflap.geometry.wing import frequency_for_reynolds, load_planform
from mjflap.lab import sensor
from mjflap.lab.rig import FlapperRig, timing_for


def test_quantise_and_instrument_are_seeded_and_on_the_grid():
    x = np.array([0.0, 0.0016, -0.0047, 1.0])
    assert np.allclose(sensor.quantise(x, 0.0031), [0, 0.0031, -0.0031 * 2, 0.0031 * 323])
    f = np.zeros((1000, 3))
    a = sensor.ft_sensor_reading(f, f, np.random.default_rng(3))
    b = sensor.ft_sensor_reading(f, f, np.random.default_rng(3))
    assert np.array_equal(a, b)
    assert np.allclose(a[:, :3] / sensor.FORCE_RESOLUTION, np.round(a[:, :3] / sensor.FORCE_RESOLUTION))
    assert 0.3 < np.std(a[:, :3]) / sensor.FORCE_NOISE < 1.6


def test_periodic_derivatives_of_a_harmonic_are_exact():
    n, dt = 600, 1e-3
    t = np.arange(n) * dt
    w = 2 * math.pi * 5 / (n * dt) * 3
    x = np.sin(w * t) + 0.2 * np.cos(2 * w * t)
    v, d1, d2 = sensor.periodic_derivatives(x, dt)
    assert np.allclose(v, x, atol=1e-12)
    assert np.allclose(d1, w * np.cos(w * t) - 0.4 * w * np.sin(2 * w * t), atol=1e-9)
    assert np.allclose(d2, -w * w * np.sin(w * t) - 0.8 * w * w * np.cos(2 * w * t), atol=1e-6)


def test_zero_phase_lowpass_has_the_butterworth_response_and_no_lag():
    N, beats, dt = 400, 4, 1e-3
    f0 = 1 / (N * dt)
    t = np.arange(N * beats) * dt
    fc = 10 * f0
    y = sensor.zero_phase_lowpass(np.cos(2 * math.pi * 5 * f0 * t) + np.cos(2 * math.pi * 20 * f0 * t), dt, fc, N)
    expect = (sensor.butterworth_gain2(5 * f0, fc) * np.cos(2 * math.pi * 5 * f0 * t)
              + sensor.butterworth_gain2(20 * f0, fc) * np.cos(2 * math.pi * 20 * f0 * t))
    assert np.max(np.abs(y - expect)) < 2e-3


def test_first_order_filter_keeps_the_mean_and_lags_slightly():
    N, dt = 500, 1e-4
    t = np.arange(3 * N) * dt
    x = 0.3 + np.sin(2 * math.pi * t / (N * dt))
    y = sensor.first_order_lowpass(x, dt, 1000.0, N)
    assert np.mean(y) == pytest.approx(0.3, abs=1e-9)
    assert np.max(np.abs(y - x)) < 0.02


def test_beat_average():
    x = np.tile(np.arange(5.0), 4) + np.repeat([0.0, 1.0, 2.0, 3.0], 5)
    assert np.allclose(sensor.beat_average(x, 5), np.arange(5.0) + 1.5)


KNOWN = np.array([0.05, 0.02, -0.03, 0.002, -0.001, 0.003])  # N, N m about B, wing frame


@numba.njit
def _known_kernel(state, r, c, dr, rho, coeffs, out):
    for i in range(6):
        out[i] = coeffs[i]


class KnownWrench(AeroModel):
    """A constant wing-frame wrench: what the pipeline must give back."""
    name = "known"
    coefficient_names = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")

    def coefficients(self):
        return KNOWN.copy()

    @staticmethod
    def kernel():
        return _known_kernel


@pytest.mark.parametrize("beta_deg", [0.0, 60.0])
def test_pipeline_recovers_a_known_wrench_while_the_wing_flaps(beta_deg):
    """Encoders + noisy, quantised Nano17 -> Newton-Euler subtraction -> filters -> wing frame.

    The beat-averaged residual stays within 1 force resolution and 15 torque resolutions
    (0.23 N mm): the inertial loads it removes are ~1.2 N and ~0.18 N m."""
    p = KinematicParams(beta_deg=beta_deg)
    s = load_planform().strips()
    f = frequency_for_reynolds(18326, p.theta_f, s)
    tm = timing_for(f)
    N, beats = tm.samples_per_cycle, 6
    rig = FlapperRig(p.beta, timestep=tm.timestep)
    rec = rig.run(reference_motion(p, f, N * tm.substeps, beats), KnownWrench(), s, 1.2, substeps=tm.substeps)
    assert np.allclose(rec.aero_force, KNOWN[:3]) and np.allclose(rec.aero_moment, KNOWN[3:])
    enc = sensor.encoder_reading(rec.theta)
    raw = sensor.ft_sensor_reading(rec.sensor_force, rec.sensor_torque, np.random.default_rng(0))
    keep = slice(2 * N, beats * N)
    m = sensor.encoder_motion(enc[keep, 0], enc[keep, 1], rec.timestep, f, p.beta)
    pos, rot = rig.sensor_mount()
    w = sensor.measured_aero_wrench(raw[keep], m, rig.wing_mass_properties(), pos, rot, rec.timestep, N)
    got = sensor.beat_average(np.concatenate([w.force, w.moment], 1), N)
    res = np.abs(got - KNOWN)
    assert np.all(res[:, :3] < 1.0 * sensor.FORCE_RESOLUTION), res[:, :3].max(0)
    assert np.all(res[:, 3:] < 15.0 * sensor.TORQUE_RESOLUTION), res[:, 3:].max(0)
    # Without the subtraction the answer would be wrong by the inertial load, far beyond that.
    naive = sensor.beat_average(sensor.site_to_wing(-raw[keep], pos, rot).force, N)
    assert np.max(np.abs(naive - KNOWN[:3])) > 100 * sensor.FORCE_RESOLUTION


def test_the_chain_holds_up_to_the_papers_sharpest_flip_and_says_where_it_stops(capsys):
    """Through a perfect lab (true mass properties, no F/T offset or noise) the measured F_v/D stays
    within 0.5 % of the model on the encoder kinematics up to delta_T = 3000 (Exp. 3's fastest flip);
    at 1e5 (a near square-wave forcing) the reference's jump in angular acceleration falls between
    samples and the Newton-Euler subtraction misses by > 3 %, and `mjflap run` says so in one line."""
    from mjflap.cli import main
    from mjflap.lab.runner import RunConfig, run_flapper
    perfect = dict(lab_truth=True, ft_bias=False, ft_noise=False)
    err = {}
    for dt in (sensor.MEASURABLE_DELTA_T_MAX, 1e5):
        r = run_flapper(KinematicParams(delta_t=dt, phi_r_deg=-7.0),
                        config=RunConfig(cycles=4, physics="paper", model="paper", **perfect))
        err[dt] = r.measured.Fv_over_D / r.model.Fv_over_D - 1.0
    assert abs(err[sensor.MEASURABLE_DELTA_T_MAX]) < 0.005 and err[1e5] < -0.03, err
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--delta-t", "3000", "--json"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["run", "--cycles", "1", "--settle-cycles", "1", "--delta-t", "1e5", "--json"]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "delta_T = 100000" in lines[0] and "3000" in lines[0]


def test_the_settling_beats_noise_is_skipped_not_held(monkeypatch):
    from mjflap.lab import sensor
    rng = np.random.default_rng(5)
    f, m = rng.normal(size=(1000, 3)), rng.normal(size=(1000, 3))
    whole = sensor.ft_sensor_reading(f, m, np.random.default_rng(7))[400:]
    monkeypatch.setattr(sensor, "SKIP_CHUNK", 97)          # skipped in several calls
    tail = sensor.ft_sensor_reading_tail(f[400:], m[400:], np.random.default_rng(7), skip=400)
    assert np.array_equal(whole, tail)
