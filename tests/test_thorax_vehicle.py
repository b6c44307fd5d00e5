"""Thorax actuation of the free-flight vehicle (mjflap.vehicle.model, rig, trim): each wing on the thorax's
excitation hinge, flapping spring and clamp, its rotation passive. Held still, the vehicle's wing beats as
the fixed-rig thorax (mjflap.thorax.steady_state) does at the same design, an independent build of the
same model (its own MJCF, step loop and start); free, it trims to a hover orbit."""
import json
import math

import numpy as np
import pytest
from fault_helpers import _cli, _one_line

from mjflap import records
from mjflap.errors import InputError
from mjflap.thorax.params import THETA_E_MIN_DEG, load_thorax_params
from mjflap.thorax.steady_state import simulate_thorax
from mjflap.vehicle.model import THORAX_DESIGN, ThoraxDrive, Vehicle, WingDrive
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.trim import TrimRecord, periodicity_error
from tests.test_schemas import validate

DESIGN = load_thorax_params(THORAX_DESIGN)
HELD_BEATS = 16
"""Beats the held wing flies before the one compared (the fixed-rig thorax settles to 1e-3 deg in fewer)."""
_HELD = {}


def _held(amplitude_deg: float):
    """(rig, the steady beat's FlightRecord) of the thorax vehicle held still: its body 1e6 kg and 1e4 kg m^2
    without gravity, so the wings' reactions cannot move it, flown from the fixed rig's start (the flap
    spring relaxed at Theta_e) for HELD_BEATS beats at the drive Theta_e = ``amplitude_deg``."""
    if amplitude_deg not in _HELD:
        v = Vehicle("paper-scale", actuation="thorax")
        v.spec.option.gravity = [0.0, 0.0, 0.0]
        body = v.spec.body("body")
        body.mass, body.inertia = 1e6, [1e4, 1e4, 1e4]
        rig = FreeFlightRig(v)
        m = rig.model
        jq, _ = rig.joint_indices()
        q = m.key("rest").qpos.copy()
        for w, (sign, name) in enumerate(zip((1.0, -1.0), v.excitation_names())):
            q[m.joint(name).qposadr[0]] = q[jq[2 * w]] = sign * math.radians(amplitude_deg)
        rig.set_state(q, np.zeros(m.nv))
        cmd = v.beat_commands(m, ThoraxDrive(amplitude_deg))
        rig.fly(np.tile(cmd, (HELD_BEATS, 1)), every=cmd.shape[0])
        _HELD[amplitude_deg] = (rig, rig.fly(cmd))
    return _HELD[amplitude_deg]


def test_a_design_given_in_memory_is_named_by_its_values_digest():
    """Two ``ThoraxParams`` given in memory were both recorded as "ThoraxParams" (trim.json, hover.json, trials.json
    told them apart by nothing): the source now carries the values' digest, equal for equal values."""
    from mjflap.vehicle.model import params_digest, thorax_design
    other = DESIGN.with_(kf1=1.01 * DESIGN.kf1)
    (a, sa), (b, sb), (c, sc) = (thorax_design(p) for p in (DESIGN, other, DESIGN.with_()))
    assert a == DESIGN and b == other and sa != sb and sa == sc == f"ThoraxParams {params_digest(DESIGN)}"
    assert sa.startswith("ThoraxParams sha256:") and len(sa) == len("ThoraxParams sha256:") + 12
    with pytest.raises(InputError, match=r"thorax = 3 must be a thorax design file's path, a ThoraxParams or None"):
        thorax_design(3)            # was "parameter file '3' does not exist"
    with pytest.raises(InputError, match=r"thorax = \{'kf1': 1\} must be"):
        Vehicle("paper-scale", actuation="thorax", thorax={"kf1": 1})


