"""Issue 12: the defects a hostile probe of bad input and faults found, one test (or a few) per
item. Each reproduces the defect (it failed before the fix) and checks the behaviour the README
and docs/reliability.md promise: one line on stderr, the documented exit code, nothing
half-written, no finished result lost. Faults that cannot be made for real in CI (a full disk,
an unusable display) are injected by monkeypatching the one call that would fail."""
import errno
import json
import math
import os
import shutil
import subprocess
import sys
import time
import tracemalloc
import warnings

import numpy as np
import pytest

from mjflap import records
from mjflap.cli import main
from mjflap.errors import InputError, OutputError
from mjflap.output import atomic

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEAD_PID = 2**22 + 4321        # above Linux's largest pid_max: never a live process


def _cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err[:2000]}"
    assert "Traceback" not in err
    return lines[0]


def _sine_log(path, beats, n=None, header="t,theta_f,theta_r", extra=None, bom=False, dt=1e-3):
    """A synthetic encoder log: theta_f = 1 rad cos, theta_r = 0.5 sin, ``beats`` beats of 400 samples."""
    n = n or int(round(400 * beats))
    t = np.arange(n) * dt
    T = 400 * dt
    cols = [t, np.cos(2 * np.pi * t / T), 0.5 * np.sin(2 * np.pi * t / T)]
    if extra is not None:
        cols += extra(t, T)
    text = header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in np.column_stack(cols)) + "\n"
    with open(path, "w", encoding="utf-8-sig" if bom else "utf-8") as fh:
        fh.write(text)
    return str(path)


def _make_readonly(path):
    """Make folder ``path`` unwritable, even for root (chattr +i), or skip."""
    if os.geteuid() != 0:
        os.chmod(path, 0o555)
        return lambda: os.chmod(path, 0o755)
    if shutil.which("chattr") and subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode == 0:
        return lambda: subprocess.run(["chattr", "-i", str(path)], capture_output=True)
    pytest.skip("running as root without chattr: no way to make a read-only folder")


# 1. Any valid planform flies; a copy of the default is the default. ----------------------------

def test_ordinary_planforms_build_a_valid_rig(tmp_path):
    from mjflap.geometry.mass import lamina_mass_properties
    from mjflap.geometry.wing import load_planform
    from mjflap.lab.rig import FlapperRig
    shutil.copy(os.path.join(ROOT, "models", "flapper", "wing.csv"), tmp_path / "copy.csv")
    (tmp_path / "rect.csv").write_text("r,c\n0,0.05\n0.25,0.05\n")
    x = np.linspace(0, 1, 41)
    (tmp_path / "ellipse.csv").write_text("r,c\n" + "".join(f"{0.25 * a!r},{0.06 * math.sqrt(max(0.0, 1 - a * a))!r}\n"
                                                             for a in x.tolist()))
    default = FlapperRig().wing_mass_properties()
    copy = FlapperRig(planform=load_planform(str(tmp_path / "copy.csv"))).wing_mass_properties()
    assert np.array_equal(copy.inertia, default.inertia) and np.array_equal(copy.com, default.com)
    for name in ("rect.csv", "ellipse.csv"):
        p = load_planform(str(tmp_path / name))
        rig = FlapperRig(planform=p)         # raised "inertia must satisfy A + B >= C" before
        ev = np.linalg.eigvalsh(rig.wing_mass_properties().inertia)
        assert ev[0] + ev[1] > ev[2] * (1 + 1e-9), name        # a margin far above rounding (1e-16)
        lam = lamina_mass_properties(p, 0.012)
        assert np.allclose(rig.wing_mass_properties().inertia, lam.inertia, rtol=1e-6, atol=1e-13)
    # The default's own lamina, computed (as for a planform with other numbers), is valid too.
    from mjflap.geometry.mass import LAMINA_THICKNESS
    I = lamina_mass_properties(load_planform(), 0.012).inertia
    ev = np.linalg.eigvalsh(I)
    assert ev[0] + ev[1] - ev[2] == pytest.approx(0.012 * LAMINA_THICKNESS**2 / 6, rel=1e-3)
    # A "wing" of 1e-300 m chord is a rod (its lamina sits on the triangle inequality): refused.
    (tmp_path / "rod.csv").write_text("r,c\n0,1e-300\n0.25,1e-300\n")
    with pytest.raises(InputError, match="aspect ratio"):
        load_planform(str(tmp_path / "rod.csv"))


def test_the_model_file_states_the_default_lamina():
    import mujoco

    from mjflap.geometry.mass import lamina_mass_properties
    from mjflap.geometry.wing import load_planform
    from mjflap.lab.rig import DEFAULT_MODEL
    m = mujoco.MjModel.from_xml_path(DEFAULT_MODEL)     # the XML alone, as any MuJoCo tool sees it
    b = m.body("wing")
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, b.iquat)
    R = R.reshape(3, 3)
    lam = lamina_mass_properties(load_planform(), float(b.mass[0]))
    # flapper.xml states it to 7 digits (I_zz rounded up so that A + B >= C holds in them).
    assert np.allclose(b.ipos, lam.com, rtol=1e-7, atol=1e-9)
    assert np.allclose(R @ np.diag(b.inertia) @ R.T, lam.inertia, rtol=2e-7, atol=1e-12)


def test_a_copy_of_the_default_planform_flies_exactly_as_the_default(tmp_path):
    from mjflap.lab.runner import RunConfig, run_flapper
    copy = tmp_path / "wing.csv"
    shutil.copy(os.path.join(ROOT, "models", "flapper", "wing.csv"), copy)
    a = records.to_json(run_flapper(config=RunConfig(cycles=1, settle_cycles=1)).record())
    b = records.to_json(run_flapper(config=RunConfig(cycles=1, settle_cycles=1, planform=str(copy))).record())
    for d in (a, b):
        d.pop("wall_s")
        d["config"].pop("planform")
    assert a == b


# 2. evaluate: whole beats, robustly; ddtheta_r from the given dtheta_r. ------------------------

@pytest.mark.parametrize("case", ["1.5 beats", "1.3 beats", "2.5 beats", "ramp", "constant", "one beat",
                                  "unsteady"])
