"""Robustness and recovery trials: the machinery on a few short trials (the variation drawn and applied,
each kind's judgement, the same trial for the same seed, the folder and its schema) and bad input. The
campaigns of 100 are benchmark figures (benchmarks/free_flight.py), not tests."""
import json
import math

import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.vehicle import trials as T


@pytest.fixture(scope="module")
def robust():
    """Three 1 s robustness trials of paper-scale under the LQR from the noisy sensors."""
    return T.trials("robustness", "paper-scale", count=3, seed=5, seconds=1.0)


@pytest.mark.slow
def test_robustness_trials_vary_the_vehicle_within_the_stated_spreads(robust):
    r = robust.record
    assert r.count == 3 and [t.seed for t in r.trials] == [5, 6, 7] and r.sensors == "noisy"
    for t in r.trials:
        assert abs(t.mass_factor - 1.0) <= T.MASS_SPREAD and abs(t.wing_asymmetry) <= T.WING_SPREAD
        assert np.all(np.abs(t.com_shift_mm) <= 1e3 * T.COM_SPREAD) and not t.diverged
        assert t.passed == (t.position_max_judged <= T.ROBUST_BOUND) and t.position_max_judged == t.position_max
    assert len({t.mass_factor for t in r.trials}) == 3
    assert r.passed == sum(t.passed for t in r.trials) and r.pass_fraction == r.passed / 3


@pytest.mark.slow
def test_the_same_seed_flies_the_same_trial(robust):
    setup = T._Setup("paper-scale", "", "lqr", "noisy", 5.0, "robustness", 1.0)
    assert T.run_trial(setup, 6) == robust.record.trials[1]