def test_a_bad_value_in_a_design_file_names_the_file(tmp_path):
    """``{"kf1": true}`` said "kf1 = True is not a number", naming no file; a refusal that names it already is
    left as it is."""
    bad = tmp_path / "design.json"
    bad.write_text('{"kf1": true}')
    with pytest.raises(InputError) as e:
        Vehicle("paper-scale", actuation="thorax", thorax=bad)          # a path object, as a string
    assert str(e.value) == f"thorax design {str(bad)!r}: kf1 = True is not a number"
    with pytest.raises(InputError) as e:
        Vehicle("paper-scale", actuation="thorax", thorax=str(tmp_path / "none.json"))
    assert str(e.value).count("none.json") == 1 and "does not exist" in str(e.value)


def test_the_thorax_vehicle_carries_the_designs_thorax_and_no_rotation_actuator():
    v = Vehicle("paper-scale", actuation="thorax")
    m = v.spec.compile()
    assert v.thorax == DESIGN and v.thorax_source == "models/thorax/designed.json"
    # the drives act on the excitation hinges only: nothing turns the flap or the rotation hinge directly
    driven = {m.joint(int(m.actuator_trnid[a, 0])).name for a in range(m.nu)}
    assert driven == {"left_excitation", "right_excitation"}
    star = math.radians(DESIGN.theta_r_star_deg)
    for side in ("left", "right"):
        # the springs, damper and clamp as models/thorax writes them (mjflap.thorax.rig.ThoraxRig)
        assert list(v.spec.joint(f"{side}_rotation").stiffness) == [DESIGN.kr1, 0.0, DESIGN.kr2]
        assert m.dof_damping[m.joint(f"{side}_rotation").dofadr[0]] == DESIGN.mu_r
        assert list(v.spec.tendon(f"{side}_flapping_spring").stiffness) == [DESIGN.kf1, 0.0, DESIGN.kf2]
        clamp = m.tendon(f"{side}_rotation_clamp").id
        assert m.tendon_stiffness[clamp] == DESIGN.kr3 and m.tendon_limited[clamp]
        np.testing.assert_allclose(m.tendon_range[clamp], [-star, star], rtol=1e-12)
        np.testing.assert_allclose(m.tendon_solref_lim[clamp], [DESIGN.clamp_timeconst, 1.0])
    assert m.opt.timestep == pytest.approx(DESIGN.timestep, rel=1e-12) and v.steps_per_beat == DESIGN.steps_per_cycle
    assert m.opt.integrator == 0                                  # Euler, as the thorax model
    # the same body as the servo vehicle: only the two drive rotors' negligible mass is added
    servo = Vehicle("paper-scale").spec.compile()
    assert m.body_subtreemass[1] == pytest.approx(servo.body_subtreemass[1], abs=3e-6)


def test_a_thorax_drive_mirrors_the_right_wing_and_refuses_out_of_range_inputs():
    v = Vehicle("paper-scale", actuation="thorax")
    m = v.spec.compile()
    left, right = m.actuator("left_excitation").id, m.actuator("right_excitation").id
    cmd = v.beat_commands(m, ThoraxDrive(20.0, bias_deg=3.0))
    np.testing.assert_array_equal(cmd[:, right], -cmd[:, left])
    # the mean command is the bias (the feedforward terms average out over a whole beat)
    assert np.mean(cmd[:, left]) == pytest.approx(math.radians(3.0), abs=1e-9)
    split = v.beat_commands(m, ThoraxDrive(20.0, differential_deg=4.0))
    assert np.ptp(split[:, left]) > np.ptp(split[:, right])
    with pytest.raises(InputError, match="ThoraxDrive"):
        v.beat_commands(m, WingDrive(60.0))
    for bad in ({"amplitude_deg": 0.0}, {"amplitude_deg": 95.0}, {"amplitude_deg": 20.0, "bias_deg": 50.0},
                {"amplitude_deg": 2.0, "differential_deg": 8.0}):
        with pytest.raises(InputError):
            ThoraxDrive(**bad)


