"""Experiment files of one's own (``mjflap experiment FILE.json``): a sweep whose points name measured
kinematics tables, flown exactly as the library flies each table, measured as well as a parametric
flight, tabulated and validated; a table of a parametric flight's reference gives that flight's
numbers; and every bad file, table or point is refused in one line before anything is written."""
import json

import numpy as np
import pytest

from mjflap.cli import main
from mjflap.geometry.kinematic_table import read_kinematics_table
from mjflap.geometry.kinematics import KinematicParams, reference_motion
from mjflap.geometry.wing import load_planform
from mjflap.lab.imperfections import point_seed
from mjflap.lab.runner import RunConfig, run_flapper

RE = 18326.0
WIDE = KinematicParams(theta_f_deg=80.0)
NARROW = KinematicParams(theta_f_deg=50.0, phi_r_deg=10.0)


def _write_table(path, params, f=3.0, n=400):
    """One beat of the parametric reference of ``params`` at ``n`` rows and the closing row (rad, s)."""
    m = reference_motion(params, f, n, 1)
    cols = (np.append(m.t, 1.0 / f), np.append(m.theta_f, m.theta_f[0]), np.append(m.theta_r, m.theta_r[0]))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("t,theta_f,theta_r\n" + "".join(",".join(repr(float(x)) for x in row) + "\n"
                                                    for row in zip(*cols)))


def _experiment(tmp_path, name="mybeats", **changes):
    _write_table(tmp_path / "beats" / "wide.csv", WIDE)
    _write_table(tmp_path / "beats" / "narrow.csv", NARROW)
    doc = {"title": "measured beats", "kind": "sweep", "re": RE, "cycles": 2,
           "grid": {"kinematics": ["beats/wide.csv", "beats/narrow.csv"]}, "fixed": {"beta_deg": 0}, **changes}
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(doc))
    return path


def test_a_sweep_of_measured_tables_flies_each_table_as_the_library_does(tmp_path, capsys):
    from test_schemas import validate
    path = _experiment(tmp_path)
    out = tmp_path / "res"
    assert main(["experiment", str(path), "--workers", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "sweeps of your own" in printed and "mybeats.csv" in printed
    table = json.loads((out / "mybeats.json").read_text())
    validate("table", table)
    assert [p["id"] for p in table["points"]] == ["b0_wide", "b0_narrow"]
    strips = load_planform().strips(RunConfig().strips)
    for p, name in zip(table["points"], ("wide", "narrow")):
        assert p["kinematics"] is None and p["table"]["source"] == f"beats/{name}.csv"
        assert p["Re"] == pytest.approx(RE, rel=1e-12)
        # the point is the library's flight of that table at that Re, with the point's own seed
        t = read_kinematics_table(str(tmp_path / "beats" / f"{name}.csv")).at_reynolds(RE, strips)
        r = run_flapper(config=RunConfig(re=RE, cycles=2, seed=point_seed(f"mybeats/{p['id']}")), kinematics=t)
        for key in ("CL", "CD", "P_total", "P_rot"):
            assert p["measured"][key] == pytest.approx(getattr(r.measured, key), rel=1e-12, abs=1e-15), key
            # ... and measured as well as a parametric flight (tests/test_runner.py: 1.5 %)
            if key != "P_rot":
                assert p["measured"][key] == pytest.approx(p["model"][key], rel=0.015), (name, key)
        validate("point", json.loads((out / "points" / "mybeats" / f"{p['id']}.json").read_text()))
    csv = (out / "mybeats.csv").read_text().splitlines()
    assert csv[0].startswith("id,beta_deg,kinematics,f_Hz") and csv[1].split(",")[2] == "beats/wide.csv"
    report = (out / "report.md").read_text()
    assert "## measured beats (your sweep:" in report and "| b0_narrow |" in report
    assert json.loads((out / "summary.json").read_text())["experiments"] == ["mybeats"]
    # resumed: nothing flies again, also with the folder moved (the tables count by content)
    moved = tmp_path / "moved"
    (tmp_path).joinpath("res").rename(moved)
    assert main(["experiment", str(path), "--workers", "1", "--out", str(moved), "--resume"]) == 0
    again = json.loads((moved / "mybeats.json").read_text())
    assert [p["measured"] for p in again["points"]] == [p["measured"] for p in table["points"]]
    # a table edited since its points flew: those points are of other inputs, refused in one line
    _write_table(tmp_path / "beats" / "wide.csv", KinematicParams(theta_f_deg=78.0))
    capsys.readouterr()
    assert main(["experiment", str(path), "--workers", "1", "--out", str(moved), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "b0_wide.json" in err[0] and "other inputs" in err[0]


def test_a_table_of_a_parametric_reference_gives_the_parametric_points_numbers(tmp_path):
    """The same point twice in one lab without noise or drift: as Eqs. 17-18 in one file, as a table of
    their reference (interpolated, every rig sample) in another; the forces agree to 1e-6, the powers
    to 1e-3 (the feed-forward sees the series' acceleration: tests/test_kinematic_table.py)."""
    from mjflap.geometry.wing import frequency_for_reynolds
    from mjflap.lab.rig import timing_for
    from mjflap.paper.replay import experiment
    f = frequency_for_reynolds(RE, WIDE.theta_f, load_planform().strips(RunConfig().strips))
    tm = timing_for(f)
    _write_table(tmp_path / "beats" / "wide.csv", WIDE, f=f, n=tm.samples_per_cycle * tm.substeps)
    lab = {"lab_truth": True, "ft_bias": False, "ft_noise": False}
    (tmp_path / "table.json").write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1, "harmonics": None,
                                                      "fixed": {"kinematics": "beats/wide.csv"}}))
    (tmp_path / "params.json").write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1,
                                                       "fixed": {"theta_f_deg": 80.0}}))
    got = {}
    for name in ("table", "params"):
        experiment(str(tmp_path / f"{name}.json"), out=str(tmp_path / name), workers=1, lab_config=lab)
        (got[name],) = json.loads((tmp_path / name / f"{name}.json").read_text())["points"]
    a, b = got["params"], got["table"]
    assert b["f"] == pytest.approx(a["f"], rel=1e-9)
    for side in ("measured", "model"):
        for key in ("CL", "CD", "L_over_D", "Fv"):
            assert b[side][key] == pytest.approx(a[side][key], rel=1e-6), (side, key)
        for key in ("P_flap", "P_total"):
            assert b[side][key] == pytest.approx(a[side][key], rel=1e-3), (side, key)


