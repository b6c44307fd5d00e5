"""Helpers of the engine tests: module-level fly functions (worker processes import them by name), and
the process tree of a sweep started as a command."""
import os
import subprocess
import sys
import time

from mjflap.errors import SimulationError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = {**os.environ, "PYTHONPATH": ROOT}


def fly_logged_failure(task: dict) -> dict:
    """Fails deterministically, leaving its id in ``task['log']`` at each attempt (to count retries)."""
    with open(task["log"], "a", encoding="utf-8") as fh:
        fh.write(f"{task['id']}\n")
    raise SimulationError("non-finite state at t = 0.1 s (test)")


def fly_other_numba(task: dict) -> dict:
    """A point as a worker with another numba would return it (nothing flown)."""
    from mjflap.output.versions import versions
    return {"id": task["id"], "measured": {}, "versions": {**versions(), "numba": "0.0.1", "git_commit": "x"}}


def fly_other_commit(task: dict) -> dict:
    """A point from a worker on another git commit only (a wheel, or another checkout)."""
    from mjflap.output.versions import versions
    return {"id": task["id"], "measured": {}, "versions": {**versions(), "git_commit": "elsewhere"}}


def fly_other_models(task: dict) -> dict:
    """A point from a worker with the same versions but other model files: its input_hash differs."""
    from mjflap.output.versions import versions
    return {"id": task["id"], "measured": {}, "versions": versions(), "input_hash": "f" * 64}


def children(pid) -> set:
    """Every descendant of ``pid`` (from /proc)."""
    parents = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    parents[int(d)] = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def alive(pids) -> set:
    """Those of ``pids`` still running (not zombies)."""
    running = set()
    for p in pids:
        try:
            with open(f"/proc/{p}/stat") as fh:
                if fh.read().rsplit(")", 1)[1].split()[0] != "Z":
                    running.add(p)
        except OSError:
            pass
    return running


def start_mid_sweep(out, engine, name="exp1", workers=2):
    """An `experiment NAME --quick` in its own process group, returned once its first point is done."""
    cmd = [sys.executable, "-m", "mjflap", "experiment", name, "--quick", "--workers", str(workers), "--engine",
           engine, "--out", str(out)]
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.time() + 120
    for line in proc.stderr:
        if line.startswith("  1/") or time.time() > deadline:
            break
    return cmd, proc


def no_orphans(kids):
    deadline = time.time() + 15
    while alive(kids) and time.time() < deadline:
        time.sleep(0.1)
    assert not alive(kids), f"worker processes outlived their driver: {sorted(alive(kids))}"


def fake_point(task: dict, **changes) -> dict:
    """A point file of ``task`` shaped as ``fly_point`` writes it (``points.is_point`` accepts it), with
    made-up numbers and this code's stamps, then ``changes``: nothing is flown."""
    from mjflap.output.versions import input_hash, versions
    from mjflap.paper.points import POINT_METRICS
    metrics = {k: 1.0 for k in POINT_METRICS}
    d = {"id": task["id"], "params": task["params"], "physics": task["physics"], "model_name": task["model"],
         "cycles": task["cycles"], "seed": task.get("seed", 0), "f": 1.0, "Re": 1.0, "K": 0.1,
         "measured": dict(metrics), "model": dict(metrics), "lab": {}, "lab_config": task.get("lab", {}),
         "versions": versions(), "input_hash": input_hash(task), "inertial": {}, "beat_coarse": {},
         "rotation_phase": {}, "tracking_rms_deg": {}, **({"beat": {}} if task.get("beats") else {})}
    d.update(changes)
    from mjflap.output.versions import with_digest
    return with_digest(d)          # stamped like a written file: the tests change fields, never the stamp


def wait_for_handler(pid: int, signum: int, timeout: float = 60.0) -> None:
    """Block until process ``pid`` has installed a handler for ``signum`` (/proc's SigCgt mask): from
    then on mjflap's command answers that signal itself, rather than dying of it unhandled."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            with open(f"/proc/{pid}/status") as fh:
                caught = next(int(line.split()[1], 16) for line in fh if line.startswith("SigCgt:"))
            if caught >> (signum - 1) & 1:
                return
        except (OSError, StopIteration):
            pass
        time.sleep(0.02)
    raise AssertionError(f"process {pid} never installed a handler for signal {signum}")


def point_tasks(n: int) -> list:
    """``n`` one-beat sweep tasks of the paper air (fly_point's input)."""
    return [{"id": f"p{i}", "params": {"theta_f_deg": 60.0 + 10 * i, "alpha_deg": 35.0}, "re": 18326.0,
             "cycles": 1, "physics": "paper", "model": "paper", "beats": False} for i in range(n)]


def _paper_copy_class():
    from mjflap.aero import PaperModel

    class PaperCopy(PaperModel):
        """The paper's model under another name: a user's model class, registered at run time."""

    PaperCopy.__qualname__ = "PaperCopy"
    return PaperCopy


PaperCopy = _paper_copy_class()


class NotAModel:
    """A factory that returns something other than an AeroModel."""


SIGNAL_ANSWER_S = 3.0
"""s, the longest a command may take to answer a signal inside a compiled loop in the tests: about a
second on an idle machine (a piece of ~0.2 s, then the exit), with room for a loaded one; the loops
in one piece, as before, waited 5-9 s in these tests' flights."""