def test_evaluate_refuses_logs_that_are_not_whole_beats(tmp_path, capsys, case):
    path = tmp_path / "log.csv"
    t = np.arange(1200) * 1e-3
    if case in ("1.5 beats", "1.3 beats", "2.5 beats", "one beat"):
        beats = {"1.5 beats": 1.5, "1.3 beats": 1.3, "2.5 beats": 2.5, "one beat": 1.0}[case]
        t = np.arange(int(400 * beats)) * 1e-3
        thf = np.sin(2 * np.pi * t / 0.4)           # the old test took bin 1 as the fundamental: "whole"
    elif case == "ramp":
        thf = 0.5 * t
    elif case == "constant":
        thf = 0.7 + 1e-12 * np.cos(2 * np.pi * t / (t.size * 1e-3))     # gave C_L ~ 1e33
    else:
        # Two beats whose amplitude changes by 10 %: the power sits at the harmonics (> 99 %),
        # but the second beat is not the first: only the one-period shift test sees it.
        thf = np.cos(2 * np.pi * t / 0.6) * np.where(t < 0.6, 1.0, 0.9)
    np.savetxt(path, np.column_stack([t, thf, 0.3 * np.sin(2 * np.pi * t / 0.4)]), delimiter=",",
               header="t,theta_f,theta_r", comments="")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)      # item 12: no RuntimeWarning leaks either
        code, out, err = _cli(capsys, "evaluate", path)
    assert code == 2 and out == ""
    line = _one_line(err)
    assert "whole beats" in line or "does not oscillate" in line
    if case == "unsteady":
        assert "shifted by one period" in line


def test_evaluate_accepts_whole_beats_of_uneven_length(tmp_path, capsys):
    # 3 beats in 1000 samples: 333.3 samples per beat, still whole beats.
    n = 1000
    t = np.arange(n) * 1e-3
    T = n * 1e-3 / 3
    np.savetxt(tmp_path / "log.csv", np.column_stack([t, np.cos(2 * np.pi * t / T), 0.3 * np.sin(2 * np.pi * t / T)]),
               delimiter=",", header="t,theta_f,theta_r", comments="")
    code, out, err = _cli(capsys, "evaluate", tmp_path / "log.csv", "--json")
    assert code == 0, err
    assert json.loads(out)["cycles"] == 3


def test_evaluate_takes_the_rotation_acceleration_from_the_logged_rate(tmp_path):
    from mjflap.lab.encoder_log import motion_from_log, read_encoder_log
    # A logged rate that is the angle's derivative plus a 3 % third harmonic (a rate sensor sees what
    # the encoder's angle does not resolve): the acceleration must follow the logged rate, not the angle.
    w = 2 * np.pi / 0.4
    path = _sine_log(tmp_path / "log.csv", 4, header="t,theta_f,theta_r,dtheta_r",
                     extra=lambda t, T: [0.5 * w * (np.cos(w * t) + 0.03 * np.cos(3 * w * t))])
    motion, beats = motion_from_log(read_encoder_log(path), 0.0, path)
    assert beats == 4
    expect = -0.5 * w**2 * (np.sin(w * motion.t) + 0.09 * np.sin(3 * w * motion.t))
    assert np.max(np.abs(motion.ddtheta_r - expect)) < 2e-3 * np.max(np.abs(expect))


# 3. --rerun on a full disk. ---------------------------------------------------------------------