@pytest.mark.parametrize("change, said", [
    ({"fixed": {"beta_deg": 0, "theta_f_deg": 60}}, "takes no parameter but beta_deg"),
    ({"grid": {"kinematics": ["beats/none.csv"]}}, "none.csv' does not exist"),
    ({"grid": {"kinematics": [1, 2]}}, "list of file names"),
    ({"claims": ["exp1-cl"]}, "lists claims"),
    ({"kind": "calibration"}, "a file of your own is a sweep"),
    ({"harmonics": "x"}, "harmonics = 'x'"),
    ({"grid": {"kinematics": ["beats/wide.csv", "other/wide.csv"]}}, "come out twice"),
    ({"grid": {"kinematics": ["beats/wide.csv"], "beta_deg": [10, 10.0]}}, "a value listed twice in the grid"),
    ({"grid": {"kinematics": ["beats/tiny.csv"]}}, "point b0_tiny: kinematics table beats/tiny.csv flies at f ="),
    ({"grid": {"kinematics": ["beats/broken.csv"]}}, "the ends of theta_f do not meet"),
    ({"re": "abc"}, "re = 'abc' must be a number in (0, 1e7]"),
    ({"grid": {"kinematics": ["beats/still.csv"]}}, "flaps with Theta_f = 0 deg"),
    ({"cycles": 2.7}, "cycles = 2.7 is outside the allowed range [1, 1000] (an integer)"),
    ({"physics": "vortex-lattice"}, "unknown field(s) 'physics'"),
    ({"grid": {}, "fixed": {}}, "names no point"),
    ({"fixed": {"kinematics": "beats/wide.csv"}}, "kinematics is in both grid and fixed"),
    ({"grid": {"beta_deg": list(range(400)), "kinematics": ["beats/wide.csv"] * 300}}, "over the 100,000"),
])
def test_a_bad_experiment_file_is_refused_in_one_line_before_anything_is_written(tmp_path, capsys, change, said):
    _write_table(tmp_path / "other" / "wide.csv", WIDE)
    _write_table(tmp_path / "beats" / "tiny.csv", KinematicParams(theta_f_deg=3.0))    # 87 Hz at this Re
    (tmp_path / "beats" / "still.csv").write_text("t,theta_f,theta_r\n" + "".join(
        f"{i / 100},0.0,0.1\n" for i in range(101)))                                    # a wing that never flaps
    path = _experiment(tmp_path, **change)
    rows = (tmp_path / "beats" / "wide.csv").read_text().splitlines()
    rows[-1] = rows[-1].split(",")[0] + ",0.9,0.0"
    (tmp_path / "beats" / "broken.csv").write_text("\n".join(rows) + "\n")
    assert main(["experiment", str(path), "--workers", "1", "--out", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0], err
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize("name, said", [("summary", "none of summary, report, points"),
                                        ("my beats", "letters, digits"), ("-x", "letters, digits")])
def test_a_file_whose_table_would_be_taken_for_another_file_is_refused(tmp_path, capsys, name, said):
    """Its stem names its table NAME.json in --out: summary.json would replace the folder's summary."""
    path = _experiment(tmp_path, name=name)
    assert main(["experiment", str(path), "--out", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0], err
    assert not (tmp_path / "res").exists()


def test_a_bad_quick_block_or_a_list_or_a_deep_file_is_one_line(tmp_path, capsys):
    path = _experiment(tmp_path, quick=[1])
    assert main(["experiment", str(path), "--quick", "--out", str(tmp_path / "res")]) == 2
    assert "quick must be an object" in capsys.readouterr().err
    for text, said in (("[{}]", "must hold a JSON object"), ("[" * 100000 + "]" * 100000, "deeper")):
        path.write_text(text)
        assert main(["experiment", str(path), "--out", str(tmp_path / "res")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and said in err[0], err
    assert not (tmp_path / "res").exists()


def test_a_file_named_like_the_papers_experiment_or_missing_is_refused(tmp_path, capsys):
    path = _experiment(tmp_path, name="exp1")
    assert main(["experiment", str(path), "--out", str(tmp_path / "res")]) == 2
    assert "named like the paper's experiment 'exp1'" in capsys.readouterr().err
    assert main(["experiment", str(tmp_path / "nothere.json"), "--out", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err
    assert "unknown" in err and "experiment file of your own" in err
    assert not (tmp_path / "res").exists()


def test_a_point_id_too_long_for_a_file_name_is_refused_up_front(tmp_path, capsys):
    """A table named with 245 characters flew its point and then failed writing its file: the ids are
    held to MAX_ID_BYTES when the file is read."""
    name = "b" * 245
    _write_table(tmp_path / f"{name}.csv", WIDE)
    path = tmp_path / "long.json"
    path.write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1, "grid": {"kinematics": [f"{name}.csv"]}}))
    assert main(["experiment", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "longer than the 200 bytes" in err[0] and not (tmp_path / "r").exists()


@pytest.mark.parametrize("changes, said", [
    ({"title": 5, "fixed": {"alpha_deg": 35}}, "title = 5 must be a string"),
    ({"grid": {"alpha_deg": [30, 40]}, "fixed": {"alpha_d_deg": 20}}, "alpha_deg sets both angles"),
    ({"fixed": {"alpha_deg": 35}, "harmonics": 12}, "its points name none"),
    ({"title": "A\x1b[2J", "fixed": {"alpha_deg": 35}}, r"title = 'A\\x1b\[2J' holds the control character"),
    ({"title": "two\nlines", "fixed": {"alpha_deg": 35}}, "title = 'two.*holds the control character"),
    ({"description": "bell\x07", "fixed": {"alpha_deg": 35}}, r"newlines are allowed"),
    ({"title": "t" * 201, "fixed": {"alpha_deg": 35}}, "title has 201 characters, over the 200 allowed"),
])
def test_fields_that_contradict_or_do_nothing_are_refused(tmp_path, changes, said):
    """A third probe found these accepted silently: a title that is no string, alpha_deg beside
    alpha_d_deg (the latter won), harmonics with no table to fit, a title whose escape sequence
    report.md and the terminal then carried."""
    from mjflap.errors import InputError
    from mjflap.paper.experiments import load_experiment
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1, **changes}))
    with pytest.raises(InputError, match=said):
        load_experiment(str(path))


def test_a_description_may_run_over_lines(tmp_path):
    from mjflap.paper.experiments import load_experiment
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1, "fixed": {"alpha_deg": 35},
                                "description": "first line\nsecond line"}))
    assert load_experiment(str(path)).description == "first line\nsecond line"


