import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from fault_helpers import _cli, _one_line
from sweep_helpers import ROOT

from mjflap.cli import main
from mjflap.errors import InputError
from mjflap.output.versions import versions


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_run_json_and_out_files(tmp_path, capsys):
    out = tmp_path / "nominal"
    code, stdout, err = _run(capsys, "run", "--cycles", "3", "--out", str(out), "--json")
    assert code == 0, err
    obj = json.loads(stdout)
    for key in ("params", "f", "Re", "K", "tracking_rms_deg", "measured", "model"):
        assert key in obj
    assert set(obj["tracking_rms_deg"]) == {"flap", "rot"}
    for side in ("measured", "model"):
        assert {"CL", "CD", "L_over_D", "Fv", "Fh", "Fv_over_D", "P_rot", "P_flap", "P_total"} <= set(obj[side])
    assert sorted(os.listdir(out)) == [".mjflap-output", "cycle.csv", "encoder.csv", "run.json"]
    assert json.loads((out / "run.json").read_text()) == obj
    assert (out / "encoder.csv").read_text().splitlines()[0] == "t,theta_f,theta_r,dtheta_f,dtheta_r"
    head = (out / "cycle.csv").read_text().splitlines()[0].split(",")
    assert head[0] == "t_over_T" and "measured_F_x" in head and "model_D" in head

    # The encoder log (raw quantised angles + the run's rates) feeds `evaluate`: the model's L/D
    # is the run's up to the encoder quantisation of theta_r (the run used smoothed angles).
    code, stdout, err = _run(capsys, "evaluate", str(out / "encoder.csv"), "--json")
    assert code == 0, err
    ev = json.loads(stdout)
    assert ev["model"]["L_over_D"] == pytest.approx(obj["model"]["L_over_D"], rel=1e-5)
    assert ev["versions"] == obj["versions"] == versions()
    import numpy as np
    enc = np.loadtxt(out / "encoder.csv", delimiter=",", skiprows=1)
    from mjflap.lab.sensor import ENCODER_RESOLUTION
    assert np.allclose(enc[:, 1:3] / ENCODER_RESOLUTION, np.round(enc[:, 1:3] / ENCODER_RESOLUTION), atol=1e-6)
    assert ev["f"] == pytest.approx(obj["f"], rel=1e-9)
    assert math.degrees(ev["Theta_f"]) == pytest.approx(70, abs=0.05)
    assert set(ev["wing"]) >= {"R", "mean_chord", "S2", "strips"} and len(ev["wing"]["strips"]["r"]) == 40


def test_run_table_is_readable(capsys):
    code, stdout, _ = _run(capsys, "run", "--cycles", "1", "--theta-f", "90")
    assert code == 0 and "measured" in stdout and "CL" in stdout and "deg" in stdout


def test_evaluate_differentiates_rates_when_absent(tmp_path, capsys):
    import numpy as np
    f, N, beats = 2.0, 200, 3
    t = np.arange(N * beats) / (f * N)
    thf = -math.radians(60) * np.sin(2 * math.pi * f * t)
    thr = math.radians(55) * np.tanh(3 * np.cos(2 * math.pi * f * t))
    log = tmp_path / "log.csv"
    rows = (f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in zip(t, thf, thr))
    log.write_text("t,theta_f,theta_r\n" + "\n".join(rows) + "\n")
    code, stdout, err = _run(capsys, "evaluate", str(log), "--json")
    assert code == 0, err
    ev = json.loads(stdout)
    assert ev["f"] == pytest.approx(2.0, rel=1e-12)
    assert math.degrees(ev["Theta_f"]) == pytest.approx(60, rel=1e-9)
    assert ev["model"]["CL"] > 0


BAD_RUNS = [
    ["--theta-f", "0"], ["--theta-f", "91"], ["--theta-f", "-5"], ["--alpha", "0"], ["--alpha", "90"],
    ["--alpha-d", "95"], ["--alpha-u", "-1"], ["--phi-r", "31"], ["--phi-r", "-30.5"], ["--delta-t", "0"],
    ["--beta", "91"], ["--theta-f", "nan"], ["--alpha", "inf"], ["--re", "0"], ["--cycles", "0"],
    ["--cycles", "2.5"], ["--strips", "0"], ["--seed", "-3"], ["--bogus"], ["--physics", "nope"],
    ["--theta-f", "abc"], ["--planform", "/nonexistent/wing.csv"],
]


