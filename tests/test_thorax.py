"""The insect-thorax model: Fig. 4's steady state, passive rotation, energy, detection, hand-off."""
import json
import math

import mujoco
import numpy as np
import pytest

from mjflap.aero import get_model
from mjflap.errors import InputError, SimulationError
from mjflap.geometry.kinematics import HARMONICS_FILE, KinematicParams, load_harmonics
from mjflap.lab.rig import ROTATION_JOINT
from mjflap.thorax.params import ThoraxParams, load_thorax_params
from mjflap.thorax.rig import ThoraxRig
from mjflap.thorax.steady_state import harmonics_document, simulate_thorax, write_harmonics


def test_fig4_steady_state(thorax_default):
    r = thorax_default
    assert r.change_deg < r.tolerance_deg and r.cycles < 50
    assert 80.0 <= r.theta_f_deg <= 100.0
    rot = r.rotation
    # Flat near +-60 deg through the flapping phase, in the paper's sign convention.
    assert abs(rot.theta_r_down_deg - 60.0) < 3.0 and abs(rot.theta_r_up_deg + 60.0) < 3.0
    assert rot.flatness_deg < 3.0
    # A passive flip at each stroke end: theta_r changes sign exactly twice per beat.
    thr = r.steady.theta[:, 1]
    assert np.count_nonzero(np.sign(thr) != np.sign(np.roll(thr, 1))) == 2
    assert 0.02 < rot.flip_duration < 0.3
    # Downstroke (dtheta_f < 0) flies with theta_r > 0 where the wing is on its plateau.
    on_plateau = np.abs(np.degrees(thr)) > 55
    down = r.steady.dtheta[:, 0] < 0
    assert np.all(thr[on_plateau & down] > 0) and np.all(thr[on_plateau & ~down] < 0)
    # Not a pure sinusoid: third-harmonic content well above the fit's numerical floor.
    h = r.harmonics
    assert h.c[2] / h.c[0] > 0.02
    assert r.metrics.CL > 0 and r.metrics.L_over_D > 0


def test_energy_balance_closes(thorax_default):
    e = thorax_default.energy
    assert abs(e.mismatch) < 0.01
    assert e.drive > 0 and e.aero > 0 and e.damping > 0 and e.clamp >= 0


def test_no_actuator_acts_on_the_rotation_hinge():
    m = ThoraxRig(ThoraxParams()).model
    rot = m.joint(ROTATION_JOINT).id
    assert m.nu == 1
    assert m.actuator_trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_trnid[0, 0] != rot
    assert m.joint(int(m.actuator_trnid[0, 0])).name == "excitation"


def test_rotation_is_passive_it_changes_with_the_air_and_the_damping(thorax_default):
    # 100x mu_r: the hinge can no longer follow the loads; the wing stays near edge-on to its
    # path (theta_r of a few deg, alpha ~ 88 deg) instead of flipping onto the clamp.
    damped = simulate_thorax(ThoraxParams(mu_r=1e-3))
    assert damped.rotation is None or abs(damped.rotation.theta_r_down_deg) < 30
    assert damped.theta_f_deg < 0.5 * thorax_default.theta_f_deg
    # No air: nothing damps the flap, and the motion never settles into the Fig. 4 beat.
    with pytest.raises(SimulationError, match="did not reach a periodic steady state"):
        simulate_thorax(physics="none", max_cycles=60)


def test_steady_state_detection_fails_loudly_without_dissipation():
    with pytest.raises(SimulationError, match=r"did not reach a periodic steady state in 20 beats: .* deg"):
        simulate_thorax(ThoraxParams(mu_r=0.0, clamp_timeconst=0.0), physics="none", max_cycles=20)


