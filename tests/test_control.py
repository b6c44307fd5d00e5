"""The per-beat LQR and the cascaded PID about a hover orbit: their closed loops are stable on the linear
beat map, and on the nonlinear vehicle they bring a perturbed hover back to the orbit that, open loop, it
leaves, from the exact state or from the estimate of noisy, late sensors; the sensors and the estimator
against plain references and the truth."""
import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle.control import beat_lqr, fly_hover, heading_orbit
from mjflap.vehicle.model import PRESETS, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state, stability
from mjflap.vehicle.trim import periodicity_error, trim

_SETUPS = {}


def _setup(name):
    if name not in _SETUPS:
        rig = FreeFlightRig(Vehicle(name))
        o = trim(rig=rig)
        _SETUPS[name] = (rig, o, beat_lqr(o, stability(o, rig)))
    return _SETUPS[name]


def _kicked(o):
    """The orbit's start moved 3 mm in x, -2 mm in y, 2 mm up, rolled and pitched 3 deg, at 5 cm/s forward."""
    d = np.zeros(len(COORDINATES))
    d[:3] = 0.003, -0.002, 0.002
    d[3], d[4], d[10] = np.radians(3.0), np.radians(-3.0), 0.05
    return perturbed_state((o.qpos, o.qvel, o.joint_acc), d)


@pytest.mark.parametrize("name", PRESETS)
def test_the_lqr_returns_a_kicked_hover_to_its_orbit(name):
    rig, o, lqr = _setup(name)
    assert np.abs(lqr.closed_loop).max() < 1.0
    start = _kicked(o)
    held = fly_hover(o, rig, start, 80, lqr)
    assert held.position_error[0] > 4e-3
    assert held.position_error[-1] < 1e-4                         # back within 0.1 mm
    tilt = np.linalg.norm(held.deviation[-1, 3:5])                # roll and pitch; the heading is not held
    assert tilt < np.radians(0.05)
    assert np.all(np.abs(held.drive[:, 0] - o.drive.amplitude_deg) < 30)
    free = fly_hover(o, rig, start, 40, None)
    assert free.position_error[-1] > 0.05                         # open loop the orbit is left
    again = fly_hover(o, rig, start, 80, lqr)
    assert np.array_equal(again.deviation, held.deviation)        # the same flight, bit for bit


