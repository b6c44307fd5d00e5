"""Measured kinematics (mjflap.geometry.kinematic_table): a table's series against the parametric
reference it was sampled from, its flight on the rig against the parametric flight and against the
analysis model, evaluate on tables and arrays, and the refusals of bad tables."""
import json
import math

import numpy as np
import pytest

import mjflap
from mjflap import records
from mjflap.geometry.kinematic_table import KinematicTable, read_kinematics_table
from mjflap.geometry.kinematics import KinematicParams, reference_motion
from mjflap.geometry.wing import DEFAULT_STRIPS, frequency_for_reynolds, load_planform
from mjflap.lab.rig import timing_for
from mjflap.lab.runner import RunConfig, run_flapper


def _table_of(params, f, n, **kw):
    """The parametric reference's one beat at ``n`` samples, with the closing row."""
    m = reference_motion(params, f, n, 1)
    return m, KinematicTable(t=np.append(m.t, 1.0 / f), theta_f=np.append(m.theta_f, m.theta_f[0]),
                             theta_r=np.append(m.theta_r, m.theta_r[0]), **kw)


def _nominal_grid():
    p = KinematicParams()
    f = frequency_for_reynolds(RunConfig().re, p.theta_f, load_planform().strips(DEFAULT_STRIPS))
    tm = timing_for(f)
    return p, f, tm.samples_per_cycle * tm.substeps


def test_an_interpolated_table_reproduces_the_reference_it_was_sampled_from():
    p, f, n = _nominal_grid()
    m, table = _table_of(p, f, n, harmonics=None)
    b = table.beat(n)
    for name in ("theta_f", "theta_r", "dtheta_f", "dtheta_r"):
        ref = getattr(m, name)
        assert np.max(np.abs(getattr(b, name) - ref)) <= 1e-6 * np.max(np.abs(ref)), name
    assert table.flight_frequency == pytest.approx(f, rel=1e-12)
    assert table.amplitude == pytest.approx(p.theta_f, rel=1e-12)       # c1 of Eq. 17
    assert max(table.fit_error_deg().values()) < 1e-10


def test_a_table_of_the_reference_flies_the_parametric_flight():
    """The table's flight equals the parametric one: the forces to 1e-9 (the reference angles are the
    same to 1e-15), the powers to 1e-3 (the servos' feed-forward sees the series' acceleration, which
    differs from Eq. 18's by ~1e-4 of its peak at the sharp flip)."""
    p, f, n = _nominal_grid()
    _, table = _table_of(p, f, n, harmonics=None)
    config = RunConfig(cycles=1, settle_cycles=1)
    a, b = run_flapper(p, config=config), run_flapper(config=config, kinematics=table)
    assert b.f == pytest.approx(a.f, rel=1e-12) and b.Re == pytest.approx(a.Re, rel=1e-9)
    for key in ("CL", "CD", "L_over_D"):
        assert getattr(b.measured, key) == pytest.approx(getattr(a.measured, key), rel=1e-9), key
        assert getattr(b.model, key) == pytest.approx(getattr(a.model, key), rel=1e-9), key
    for key in ("P_rot", "P_flap", "P_total"):
        assert getattr(b.measured, key) == pytest.approx(getattr(a.measured, key), rel=1e-3), key
    d = records.to_json(b.record())
    assert d["params"] is None and d["kinematics"]["rows"] == n + 1 and d["rotation_phase"]["forcing_deg"] is None


def test_a_smoothed_measured_beat_is_measured_as_well_as_a_parametric_one():
    """A coarse table (400 rows, the default 24 harmonics) of another point: the lab's measured forces
    match the analysis model on the encoder kinematics within the parametric flights' tolerance
    (tests/test_runner.py: 1.5 %)."""
    p = KinematicParams(theta_f_deg=60.0, phi_r_deg=10.0)
    _, table = _table_of(p, 3.5, 400)
    r = mjflap.run(kinematics=table, config=RunConfig(cycles=2))
    for key in ("CL", "CD", "P_total"):
        assert getattr(r.measured, key) == pytest.approx(getattr(r.model, key), rel=0.015), key
    assert r.f == pytest.approx(3.5) and r.kinematics.describe()["harmonics"] == 24