def test_springs_are_the_papers_polynomials():
    p = ThoraxParams()
    rig = ThoraxRig(p)
    m = rig.model
    d = mujoco.MjData(m)
    q = {n: m.joint(n).qposadr[0] for n in ("excitation", "flap", "rotation")}
    star = math.radians(p.theta_r_star_deg)
    for th_e, th_f, th_r in ((0.3, -0.4, 0.5), (0.1, 0.9, star + 0.05), (-0.2, 0.2, -star - 0.1)):
        d.qpos[q["excitation"]], d.qpos[q["flap"]], d.qpos[q["rotation"]] = th_e, th_f, th_r
        mujoco.mj_forward(m, d)
        x = th_e - th_f
        clamp = p.kr3 * math.copysign(max(abs(th_r) - star, 0.0), th_r)
        assert d.qfrc_passive[m.joint("flap").dofadr[0]] == pytest.approx(p.kf1 * x + p.kf2 * x ** 3, rel=1e-12)
        assert d.qfrc_passive[m.joint("rotation").dofadr[0]] == pytest.approx(
            -(p.kr1 * th_r + p.kr2 * th_r ** 3 + clamp), rel=1e-12)
    # Eq. 12's inertia about B: the mass matrix at theta_r = 0 is [[J_z, J_yz], [J_yz, J_y]].
    d.qpos[:] = 0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    f, r = m.joint("flap").dofadr[0], m.joint("rotation").dofadr[0]
    assert M[f, f] == pytest.approx(p.jz, rel=1e-6) and M[r, r] == pytest.approx(p.jy, rel=1e-9)
    assert M[f, r] == pytest.approx(p.jyz, rel=1e-9)


def test_compiled_loop_equals_the_python_reference_on_the_thorax():
    recs = []
    for loop in ("compiled", "python"):
        rig = ThoraxRig(ThoraxParams(steps_per_cycle=1000))
        recs.append(rig.advance(2, get_model("paper"), rig.strips(20), 1.2, loop=loop))
    a, b = recs
    for name in ("theta", "dtheta", "theta_e", "drive_torque", "clamp_torque", "aero_moment"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)


def test_deterministic(thorax_default):
    again = simulate_thorax()
    np.testing.assert_array_equal(again.steady.theta, thorax_default.steady.theta)


def test_committed_flap_shape_is_the_thorax_fit(thorax_default, tmp_path):
    """models/flapper/flap_harmonics.json is `make harmonics` output, not typed."""
    committed = json.loads(open(HARMONICS_FILE, encoding="utf-8").read())
    fresh = harmonics_document(thorax_default)
    assert committed["thorax_params"] == fresh["thorax_params"]
    # As complex amplitudes: the phase of the (vanishing) second harmonic is not meaningful.
    def phasors(rows):
        return np.array([r["c_over_c1"] * np.exp(1j * r["theta_n_rad"]) for r in rows])
    np.testing.assert_allclose(phasors(committed["harmonics"]), phasors(fresh["harmonics"]), atol=1e-6)
    # ... and it is what the flapper flies by default.
    assert KinematicParams().harmonics == load_harmonics(HARMONICS_FILE)
    path = tmp_path / "h.json"
    write_harmonics(thorax_default, str(path))
    h = [{"c_over_c1": a, "theta_n_rad": p} for a, p in load_harmonics(str(path))]
    np.testing.assert_allclose(phasors(h), phasors(committed["harmonics"]), atol=1e-6)


def test_bad_parameters_are_refused(tmp_path):
    with pytest.raises(InputError, match=r"theta_e = 120.* \[0.1, 90\] deg"):
        ThoraxParams(theta_e_deg=120)
    for tiny in ({"theta_e_deg": 1e-5}, {"span": 1e-10}):      # flown to a trivially "steady" nothing before
        with pytest.raises(InputError, match="outside the allowed range"):
            ThoraxParams(**tiny)
    with pytest.raises(InputError, match="jyz"):
        ThoraxParams(jyz=1e-5)
    with pytest.raises(InputError, match="clamp_timeconst"):
        ThoraxParams(clamp_timeconst=1e-6)
    bad = tmp_path / "p.json"
    bad.write_text('{"kr3": 0.2, "stiffness": 1}')
    with pytest.raises(InputError, match="unknown parameter"):
        load_thorax_params(str(bad))
    good = tmp_path / "q.json"
    good.write_text('{"kr3": 0.2, "theta_e_deg": 25}')
    assert load_thorax_params(str(good)) == ThoraxParams(kr3=0.2, theta_e_deg=25)