@pytest.mark.parametrize("argv", BAD_RUNS, ids=" ".join)
def test_bad_run_input_is_one_line_exit_2_nothing_written(argv, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "run", *argv, "--out", str(out))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mjflap: error:") and "Traceback" not in err
    assert not out.exists() and os.listdir(tmp_path) == []


_HEAD = "t,theta_f,theta_r\n"
BAD_LOGS = {
    "empty": "",
    "missing-column": "t,theta_f\n0,1\n",
    "not-a-number": _HEAD + "0,1,x\n",
    "too-short": _HEAD + "".join(f"{k * 0.01},0.1,0.2\n" for k in range(10)),
    "not-whole-cycles": _HEAD + "".join(f"{k * 0.01},{math.sin(k * 0.37)},0\n" for k in range(300)),
    "non-uniform": _HEAD + "".join(f"{k * 0.01 + (k % 2) * 0.003},{math.sin(k * 0.1)},0\n" for k in range(300)),
}


@pytest.mark.parametrize("content", list(BAD_LOGS.values()), ids=list(BAD_LOGS))
def test_bad_encoder_logs(content, tmp_path, capsys):
    log = tmp_path / "log.csv"
    log.write_text(content)
    code, _, err = _run(capsys, "evaluate", str(log))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "encoder log" in err


def test_missing_files(tmp_path, capsys):
    code, _, err = _run(capsys, "evaluate", str(tmp_path / "none.csv"))
    assert code == 2 and "does not exist" in err
    code, _, err = _run(capsys, "evaluate", str(tmp_path / "none.csv"), "--beta", "100")
    assert code == 2 and ("beta" in err or "does not exist" in err)


def test_missing_model_file():
    from mjflap.errors import InputError
    from mjflap.lab.rig import FlapperRig
    with pytest.raises(InputError, match="model file .* does not exist"):
        FlapperRig(model_path="/nonexistent/scene.xml")


def test_out_never_overwrites_a_users_folder(tmp_path, capsys):
    user = tmp_path / "thesis"
    user.mkdir()
    (user / "thesis.tex").write_text("precious\n")
    code, _, err = _run(capsys, "run", "--cycles", "1", "--out", str(user))
    assert code == 2 and "refusing" in err
    assert (user / "thesis.tex").read_text() == "precious\n"
    code, _, err = _run(capsys, "run", "--out", "")
    assert code == 2 and "empty" in err
    (tmp_path / "afile").write_text("x")
    code, _, err = _run(capsys, "run", "--out", str(tmp_path / "afile" / "sub"))
    assert code == 2 and "not a writable folder" in err


def test_rewriting_an_output_folder_is_all_or_nothing(tmp_path, monkeypatch):
    from mjflap.output import atomic
    out = tmp_path / "run"
    atomic.write_dir(str(out), {"a.txt": "old\n", "run.json": "{}\n"}, marker="run.json")
    (out / "notes.txt").write_text("mine\n")  # a user's file beside our outputs survives
    real_replace = atomic.os.replace

    def failing_replace(src, dst):
        if dst.endswith("a.txt"):
            raise OSError("disk full")
        return real_replace(src, dst)
    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(OSError):
        atomic.write_dir(str(out), {"a.txt": "new\n", "run.json": "{}\n"}, marker="run.json")
    monkeypatch.undo()
    # The marker is gone, so nobody mistakes the folder for a finished result; no temporaries left.
    assert sorted(os.listdir(out)) == [".mjflap-output", "a.txt", "notes.txt"]
    assert (out / "a.txt").read_text() == "old\n" and (out / "notes.txt").read_text() == "mine\n"
    atomic.write_dir(str(out), {"a.txt": "new\n", "run.json": "{}\n"}, marker="run.json")
    assert sorted(os.listdir(out)) == [".mjflap-output", "a.txt", "notes.txt", "run.json"]


@pytest.mark.parametrize("argv, match", [(["--theta-f", "2"], "outside the rig's range"),
                                         (["--re", "1e7"], "outside the rig's range"),
                                         (["--theta-f", "1e-300"], "outside the rig's range")])