def test_the_cascaded_pid_refuses_a_thorax_vehicle_in_one_line(capsys, tmp_path):
    """The PID pairs its loops with the servo drive's inputs; the thorax's four are the LQR's. Refused before
    any trim (the library's check and the command's, exit 2, nothing written)."""
    from types import SimpleNamespace

    from mjflap.vehicle.pid import cascaded_pid
    with pytest.raises(InputError, match="servo drive's amplitude, offset"):
        cascaded_pid(None, SimpleNamespace(record=SimpleNamespace(actuation="thorax")))
    out = tmp_path / "out"
    code, _, err = _cli(capsys, "hover", "--actuation", "thorax", "--controller", "pid", "--out", out)
    assert code == 2 and "lqr or none" in _one_line(err) and not out.exists()


@pytest.mark.parametrize("beta_deg", [0.0, 20.0])
def test_a_few_free_beats_are_finite_and_mirror_symmetric(beta_deg):
    v = Vehicle("paper-scale", actuation="thorax", thorax=DESIGN.with_(beta_deg=beta_deg))
    rig = FreeFlightRig(v)
    rig.set_state(rig.model.key("rest").qpos, np.zeros(rig.model.nv))
    rec = rig.fly(np.tile(v.beat_commands(rig.model, v.nominal_drive()), (3, 1)), every=100)
    assert np.all(np.isfinite(rec.qpos)) and np.all(np.isfinite(rec.force))
    # mirror-symmetric, the stroke planes tilted or not: no sideways force, roll or yaw
    assert np.abs(rec.force[:, 1]).max() < 1e-9 and np.abs(rec.qvel[:, [3, 5]]).max() < 1e-9


@pytest.mark.slow
def test_held_still_the_lift_grows_as_the_flap_amplitude_squared():
    # held still, at the design's drive and 25 % below it (both on the thorax's resonant branch): quasi-steady
    # air at a fixed frequency and a near-equal plateau of the passive rotation lifts as Theta_f^2, within 5 %
    beats = {}
    for amp in (DESIGN.theta_e_deg, 0.75 * DESIGN.theta_e_deg):
        rig, beat = _held(amp)
        flap = beat.qpos[:, rig.joint_indices()[0][0]]
        beats[amp] = (0.5 * np.ptp(flap), beat.mean_force[2])
    (a_hi, l_hi), (a_lo, l_lo) = beats[DESIGN.theta_e_deg], beats[0.75 * DESIGN.theta_e_deg]
    assert a_hi > a_lo and l_hi > l_lo > 0
    assert (l_lo / l_hi) / (a_lo / a_hi) ** 2 == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
def test_held_still_the_thorax_vehicle_beats_as_the_fixed_rig_thorax():
    """Two builds of the paper's thorax at the shipped design: models/thorax flown by the lab's step loop
    (simulate_thorax) and the vehicle's MjSpec build flown by the free-flight loop with its body held. They
    share ThoraxParams, the planform and the aero kernel, not the MJCF, the loop or the start. Tolerances:
    0.1 deg on the flap amplitude and the rotation's extremes, 0.5 % on the mean vertical force."""
    fixed = simulate_thorax(DESIGN)
    rig, beat = _held(DESIGN.theta_e_deg)
    jq, _ = rig.joint_indices()
    flap, rot = np.degrees(beat.qpos[:, jq[0]]), np.degrees(beat.qpos[:, jq[1]])
    f_flap, f_rot = np.degrees(fixed.steady.theta[:, 0]), np.degrees(fixed.steady.theta[:, 1])
    assert 0.5 * np.ptp(flap) == pytest.approx(0.5 * np.ptp(f_flap), abs=0.1)
    assert rot.max() == pytest.approx(f_rot.max(), abs=0.1) and rot.min() == pytest.approx(f_rot.min(), abs=0.1)
    # one wing's vertical force on the fixed rig; the vehicle has two
    assert beat.mean_force[2] == pytest.approx(2.0 * fixed.metrics.Fv, rel=5e-3)


