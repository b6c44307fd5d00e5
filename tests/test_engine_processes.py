"""Workers never outlive their driver: SIGKILL, SIGTERM and Ctrl-C of a sweep command with their one
line and exit code and no worker left behind on either engine; a local pool worker killed, the
sweep stopped in one line with its finished points kept."""
import json
import os
import signal

import pytest
from sweep_helpers import children as _children
from sweep_helpers import no_orphans as _no_orphans
from sweep_helpers import start_mid_sweep as _start_mid_sweep


@pytest.mark.parametrize("engine,sig,code,line", [
    ("local", signal.SIGTERM, 143, "mjflap: terminated"),
    ("local", signal.SIGINT, 130, "mjflap: interrupted"),
    ("local", signal.SIGKILL, -9, None),            # the Dask engine's SIGKILL: the resume test below
    ("dask", signal.SIGTERM, 143, "mjflap: terminated"),
    ("dask", signal.SIGINT, 130, "mjflap: interrupted"),
])
@pytest.mark.slow
def test_signals_give_one_line_and_leave_no_worker_behind(tmp_path, engine, sig, code, line):
    # 24 points: the signal lands mid-sweep. One Dask worker (a nanny and its worker process) shows as
    # well as two that none is left behind; the local pool needs two to run in processes at all.
    cmd, proc = _start_mid_sweep(tmp_path / "r", engine, name="exp3", workers=1 if engine == "dask" else 2)
    kids = _children(proc.pid)
    assert len(kids) >= 2, "the sweep should run in worker processes"
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)                    # Ctrl-C: the whole process group
    else:
        proc.send_signal(sig)
    # Progress lines still in the pipe start with two spaces; strip() on the whole text would eat the
    # first one's indent and make it look like a message.
    rest = [r for r in proc.stderr.read().splitlines() if r.strip() and not r.startswith("  ")]
    if sig == signal.SIGKILL:
        # Python's resource tracker outlives a killed driver by design, to free the pool's
        # semaphores, and says so; nothing of mjflap's may print.
        rest = [r for r in rest if "resource_tracker" not in r]
    assert (proc.wait(timeout=60), rest) == (code, [line] if line else [])
    _no_orphans(kids)


def _cmdline(pid) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


@pytest.mark.slow
def test_a_killed_local_worker_stops_the_sweep_in_one_line_and_keeps_the_finished_points(tmp_path):
    # The local pool does not reschedule (that is Dask's): the sweep stops, exit 1, and --resume continues.
    out = tmp_path / "r"
    pdir = out / "points" / "exp3"
    cmd, proc = _start_mid_sweep(out, "local", name="exp3")
    kids = _children(proc.pid)
    pool = sorted(k for k in kids if "spawn_main" in _cmdline(k))
    assert len(pool) == 2, [(k, _cmdline(k)) for k in kids]
    finished = {f: (pdir / f).read_text() for f in os.listdir(pdir) if f.endswith(".json") and f[0] != "."}
    os.kill(pool[0], signal.SIGKILL)
    rest = [r for r in proc.stderr.read().splitlines() if r.strip() and not r.startswith("  ")]
    assert proc.wait(timeout=60) == 1
    assert len(rest) == 1 and "worker process died" in rest[0] and "--resume" in rest[0], rest
    _no_orphans(kids)
    after = {f: (pdir / f).read_text() for f in os.listdir(pdir) if f[0] != "."}
    assert 1 <= len(after) < 24 and not (out / "summary.json").exists(), sorted(after)
    assert all(after[f] == text for f, text in finished.items())       # finished points untouched
    assert all("measured" in json.loads(text) for text in after.values())


def test_workers_of_a_driver_killed_while_they_start_do_not_outlive_it(tmp_path):
    """SIGKILL of the driver while its pool's workers are still starting (importing, before their
    initializer ran): they learn the driver's PID from it, not from getppid() once it is gone, so they
    exit instead of living on under PID 1."""
    import subprocess
    import sys
    import time

    from sweep_helpers import ENV
    from sweep_helpers import alive as _alive
    cmd = [sys.executable, "-m", "mjflap", "experiment", "exp1", "--quick", "--workers", "2", "--out",
           str(tmp_path / "r")]
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline, kids = time.time() + 60, set()
    while time.time() < deadline and not kids:
        kids = {k for k in _children(proc.pid) if "spawn_main" in _cmdline(k)}
        time.sleep(0.01)
    assert kids, "the pool's workers never started"
    proc.kill()
    proc.wait()
    deadline = time.time() + 15
    while _alive(kids) and time.time() < deadline:
        time.sleep(0.1)
    assert not _alive(kids), f"workers outlived their killed driver: {sorted(_alive(kids))}"