@pytest.mark.parametrize("physics", ["sane-dickinson", "mujoco-fluid"])
def test_power_required_is_the_full_minus_m_dot_omega(physics):
    """Models with chordwise forces have M_x != 0: the cycle power of analysis.force_series must
    still equal the energy balance's -M . omega (a review found P_flap missing the M_x term)."""
    r = simulate_thorax(physics=physics)
    assert r.metrics.P_total == pytest.approx(r.energy.aero, rel=1e-9)
    assert abs(r.energy.mismatch) < 0.01


def _beat(k, n=8):
    from mjflap.thorax.rig import ThoraxRecording
    t = (k * n + np.arange(n)) * 0.01
    col = np.full(n, float(k))
    return ThoraxRecording(t=t, theta=np.stack([col, -col], 1), dtheta=np.stack([col, col], 1), theta_e=col,
                           dtheta_e=col, drive_torque=col, clamp_torque=col, aero_force=np.zeros((n, 3)) + k,
                           aero_moment=np.zeros((n, 3)), timestep=0.01, f=1.0 / (n * 0.01), samples_per_cycle=n,
                           wake=(k,))


def test_phase_average_and_concatenation_of_beats():
    """The stateful air's steady beat is the step-by-step mean of the window's beats on the last
    beat's clock (and wake); its cycle means run over all of them, concatenated."""
    from mjflap.thorax.steady_state import _concatenate, _phase_average
    beats = [_beat(k) for k in (1, 2, 6)]
    avg = _phase_average(beats)
    assert np.array_equal(avg.theta[:, 0], np.full(8, 3.0)) and np.array_equal(avg.theta[:, 1], np.full(8, -3.0))
    assert np.array_equal(avg.t, beats[-1].t) and avg.wake == (6,) and avg.samples_per_cycle == 8
    whole = _concatenate(beats)
    assert whole.t.shape == (24,) and np.array_equal(whole.drive_torque[8:16], np.full(8, 2.0))
    assert _phase_average(beats[:1]) is beats[0] and _concatenate(beats[:1]) is beats[0]


def test_a_stateful_air_needs_two_windows_of_beats():
    with pytest.raises(InputError, match="max_cycles = 5"):
        simulate_thorax(physics="vortex-lattice", max_cycles=5)


def test_window_drift_against_its_noise_and_a_transient():
    """Independent jitter alone drifts by ~sigma sqrt(2 / W) (sigma 1 deg, W 10: 0.447 deg); a
    shift shows in full; a window still in its start-up transient does not widen the jitter."""
    from mjflap.thorax.steady_state import window_drift
    rng = np.random.default_rng(7)
    W, n = 10, 400
    sigma = math.radians(1.0)
    a, b = rng.normal(0, sigma, (W, n, 2)), rng.normal(0, sigma, (W, n, 2))
    drift, jitter = window_drift(a, b)
    assert jitter == pytest.approx(math.sqrt((W - 1) / W), rel=0.03)     # scatter about the window's own mean
    assert drift == pytest.approx(math.sqrt(2 / W), rel=0.05)
    drift, _ = window_drift(a, b + math.radians(3.0))
    assert drift == pytest.approx(3.0, rel=0.05)
    transient = a + math.radians(20.0) * np.linspace(1, 0, W)[:, None, None]
    assert window_drift(transient, b)[1] == pytest.approx(window_drift(a, b)[1], rel=0.05)