@pytest.mark.slow
def test_the_thorax_vehicle_trims_to_a_hover_orbit(thorax_orbit):
    rig, o = thorax_orbit
    r = o.record
    assert r.converged and r.residual <= 1e-8 and r.cpu_s < 60.0
    assert abs(r.vertical_force_over_weight - 1.0) < 1e-3
    assert r.actuation == "thorax" and r.thorax_design == "models/thorax/designed.json"
    # the preset weighs 80 % of what the designed thorax lifts at its drive: it hovers on less
    assert 0.0 < r.excitation_amplitude_deg < DESIGN.theta_e_deg
    assert isinstance(o.drive, ThoraxDrive) and o.drive.amplitude_deg == r.excitation_amplitude_deg
    # the rotation is passive and flips: it swings past the clamp angle on both strokes
    assert r.rotation_range_deg[0] < -DESIGN.theta_r_star_deg and r.rotation_range_deg[1] > DESIGN.theta_r_star_deg
    s0 = (o.qpos, o.qvel, o.joint_acc)
    rig.set_state(*s0)
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    assert np.abs(periodicity_error(s0, rig.flight_state()) / o.scales).max() <= 1e-8
    doc = json.loads(records.dumps(r))
    validate("trim", doc)
    assert records.from_json(TrimRecord, doc).excitation_amplitude_deg == r.excitation_amplitude_deg


def test_a_servo_trim_record_keeps_its_old_fields_and_says_servo():
    assert TrimRecord.__dataclass_fields__["actuation"].default == "servo"
    assert TrimRecord.__dataclass_fields__["thorax_design"].default is None


@pytest.mark.parametrize("argv, said", [
    (["--actuation", "thorax", "--thorax", "{missing}"], "does not exist"),
    (["--actuation", "thorax", "--thorax", "{bad_json}"], ""),
    (["--actuation", "thorax", "--thorax", "{out_of_range}"], "kf1"),
    (["--actuation", "thorax", "--thorax", "{unknown}"], "unknown parameter"),
    (["--thorax", "{good}"], "actuation"),
    (["--actuation", "thorax", "--vehicle", "hummingbird"], "paper-scale"),
    (["--actuation", "muscle"], "servo, thorax"),
], ids=["missing", "bad-json", "out-of-range", "unknown-key", "servo-with-design", "hummingbird", "bad-kind"])
def test_a_bad_thorax_choice_is_one_line_exit_2_nothing_written(argv, said, tmp_path, capsys):
    files = {"missing": tmp_path / "none.json", "bad_json": tmp_path / "bad.json",
             "out_of_range": tmp_path / "range.json", "unknown": tmp_path / "unknown.json", "good": THORAX_DESIGN}
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "range.json").write_text('{"kf1": -1}')
    (tmp_path / "unknown.json").write_text('{"stiffness": 1}')
    out = tmp_path / "out"
    code, _, err = _cli(capsys, "trim", *[a.format(**files) for a in argv], "--out", out)
    assert code == 2
    line = _one_line(err)
    assert line.startswith("mjflap: error:") and said in line
    assert not out.exists()


@pytest.mark.slow
def test_the_thorax_trims_newton_step_finishes_from_near_the_orbit(thorax_orbit):
    """_ThoraxShooting.solve, the fallback where hybr stalls: from the orbit's unknowns moved by 1e-4 of each
    one's scale it reaches the trim's tolerance again."""
    from mjflap.vehicle.trim import MAX_NEWTON, RESIDUAL_TOLERANCE, _pitch, _ThoraxShooting
    rig, o = thorax_orbit
    shoot = _ThoraxShooting(rig)
    q, v, a = o.qpos, o.qvel, o.joint_acc
    jq, jv, eq, ev = shoot.jq, shoot.jv, shoot.eq, shoot.ev
    p = np.array([_pitch(q[3:7]), v[0], v[2], v[4], q[jq[0]], q[jq[1]], q[eq[0]], v[jv[0]], v[jv[1]], v[ev[0]],
                  a[0], a[1], math.radians(o.drive.amplitude_deg), math.radians(o.drive.bias_deg)])
    x = p / shoot.x_scale
    assert np.abs(shoot.residual(x)).max() <= RESIDUAL_TOLERANCE
    moved = x + 1e-4 * np.where(np.arange(x.size) % 2 == 0, 1.0, -1.0)
    assert np.abs(shoot.residual(moved)).max() > 1e3 * RESIDUAL_TOLERANCE
    x1, steps = shoot.solve(moved, RESIDUAL_TOLERANCE)
    assert np.abs(shoot.residual(x1)).max() <= 0.1 * RESIDUAL_TOLERANCE and steps <= MAX_NEWTON