@pytest.mark.slow
def test_a_vehicle_made_heavier_settles_lower_without_control_action():
    """FreeFlightRig.vary: 10 % heavier, the same orbit's drive lifts less than the weight, so the
    vehicle sinks; its whole mass and centre of mass are what was asked."""
    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    orbit = T._design(T._Setup("paper-scale", "", "lqr", "noisy", 5.0, "robustness", 1.0))[0]
    rig = FreeFlightRig(Vehicle("paper-scale"))
    m0 = rig.mass
    body = rig.model.body("body").id

    def com(state):
        rig.set_state(*state)
        d = rig.data
        return d.xmat[body].reshape(3, 3).T @ (d.subtree_com[body] - d.xpos[body])     # body frame
    pose = (rig.model.qpos0.copy(), np.zeros(rig.model.nv))
    before = com(pose), com((orbit.qpos, orbit.qvel))
    rig.vary(mass_factor=1.1, com_shift=(1e-3, 0.0, 0.0), wing_gains=(1.0, 1.0))
    assert math.isclose(rig.mass, 1.1 * m0, rel_tol=1e-12)
    np.testing.assert_allclose(com(pose) - before[0], [1e-3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(com((orbit.qpos, orbit.qvel)) - before[1], [1e-3, 0.0, 0.0], atol=2e-5)
    rig.fly(rig.vehicle.beat_commands(rig.model, orbit.drive))
    assert rig.state()[1][2] < -0.05                                      # sinking after a beat
    with pytest.raises(InputError, match="varied already"):               # a second change would compound
        rig.vary(mass_factor=1.1)
    fresh = FreeFlightRig(Vehicle("paper-scale"))
    for bad in ({"wing_gains": (1.1,)}, {"wing_gains": 1.0}, {"com_shift": (0.0, 1e-3)},
                {"com_shift": (float("nan"), 0.0, 0.0)}, {"mass_factor": -1.0}):
        with pytest.raises(InputError, match="vary|must leave"):
            fresh.vary(**bad)


@pytest.mark.slow
def test_mjflap_trials_writes_its_folder(tmp_path, capsys):
    from mjflap import records
    from mjflap.cli import main
    from tests.test_schemas import validate
    out = tmp_path / "rec"
    assert main(["trials", "recovery", "--trials", "1", "--seconds", "2.1", "--out", str(out)]) == 0
    assert "passed" in capsys.readouterr().out
    doc = json.loads((out / "trials.json").read_text())
    validate("trials", doc)
    r = records.from_json(T.TrialsRecord, doc)
    t = r.trials[0]
    assert r.kind == "recovery" and t.mass_factor == 1.0
    assert math.isclose(np.hypot(*t.kick[:2]), T.RECOVERY_TILT) and math.isclose(np.linalg.norm(t.kick[2:5]), 3.0)
    assert t.passed == (t.position_max_judged <= T.ROBUST_BOUND and t.tilt_max_judged_deg <= 5.0)
    rows = (out / "trials.csv").read_text().splitlines()
    assert rows[0].startswith("seed,mass_factor") and len(rows) == 2
    row = dict(zip(rows[0].split(","), map(float, rows[1].split(","))))      # the row holds the trial's kick
    assert [row[c] for c in T.KICK_COLUMNS] == t.kick


@pytest.mark.parametrize("kw, says", [
    (dict(kind="sideways"), "kind = 'sideways' must be one of robustness, recovery"),
    (dict(count=0), "count = 0 is outside the allowed range [1, 10000]"),
    (dict(controller="sideways"), "controller = 'sideways' must be one of lqr, lqr-limited, pid, none"),
    (dict(actuation="muscle"), "actuation = 'muscle' must be one of servo, thorax"),
    (dict(actuation="thorax", controller="pid"), "a thorax vehicle flies lqr or none"),
    (dict(actuation="thorax", controller="lqr-limited"), "a thorax vehicle flies lqr or none"),
    (dict(actuation="thorax", vehicle="hummingbird"), "drives the paper-scale vehicle only"),
    (dict(thorax="models/thorax/designed.json"), "actuation = 'servo'"),
    (dict(kind="recovery", seconds=2.0), "seconds = 2.0 s is outside the allowed range (2, 600] s"),
    (dict(latency_ms=-1.0), "latency_ms = -1.0 ms is outside the allowed range [0, 50] ms"),
    (dict(workers=0), "workers = 0 is outside the allowed range [1, 64]"),
])
def test_bad_trials_input_is_refused(kw, says):
    with pytest.raises(InputError, match=None) as e:
        T.trials(**kw)
    assert says in str(e.value)


@pytest.mark.parametrize("kw, says", [
    (dict(seconds="3"), "seconds = '3' is not a number"),
    (dict(seconds=float("nan")), "seconds = nan must be a finite number"),
    (dict(latency_ms="5"), "latency_ms = '5' is not a number"),
    (dict(count=True), "count = True is outside the allowed range [1, 10000]"),
    (dict(workers=True), "workers = True is outside the allowed range [1, 64]"),
    (dict(seed=False), "seed = False is outside the allowed range"),
    (dict(seed=1.0), "seed = 1.0 is outside the allowed range"),
    (dict(kind=["robustness"]), "kind = ['robustness'] must be one of robustness, recovery"),
    (dict(vehicle=["paper-scale"]), "vehicle = ['paper-scale'] must be one of paper-scale, hummingbird"),
])
def test_trials_refuses_a_value_of_the_wrong_type_with_input_error(kw, says):
    """A string, a bool or a list where a number or a name goes: InputError naming it (was a TypeError, or a bool
    taken for 1), before any trim."""
    with pytest.raises(InputError) as e:
        T.trials(**kw)
    assert says in str(e.value) and "\n" not in str(e.value)


def test_trials_takes_numpy_integers_as_the_cli_takes_integers(monkeypatch):
    """numpy integers (a seed from an array) pass the checks as Python ones do (they were refused)."""
    def stop(setup):
        raise RuntimeError("checked")
    monkeypatch.setattr(T, "_design", stop)
    with pytest.raises(RuntimeError, match="checked"):
        T.trials(count=np.int64(2), workers=np.int32(1), seed=np.uint16(7))


def _trial(seed, passed):
    return T.Trial(seed=seed, mass_factor=1.0, com_shift_mm=[0.0, 0.0, 0.0], wing_asymmetry=0.0, kick=[0.0] * 8,
                   diverged=not passed, position_max=0.01, position_max_judged=0.01, tilt_max_judged_deg=1.0,
                   final_position_error=0.01, passed=passed)


def test_trials_csv_writes_the_seeds_and_flags_as_integers():
    """trials.csv's seed, diverged and passed columns read back as whole numbers (they were written 100.0, 1.0),
    the large seeds a user may give exact; the measures stay full-precision floats."""
    import dataclasses
    big = 2 ** 62
    rec = T.TrialsRecord(kind="robustness", vehicle="paper-scale", air="paper", controller="lqr", sensors="noisy",
                         latency_ms=5.0, seconds=1.0, first_seed=big, criteria=T.criteria("robustness"), count=2,
                         passed=1, diverged=1, pass_fraction=0.5, trials=[_trial(big, True), _trial(big + 1, False)],
                         workers=1, wall_s=0.0, versions={})
    rows = [r.split(",") for r in T.TrialsResult(record=rec).files()["trials.csv"].splitlines()]
    col = {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}
    assert col["seed"] == [str(big), str(big + 1)]
    assert col["passed"] == ["1", "0"] and col["diverged"] == ["0", "1"]
    assert col["position_max"] == ["0.01", "0.01"]
    assert len(rows[0]) == len(dataclasses.fields(T.Trial)) + 2 + len(T.KICK_COLUMNS) - 1   # com 3, kick 8


def test_mjflap_trials_refuses_bad_input_in_one_line(capsys):
    from mjflap.cli import main
    assert main(["trials", "recovery", "--seconds", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seconds = 1.0 s is outside the allowed range (2, 600] s" in err[0]


@pytest.mark.parametrize("kw, argv, api_says, cli_says", [
    (dict(count=0), ["robustness", "--trials", "0"], "count = 0 is outside", "--trials = 0 is outside"),
    (dict(latency_ms=60.0), ["robustness", "--latency", "60"], "latency_ms = 60.0 ms", "--latency = 60.0 ms"),
    (dict(kind="sideways"), ["sideways"], "kind = 'sideways' must be", "KIND = 'sideways' must be"),
    (dict(air="whitney-wood"), ["robustness", "--air", "whitney-wood"],
     "this flight has the explicit coupling only: fly it in an air with less added mass",
     "this flight has the explicit coupling only: fly it in an air with less added mass"),
], ids=["count", "latency", "kind", "added-mass"])
def test_a_trials_refusal_names_the_api_argument_in_python_and_the_flag_on_the_command_line(kw, argv, api_says,
                                                                                            cli_says, capsys):
    """``trials(count=0)`` said ``trials = 0`` (no such argument); ``mjflap trials --trials 0`` said it too.
    Neither suggests the iterated coupling, which trials cannot fly (``mjflap trials`` has no ``--coupling``)."""
    from fault_helpers import _cli, _one_line
    kw = {"kind": "robustness", **kw}
    with pytest.raises(InputError) as e:
        T.check_trials(**kw)
    assert api_says in str(e.value) and "--" not in str(e.value)
    assert "iterated" not in str(e.value)
    if kw.get("air"):       # trials itself refuses it before its trim, whose message offers the iterated coupling
        with pytest.raises(InputError, match="explicit coupling only") as e:
            T.trials(**kw)
        assert "iterated" not in str(e.value)
    code, _, err = _cli(capsys, "trials", *argv)
    line = _one_line(err)
    assert code == 2 and cli_says in line and "coupling" not in line.replace("explicit coupling", "")


@pytest.mark.parametrize("argv, says", [
    (["--actuation", "thorax", "--controller", "pid"], "a thorax vehicle flies lqr or none"),
    (["--actuation", "thorax", "--controller", "lqr-limited"], "a thorax vehicle flies lqr or none"),
    (["--actuation", "thorax", "--vehicle", "hummingbird"], "drives the paper-scale vehicle only"),
    (["--actuation", "thorax", "--thorax", "{missing}"], "does not exist"),
    (["--thorax", "models/thorax/designed.json"], "actuation = 'servo'"),
], ids=["pid", "lqr-limited", "hummingbird", "missing-design", "servo-with-design"])
def test_mjflap_trials_refuses_a_bad_thorax_choice_in_one_line_before_any_flight(argv, says, tmp_path, capsys):
    from mjflap.cli import main
    out = tmp_path / "out"
    argv = [a.format(missing=tmp_path / "none.json") for a in argv]
    assert main(["trials", "robustness", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mjflap: error:") and says in err[0]
    assert not out.exists()


@pytest.mark.parametrize("actuation", ["servo", "thorax"])
def test_a_recovery_kick_lands_in_the_vehicles_own_velocity_coordinates(actuation):
    """trial_start on each vehicle's state layout (the thorax's 28 coordinates put the body's velocity after
    six hinges, the servo's after four): the start's body velocity and angular velocity are the kick's, its
    tilt RECOVERY_TILT, and no hinge is moved."""
    from types import SimpleNamespace

    import mujoco

    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    from mjflap.vehicle.state import scales
    rig = FreeFlightRig(Vehicle("paper-scale", actuation=actuation))
    m = rig.model
    orbit = SimpleNamespace(qpos=m.key("rest").qpos.copy(), qvel=np.zeros(m.nv), joint_acc=np.zeros(4),
                            scales=scales(rig))
    (q, v, a), mass, com, asym, kick = T.trial_start("recovery", orbit, 11)
    assert mass == 1.0 and asym == 0.0 and not com.any()
    np.testing.assert_allclose(v[:3], kick[5:8], rtol=0, atol=1e-15)
    np.testing.assert_allclose(v[3:6], kick[2:5], rtol=0, atol=1e-15)
    assert not v[6:].any() and not a.any() and np.array_equal(q[7:], orbit.qpos[7:])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q[3:7])
    assert math.isclose(math.acos(R[8]), T.RECOVERY_TILT, rel_tol=1e-9)
    start, mass, com, asym, kick = T.trial_start("robustness", orbit, 11)
    assert not kick.any() and all(np.array_equal(x, y) for x, y in zip(start, (orbit.qpos, orbit.qvel,
                                                                               orbit.joint_acc)))


@pytest.fixture
def thorax_design(thorax_orbit, thorax_stability, monkeypatch):
    """The trials' design from the session's thorax orbit and stability (no trim here), its cache emptied."""
    import mjflap.vehicle.hover as hover_module
    rig, orbit = thorax_orbit
    monkeypatch.setattr(T, "trim", lambda rig: orbit)
    monkeypatch.setattr(hover_module, "stability", lambda o, rig: thorax_stability)
    monkeypatch.setattr(T, "_DESIGN", {})
    return orbit


@pytest.mark.slow
def test_thorax_robustness_trials_vary_the_vehicle_and_say_so(thorax_design, tmp_path):
    """Two 0.5 s robustness trials of the thorax vehicle under its LQR (ideal sensors): each varied within the
    stated spreads, trials.json says thorax, the design and what was varied, and validates; a trial flown
    again alone is the same trial."""
    from mjflap import records
    from tests.test_schemas import validate
    r = T.trials("robustness", actuation="thorax", count=2, seed=3, seconds=0.5, sensors="ideal")
    rec = r.record
    assert rec.actuation == "thorax" and rec.thorax_design == "models/thorax/designed.json"
    assert "thorax's springs, clamp and drive as designed" in rec.varied and rec.count == 2
    for t in rec.trials:
        assert abs(t.mass_factor - 1.0) <= T.MASS_SPREAD and abs(t.wing_asymmetry) <= T.WING_SPREAD
        assert t.mass_factor != 1.0 and not t.diverged and t.position_max > 0.0
        assert t.passed == (t.position_max_judged <= T.ROBUST_BOUND)
    doc = json.loads(records.dumps(rec))
    validate("trials", doc)
    setup = T._Setup("paper-scale", "", "lqr", "ideal", 5.0, "robustness", 0.5, "thorax", None)
    assert T.run_trial(setup, 4) == rec.trials[1]
    r.save(tmp_path / "out")
    rows = (tmp_path / "out" / "trials.csv").read_text().splitlines()
    assert len(rows) == 3 and json.loads((tmp_path / "out" / "trials.json").read_text())["actuation"] == "thorax"


@pytest.mark.slow
def test_mjflap_trials_flies_a_thorax_recovery_open_loop(thorax_design, tmp_path, capsys):
    """`mjflap trials recovery --actuation thorax --controller none`: no sensor is read (the record says
    ideal), and a 30 deg kick left alone fails its bounds."""
    from mjflap.cli import main
    out = tmp_path / "rec"
    assert main(["trials", "recovery", "--actuation", "thorax", "--controller", "none", "--trials", "1",
                 "--seconds", "2.1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "thorax actuation (models/thorax/designed.json), none, ideal sensors" in printed
    doc = json.loads((out / "trials.json").read_text())
    assert doc["controller"] == "none" and doc["sensors"] == "ideal" and doc["varied"] == ""
    assert doc["passed"] == 0 and doc["trials"][0]["passed"] is False


@pytest.mark.parametrize("argv", [["--air", "nonsense"], ["--seconds", "0"], ["--trials", "0"],
                                  ["--actuation", "thorax", "--controller", "pid"], ["--air", "whitney-wood"]])
def test_mjflap_trials_checks_everything_before_it_takes_its_out(argv, tmp_path, monkeypatch, capsys):
    """Every refusal comes before ``--out`` is made (the folder was made, stamped, then removed again when
    ``trials`` refused an air or a range inside the hold): ``check_trials`` runs first."""
    from mjflap.cli import commands, main

    def no_hold(out, marker):
        raise AssertionError("--out was taken before the checks")
    monkeypatch.setattr(commands, "held", no_hold)
    assert main(["trials", "robustness", *argv, "--out", str(tmp_path / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()