def test_evaluate_takes_a_table_and_arrays_with_the_files_checks(tmp_path):
    p, f, n = KinematicParams(), 3.0, 2000
    m, table = _table_of(p, f, n, harmonics=None)
    ev_table = mjflap.evaluate(table)
    beats = reference_motion(p, f, n, 3)
    ev_arrays = mjflap.evaluate({"t": beats.t, "theta_f": beats.theta_f, "theta_r": beats.theta_r})
    assert ev_table.f == pytest.approx(f) and ev_arrays.f == pytest.approx(f, rel=1e-9)
    assert ev_arrays.metrics.CL == pytest.approx(ev_table.metrics.CL, rel=2e-3)
    path = tmp_path / "log.csv"
    np.savetxt(path, np.c_[beats.t, beats.theta_f, beats.theta_r], delimiter=",", header="t,theta_f,theta_r",
               comments="")
    assert mjflap.evaluate(str(path)).metrics.CL == pytest.approx(ev_arrays.metrics.CL, rel=1e-6)
    for bad, match in (({"t": beats.t, "theta_f": beats.theta_f}, "'theta_r' is missing"),
                       ({"t": beats.t, "theta_f": beats.theta_f, "theta_r": beats.theta_r[:-1]}, "has 5999 values"),
                       ({**{"t": beats.t, "theta_f": beats.theta_f, "theta_r": beats.theta_r}, "x": [1]},
                        "unknown column 'x'"),
                       (list(range(100000)), "not a list")):
        with pytest.raises(mjflap.InputError, match=match) as e:
            mjflap.evaluate(bad)
        assert len(str(e.value)) < 200