def test_the_lqr_on_the_first_three_inputs_is_the_design_on_those_columns_alone():
    """``beat_lqr(..., inputs=3)`` (the drive as first shipped: no differential rotation phase) is the LQR of
    the same map with B cut to its first three columns, and its law leaves the fourth input alone."""
    from dataclasses import replace
    rig, o, lqr = _setup("paper-scale")
    s = stability(o, rig)
    three = beat_lqr(o, s, inputs=3)
    cut = beat_lqr(o, replace(s, drive=s.drive[:, :3]))
    assert lqr.gain.shape == (4, len(COORDINATES) - 1) and three.gain.shape == (3, len(COORDINATES) - 1)
    np.testing.assert_allclose(three.gain, cut.gain, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(three.integral_gain, cut.integral_gain, rtol=1e-12, atol=0.0)
    assert np.abs(three.closed_loop).max() < 1.0
    flown = fly_hover(o, rig, _kicked(o), 4, three)
    assert np.all(flown.drive[:, 3] == o.drive.rotation_phase_differential_deg)
    for bad in (0, 5, 2.5, True):
        with pytest.raises(InputError, match=r"inputs = .* is outside the allowed range \[1, 4\]"):
            beat_lqr(o, s, inputs=bad)
    np.testing.assert_array_equal(beat_lqr(o, s, inputs=np.int64(3)).gain, three.gain)   # numpy's integers too


def test_the_orbit_turned_to_any_heading_is_the_same_hover():
    """heading_orbit(orbit, q) is the orbit's start turned about the vertical: flown for a beat, it returns to
    itself as the orbit does."""
    rig, o, _ = _setup("hummingbird")
    q = np.array([np.cos(0.35), 0.0, 0.0, np.sin(0.35)])            # 40 deg of heading
    turned = heading_orbit(o, q)
    rig.set_state(*turned)
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    e = periodicity_error(turned, rig.flight_state()) / o.scales
    assert np.abs(e).max() < 1e-8
    assert not np.allclose(turned[1][:2], o.qvel[:2])


def test_bad_hover_input_is_refused():
    rig, o, lqr = _setup("hummingbird")
    with pytest.raises(InputError, match=r"beats = 0 is outside the allowed range \[1, 100000\]"):
        fly_hover(o, rig, (o.qpos, o.qvel, o.joint_acc), 0, lqr)
    # an estimate older than the 29.4 ms beat cannot be carried to the beat's start
    from mjflap.vehicle.control import latency_map
    with pytest.raises(InputError, match=r"latency = 40 ms is outside the allowed range \[0, 28.34\] ms"):
        latency_map(o, rig, 0.040, 1e-3)


def test_mjflap_hover_writes_its_folder_and_holds_the_kicked_vehicle(tmp_path, capsys):
    import json

    from mjflap import records
    from mjflap.cli import main
    from mjflap.vehicle.hover import HoverRecord
    from tests.test_schemas import validate
    out = tmp_path / "hover"
    assert main(["hover", "--vehicle", "hummingbird", "--seconds", "1", "--out", str(out)]) == 0
    assert "position error" in capsys.readouterr().out
    doc = json.loads((out / "hover.json").read_text())
    validate("hover", doc)
    h = records.from_json(HoverRecord, doc)
    assert h.beats == 34 and h.controller == "lqr" and h.trim_residual <= 1e-8
    assert h.position_max >= 3e-3 and h.final_position_error < 1e-4        # kicked 3 mm, and back
    rows = (out / "path.csv").read_text().splitlines()
    assert rows[0] == "t,x,y,z" and len(rows) == 1 + 34 * 400 // 10
    assert main(["hover", "--vehicle", "hummingbird", "--seconds", "1", "--controller", "none", "--json"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert free["final_position_error"] > 10 * h.final_position_error


def test_mjflap_hover_with_the_split_coupling_records_it(tmp_path, capsys):
    """``mjflap hover --split-added-inertia`` (in the paper air here, for speed: the split is the rig's, in any
    air; ``benchmarks/free_flight_lattice.py`` flies it in the vortex lattice it is for): the split rig's own
    orbit converges, the records say the split, and hover.json keeps its schema."""
    import json

    from mjflap.cli import main
    from mjflap.geometry.wing import AIR_DENSITY
    from mjflap.vehicle.rig import rotation_added_inertia
    from tests.test_schemas import validate
    out = tmp_path / "hover"
    assert main(["hover", "--split-added-inertia", "--seconds", "0.1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "position error" in printed and "kg m^2 of each rotation hinge's added inertia split" in printed
    doc = json.loads((out / "hover.json").read_text())
    validate("hover", doc)
    split = rotation_added_inertia(Vehicle("paper-scale").strips, AIR_DENSITY)
    assert doc["beats"] == 2 and doc["trim_residual"] <= 1e-8
    assert doc["added_inertia_split"] == pytest.approx(split, rel=1e-12) and split > 0
    assert np.isfinite(doc["position_rms"]) and doc["position_max"] >= 3e-3


@pytest.mark.parametrize("argv, says", [
    (["--seconds", "0"], "--seconds = 0.0 s is outside the allowed range (0, 600] s"),
    (["--tilt", "31"], "--tilt = 31.0 deg is outside the allowed range [0, 30] deg"),
    (["--offset", "-1"], "--offset = -1.0 mm is outside the allowed range [0, 50] mm"),
    (["--controller", "mpc"], "--controller = 'mpc' must be one of lqr, lqr-limited, pid, none"),
    (["--sensors", "perfect"], "--sensors = 'perfect' must be one of ideal, noisy"),
    (["--latency", "51"], "--latency = 51.0 ms is outside the allowed range [0, 50] ms"),
])
def test_mjflap_hover_refuses_bad_input_in_one_line(capsys, argv, says):
    from mjflap.cli import main
    assert main(["hover", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and "Traceback" not in captured.err


def test_the_lqr_with_integral_action_and_the_pid_are_stable_on_the_linear_map():
    from mjflap.vehicle.pid import cascaded_pid
    for name in PRESETS:
        rig, o, lqr = _setup(name)
        assert lqr.integral_gain is not None and lqr.closed_loop.size == 26
        assert np.abs(lqr.closed_loop).max() < 1.0
        st = stability(o, rig)
        assert np.abs(beat_lqr(o, st, position_scale=None, integral_beats=None).closed_loop).max() < 1.0
        pid = cascaded_pid(o, st)
        assert np.abs(pid.closed_loop).max() < 1.0 and pid.closed_loop.size == 28


def test_the_pid_loop_gains_place_the_three_poles():
    """Ackermann's formula against the poles it was asked for, on a random loop (a plain eigenvalue check)."""
    from mjflap.vehicle.pid import loop_gains
    rng = np.random.default_rng(4)
    block, b = np.eye(2) + 0.1 * rng.normal(size=(2, 2)), rng.normal(size=2)
    k = loop_gains(block, b, 6.0)
    A = np.zeros((3, 3))
    A[:2, :2], A[2, 0], A[2, 2] = block, 1.0, 1.0
    poles = np.linalg.eigvals(A - np.outer(np.r_[b, 0.0], k))
    np.testing.assert_allclose(np.sort_complex(poles).real, np.exp(-2 * np.pi / 6.0), atol=2e-4)
    assert np.abs(poles.imag).max() < 2e-4


@pytest.mark.slow
def test_the_pid_returns_a_kicked_hover_to_its_orbit():
    from mjflap.vehicle.pid import cascaded_pid
    rig, o, _ = _setup("paper-scale")
    pid = cascaded_pid(o, stability(o, rig))
    held = fly_hover(o, rig, _kicked(o), 120, pid)
    assert held.position_error[0] > 4e-3 and held.position_error[-1] < 5e-4
    assert np.linalg.norm(held.deviation[-1, 3:5]) < np.radians(0.2)


@pytest.fixture(scope="module")
def noisy_flights():
    """Paper-scale, 20 beats from the kick under the LQR from the noisy sensors' estimate: seed 3 twice,
    seed 4 once."""
    from mjflap.vehicle.control import latency_map
    from mjflap.vehicle.sensors import SensorSpec
    rig, o, lqr = _setup("paper-scale")
    carry = latency_map(o, rig, 5e-3, 1e-3)
    def fly(seed):
        return fly_hover(o, rig, _kicked(o), 20, lqr, sensors=SensorSpec(), seed=seed, carry=carry)
    return fly(3), fly(3), fly(4)


@pytest.mark.slow
def test_the_lqr_flies_from_the_noisy_estimate_the_same_for_a_seed(noisy_flights):
    a, b, c = noisy_flights
    assert np.array_equal(a.deviation, b.deviation) and np.array_equal(a.seen, b.seen)
    assert not np.array_equal(a.deviation, c.deviation)
    assert a.position_error[-1] < 0.5 * a.position_error[0]                  # held, not left
    pos, att = a.estimate_error.T
    assert pos.max() < 1e-3 and att.max() < np.radians(0.5)                  # the estimate at its own time
    exact = a.deviation[:-1]
    assert not np.allclose(a.seen[:, :3], exact[:, :3], atol=1e-9)            # it read the estimate, not the truth


def _still(n, dt, quat=(1.0, 0.0, 0.0, 0.0), nq=11, nv=10, nsens=6):
    t = np.arange(n) * dt
    qpos = np.zeros((n, nq))
    qpos[:, 3:7] = quat
    return t, qpos, np.zeros((n, nv)), np.zeros((n, nsens))


def test_the_imu_noise_and_bias_have_the_stated_size():
    """A vehicle at rest: the gyro reads its bias plus white noise of density sqrt(rate / 2), the
    accelerometer the reaction to gravity plus its own; each bias within its bound."""
    from mjflap.vehicle.sensors import Sensors, SensorSpec
    rig, _, _ = _setup("paper-scale")
    spec = SensorSpec()
    sn = Sensors(spec, rig.model, 7)
    dt = rig.timestep
    imu, mocap = sn.sample(*_still(200000, dt), dt)
    assert abs(imu.t.size - 200000 * dt * 1000) <= 2 and abs(mocap.t.size - 200000 * dt * 200) <= 2
    assert np.all(np.abs(sn.gyro_bias) <= spec.imu.gyro_bias) and np.all(np.abs(sn.accel_bias) <= spec.imu.accel_bias)
    np.testing.assert_allclose(imu.gyro.std(axis=0), spec.imu.gyro_sigma, rtol=0.05)
    np.testing.assert_allclose(imu.gyro.mean(axis=0), sn.gyro_bias, atol=5 * spec.imu.gyro_sigma / np.sqrt(imu.t.size))
    np.testing.assert_allclose(imu.accel.mean(axis=0), sn.accel_bias + [0.0, 0.0, 9.81],
                               atol=5 * spec.imu.accel_sigma / np.sqrt(imu.t.size))
    np.testing.assert_allclose(imu.accel.std(axis=0), spec.imu.accel_sigma, rtol=0.05)
    np.testing.assert_allclose(mocap.position.std(axis=0), spec.mocap.position_noise, rtol=0.1)
    np.testing.assert_allclose(imu.arrival - imu.t, spec.imu.latency)


def test_a_sample_is_not_used_before_it_arrives():
    from mjflap.vehicle.estimation import Estimator
    from mjflap.vehicle.sensors import Sensors, SensorSpec
    rig, o, _ = _setup("paper-scale")
    dt = rig.timestep
    sn = Sensors(SensorSpec.with_latency(0.01), rig.model, 1)
    est = Estimator(0.0, o.qpos, o.qvel, rig.model.opt.gravity, 200.0)
    imu, mocap = sn.sample(*_still(400, dt), dt)
    est.add(imu, mocap)
    est.update(imu.t[0] + 0.01 - 1e-6)
    assert est.state()[0] == 0.0
    est.update(imu.t[0] + 0.01)
    assert est.state()[0] == imu.t[0]


def test_the_estimator_tracks_the_true_flight_from_noise_free_sensors():
    """Ten open-loop beats of the orbit: with the noise, the biases and the latency set to zero, the
    estimate follows the truth (the accelerometer's mean specific force integrates to the integrator's own
    velocity change; the gyro is a point sample)."""
    from mjflap.vehicle.estimation import Estimator
    from mjflap.vehicle.sensors import ImuSpec, MocapSpec, Sensors, SensorSpec
    rig, o, _ = _setup("paper-scale")
    quiet = SensorSpec(ImuSpec(gyro_density=0, gyro_bias=0, accel_density=0, accel_bias=0, latency=0),
                       MocapSpec(position_noise=0, attitude_noise=0, latency=0))
    sn = Sensors(quiet, rig.model, 0)
    rig.set_state(o.qpos, o.qvel, o.joint_acc)
    est = Estimator(0.0, o.qpos, o.qvel, rig.model.opt.gravity, 200.0)
    cmd, dt = rig.vehicle.beat_commands(rig.model, o.drive), rig.timestep
    for _ in range(10):
        rec = rig.fly(cmd)
        est.add(*sn.sample(rec.t, rec.qpos, rec.qvel, rec.sensordata, dt))
        est.update(rec.t[-1] + dt)
        t_e, p, v, q, w = est.state()
        j = int(round((t_e - rec.t[0]) / dt))
        assert np.abs(p - rec.qpos[j, :3]).max() < 1e-5
        assert np.abs(v - rec.qvel[j, :3]).max() < 5e-4
        # w = gyro - the bias estimate, which takes up the trapezoidal turn's error against the motion capture
        assert np.abs(w - rec.qvel[j, 3:6]).max() < 1e-2
        assert 2.0 * np.arccos(min(1.0, abs(q @ rec.qpos[j, 3:7]))) < 2e-3         # rad


def test_the_thorax_drive_clip_takes_fewer_inputs_and_holds_the_rest():
    """``_clipped_thorax`` with the first k of the thorax drive's inputs (an LQR designed on k) is the clip of
    the same change padded with zeros: the inputs past k keep the base drive's values."""
    from mjflap.vehicle.control import _clipped_thorax
    from mjflap.vehicle.model import ThoraxDrive
    base = ThoraxDrive(20.0, bias_deg=1.0, differential_deg=0.5, bias_differential_deg=-0.4)
    u = np.radians([1.0, -2.0, 0.3])
    got = _clipped_thorax(base, u)
    assert got == _clipped_thorax(base, np.append(u, 0.0))
    assert got.bias_differential_deg == base.bias_differential_deg and got.amplitude_deg == pytest.approx(21.0)