def test_grid_values_beyond_six_digits_get_distinct_point_ids(tmp_path):
    """A third probe found 30.0000001 and 30.0000002 sharing one id, refused with a hint about tables."""
    from mjflap.paper.experiments import load_experiment, point_id
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1,
                                "grid": {"alpha_deg": [30.0000001, 30.0000002, 35]}}))
    ids = [pid for pid, _ in load_experiment(str(path)).points()]
    assert ids == ["a30.0000001", "a30.0000002", "a35"]
    assert point_id({"alpha_deg": 35.0, "theta_f_deg": 60.0, "phi_r_deg": -12.5}) == "a35_phim12.5_tf60"   # unchanged


def test_a_point_file_whose_flight_was_edited_is_flown_again_on_resume(tmp_path, capsys):
    """A third probe found an edited point's table description reused on --resume (in every table
    and report made from the folder); a parametric point's kinematics the same."""
    table_file = _experiment(tmp_path, name="beat", cycles=1, grid={"kinematics": ["beats/wide.csv"]})
    plain_file = tmp_path / "plain.json"
    plain_file.write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1, "grid": {"alpha_deg": [35]}}))
    for path, point, key, field in ((table_file, "beat/b0_wide.json", "table", "frequency_hz"),
                                    (plain_file, "plain/a35.json", "kinematics", "theta_f_deg")):
        out = tmp_path / path.stem
        assert main(["experiment", str(path), "--workers", "1", "--out", str(out)]) == 0
        stored = out / "points" / point
        flown = json.loads(stored.read_text())
        edited = json.loads(stored.read_text())
        edited[key][field] *= 2
        stored.write_text(json.dumps(edited))
        assert main(["experiment", str(path), "--workers", "1", "--out", str(out), "--resume"]) == 0
        again = json.loads(stored.read_text())
        assert again[key] == flown[key] and again["wall_s"] != edited["wall_s"], point     # flown again
        row = json.loads((out / f"{path.stem}.json").read_text())["points"][0]
        assert row[key][field] == flown[key][field]
    capsys.readouterr()