def _body_rows(n):
    from mjflap.vehicle.stability import velocity_start
    iv = velocity_start(n)
    return np.r_[0:6, iv:iv + 6]


@pytest.mark.slow
def test_the_thorax_vehicles_stability_is_taken_in_its_own_state(thorax_orbit, thorax_stability):
    """28 coordinates (each wing's excitation hinge too), 4 drive inputs; the still air's symmetries: the
    position columns are the identity, and the mirror-symmetric orbit keeps the longitudinal and lateral
    derivatives apart; the record validates against its schema."""
    from mjflap.vehicle.stability import THORAX_DRIVE_INPUTS, THORAX_STEP, StabilityRecord, coordinates
    rig, o = thorax_orbit
    s = thorax_stability
    names = coordinates(rig.model)
    assert len(names) == 28 == o.scales.size and {"left_excitation", "right_excitation_rate"} <= set(names)
    assert s.monodromy.shape == (28, 28) and s.drive.shape == (28, 4) and s.multipliers.shape == (28,)
    scaled = s.monodromy * o.scales[None, :] / o.scales[:, None]
    np.testing.assert_allclose(scaled[:, :3], np.eye(28)[:, :3], atol=1e-6)
    assert np.sum(np.abs(s.multipliers - 1.0) < 1e-5) >= 3        # x, y, z
    D = s.derivatives
    for i in range(3):                                              # X_u, Y_v, Z_w oppose the motion
        assert D[i, i] < 0.0
    scale = np.abs(D).max()
    for row, cols in (((0, 2, 4), (1, 3, 5)), ((1, 3, 5), (0, 2, 4))):
        assert np.abs(D[np.ix_(row, cols)]).max() < 1e-6 * scale
    # a mirror-symmetric drive change moves no lateral coordinate, a differential no longitudinal one
    lateral = [names.index(c) for c in ("y", "roll", "yaw", "vy", "p", "r")]
    longitudinal = [names.index(c) for c in ("x", "z", "pitch", "vx", "vz", "q")]
    Bs = s.drive / o.scales[:, None]
    assert np.abs(Bs[np.ix_(lateral, [0, 1])]).max() < 1e-6 * np.abs(Bs[:, :2]).max()
    assert np.abs(Bs[np.ix_(longitudinal, [2, 3])]).max() < 1e-6 * np.abs(Bs[:, 2:]).max()
    r = s.record
    assert r.actuation == "thorax" and r.coordinates == list(names) and r.step == THORAX_STEP
    assert r.drive_inputs == list(THORAX_DRIVE_INPUTS) and r.beat_maps == 2 * 28 + 2 * 4
    doc = json.loads(records.dumps(r))
    validate("stability", doc)
    assert records.from_json(StabilityRecord, doc).drive_inputs == list(THORAX_DRIVE_INPUTS)


@pytest.mark.slow
def test_the_thorax_step_sees_the_maps_slope_where_a_tiny_one_sees_the_clamps_steps(thorax_orbit, thorax_stability):
    """Why THORAX_STEP: the beat map's change under a 1 deg bias (a secant, the size a controller uses) is
    the drive matrix's at THORAX_STEP within 10 % on the body's coordinates, while a central difference at
    the servo vehicle's 1e-6 is off by more than half of it (the clamp's soft limit engages at a physics
    step that the tiny change does not move)."""
    from dataclasses import replace

    from mjflap.vehicle.stability import STEP
    rig, o = thorax_orbit
    s0, body = (o.qpos, o.qvel, o.joint_acc), _body_rows(o.scales.size)

    def beat(bias_deg):
        rig.set_state(*s0)
        rig.fly(rig.vehicle.beat_commands(rig.model, replace(o.drive, bias_deg=bias_deg)))
        return periodicity_error(s0, rig.flight_state())[body] / o.scales[body]
    secant = (beat(1.0) - beat(-1.0)) / (2.0 * math.radians(1.0))
    tiny = (beat(math.degrees(STEP)) - beat(-math.degrees(STEP))) / (2.0 * STEP)
    at_step = thorax_stability.drive[body, 1] / o.scales[body]
    big = np.abs(secant).max()
    assert np.abs(at_step - secant).max() < 0.1 * big
    assert np.abs(tiny - secant).max() > 0.5 * big


