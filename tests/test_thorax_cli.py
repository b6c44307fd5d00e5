"""`mjflap thorax` as a user runs it."""
import csv
import io
import json
import os

import numpy as np
import pytest

from mjflap.cli import main
from mjflap.output.versions import versions


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_thorax_json_and_out_files(tmp_path, capsys):
    out = tmp_path / "fig4"
    code, stdout, err = _run(capsys, "thorax", "--json", "--out", str(out))
    assert code == 0, err
    obj = json.loads(stdout)
    for key in ("Theta_f_deg", "harmonics", "flapper_harmonics", "rotation", "metrics", "energy", "Re", "K", "cycles"):
        assert key in obj
    assert {"theta_r_down_deg", "theta_r_up_deg", "alpha_d_deg", "alpha_u_deg", "flip_duration_T",
            "phi_r_deg"} <= set(obj["rotation"])
    assert {"CL", "L_over_D", "P_total"} <= set(obj["metrics"])
    assert abs(obj["energy"]["mismatch"]) < 0.01
    assert obj["versions"] == versions()
    # the flip's timing at the real reversals, not Eq. 18's phase against the fundamental
    from mjflap.geometry.kinematic_fit import reversal_phase_deg
    steady = np.loadtxt(out / "steady.csv", delimiter=",", skiprows=1)
    head = (out / "steady.csv").read_text().splitlines()[0].split(",")
    got = reversal_phase_deg(np.radians(steady[:, head.index("theta_f_deg")]),
                             np.radians(steady[:, head.index("theta_r_deg")]))
    assert obj["rotation"]["measured_phase_deg"] == pytest.approx(got, abs=0.05)
    assert abs(obj["rotation"]["measured_phase_deg"] - obj["rotation"]["phi_r_deg"]) > 5
    assert sorted(os.listdir(out)) == [".mjflap-output", "steady.csv", "thorax.json"]
    assert json.loads((out / "thorax.json").read_text()) == obj
    rows = list(csv.reader(io.StringIO((out / "steady.csv").read_text())))
    assert rows[0] == ["t_over_T", "theta_e_deg", "theta_f_deg", "theta_r_deg", "aero_Fx_N", "aero_My_Nm", "aero_Mz_Nm"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (obj["params"]["steps_per_cycle"], 7)
    assert 0.5 * np.ptp(data[:, 2]) == pytest.approx(obj["stroke_peak_deg"], rel=1e-9)


def test_thorax_table_and_parameter_file(tmp_path, capsys):
    params = tmp_path / "p.json"
    params.write_text('{"theta_e_deg": 25}')
    code, stdout, err = _run(capsys, "thorax", "--params", str(params), "--kr3", "0.2")
    assert code == 0, err
    assert "Theta_e 25 deg" in stdout and "mismatch" in stdout and "wall time" in stdout


@pytest.mark.parametrize("argv, match", [
    (["--theta-e", "120"], "theta_e = 120"),
    (["--omega-e", "-1"], "omega_e"),
    (["--jyz", "1e-5"], "jyz"),
    (["--steps-per-cycle", "10"], "steps_per_cycle"),
    (["--physics", "warp-drive"], "physics 'warp-drive': aero model 'warp-drive' is unknown"),
    (["--params", "/nonexistent.json"], "does not exist"),
    (["--max-cycles", "1"], "max_cycles"),
    (["--mu-r", "1"], "too large for the physics step"),
    (["--kf1", "0", "--kf2", "0"], "flapping spring"),
    (["--jy", "1e-12", "--jz", "1e-12", "--jyz", "0"], "must not exceed jy + jz"),
    (["--clamp-timeconst", "-1"], "must be 0 (no wall) or in"),
])
def test_bad_thorax_input_is_one_line_exit_2(argv, match, tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = _run(capsys, "thorax", *argv, "--out", str(out))
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err
    assert not out.exists()


@pytest.mark.parametrize("content, match", [
    ('{"omega_e": "57"}', "is not a number"),
    ('{"kr3": true}', "is not a number"),
    ('{"kr3": null}', "is not a number"),
    ('{"kr3": 1' + '0' * 400 + '}', "is not a number"),
    ('{"steps_per_cycle": 4000.0}', "(an integer)"),
    ('{"stiffness": 1}', "unknown parameter"),
    ('[1, 2]', "JSON object"),
    ('{"kr3": ', "not a JSON object"),
])
def test_bad_parameter_files(content, match, tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(content)
    code, _, err = _run(capsys, "thorax", "--params", str(f))
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err, err


def test_a_thorax_that_never_settles_is_exit_1_with_how_far_it_got(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = _run(capsys, "thorax", "--physics", "none", "--mu-r", "0", "--clamp-timeconst", "0",
                        "--max-cycles", "10", "--out", str(out))
    assert code == 1 and "10 beats" in err and "deg" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() or os.listdir(out) == []


def test_a_diverging_thorax_is_one_line_exit_1(capsys):
    # A 10 m wing in air at 57 rad/s: the aerodynamic load overwhelms the hinge springs.
    code, out, err = _run(capsys, "thorax", "--span", "10", "--max-cycles", "5")
    assert code == 1 and len(err.strip().splitlines()) == 1 and "diverged" in err and "MuJoCo:" in err


def test_out_that_cannot_be_created_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = _run(capsys, "thorax", "--out", str(blocker / "sub"))
    assert code == 2 and "cannot be created" in err


@pytest.mark.parametrize("flag, name, said", [
    ("--write-kinematics", "R/exp1.csv", "the output folder of an mjflap command"),
    ("--write-harmonics", "R/summary.json", "the output folder of an mjflap command"),
    ("--write-harmonics", "R/points/new.json", "the output folder of an mjflap command"),
    ("--write-kinematics", "beat.json", "must name a .csv file"),
    ("--write-harmonics", "shape.csv", "must name a .json file"),
])
def test_the_thorax_writes_no_file_into_another_commands_folder(tmp_path, capsys, flag, name, said):
    """--write-harmonics / --write-kinematics took any path: a finished replay's summary.json was
    replaced by a harmonics file (its verdicts lost), a CSV went into a .json name."""
    from mjflap.output import atomic
    (tmp_path / "R" / "points").mkdir(parents=True)
    (tmp_path / "R" / atomic.STAMP).write_text("")
    (tmp_path / "R" / "summary.json").write_text("{}")
    assert main(["thorax", flag, str(tmp_path / name)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0], err
    assert (tmp_path / "R" / "summary.json").read_text() == "{}"
    assert name == "R/summary.json" or not (tmp_path / name).exists()
