
import math
import os
import shutil
import subprocess
import sys
import time
import tracemalloc

import pytest
from fault_helpers import _cli, _one_line
from sweep_helpers import ROOT

from mjflap import InputError, KinematicParams, RunConfig, records
from mjflap.lab.runner import run_flapper


@pytest.mark.parametrize("which", ["nominal_run", "wide_run"])
def test_measured_matches_the_model_within_2_percent(which, request):
    r = request.getfixturevalue(which)
    for k in ("CL", "CD", "L_over_D"):
        assert getattr(r.measured, k) == pytest.approx(getattr(r.model, k), rel=0.02), k


def test_nominal_run_reports_the_papers_scaling(nominal_run, wide_run):
    assert nominal_run.Re == pytest.approx(18326, rel=1e-9)
    assert wide_run.K == pytest.approx(0.0385, rel=0.005)
    # f Theta_f is what Re fixes: f scales inversely with Theta_f.
    assert nominal_run.f * 70 == pytest.approx(wide_run.f * 90, rel=1e-12)
    # Hovering at beta = 0 with alpha_u = alpha_d: lift up, net horizontal force ~ 0.
    assert nominal_run.measured.Fv > 0
    assert abs(nominal_run.model.Fh) < 1e-3 * nominal_run.model.Fv
    assert nominal_run.measured.CL > 0 and nominal_run.measured.P_total > 0


def test_same_seed_same_numbers_other_seed_other_noise():
    # The ideal lab (--lab-truth): the seed drives the F/T noise alone. With the default lab it also
    # draws the sensor's offset and drift and the tare's noise (tests/test_lab.py).
    p, c = KinematicParams(), RunConfig.ideal_lab(cycles=2, seed=7)
    a, b = (records.to_json(run_flapper(p, config=c).record()) for _ in range(2))
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b
    other = records.to_json(run_flapper(p, config=RunConfig.ideal_lab(cycles=2, seed=8)).record())
    # The seed drives the F/T noise only; encoders are noise-free quantisers, so the model side is unchanged.
    assert other["measured"] != a["measured"] and other["model"] == a["model"]
    assert other["measured"]["CL"] == pytest.approx(a["measured"]["CL"], rel=0.01)


def test_truncated_model_misses_the_rotational_peaks(nominal_run):
    """At Theta_f = 70 deg the rotational term F2 changes the beat; C1 F1 alone differs."""
    t = run_flapper(KinematicParams(), config=RunConfig(cycles=2, model="paper-truncated"))
    assert abs(t.model.CD / nominal_run.model.CD - 1) > 0.01


@pytest.mark.parametrize("kw, match", [({"cycles": 0}, "cycles"), ({"re": -1}, "re"), ({"rho": float("nan")}, "rho"),
                                       ({"strips": 0}, "strips"), ({"physics": "nope"}, "unknown"),
                                       ({"seed": -1}, "seed"), ({"planform": "/nonexistent.csv"}, "does not exist")])
def test_bad_run_configuration(kw, match):
    with pytest.raises(InputError, match=match):
        c = RunConfig(**kw)
        run_flapper(KinematicParams(), config=c)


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


def test_a_slow_beat_whose_loads_the_sensor_drift_swamps_says_so(capsys):
    """A third probe found a 0.05 Hz run giving C_L 57 (the air's 0.83) with no word: the drift the
    sensor's specification leads one to expect over the flight is now set against the air loads,
    recorded in run.json and, above DRIFT_SHARE_NOTICE, said in one line on stderr."""
    import json

    from mjflap.lab.runner import DRIFT_SHARE_NOTICE
    code, out, err = _cli(capsys, "run", "--re", 2000, "--cycles", 2, "--json")       # ~0.4 Hz
    drift = json.loads(out)["sensor_drift"]
    line = _one_line(err)
    assert code == 0 and drift["share"] > 1 and "F/T sensor's expected drift" in line and "raise --re" in line
    assert drift["share"] == pytest.approx(drift["expected_N"] / drift["air_force_N"], rel=1e-12)
    code, out, err = _cli(capsys, "run", "--cycles", 2, "--json")                        # the nominal beat
    assert code == 0 and err == "" and json.loads(out)["sensor_drift"]["share"] < DRIFT_SHARE_NOTICE
    code, out, err = _cli(capsys, "run", "--re", 2000, "--cycles", 2, "--no-ft-bias", "--json")
    assert code == 0 and err == "" and json.loads(out)["sensor_drift"]["share"] == 0.0