@pytest.mark.parametrize("change, match", [
    (lambda t, f, r: (t, np.append(f[:-1], f[-1] + 0.05), r), "ends of theta_f do not meet"),
    (lambda t, f, r: (t[::-1], f, r), "t must increase"),
    (lambda t, f, r: (t, np.degrees(f), r), "theta_f reaches 4172 deg, outside the rig's range"),
    (lambda t, f, r: (t[:3], f[:3], r[:3]), "at least 4 rows"),
    (lambda t, f, r: (t[::20], f[::20], r[::20]), "hold at most 10 harmonics"),
])
def test_bad_tables_are_one_line(tmp_path, capsys, change, match):
    from mjflap.cli import main
    m, table = _table_of(KinematicParams(), 3.0, 400)
    t, thf, thr = change(np.asarray(table.t), np.asarray(table.theta_f), np.asarray(table.theta_r))
    path = tmp_path / "beat.csv"
    np.savetxt(path, np.c_[t, thf, thr], delimiter=",", header="t,theta_f,theta_r", comments="")
    assert main(["run", "--kinematics", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mjflap: error:"), err
    import re
    assert re.search(match, err[0]), err[0]


def test_logged_rates_in_a_table_are_held_to_the_series(tmp_path):
    m, table = _table_of(KinematicParams(), 3.0, 400)
    t, f, r = table.t, table.theta_f, table.theta_r
    good = np.append(m.dtheta_f, m.dtheta_f[0])
    assert KinematicTable(t=t, theta_f=f, theta_r=r, dtheta_f=good).period == pytest.approx(1 / 3.0)
    with pytest.raises(mjflap.InputError, match="logged dtheta_f differs"):
        KinematicTable(t=t, theta_f=f, theta_r=r, dtheta_f=np.degrees(good))      # deg/s
    path = tmp_path / "beat.csv"
    np.savetxt(path, np.c_[t, f, r, good], delimiter=",", header="t,theta_f,theta_r,dtheta_f", comments="")
    assert read_kinematics_table(str(path)).source == str(path)


def test_run_refuses_parameter_flags_with_a_table(tmp_path, capsys):
    from mjflap.cli import main
    _, table = _table_of(KinematicParams(), 3.0, 400)
    path = tmp_path / "beat.csv"
    np.savetxt(path, np.c_[table.t, table.theta_f, table.theta_r], delimiter=",", header="t,theta_f,theta_r",
               comments="")
    for argv, said in ((["--theta-f", "50"], "--theta-f does not go with --kinematics"),
                       (["--re", "9000", "--frequency", "3"], "--re and --frequency both set")):
        assert main(["run", "--kinematics", str(path), *argv]) == 2
        assert said in capsys.readouterr().err
    assert main(["run", "--frequency", "3"]) == 2 and "--kinematics only" in capsys.readouterr().err
    assert math.isclose(table.period, 1 / 3.0)


def test_the_public_api_is_one_name_per_thing():
    names = set(mjflap.__all__)
    for name in ("run", "evaluate", "revolve", "thorax", "replay", "experiment", "compare", "design", "export_model",
                 "KinematicParams", "KinematicTable", "ThoraxParams", "AeroModel", "register_model", "get_model",
                 "model_names", "load_planform", "InputError", "SimulationError", "RunConfig", "RunResult"):
        assert name in names and getattr(mjflap, name) is not None, name
    targets = [getattr(mjflap, n) for n in mjflap.__all__ if n != "__version__"]
    assert len({id(t) for t in targets}) == len(targets), "two public names for one thing"
    assert not {"run_flapper", "evaluate_log", "WingMotion", "reference_motion"} & names
    import importlib.resources
    assert importlib.resources.files("mjflap").joinpath("py.typed").is_file()
    with pytest.raises(TypeError, match=r"params must be a KinematicParams.*config=RunConfig"):
        mjflap.run(mjflap.RunConfig())                  # the settings given where the kinematics go
    with pytest.raises(TypeError, match="kinematics must be a KinematicTable"):
        mjflap.run(kinematics="beat.csv")


def _public_callables():
    """(name, function) of every public function and every public method of a public class."""
    import inspect
    for name in mjflap.__all__:
        obj = getattr(mjflap, name, None)
        if inspect.isclass(obj):
            if issubclass(obj, BaseException):
                continue
            for attr, value in vars(obj).items():
                value = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                if not attr.startswith("_") and inspect.isfunction(value):
                    yield f"{name}.{attr}", value
        elif inspect.isfunction(obj):
            yield name, obj


def test_every_public_function_is_fully_typed():
    """py.typed promises it: every parameter and every return of the public API is annotated, and the
    annotations resolve at run time (typing.get_type_hints), so type checkers and IDEs can use them."""
    import inspect
    import typing
    untyped = []
    for where, fn in _public_callables():
        sig = inspect.signature(fn)
        untyped += [f"{where}({n})" for n, p in sig.parameters.items()
                    if n not in ("self", "cls") and p.annotation is inspect.Parameter.empty]
        if sig.return_annotation is inspect.Signature.empty:
            untyped.append(f"{where} -> ?")
        typing.get_type_hints(fn)                        # raises NameError on an unresolvable annotation
    assert not untyped, untyped
    assert len(list(_public_callables())) > 30           # the walk found the API


def test_the_thorax_hands_its_passive_beat_to_the_flapper(tmp_path, capsys):
    """`thorax --write-kinematics` writes the steady beat (every step, its rates) as a table the flapper
    flies (`run --kinematics FILE --re RE`): the lab measures it as it measures a parametric flight."""
    from mjflap.cli import main
    path = tmp_path / "fig4.csv"
    assert main(["thorax", "--write-kinematics", str(path), "--json"]) == 0
    thorax = json.loads(capsys.readouterr().out)
    table = read_kinematics_table(str(path))
    assert math.degrees(table.amplitude) == pytest.approx(thorax["harmonics"]["c_deg"][0], rel=1e-3)
    assert main(["run", "--kinematics", str(path), "--re", "18326", "--cycles", "1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["Re"] == pytest.approx(18326.0) and r["kinematics"]["rows"] == table.t.size
    for key in ("CL", "P_total"):
        assert r["measured"][key] == pytest.approx(r["model"][key], rel=0.02), key


@pytest.mark.parametrize("change, said", [
    (lambda t, f, r: (t, f * 1e-320, r), "flaps with Theta_f"),                 # a subnormal amplitude
    (lambda t, f, r: (t * 1e306, f, r), "its rows span"),                       # a beat of 1e305 s
    (lambda t, f, r: (t, f, 3.2 * r), "|theta_r| reaches"),                     # past Eq. 24's range
])
def test_a_table_outside_what_the_rig_and_model_can_fly_is_refused(change, said):
    """A third probe flew these: a ZeroDivisionError for a subnormal Theta_f, a whole run and then an
    infinity written to JSON for a beat of astronomical length, and model metrics for |theta_r| past 90 deg."""
    from mjflap.geometry.wing import load_planform
    t = np.linspace(0.0, 0.25, 101)
    f, r = 1.2 * np.cos(2 * np.pi * 4 * t), 0.5 * np.sin(2 * np.pi * 4 * t)
    t, f, r = change(t, f, r)
    with pytest.raises(mjflap.InputError, match=said.replace("|", r"\|")):
        KinematicTable(t=t, theta_f=f, theta_r=r).at_reynolds(18326.0, load_planform().strips(40))