def test_a_point_over_the_memory_bound_is_refused_before_anything_is_written(tmp_path, capsys, monkeypatch):
    """A third probe found a sweep's memory estimate made only when a point flew, after the folder
    was stamped and other points had flown: it is now every point's, before any flies."""
    from mjflap.lab import runner
    monkeypatch.setattr(runner, "memory_bound", lambda max_memory_gb=None: 12e9)   # the same on every machine
    path = tmp_path / "slow.json"
    path.write_text(json.dumps({"kind": "sweep", "re": 400.0, "cycles": 1000,      # ~0.2 Hz, 25k samples a beat
                                "grid": {"alpha_deg": [35, 40]}}))
    assert main(["experiment", str(path), "--workers", "1", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "point a35: this run needs about" in err[0] and "GB of memory" in err[0], err
    assert not (tmp_path / "r").exists()


def test_another_experiment_file_of_the_same_name_is_refused_on_resume(tmp_path, capsys):
    """A third probe found /b/mine.json resumed into the folder of /a/mine.json: exit 0, and the
    first file's finished table replaced by the second's. The same file, edited, still resumes."""
    for folder, alpha in (("a", 35), ("b", 40)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "mine.json").write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1,
                                                                 "grid": {"alpha_deg": [alpha]}}))
    out = tmp_path / "X"
    assert main(["experiment", str(tmp_path / "a" / "mine.json"), "--workers", "1", "--out", str(out)]) == 0
    before = (out / "mine.json").read_text()
    assert json.loads(before)["experiment_file"] == str(tmp_path / "a" / "mine.json")
    capsys.readouterr()
    assert main(["experiment", str(tmp_path / "b" / "mine.json"), "--workers", "1", "--out", str(out),
                 "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another file of the same name 'mine'" in err[0], err
    assert (out / "mine.json").read_text() == before and not (out / "points" / "mine" / "a40.json").exists()
    (tmp_path / "a" / "mine.json").write_text(json.dumps({"kind": "sweep", "re": RE, "cycles": 1,
                                                          "grid": {"alpha_deg": [35, 40]}}))
    assert main(["experiment", str(tmp_path / "a" / "mine.json"), "--workers", "1", "--out", str(out),
                 "--resume"]) == 0
    assert [p["id"] for p in json.loads((out / "mine.json").read_text())["points"]] == ["a35", "a40"]
    capsys.readouterr()