@pytest.mark.slow
def test_the_monodromy_matrix_predicts_a_thorax_beat_kicked_in_the_bodys_motion(thorax_orbit, thorax_stability):
    """A kick of 2e-2 of each scale in the body's velocity and angular velocity, flown for a beat, ends at
    Phi d on the body's coordinates within 5 % of the largest change (the clamp's steps make the map rough
    below THORAX_STEP, so this is a secant check, not a second-order one)."""
    from mjflap.vehicle.stability import perturbed_state, velocity_start
    rig, o = thorax_orbit
    n, body = o.scales.size, _body_rows(o.scales.size)
    iv = velocity_start(n)
    d = np.zeros(n)
    d[iv:iv + 6] = 2e-2 * o.scales[iv:iv + 6] * np.array([1.0, -1.0, 0.5, 1.0, -1.0, 0.5])
    s0 = (o.qpos, o.qvel, o.joint_acc)
    rig.set_state(*perturbed_state(s0, d))
    rig.fly(rig.vehicle.beat_commands(rig.model, o.drive))
    got = periodicity_error(s0, rig.flight_state())[body] / o.scales[body]
    predicted = (thorax_stability.monodromy @ d)[body] / o.scales[body]
    assert np.abs(got - predicted).max() < 0.05 * np.abs(got).max()


@pytest.mark.slow
def test_the_thorax_lqr_sets_each_wings_amplitude_and_bias_and_holds_a_longitudinal_kick(thorax_orbit,
                                                                                        thorax_stability):
    """The LQR on the thorax's four inputs, heading held: its linear closed loop is stable, and flown from 3 mm
    off the orbit along x it comes back within 1 mm in 40 beats (2.1 s), its attitude error 1 deg RMS and
    2 deg at most, every drive in its ThoraxDrive range; the same flight twice is the same flight. (A roll
    kick it does not hold: docs/background/free-flight.md#thorax-hover.)"""
    from mjflap.vehicle.control import beat_lqr, fly_hover
    from mjflap.vehicle.stability import perturbed_state
    rig, o = thorax_orbit
    lqr = beat_lqr(o, thorax_stability)
    assert lqr.gain.shape == (4, 28) and lqr.holds_heading and np.abs(lqr.closed_loop).max() < 1.0
    d = np.zeros(o.scales.size)
    d[0] = 3e-3
    start = perturbed_state((o.qpos, o.qvel, o.joint_acc), d)
    f = fly_hover(o, rig, start, 40, lqr)
    assert f.deviation.shape == (41, 28) and f.drive.shape == (40, 4)
    att = np.degrees(f.attitude_error)
    assert f.position_error[-1] < 1e-3 and np.sqrt(np.mean(att ** 2)) < 1.0 and att.max() < 2.0
    for row in f.drive:
        ThoraxDrive(*row)                       # raises outside the drive's ranges
    assert np.ptp(f.drive[:, 0]) > 0.05 and np.ptp(f.drive[:, 1]) > 0.05     # it does steer the drive
    again = fly_hover(o, rig, start, 40, lqr)
    np.testing.assert_array_equal(again.deviation, f.deviation)