def _truncating_disconnect(monkeypatch, folder):
    """rerun's writer thread hitting a full disk: the file on disk ends early, and rerun only logs it."""
    import rerun as rr
    original = rr.RecordingStream.disconnect

    def disconnect(self):
        original(self)
        for name in os.listdir(folder):
            if name.endswith(".tmp"):
                tmp = os.path.join(folder, name)
                with open(tmp, "r+b") as fh:
                    fh.truncate(os.path.getsize(tmp) // 2)
    monkeypatch.setattr(rr.RecordingStream, "disconnect", disconnect)


def test_rerun_on_a_full_disk_fails_and_keeps_the_out_files(tmp_path, capsys, monkeypatch):
    _truncating_disconnect(monkeypatch, tmp_path)
    out, rrd = tmp_path / "run", tmp_path / "run.rrd"
    code, stdout, err = _cli(capsys, "run", "--cycles", 1, "--settle-cycles", 1, "--out", out, "--rerun", rrd)
    assert code == 1
    assert "not written completely" in _one_line(err)
    assert (out / "run.json").is_file() and (out / "encoder.csv").is_file()
    assert sorted(os.listdir(tmp_path)) == ["run"]           # no recording, no temporary


def test_thorax_recording_on_a_full_disk_leaves_nothing(tmp_path, monkeypatch, thorax_default):
    _truncating_disconnect(monkeypatch, tmp_path)
    with pytest.raises(OutputError, match="not written completely"):
        thorax_default.save_recording(str(tmp_path / "t.rrd"))     # what `thorax --rerun` calls
    assert os.listdir(tmp_path) == []


# 4. Only the marker makes a folder mjflap's. -----------------------------------------------------

@pytest.mark.parametrize("marker", ["run.json", "thorax.json", "summary.json", "compare.json"])
def test_a_folder_holding_only_a_result_name_is_the_users(tmp_path, marker):
    user = tmp_path / "mine"
    user.mkdir()
    (user / marker).write_text("the user's own file\n")
    with pytest.raises(InputError, match="did not make"):
        atomic.check_out_dir(str(user), marker)
    assert (user / marker).read_text() == "the user's own file\n"


def test_run_refuses_a_users_folder_before_flying(tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "run.json").write_text("{}")
    (user / "notes.txt").write_text("keep")
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--out", user)
    assert code == 2 and "did not make" in _one_line(err)
    assert sorted(os.listdir(user)) == ["notes.txt", "run.json"] and (user / "run.json").read_text() == "{}"


# 6. Output targets probed up front; a full disk at write time. -----------------------------------

def test_unwritable_targets_are_refused_before_the_work(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    undo = _make_readonly(ro)
    try:
        with pytest.raises(InputError, match="cannot be written"):
            atomic.check_out_dir(str(ro), "run.json")
    finally:
        undo()
    with pytest.raises(InputError, match="too long"):
        atomic.check_out_dir(str(tmp_path / ("x" * 250)), "run.json")
    os.symlink(str(tmp_path / "nowhere"), str(tmp_path / "link"))
    with pytest.raises(InputError, match="does not exist"):
        atomic.check_out_dir(str(tmp_path / "link"), "run.json")


def test_long_names_are_refused_by_run_in_one_line(tmp_path, capsys):
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--out", tmp_path / ("y" * 250))
    assert code == 2 and "too long" in _one_line(err)
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--rerun", tmp_path / ("z" * 246 + ".rrd"))
    assert code == 2 and "too long" in _one_line(err)
    assert os.listdir(tmp_path) == []


class _FullDisk:
    """A file whose writes fail as on a full disk, after writing part of the data."""

    def __init__(self, real):
        self.real = real

    def write(self, data):
        self.real.write(data[: len(data) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def __enter__(self):
        return self

    def __exit__(self, *a):
        self.real.close()


def _fill_disk(monkeypatch):
    real_open, real_fdopen = open, os.fdopen

    def full_open(*a, **k):           # reads still work on a full disk; writes fail part-way
        mode = a[1] if len(a) > 1 else k.get("mode", "r")
        return _FullDisk(real_open(*a, **k)) if any(c in mode for c in "wax+") else real_open(*a, **k)
    monkeypatch.setattr(atomic, "open", full_open, raising=False)
    monkeypatch.setattr(atomic.os, "fdopen", lambda *a, **k: _FullDisk(real_fdopen(*a, **k)))


def test_a_full_disk_at_write_time_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    from mjflap.lab.runner import RunConfig, run_flapper
    result = run_flapper(config=RunConfig(cycles=1, settle_cycles=1))
    import mjflap.lab.runner
    monkeypatch.setattr(mjflap.lab.runner, "run_flapper", lambda *a, **k: result)
    _fill_disk(monkeypatch)
    code, _, err = _cli(capsys, "run", "--out", tmp_path / "new")
    assert code == 1 and "No space left" in _one_line(err)
    assert os.listdir(tmp_path) == []                        # nothing half-written
    monkeypatch.undo()
    existing = tmp_path / "old"
    atomic.write_dir(str(existing), {"run.json": "{}\n", "a.csv": "1\n"}, marker="run.json")
    _fill_disk(monkeypatch)
    with pytest.raises(OutputError, match="No space left"):
        atomic.write_dir(str(existing), {"run.json": "{}\n", "a.csv": "2\n"}, marker="run.json")
    monkeypatch.undo()
    # no temporaries, and the old set whole: the new one failed before anything was replaced
    assert sorted(os.listdir(existing)) == [".mjflap-output", "a.csv", "run.json"]
    assert (existing / "a.csv").read_text() == "1\n" and (existing / "run.json").read_text() == "{}\n"


# 7. Refused commands write nothing. -------------------------------------------------------------

def _stamped(path):
    path.mkdir(parents=True)
    (path / atomic.STAMP).write_text("")
    return path


def test_a_refused_replay_leaves_the_thorax_result_alone(tmp_path):
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    (out / "points" / "thorax").mkdir(parents=True)
    (out / "points" / "thorax" / "result.json").write_text("sentinel")
    from mjflap.aero import model_names
    from mjflap.paper.experiments import load_experiment
    cal = load_experiment("calibration", quick=True)
    (out / "points" / "calibration").mkdir()
    # One finished calibration point: a replay without --resume must refuse before the thorax runs.
    first = cal.extra["physics"][0] if isinstance(cal.extra.get("physics"), list) else model_names()[0]
    (out / "points" / "calibration" / f"{first}_{cal.points()[0][0]}.json").write_text("{}")
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="--resume"):
        replay(["thorax", "calibration"], out=str(out), quick=True, workers=1)
    assert time.perf_counter() - t0 < 5                      # refused before any work
    assert (out / "points" / "thorax" / "result.json").read_text() == "sentinel"


def test_a_refused_exp4_resume_keeps_its_optimum(tmp_path, capsys):
    from mjflap.output.versions import input_hash, versions
    from mjflap.paper.experiments import load_experiment
    from mjflap.paper.kinds.optimisation import optimisation_setup
    exp = load_experiment("exp4", quick=True)
    out = _stamped(tmp_path / "res")
    d = out / "points" / "exp4"
    d.mkdir(parents=True)
    # Stamped as mjflap writes them (issue 10): the paper model's optimum, and one of its flights.
    setup = optimisation_setup(exp, "paper")
    saved = json.dumps({"betas_deg": setup["betas_deg"], "model": "paper", "optima": [], "versions": versions(),
                        "input_hash": input_hash(setup)})
    (d / "optimum.json").write_text(saved)
    (d / "beta0.json").write_text(json.dumps({"measured": {}, "physics": "paper", "model_name": "paper",
                                              "cycles": exp.cycles, "versions": versions()}))
    t0 = time.perf_counter()
    code, _, err = _cli(capsys, "experiment", "exp4", "--quick", "--resume", "--model", "whitney-wood",
                        "--out", out, "--workers", 1)
    assert code == 2 and "was flown with" in _one_line(err)
    assert time.perf_counter() - t0 < 5
    assert (d / "optimum.json").read_text() == saved
    # An optimum of other code is refused too, up front, and kept as it was (never re-optimised over).
    old = json.dumps({**json.loads(saved), "versions": {"mjflap": "0.0.1"}})
    (d / "optimum.json").write_text(old)
    code, _, err = _cli(capsys, "experiment", "exp4", "--quick", "--resume", "--out", out, "--workers", 1)
    assert code == 2 and "made by mjflap 0.0.1" in _one_line(err)
    assert (d / "optimum.json").read_text() == old


# 8. Concurrent writers. -------------------------------------------------------------------------

_HOLD = "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDONLY); fcntl.flock(fd, fcntl.LOCK_EX); " \
        "print('held', flush=True); time.sleep(float(sys.argv[2]))"


def _hold_lock(path, seconds):
    p = subprocess.Popen([sys.executable, "-c", _HOLD, str(path), str(seconds)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p


def test_a_second_replay_into_a_busy_folder_is_refused(tmp_path):
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    holder = _hold_lock(out, 30)
    try:
        with pytest.raises(OutputError, match="another mjflap process"):
            replay(["thorax"], out=str(out), quick=True, workers=1, resume=True)
    finally:
        holder.kill()
        holder.wait()
    assert sorted(os.listdir(out)) == [atomic.STAMP]


def test_a_second_writer_waits_for_the_first_then_writes_a_whole_set(tmp_path, monkeypatch):
    from mjflap.output import locking
    out = tmp_path / "o"
    atomic.write_dir(str(out), {"run.json": "A\n", "a.csv": "A\n"}, marker="run.json")
    holder = _hold_lock(out, 0.5)
    t0 = time.perf_counter()
    atomic.write_dir(str(out), {"run.json": "B\n", "a.csv": "B\n"}, marker="run.json")
    assert time.perf_counter() - t0 >= 0.3                   # it waited for the holder
    holder.wait()
    assert (out / "run.json").read_text() == "B\n" and (out / "a.csv").read_text() == "B\n"
    monkeypatch.setattr(locking, "WRITE_WAIT_S", 0.2)
    holder = _hold_lock(out, 30)
    try:
        with pytest.raises(OutputError, match="another mjflap process"):
            atomic.write_dir(str(out), {"run.json": "C\n", "a.csv": "C\n"}, marker="run.json")
    finally:
        holder.kill()
        holder.wait()
    assert (out / "a.csv").read_text() == "B\n"


# 9. Bounded cost. -------------------------------------------------------------------------------

def test_a_run_beyond_the_memory_bound_is_refused_up_front(capsys):
    t0 = time.perf_counter()
    # ~0.05 Hz, 1000 beats (~80 GB): refused whatever memory the test machine has
    code, _, err = _cli(capsys, "run", "--re", 250, "--cycles", 1000, "--max-memory", 8)
    line = _one_line(err)
    assert code == 2 and "GB" in line and "--max-memory" in line and "--cycles" in line
    assert time.perf_counter() - t0 < 5


def test_a_lattice_beyond_the_memory_bound_is_refused_up_front(capsys):
    """--max-memory 0.05 accepted a fine lattice whose buffer alone peaked at 868 MB: the estimate
    now holds the air's own state (AeroModel.state_bytes)."""
    t0 = time.perf_counter()
    code, _, err = _cli(capsys, "run", "--physics", "vortex-lattice:M=40,N=50,wake_chords=200,wake_step=0.04",
                        "--cycles", 1, "--max-memory", 0.05)
    line = _one_line(err)
    assert code == 2 and "the air's own state" in line and "--max-memory" in line
    assert time.perf_counter() - t0 < 5


def test_the_memory_bound_honours_the_address_space_limit():
    """``ulimit -v`` (and a container's cgroup limit) bounds what a run may ask, not only the RAM."""
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (3 * 10**9, resource.RLIM_INFINITY)); "
            "from mjflap.lab.runner import memory_bound; print(memory_bound())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout) <= 1.5e9


def test_evaluate_refuses_a_log_beyond_the_memory_bound_up_front(tmp_path, capsys, monkeypatch):
    import mjflap.lab.runner
    monkeypatch.setattr(mjflap.lab.runner, "memory_bound", lambda *a: 1e5)   # 1e5 B: ~230 rows
    path = _sine_log(tmp_path / "log.csv", 3)
    code, _, err = _cli(capsys, "evaluate", path)
    line = _one_line(err)
    assert code == 2 and "to read" in line and "GB" in line and "bound" in line


def test_a_log_under_the_size_cap_that_would_not_fit_in_memory_is_refused_before_it_is_read(tmp_path, capsys,
                                                                                            monkeypatch):
    """A 1.2 GB log (under the 1.28 GB cap) of a header and NULs took 82 s and 12.5 GB before its
    refusal; reading costs ~11 B per byte, so it is now judged against the memory bound first."""
    import mjflap.lab.runner
    monkeypatch.setattr(mjflap.lab.runner, "memory_bound", lambda *a: 1e9)
    path = tmp_path / "sparse.csv"
    with open(path, "wb") as fh:
        fh.write(b"t,theta_f,theta_r\n")
        fh.truncate(200_000_000)                     # sparse: 200 MB of NULs, no disk used
    t0 = time.perf_counter()
    code, _, err = _cli(capsys, "evaluate", str(path))
    line = _one_line(err)
    assert code == 2 and "needs about 2.4 GB of memory to read" in line and time.perf_counter() - t0 < 5


def test_running_out_of_memory_is_one_line_and_exit_1(capsys, monkeypatch):
    import mjflap.lab.runner

    def exhausted(*a, **k):
        raise MemoryError("Unable to allocate 53.4 MiB")
    monkeypatch.setattr(mjflap.lab.runner, "run_flapper", exhausted)
    code, _, err = _cli(capsys, "run", "--cycles", 1)
    assert code == 1 and "out of memory" in _one_line(err)


def test_the_memory_estimate_bounds_the_measured_peak():
    from mjflap.lab.rig import timing_for
    from mjflap.lab.runner import RunConfig, estimate_memory, run_flapper
    from mjflap.lab.tare import hold_samples
    run_flapper(config=RunConfig(re=4000, cycles=1, settle_cycles=1))      # compile and cache first
    tracemalloc.start()
    try:
        r = run_flapper(config=RunConfig(re=4000, cycles=3, settle_cycles=4))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    tm = timing_for(r.f)
    est = estimate_memory(tm.samples_per_cycle, tm.substeps, 3, tare_samples=hold_samples(tm.sample_interval))
    # Settling beats are flown but not recorded: the peak follows the measured beats only (and the
    # default lab's tare, one held pose at a time).
    assert 0.5 * est < peak < est, (peak, est)


def test_flying_the_settling_beats_unrecorded_keeps_the_time_base_bit_for_bit():
    """The F/T drift is a function of time: run_beats' t must be run's on the tiled reference; with
    each beat's own reference (beat_at) the whole flight is run's, bit for bit."""
    from mjflap.geometry.kinematics import KinematicParams, beat_reference, reference_motion
    from mjflap.lab.rig import FlapperRig, timing_for
    f = 8.0
    tm = timing_for(f)
    rig = FlapperRig(timestep=tm.timestep)
    M = tm.samples_per_cycle * tm.substeps
    p = KinematicParams()
    strips = rig.planform.strips(10)
    whole = rig.run(reference_motion(p, f, M, 3), None, strips, 1.2, substeps=tm.substeps)
    tail = rig.run_beats(reference_motion(p, f, M, 1), 3, 2, None, strips, 1.2, substeps=tm.substeps)
    keep = slice(2 * tm.samples_per_cycle, None)
    assert np.array_equal(tail.t, whole.t[keep])
    exact = rig.run_beats(reference_motion(p, f, M, 1), 3, 2, None, strips, 1.2, substeps=tm.substeps,
                          beat_at=lambda k: beat_reference(p, f, M, k))
    for name in ("t", "theta", "dtheta", "reference", "sensor_force", "sensor_torque"):
        assert np.array_equal(getattr(exact, name), getattr(whole, name)[keep]), name


def test_the_lab_reading_of_the_measured_beats_is_the_whole_records_sliced(monkeypatch):
    from mjflap.lab import imperfections, sensor
    rng = np.random.default_rng(5)
    f, m, t = rng.normal(size=(1000, 3)), rng.normal(size=(1000, 3)), np.arange(1000) * 1e-3
    bias = imperfections.FTBias(3)
    whole = imperfections.ft_reading(f, m, t, bias, np.random.default_rng(7))[400:]
    monkeypatch.setattr(sensor, "SKIP_CHUNK", 97)
    tail = imperfections.ft_reading(f[400:], m[400:], t[400:], bias, np.random.default_rng(7), skip=400)
    assert np.array_equal(whole, tail)


def test_the_settling_beats_noise_is_skipped_not_held(monkeypatch):
    from mjflap.lab import sensor
    rng = np.random.default_rng(5)
    f, m = rng.normal(size=(1000, 3)), rng.normal(size=(1000, 3))
    whole = sensor.ft_sensor_reading(f, m, np.random.default_rng(7))[400:]
    monkeypatch.setattr(sensor, "SKIP_CHUNK", 97)          # skipped in several calls
    tail = sensor.ft_sensor_reading_tail(f[400:], m[400:], np.random.default_rng(7), skip=400)
    assert np.array_equal(whole, tail)


def test_evaluate_reads_a_log_in_one_pass(tmp_path):
    from mjflap.lab.encoder_log import read_encoder_log
    path = _sine_log(tmp_path / "big.csv", 500)          # 200,000 rows
    tracemalloc.start()
    try:
        cols = read_encoder_log(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    data_bytes = 3 * cols["t"].nbytes
    assert peak < 4 * data_bytes, (peak, data_bytes)     # a list of Python floats per row costs ~20x


def test_a_long_planform_table_is_prepared_in_linear_time(tmp_path):
    from mjflap.geometry.wing import load_planform
    from mjflap.lab.rig import MAX_MEMBRANE_GEOMS, FlapperRig
    r = np.linspace(0, 0.25, 200_000)
    c = 0.05 * np.sqrt(np.clip(1 - (r / 0.25) ** 2, 0, None)) + 1e-4
    np.savetxt(tmp_path / "long.csv", np.column_stack([r, c]), delimiter=",", header="r,c", comments="")
    t0 = time.perf_counter()
    p = load_planform(str(tmp_path / "long.csv"))
    rig = FlapperRig(planform=p)
    assert time.perf_counter() - t0 < 20                 # did not finish in 2 min before
    names = [rig.model.geom(i).name for i in range(rig.model.ngeom)]
    assert sum(n.startswith("membrane_") for n in names) == MAX_MEMBRANE_GEOMS
    # The merged display boxes keep the planform's area.
    from mjflap.lab.rig import membrane_boxes
    area = sum((b - a) * ch for a, b, ch in membrane_boxes(p))
    assert area == pytest.approx(p.strips(4000).area, rel=1e-6)


# 10. Physical bounds on rho and scaled time. ----------------------------------------------------

@pytest.mark.parametrize("argv", [["run", "--rho", "5e-324"], ["run", "--rho", "1e-300"],
                                  ["thorax", "--rho", "1e-300"], ["thorax", "--omega-e", "1e-6"]])
def test_degenerate_scales_are_refused(capsys, argv):
    code, _, err = _cli(capsys, *argv)
    line = _one_line(err)
    assert code == 2 and "allowed range [" in line
    lo, hi = (float(v) for v in line.split("allowed range [")[1].split("]")[0].split(","))
    assert lo < hi                                        # item 12: never an empty range


def test_evaluate_refuses_a_tiny_rho_and_an_absurd_time_scale(tmp_path, capsys):
    path = _sine_log(tmp_path / "log.csv", 3)
    code, _, err = _cli(capsys, "evaluate", path, "--rho", "1e-300")
    assert code == 2 and "rho" in _one_line(err)
    path = _sine_log(tmp_path / "fast.csv", 3, dt=1e-300)
    code, _, err = _cli(capsys, "evaluate", path)
    assert code == 2 and "Hz" in _one_line(err)


# 11. Malformed files: one line, exit 2. ---------------------------------------------------------

def test_a_huge_csv_field_is_one_line(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("r,c\n0,0.05\n0.25," + "9" * 200_000 + "x\n")
    code, _, err = _cli(capsys, "run", "--planform", tmp_path / "p.csv")
    assert code == 2 and len(_one_line(err)) < 300
    _sine_log(tmp_path / "log.csv", 3)
    with open(tmp_path / "log.csv", "a") as fh:
        fh.write("1," + "a" * 200_000 + ",0\n")
    code, _, err = _cli(capsys, "evaluate", tmp_path / "log.csv")
    assert code == 2 and len(_one_line(err)) < 300


def test_params_nested_deep_or_with_duplicate_keys(tmp_path, capsys):
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    code, _, err = _cli(capsys, "thorax", "--params", tmp_path / "deep.json")
    assert code == 2 and "nests deeper" in _one_line(err)
    (tmp_path / "dup.json").write_text('{"omega_e": 50, "omega_e": 60}')
    code, _, err = _cli(capsys, "thorax", "--params", tmp_path / "dup.json")
    assert code == 2 and "more than once" in _one_line(err)


def test_a_corrupted_thorax_result_is_computed_again_on_resume(tmp_path, monkeypatch, thorax_default):
    import mjflap.thorax.steady_state as st
    from mjflap.paper.experiments import load_experiment
    from mjflap.paper.kinds import RunContext, get_kind
    monkeypatch.setattr(st, "simulate_thorax", lambda *a, **k: thorax_default)
    path = tmp_path / "points" / "thorax" / "result.json"
    path.parent.mkdir(parents=True)
    path.write_text('{"steady": [1, 2')
    ctx = RunContext(out=str(tmp_path), physics="paper", model="paper", resume=True)
    d = get_kind("thorax").run(load_experiment("thorax", quick=True), ctx)
    assert "steady" in d and json.loads(path.read_text())["steady"] == d["steady"]


def test_a_corrupted_optimum_is_optimised_again_on_resume(tmp_path, monkeypatch):
    import mjflap.paper.kinds.optimisation as opt
    from mjflap.paper.experiments import load_experiment
    from mjflap.paper.kinds import RunContext
    calls = []
    monkeypatch.setattr(opt, "optimise_all", lambda *a, **k: calls.append(1) or [])
    path = tmp_path / "points" / "exp4" / "optimum.json"
    path.parent.mkdir(parents=True)
    path.write_text("{not json")
    ctx = RunContext(out=str(tmp_path), physics="paper", model="paper", resume=True, workers=1)
    opt.OptimisationKind().run(load_experiment("exp4", quick=True), ctx)
    assert calls == [1] and json.loads(path.read_text())["optima"] == []


def test_a_corrupted_experiment_table_is_refused_by_name(tmp_path, capsys):
    out = _stamped(tmp_path / "res")
    for name in ("exp2", "exp3"):
        (out / f"{name}.json").write_text('{"points": [')
    code, _, err = _cli(capsys, "experiment", "power", "--quick", "--resume", "--out", out)
    assert code == 2 and "exp2.json" in _one_line(err) and "corrupted" in err


def test_a_corrupted_point_file_is_flown_again(tmp_path):
    from mjflap.engine.sweep import run_points
    (tmp_path / "a.json").write_text('{"measured": ')
    flown = []

    def fly(t):
        flown.append(t["id"])
        return {"measured": {}, "physics": "p", "model_name": "m", "cycles": 1}
    res = run_points([{"id": "a", "physics": "p", "model": "m", "cycles": 1}], str(tmp_path), fly, workers=1,
                     resume=True)
    assert flown == ["a"] and res["a"]["measured"] == {}


# 12. One line means one line. -------------------------------------------------------------------

def test_a_stray_quote_is_not_echoed(tmp_path, capsys):
    (tmp_path / "p.csv").write_text('r,c\n0,"0.05\n' + "0.1,0.05\n" * 10_000)
    code, _, err = _cli(capsys, "run", "--planform", tmp_path / "p.csv")
    assert code == 2 and len(_one_line(err)) < 300


def test_utf8_with_a_bom_is_accepted(tmp_path, capsys):
    src = open(os.path.join(ROOT, "models", "flapper", "wing.csv"), encoding="utf-8").read()
    with open(tmp_path / "p.csv", "w", encoding="utf-8-sig") as fh:
        fh.write(src)
    from mjflap.geometry.wing import load_planform
    assert load_planform(str(tmp_path / "p.csv")).r.size == load_planform().r.size
    path = _sine_log(tmp_path / "log.csv", 3, bom=True)
    code, out, err = _cli(capsys, "evaluate", path, "--json")
    assert code == 0, err
    with open(tmp_path / "p.json", "w", encoding="utf-8-sig") as fh:
        fh.write('{"omega_e": 50}')
    from mjflap.thorax.params import load_thorax_params
    assert load_thorax_params(str(tmp_path / "p.json")).omega_e == 50


@pytest.mark.parametrize("target", ["/dev/null", "folder"])
def test_devices_and_folders_are_named_for_what_they_are(tmp_path, capsys, target):
    path = target if target == "/dev/null" else str(tmp_path)
    want = "not a regular file" if target == "/dev/null" else "is a folder"
    for argv in (["run", "--planform", path], ["evaluate", path], ["thorax", "--params", path], ["view", path]):
        code, _, err = _cli(capsys, *argv)
        assert code == 2 and want in _one_line(err), argv


def _small_rrd(path):
    import rerun as rr
    rec = rr.RecordingStream("mjflap-test")
    rec.save(str(path))
    for i in range(200):
        rec.set_time("t", sequence=i)
        rec.log("a", rr.Scalars([float(i)]))
    rec.disconnect()
    return str(path)


def test_view_on_a_truncated_recording_is_one_line(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    with open(path, "r+b") as fh:
        fh.truncate(os.path.getsize(path) - 1)
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(subprocess, "Popen", lambda *a, **k: pytest.fail("no viewer for a broken file"))
    code, _, err = _cli(capsys, "view", path)
    assert code == 2 and "truncated" in _one_line(err)


# 13. view reports a viewer that fails, and binds to localhost. ----------------------------------

class _FakeViewer:
    def __init__(self, cmd, rc, message, **kw):
        self.cmd, self.rc = cmd, rc
        if kw.get("stderr") is not None and message:
            kw["stderr"].write(message.encode())
            kw["stderr"].flush()
        self.returncode = None

    def wait(self, timeout=None):
        if self.rc is None:
            raise subprocess.TimeoutExpired(self.cmd, timeout)
        self.returncode = self.rc
        return self.rc


def _mock_viewer(monkeypatch, rc, message=""):
    started = []

    def popen(cmd, **kw):
        started.append(cmd)
        return _FakeViewer(cmd, rc, message, **kw)
    monkeypatch.setattr(subprocess, "Popen", popen)
    monkeypatch.setenv("DISPLAY", ":99")
    return started


def test_view_reports_a_viewer_that_cannot_open_its_window(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    started = _mock_viewer(monkeypatch, 1, "Error: failed to open display ':99'\n")
    code, out, err = _cli(capsys, "view", path)
    assert code == 1 and out == "" and "failed to open display" in _one_line(err)
    assert started


def test_view_starts_a_viewer_bound_to_localhost(tmp_path, capsys, monkeypatch):
    path = _small_rrd(tmp_path / "r.rrd")
    started = _mock_viewer(monkeypatch, None)
    code, out, err = _cli(capsys, "view", path)
    assert code == 0 and "started" in out
    cmd = started[0]
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "0.0.0.0" not in cmd


# 14. Stale temporaries of a killed writer are cleaned on the next write. ------------------------

def test_stale_temporaries_are_removed_on_the_next_write(tmp_path):
    out = tmp_path / "o"
    atomic.write_dir(str(out), {"run.json": "{}\n"}, marker="run.json")
    dead_dir = tmp_path / f".o.{DEAD_PID}.abcdefgh.tmp"
    dead_dir.mkdir()
    (dead_dir / "run.json").write_text("half")
    dead_file = out / f".run.json.{DEAD_PID}.abcdefgh.tmp"
    dead_file.write_text("half")
    live_file = out / ".run.json.1.abcdefgh.tmp"          # pid 1 is alive: never touched
    live_file.write_text("busy")
    old = out / ".run.json.zyxwvuts.tmp"                  # an older writer's name, without a pid
    old.write_text("old")
    os.utime(old, (time.time() - 3 * 86400,) * 2)
    atomic.write_dir(str(out), {"run.json": "{}\n"}, marker="run.json")
    atomic.write_dir(str(tmp_path / "o"), {"run.json": "{}\n"}, marker="run.json")
    assert not dead_file.exists() and not old.exists() and live_file.exists()
    assert not dead_dir.exists()          # removed by the write into the existing folder


def test_a_killed_recordings_temporary_is_removed(tmp_path, thorax_default):
    from mjflap.output.recorder import record_thorax, save, thorax_blueprint
    stale = tmp_path / f".t.rrd.{DEAD_PID}.k1ll3d_x.tmp"
    stale.write_bytes(b"partial")
    save(str(tmp_path / "t.rrd"), lambda rec: record_thorax(thorax_default, rec), thorax_blueprint())
    assert sorted(os.listdir(tmp_path)) == ["t.rrd"]


def test_a_new_out_folder_removes_a_killed_writers_temporary_folder(tmp_path):
    stale = tmp_path / f".o.{DEAD_PID}.abcdefgh.tmp"
    stale.mkdir()
    atomic.write_dir(str(tmp_path / "o"), {"run.json": "{}\n"}, marker="run.json")
    assert sorted(os.listdir(tmp_path)) == ["o"]


# The same guarantees on the library's save() paths (issue 10 moved the CLI's writes there). ------

def test_every_save_path_keeps_the_output_guarantees(tmp_path, monkeypatch, thorax_default):
    from mjflap.lab.runner import RunConfig, run_flapper
    from mjflap.output import locking
    from mjflap.paper.compare import CompareResult
    run = run_flapper(config=RunConfig(cycles=1, settle_cycles=1))
    empty_compare = CompareResult(physics=(), model="paper", re=18326.0, cycles=1, points=())
    for result, marker in ((run, "run.json"), (thorax_default, "thorax.json"), (empty_compare, "compare.json")):
        user = tmp_path / f"user_{marker}"
        user.mkdir()
        (user / marker).write_text("the user's own file\n")
        with pytest.raises(InputError, match="did not make"):          # only the marker makes it ours
            result.save(str(user))
        assert os.listdir(user) == [marker] and (user / marker).read_text() == "the user's own file\n"
        with pytest.raises(InputError, match="too long"):              # probed with the temporary name
            result.save(str(tmp_path / ("x" * 250)))
    for result, name in ((run, "r"), (thorax_default, "t")):
        place = tmp_path / f"disk_{name}"
        place.mkdir()
        _fill_disk(monkeypatch)
        with pytest.raises(OutputError, match="No space left"):
            result.save(str(place / "new"))
        monkeypatch.undo()
        assert os.listdir(place) == []                                  # nothing half-written
        _truncating_disconnect(monkeypatch, place)
        with pytest.raises(OutputError, match="not written completely"):
            result.save_recording(str(place / "x.rrd"))
        monkeypatch.undo()
        assert os.listdir(place) == []                                  # no recording, no temporary
    out = tmp_path / "locked"
    run.save(str(out))
    monkeypatch.setattr(locking, "WRITE_WAIT_S", 0.2)
    holder = _hold_lock(out, 30)
    try:
        with pytest.raises(OutputError, match="another mjflap process"):
            run.save(str(out))
    finally:
        holder.kill()
        holder.wait()


def _stamped_exp1_points(out, name="exp1", **changes):
    """``name``'s quick points in ``out`` as mjflap writes them (versions, input_hash, seed and
    lab_config of the default lab), with ``changes``."""
    from mjflap.paper.experiments import load_experiment
    from mjflap.paper.replay import planned_tasks
    exp = load_experiment(name, quick=True)
    d = out / "points" / name
    d.mkdir(parents=True)
    from sweep_helpers import fake_point
    for pid, task in planned_tasks(exp, str(out), physics="paper", model="paper", resume=True).items():
        (d / f"{pid}.json").write_text(json.dumps(fake_point(task, **changes)))


@pytest.mark.parametrize("name", ["exp1", "lab_budget"])
def test_a_resume_with_another_lab_or_seed_is_refused_before_any_work(tmp_path, name):
    """Issue 14's read-back refusal (another lab or seed) is a preflight refusal: the thorax, first
    in the run, is neither flown nor written; the lab budget's points are covered too."""
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    _stamped_exp1_points(out, name)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="flown with lab"):
        replay(["thorax", name], out=str(out), quick=True, workers=1, resume=True, lab_config={"tare": False})
    out2 = _stamped(tmp_path / "res2")
    _stamped_exp1_points(out2, name, seed=12345)
    with pytest.raises(InputError, match="seed 12345"):
        replay(["thorax", name], out=str(out2), quick=True, workers=1, resume=True)
    assert time.perf_counter() - t0 < 10
    assert not (out / "points" / "thorax").exists() and not (out2 / "points" / "thorax").exists()


def test_an_exp4_resume_over_points_of_another_lab_keeps_its_optimum(tmp_path):
    """Without a reusable optimum Exp. 4's flights are not known up front; their lab and seed still
    are, so points of another lab are refused before the optimisation rewrites optimum.json."""
    from mjflap.lab.imperfections import point_seed
    from mjflap.output.versions import versions
    from mjflap.paper.experiments import load_experiment
    from mjflap.paper.points import lab_task
    from mjflap.paper.replay import replay
    exp = load_experiment("exp4", quick=True)
    out = _stamped(tmp_path / "res")
    d = out / "points" / "exp4"
    d.mkdir(parents=True)
    stale = json.dumps({"optima": [], "versions": versions(), "input_hash": "0" * 64})   # another setup
    (d / "optimum.json").write_text(stale)
    (d / "beta0.json").write_text(json.dumps({"measured": {}, "physics": "paper", "model_name": "paper",
                                              "cycles": exp.cycles, "versions": versions(),
                                              "seed": point_seed("exp4/beta0"), "lab_config": lab_task({})["lab"]}))
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="flown with lab"):
        replay(["exp4"], out=str(out), quick=True, workers=1, resume=True, lab_config={"ft_noise": False})
    assert time.perf_counter() - t0 < 5
    assert (d / "optimum.json").read_text() == stale


def test_a_bad_lab_file_is_refused_before_any_work(tmp_path, capsys):
    from mjflap.lab.runner import RunConfig, run_flapper
    from mjflap.paper.replay import replay
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="does not exist"):
        replay(["exp1"], out=str(tmp_path / "res"), quick=True, workers=1, lab_config={"lab": str(tmp_path / "no")})
    assert not (tmp_path / "res").exists()
    dup = tmp_path / "dup.json"
    dup.write_text('{"wing": {}, "wing": {}}')
    with pytest.raises(InputError, match="more than once"):
        run_flapper(config=RunConfig(cycles=1, settle_cycles=1, lab=str(dup)))
    code, _, err = _cli(capsys, "run", "--lab", tmp_path, "--cycles", 1)
    assert code == 2 and "is a folder" in _one_line(err)
    assert time.perf_counter() - t0 < 5
    # UTF-8 with a BOM is read as any other lab file.
    from mjflap.lab.belief import DEFAULT_LAB, load_lab
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + open(DEFAULT_LAB, "rb").read().replace(b'"wing.csv"',
                                                                          json.dumps(load_lab().planform).encode()))
    assert load_lab(str(bom)).cad.mass == load_lab().cad.mass


@pytest.mark.parametrize("changes, said", [({"versions": {"mjflap": "0.0.1"}}, "made by mjflap 0.0.1"),
                                           ({"input_hash": "0" * 64}, "other inputs")])
def test_a_resume_over_points_of_other_code_or_inputs_is_refused_before_any_work(tmp_path, changes, said):
    """Issue 10's resume refusals (versions, input_hash) are preflight refusals too: the thorax,
    first in the run, is neither flown nor written before exp1's points are refused."""
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    _stamped_exp1_points(out, **changes)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=said):
        replay(["thorax", "exp1"], out=str(out), quick=True, workers=1, resume=True)
    assert time.perf_counter() - t0 < 5
    assert not (out / "points" / "thorax").exists()


def test_a_thorax_result_of_other_code_is_refused_before_any_work(tmp_path):
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    _stamped_exp1_points(out)          # reusable, but for one missing point exp1 would fly first
    missing = sorted((out / "points" / "exp1").iterdir())[0]
    missing.unlink()
    (out / "points" / "thorax").mkdir(parents=True)
    old = json.dumps({"steady": {}, "versions": {"mjflap": "0.0.1"}})
    (out / "points" / "thorax" / "result.json").write_text(old)
    with pytest.raises(InputError, match="made by mjflap 0.0.1"):
        replay(["exp1", "thorax"], out=str(out), quick=True, workers=1, resume=True)
    assert not missing.exists() and not (out / "summary.json").exists()
    assert (out / "points" / "thorax" / "result.json").read_text() == old


def test_file_targets_are_probed_before_the_work(tmp_path, capsys, monkeypatch, thorax_default):
    from mjflap.lab import export
    from mjflap.thorax import steady_state
    work = []
    monkeypatch.setattr(steady_state, "simulate_thorax", lambda *a, **k: work.append("thorax") or thorax_default)
    monkeypatch.setattr(export, "model_xml", lambda *a, **k: work.append("model") or "<mujoco/>")
    code, _, err = _cli(capsys, "thorax", "--write-harmonics", tmp_path / ("h" * 250 + ".json"))
    assert code == 2 and "too long" in _one_line(err)
    code, _, err = _cli(capsys, "export-model", tmp_path / ("e" * 250 + ".xml"))
    assert code == 2 and "too long" in _one_line(err)
    from mjflap.paper.replay import replay
    with pytest.raises(InputError, match="too long"):
        replay(["thorax"], out=str(tmp_path / "res"), quick=True, workers=1, rerun=str(tmp_path / ("z" * 246 + ".rrd")))
    assert work == []                                       # refused before the thorax flies or the model is built
    ro = tmp_path / "ro"
    ro.mkdir()
    undo = _make_readonly(ro)
    try:
        code, _, err = _cli(capsys, "thorax", "--write-harmonics", ro / "h.json")
        assert code == 2 and "cannot be written" in _one_line(err)
    finally:
        undo()
    assert sorted(os.listdir(tmp_path)) == ["ro"] and os.listdir(ro) == []


# 15. The documented ranges (docs/reference/commands.md) are the code's. ----------------------------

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


@pytest.mark.parametrize("earlier, said", [
    ({"versions": {"mjflap": "0.0.1"}}, "made by mjflap 0.0.1"),
    ({"physics": "whitney-wood"}, "physics 'whitney-wood'"),
    ({"quick": False}, "quick False"),
    ({"lab": {"lab": None, "tare": False}}, "another lab"),
])
def test_an_earlier_summary_of_other_code_or_settings_is_never_carried_over(tmp_path, earlier, said):
    """An earlier summary.json's verdicts are carried into the new one only when the same code made
    them with the same physics, model and quick setting: refused up front otherwise."""
    from mjflap.output.versions import versions
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    from mjflap import records
    from mjflap.paper.claims import Verdict
    from mjflap.paper.replay import SummaryRecord, _lab_entry
    summary = records.to_json(SummaryRecord(
        physics="paper", model_name="paper", quick=True, versions=versions(), lab=_lab_entry(None),
        experiments=["exp1"],
        timings_s={}, claims=[Verdict(id="exp1-fake-claim", text="", verdict="n/a", evidence="", source="")],
        exp4=[], calibration=[], lab_budget=None))
    (out / "summary.json").write_text(json.dumps({**summary, **earlier}))
    with pytest.raises(InputError, match=said):
        replay(["thorax"], out=str(out), quick=True, workers=1)
    assert not (out / "points").exists()


def test_a_table_of_other_settings_is_never_analysed(tmp_path):
    """The power analysis reads the Exp. 2 and 3 tables of --out: only ones of this code and settings."""
    from mjflap import records
    from mjflap.output.versions import versions
    from mjflap.paper.points import fly_point
    from mjflap.paper.replay import _lab_entry, replay
    from mjflap.paper.tables import table_record
    out = _stamped(tmp_path / "res")
    point = fly_point({"id": "p0", "params": {"theta_f_deg": 60.0, "alpha_deg": 35.0}, "re": 18326.0, "cycles": 1,
                       "physics": "whitney-wood", "model": "paper", "beats": False, "seed": 1})
    table = records.dumps(table_record([point], versions=versions(), lab=_lab_entry(None)))
    for name in ("exp2", "exp3"):
        (out / f"{name}.json").write_text(table)
    with pytest.raises(InputError, match="physics 'whitney-wood'"):
        replay(["power"], out=str(out), quick=True, workers=1)
    # a table that is not one mjflap wrote (of an older layout, hand-made) is refused as such
    for doc, said in (({"points": [{"id": "p0"}], "versions": versions()}, "has no schema_version"),
                      ({**json.loads(table), "points": [{"id": "p0"}]}, "corrupted")):
        (out / "exp2.json").write_text(json.dumps(doc))
        with pytest.raises(InputError, match=said) as e:
            replay(["power"], out=str(out), quick=True, workers=1)
        assert "\n" not in str(e.value) and "exp2.json" in str(e.value)


def test_a_thorax_result_of_other_inputs_is_computed_again_on_resume(tmp_path):
    from mjflap.output.versions import input_hash, versions
    from mjflap.paper.kinds.thorax import thorax_setup
    from mjflap.paper.replay import replay
    out = _stamped(tmp_path / "res")
    (out / "points" / "thorax").mkdir(parents=True)
    stale = {"steady": {}, "versions": versions(), "input_hash": "0" * 64, "Theta_f_deg": -1.0}
    (out / "points" / "thorax" / "result.json").write_text(json.dumps(stale))
    replay(["thorax"], out=str(out), quick=True, workers=1, resume=True)
    again = json.loads((out / "points" / "thorax" / "result.json").read_text())
    assert again["input_hash"] == input_hash(thorax_setup()) and again["Theta_f_deg"] > 80


def test_lab_truth_and_a_lab_file_exclude_each_other(capsys):
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--lab-truth", "--lab", "/nonexistent/lab.json")
    assert code == 2 and "exclude each other" in _one_line(err)


def test_a_rerun_target_that_is_a_dangling_symlink_is_refused(tmp_path, capsys):
    link = tmp_path / "run.rrd"
    link.symlink_to(tmp_path / "gone" / "x.rrd")
    code, _, err = _cli(capsys, "run", "--cycles", 1, "--rerun", link)
    assert code == 2 and "does not exist" in _one_line(err) and link.is_symlink()


def test_ordinary_planforms_fly(tmp_path):
    """Issue 12 item 1 in flight, not only in the rig's build: a rectangle flies a beat."""
    from mjflap.lab.runner import RunConfig, run_flapper
    rect = tmp_path / "rect.csv"
    rect.write_text("r,c\n0,0.05\n0.25,0.05\n")
    r = run_flapper(config=RunConfig(cycles=1, settle_cycles=1, planform=str(rect)))
    assert math.isfinite(r.measured.CL) and r.measured.CL > 0


def test_the_memory_bound_honours_the_process_cgroup_and_its_ancestors(tmp_path, monkeypatch):
    """A container or a Slurm job limits the process's own cgroup (or an ancestor), not the root."""
    import mjflap.lab.runner as runner
    root = tmp_path / "cg"
    (root / "job" / "step").mkdir(parents=True)
    (root / "job" / "step" / "memory.max").write_text("max\n")
    (root / "job" / "memory.max").write_text(f"{2 * 10**9}\n")          # the job's --mem
    proc = tmp_path / "cgroup"
    proc.write_text("0::/job/step\n")
    files = runner._cgroup_memory_files(str(proc), str(root))
    assert files[:3] == [str(root / "job" / "step" / "memory.max"), str(root / "job" / "memory.max"),
                         str(root / "memory.max")]
    v1 = tmp_path / "cgroup1"
    v1.write_text("12:cpu,cpuacct:/x\n7:memory:/slurm/uid_0/job_1\n")
    assert str(root / "memory" / "slurm" / "uid_0" / "job_1" / "memory.limit_in_bytes") in \
        runner._cgroup_memory_files(str(v1), str(root))
    monkeypatch.setattr(runner, "_cgroup_memory_files", lambda: files)
    assert runner.memory_bound() <= 1e9