def test_kinematics_the_rig_cannot_fly_are_refused_up_front(argv, match, capsys):
    code, _, err = _run(capsys, "run", *argv)
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_evaluate_refuses_out_of_range_and_unreadable_logs(tmp_path, capsys):
    import numpy as np
    t = np.arange(400) / 200.0
    log = tmp_path / "big.csv"
    log.write_text("t,theta_f,theta_r\n" + "".join(f"{a:.17g},{2.6 * np.sin(2 * np.pi * a):.17g},0.5\n" for a in t))
    code, _, err = _run(capsys, "evaluate", str(log))
    assert code == 2 and "Theta_f" in err and "(0, 90]" in err
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfegarbage\x81")
    code, _, err = _run(capsys, "evaluate", str(binary))
    assert code == 2 and "UTF-8" in err
    binary.write_bytes(b"\xff\xfe\x00garbage\x81")
    code, _, err = _run(capsys, "evaluate", str(binary))
    assert code == 2 and "NUL bytes" in err
    flat = tmp_path / "flat.csv"
    flat.write_text("r,c\n0,0\n0.2,0\n")
    code, _, err = _run(capsys, "run", "--planform", str(flat))
    assert code == 2 and "area" in err


def test_console_script_reports_bad_input_without_traceback():
    """The installed entry point, as a user calls it."""
    p = subprocess.run([sys.executable, "-m", "mjflap", "run", "--theta-f", "120"], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip() == "mjflap: error: --theta-f = 120.0 deg is outside the allowed range (0, 90] deg"


@pytest.mark.parametrize("params, said", [({"kf1": list(range(100000))}, "a list of 100000 items"),
                                          ({"a\nb": 1}, r"'a\nb'"),
                                          ({"\x1b[2Jclear": 1}, r"\x1b[2Jclear")])
def test_an_error_line_quotes_a_short_sanitised_excerpt(tmp_path, capsys, params, said):
    """A --params value of 100,000 items made a 688,928-character line; a key with a newline made two
    lines; one with an escape sequence cleared the terminal."""
    (tmp_path / "p.json").write_text(json.dumps(params))
    assert main(["thorax", "--params", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and len(err) < 600 and "\x1b" not in err and said in err, repr(err)


def test_one_line_escapes_control_characters_and_cuts_long_text():
    from mjflap.errors import MESSAGE_CHARS, one_line
    assert one_line("a\nb\x1b[0m\tc") == "a\\nb\\x1b[0m\\tc"
    long = one_line("head " + "x" * 10 * MESSAGE_CHARS + " remedy")
    assert len(long) <= MESSAGE_CHARS and f"({10 * MESSAGE_CHARS + 12} characters)" in long
    assert long.startswith("head ") and long.endswith(" remedy")       # what is wrong, and what to do


def test_the_top_level_help_loads_none_of_the_science():
    """`mjflap --help` answers before numpy, numba, mujoco or scipy load (benchmarks/startup.py times it),
    lists every command in its group, and builds no command's arguments."""
    import subprocess
    import sys
    code = ("import sys\nfrom mjflap.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'numba', 'mujoco', 'scipy', 'importlib.metadata') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]", r.stdout
    from mjflap.cli.commands import COMMANDS, GROUPS
    for c in COMMANDS:
        assert f"    {c.name} " in r.stdout and c.group in GROUPS
    assert [c.group for c in COMMANDS] == sorted((c.group for c in COMMANDS), key=GROUPS.index)


def test_every_command_has_a_description_an_example_and_metavars(capsys):
    """Each command's --help describes it, shows an example that parses, and names every value's kind
    (no Python field names as metavars)."""
    import argparse

    from mjflap.cli import build_parser
    from mjflap.cli.commands import COMMANDS
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for c in COMMANDS:
        p = sub.choices[c.name]
        assert c.description and p.epilog == f"example: {c.example}"
        parser.parse_args(c.example.split()[1:])                 # the example is a valid command line
        for action in p._actions:
            if action.option_strings and action.nargs != 0 and not action.choices:
                assert action.metavar, f"mjflap {c.name} {action.option_strings[0]} has no metavar"


def test_running_out_of_memory_is_one_line_and_exit_1(capsys, monkeypatch):
    import mjflap.lab.runner

    def exhausted(*a, **k):
        raise MemoryError("Unable to allocate 53.4 MiB")
    monkeypatch.setattr(mjflap.lab.runner, "run_flapper", exhausted)
    code, _, err = _cli(capsys, "run", "--cycles", 1)
    assert code == 1 and "out of memory" in _one_line(err)


@pytest.mark.parametrize("argv", [["run", "--rho", "5e-324"], ["run", "--rho", "1e-300"],
                                  ["thorax", "--rho", "1e-300"], ["thorax", "--omega-e", "1e-6"]])
def test_degenerate_scales_are_refused(capsys, argv):
    code, _, err = _cli(capsys, *argv)
    line = _one_line(err)
    assert code == 2 and "allowed range [" in line
    lo, hi = (float(v) for v in line.split("allowed range [")[1].split("]")[0].split(","))
    assert lo < hi                                        # item 12: never an empty range


def _int_range(make):
    ok = [v for v in (0, 1, 2, 100, 101, 300, 1000, 1001, 10000, 10001) if _accepts(make, v)]
    return min(ok), max(ok)


def _accepts(make, v):
    try:
        make(v)
        return True
    except InputError:
        return False


def test_readme_ranges_match_the_code():
    from mjflap.geometry.wing import RHO_MAX, RHO_MIN
    from mjflap.lab.runner import RunConfig
    from mjflap.thorax.steady_state import MAX_CYCLES
    readme = open(os.path.join(ROOT, "docs", "reference", "commands.md"), encoding="utf-8").read()
    rows = {line.split("|")[1].strip(): line for line in readme.splitlines() if line.startswith("| `--")}
    cyc = _int_range(lambda v: RunConfig(cycles=v))
    settle = _int_range(lambda v: RunConfig(settle_cycles=v))
    assert cyc == (1, 1000) and settle == (1, 100)
    row = rows["`--cycles` / `--settle-cycles`"]
    assert f"[{cyc[0]}, {cyc[1]}]" in row and f"[{settle[0]}, {settle[1]}]" in row
    assert f"[{RHO_MIN:g}, {RHO_MAX:g}]" in rows["`--rho`"]
    assert _accepts(lambda v: RunConfig(rho=v), RHO_MIN) and not _accepts(lambda v: RunConfig(rho=v), RHO_MIN / 2)
    from mjflap.thorax.steady_state import simulate_thorax
    lo_hi = []
    for v in (1, 2, 10000, 10001):
        try:
            simulate_thorax(max_cycles=v, physics="no such model")   # stops at the next check
        except InputError as e:
            lo_hi.append(("max_cycles" not in str(e), v))
    accepted = [v for ok, v in lo_hi if ok]
    assert f"`--max-cycles` (default {MAX_CYCLES}, [{min(accepted)}, {max(accepted)}])" in readme


def test_lab_truth_and_a_lab_file_exclude_each_other(capsys):
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--lab-truth", "--lab", "/nonexistent/lab.json")
    assert code == 2 and "exclude each other" in _one_line(err)


def test_a_list_of_model_specs_keeps_each_specs_options():
    """`compare --physics vortex-lattice:M=4,N=5,paper` split at every comma and named 'N=5' a model."""
    from mjflap.cli.arguments import model_specs
    assert model_specs("vortex-lattice:M=4,N=5,paper") == ["vortex-lattice:M=4,N=5", "paper"]
    assert model_specs("paper, sane-dickinson,") == ["paper", "sane-dickinson"]
    assert model_specs("N=5") == ["N=5"]                       # no spec before it: refused as a model name


def test_a_python_caller_s_switches_are_checked_before_anything_flies(tmp_path):
    """`mjflap.experiment(path, quick="yes")` flew every point and then failed writing the summary."""
    import mjflap
    with pytest.raises(mjflap.InputError, match="quick = 'yes' must be True or False"):
        mjflap.replay(["exp1"], out=str(tmp_path / "r"), quick="yes")
    assert not (tmp_path / "r").exists()


def test_the_stored_help_is_the_parsers_and_answers_without_the_library():
    """`mjflap COMMAND --help` prints mjflap/cli/help.json (written by `make help-text`):
    it must be the real parser's text, command by command, and print before numba, mujoco or scipy load."""
    import json
    import subprocess
    import sys

    from mjflap.cli import help_texts
    from mjflap.cli.help_text import HELP_FILE
    stored = json.load(open(HELP_FILE, encoding="utf-8"))
    assert stored == help_texts(), "help.json is stale: run `make help-text`"
    code = ("import sys\nfrom mjflap.cli import main\nassert main(['design', '--help']) == 0\n"
            "print(sorted(m for m in ('numpy', 'numba', 'mujoco', 'scipy') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]" and "--search-seed N" in r.stdout



def test_numba_disable_jit_is_refused_in_one_line(capsys, monkeypatch):
    """A fourth probe: NUMBA_DISABLE_JIT=1 gave a 28-line traceback."""
    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")
    assert main(["run", "--cycles", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "NUMBA_DISABLE_JIT = '1'" in err[0], err


def test_an_input_error_names_the_api_argument_and_a_command_line_its_flag():
    """``named`` marks an argument in an InputError's message: ``str`` writes the API's name, ``spelled`` the
    flag a command maps it to (the name itself where it maps none), and a value shown in the message cannot
    pass for a name (``repr`` escapes the mark); the marks survive pickling (a worker's error)."""
    import pickle

    from mjflap.errors import InputError, named, require_range, shown
    e = InputError(f"{named('set_point')} = {shown(chr(0x1f) + 'x')} needs {named('controller')} = 'lqr'")
    assert str(e) == r"set_point = '\x1fx' needs controller = 'lqr'"
    assert e.spelled({"set_point": "--set-point"}) == r"--set-point = '\x1fx' needs controller = 'lqr'"
    assert repr(e) == "InputError(" + repr(str(e)) + ")" and e.args == (str(e),)
    back = pickle.loads(pickle.dumps(e))
    assert str(back) == str(e) and back.spelled({"controller": "--controller"}).endswith("--controller = 'lqr'")
    with pytest.raises(InputError) as r:
        require_range("offset_mm", 60.0, 0.0, 50.0, "mm")
    assert str(r.value).startswith("offset_mm = 60.0 mm") and r.value.spelled({"offset_mm": "--offset"}).startswith(
        "--offset = 60.0 mm")


def test_a_suggested_setting_reads_as_python_in_python_and_as_a_flag_on_the_command_line():
    """``setting`` writes a remedy as the caller would type it: ``coupling = 'iterated'`` in Python,
    ``--coupling iterated`` on a command line that has the flag, and the Python form where it has none."""
    from mjflap.errors import InputError, setting
    e = InputError(f"fly it on the iterated coupling ({setting('coupling', 'iterated')})")
    assert str(e) == "fly it on the iterated coupling (coupling = 'iterated')"
    assert e.spelled({"coupling": "--coupling"}) == "fly it on the iterated coupling (--coupling iterated)"
    assert e.spelled({"air": "--air"}) == str(e)


def test_a_refusal_names_only_flags_its_own_command_has():
    """``mjflap trials`` has no ``--coupling`` or ``--set-point``: the shared map is cut to each command's own
    options (and positionals' metavars: trials' KIND, not trim's ``--coupling KIND``)."""
    from mjflap.cli import _own_flags, build_parser
    from mjflap.cli.arguments import FREE_FLIGHT_FLAGS
    trials, trim = (_own_flags(build_parser(c), c, FREE_FLIGHT_FLAGS) for c in ("trials", "trim"))
    assert "coupling" not in trials and "set_point" not in trials and trials["kind"] == "KIND"
    assert trim["coupling"] == "--coupling" and "kind" not in trim and "set_point" not in trim


def test_the_flags_free_flight_refusals_name_are_the_commands_own():
    """Every flag ``FREE_FLIGHT_FLAGS`` spells an argument as is one of trim's, hover's or trials' (KIND: trials'
    positional argument), and those three commands refuse with it."""
    import argparse

    from mjflap.cli import build_parser
    from mjflap.cli.arguments import FREE_FLIGHT_FLAGS
    from mjflap.cli.commands import COMMANDS
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    options = {"KIND"} | {o for c in ("trim", "hover", "trials") for a in sub.choices[c]._actions
                          for o in a.option_strings}
    assert set(FREE_FLIGHT_FLAGS.values()) <= options
    assert {c.name for c in COMMANDS if c.flags is FREE_FLIGHT_FLAGS} == {"trim", "hover", "trials"}


@pytest.mark.parametrize("argv, said", [
    (("run", "--cycles", "0"), "--cycles = 0 is outside the allowed range [1, 1000] (an integer)"),
    (("run", "--alpha", "95"), "--alpha = 95.0 deg is outside the allowed range (0, 90) deg"),
    (("run", "--alpha", "95", "--alpha-d", "30"), "--alpha = 95.0 deg"),
    (("run", "--alpha-u", "95"), "--alpha-u = 95.0 deg"),
    (("run", "--phi-r", "500"), "--phi-r = 500.0 deg is outside the allowed range [-30, 30] deg"),
    (("run", "--max-memory", "0"), "--max-memory = 0.0 GB"),
    (("run", "--settle-cycles", "0"), "--settle-cycles = 0"),
    (("run", "--alpha", "40", "--alpha-d", "30", "--alpha-u", "30"), "--alpha sets both angles of attack: it does "
                                                                     "not go with both --alpha-d and --alpha-u"),
    (("run", "--re", "1e-5"), "--re = 1e-05 with --theta-f = 70 deg needs f = "),
    (("revolve", "--alpha", "100"), "--alpha = 100.0 deg is outside the allowed range (0, 90) deg"),
    (("revolve", "--chords", "0"), "--chords = 0.0 mean chords is outside the allowed range (0, 100] mean chords"),
    (("compare", "--cycles", "0"), "--cycles = 0"),
    (("compare", "--workers", "0"), "--workers = 0 is outside the allowed range [1, 256] (an integer)"),
    (("replay", "--workers", "0"), "--workers = 0"),
    (("experiment", "exp2", "--workers", "0"), "--workers = 0")])
def test_refusals_of_run_revolve_compare_replay_and_experiment_name_the_flag_given(capsys, argv, said):
    """The value a user typed is named by the flag they typed it with (``--alpha`` too, which sets both angles
    of attack), in one line with exit 2."""
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == "" and err.startswith(f"mjflap: error: {said}") and err.count("\n") == 1, err


def test_a_table_frequency_set_by_re_is_refused_as_re(tmp_path, capsys):
    """A kinematics table's frequency comes from --re when no --frequency is given: a --re that needs one beyond
    the table's range names --re, not the --frequency the user did not type."""
    t = [float(x) for x in np.linspace(0.0, 0.1, 251)]
    table = tmp_path / "beat.csv"
    table.write_text("t,theta_f,theta_r\n" + "".join(f"{ti!r},{1.0 * math.cos(20 * math.pi * ti)!r},"
                                                  f"{0.5 * math.sin(20 * math.pi * ti)!r}\n" for ti in t))
    tiny = tmp_path / "tiny.csv"
    tiny.write_text("r,c\n0,0.002\n0.01,0.002\n")
    code, _, err = _run(capsys, "run", "--kinematics", str(table), "--re", "1e7", "--planform", str(tiny))
    assert code == 2 and err.startswith("mjflap: error: --re = 1e+07 needs f = ") and "Hz on this wing" in err, err


def test_the_python_api_names_its_own_arguments():
    """The same checks from Python name the API's arguments, not flags."""
    import mjflap
    from mjflap.engine.config import check_workers
    from mjflap.lab.revolve import revolve
    from mjflap.lab.runner import RunConfig
    for call, said in ((lambda: RunConfig(cycles=0), "cycles = 0 is outside"),
                       (lambda: revolve(alpha_deg=100), "alpha_deg = 100 deg is outside"),
                       (lambda: check_workers(2.5), "workers = 2.5 is outside the allowed range [1, 256]")):
        with pytest.raises(mjflap.InputError) as e:
            call()
        assert str(e.value).startswith(said) and "--" not in str(e.value)


def test_every_command_flag_map_names_its_own_options():
    """Each command's {argument: flag} map names only options that command has, so ``_own_flags`` drops none
    of them: a flag renamed in the parser fails here, not as a refusal that names the library's argument."""
    from mjflap.cli import _own_flags, build_parser
    from mjflap.cli.commands import COMMANDS
    mapped = {c.name: c.flags for c in COMMANDS if c.flags}
    assert {"run", "revolve", "compare", "replay", "experiment", "trim", "hover", "trials"} <= set(mapped)
    for name, flags in mapped.items():
        if name in ("trim", "hover", "trials"):      # one shared map, cut per command (the test above)
            continue
        assert _own_flags(build_parser(name), name, flags) == dict(flags), name