@pytest.mark.slow
def test_mjflap_hover_flies_the_thorax_vehicle_and_writes_its_folder(thorax_orbit, thorax_stability, monkeypatch,
                                                                     tmp_path, capsys):
    """`mjflap hover --actuation thorax` (the orbit and its stability from this module's fixtures, a 0.5 s
    flight): hover.json says thorax and validates against its schema; path.csv has its rows."""
    import mjflap.vehicle.hover as hover_module
    from mjflap.vehicle.hover import HoverRecord
    rig, o = thorax_orbit
    monkeypatch.setattr(hover_module, "trim", lambda rig: o)
    monkeypatch.setattr(hover_module, "stability", lambda orbit, rig: thorax_stability)
    out = tmp_path / "hover"
    code, printed, _ = _cli(capsys, "hover", "--actuation", "thorax", "--tilt", "0", "--seconds", "0.5", "--out", out)
    assert code == 0 and "position error" in printed and "thorax actuation (models/thorax/designed.json)" in printed
    doc = json.loads((out / "hover.json").read_text())
    validate("hover", doc)
    r = records.from_json(HoverRecord, doc)
    assert r.actuation == "thorax" and r.thorax_design == "models/thorax/designed.json" and r.beats == 9
    assert r.position_max >= 3e-3 and r.attitude_rms_deg < 1.0
    assert lo_hi_within(r.amplitude_range_deg, THETA_E_MIN_DEG, 90.0)
    rows = (out / "path.csv").read_text().splitlines()
    assert rows[0] == "t,x,y,z" and len(rows) == 1 + 9 * rig.vehicle.steps_per_beat // 10


def lo_hi_within(pair, lo, hi):
    return lo <= pair[0] <= pair[1] <= hi


@pytest.mark.slow
def test_mjflap_trim_writes_the_thorax_vehicles_stability(thorax_orbit, thorax_stability, monkeypatch, tmp_path,
                                                          capsys):
    """`mjflap trim --actuation thorax --out` writes stability.json and stability.png beside trim.json (the
    orbit and its stability from this module's fixtures)."""
    import mjflap.vehicle.stability
    import mjflap.vehicle.trim
    rig, o = thorax_orbit
    monkeypatch.setattr(mjflap.vehicle.trim, "trim", lambda rig: o)
    monkeypatch.setattr(mjflap.vehicle.stability, "stability", lambda orbit, rig: thorax_stability)
    out = tmp_path / "trim"
    code, printed, _ = _cli(capsys, "trim", "--actuation", "thorax", "--out", out)
    assert code == 0 and "Floquet" in printed and "thorax drive" in printed
    validate("stability", json.loads((out / "stability.json").read_text()))
    assert json.loads((out / "stability.json").read_text())["actuation"] == "thorax"
    assert (out / "stability.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_coordinates_follow_each_vehicles_hinges_and_the_servo_ones_are_unchanged():
    from mjflap.vehicle.control import joint_parts
    from mjflap.vehicle.stability import COORDINATES, coordinates, velocity_start
    servo = coordinates(Vehicle("paper-scale").spec.compile())
    assert servo == COORDINATES and velocity_start(24) == 10
    np.testing.assert_array_equal(joint_parts(24), np.r_[6:10, 16:24])
    thorax = coordinates(Vehicle("paper-scale", actuation="thorax").spec.compile())
    assert len(thorax) == 28 and velocity_start(28) == thorax.index("vx") == 12
    assert [thorax[i] for i in joint_parts(28)][:6] == [c for c in thorax[6:12]]
    assert all("excitation" not in c for c in thorax[-4:])      # the air reads the wings' accelerations only


def test_the_thorax_lqrs_drive_stays_in_its_ranges_however_large_the_change():
    from mjflap.vehicle.control import _clipped_thorax
    base = ThoraxDrive(17.0)
    for u in ([-10.0, 0.0, 0.0, 0.0], [10.0, 10.0, 10.0, 10.0], [0.0, -10.0, -10.0, 10.0], [-0.29, 0.0, 3.0, 0.0]):
        d = _clipped_thorax(base, np.array(u))           # constructs: ThoraxDrive refuses anything outside
        assert THETA_E_MIN_DEG < d.amplitude_deg < 90.0 and abs(d.bias_deg) < 45.0
    small = _clipped_thorax(base, np.radians([0.5, -0.25, 1.0, -2.0]))
    assert (small.amplitude_deg, small.bias_deg, small.differential_deg, small.bias_differential_deg) == \
        pytest.approx((17.5, -0.25, 1.0, -2.0))
