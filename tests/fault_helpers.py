"""Helpers of the tests of bad input and faults (docs/reliability.md): the command line's one line
on stderr, synthetic encoder logs, and the faults CI cannot make for real, injected by replacing the one
call that would fail (a full disk, a truncated recording) or made for real (a read-only folder, a folder
lock held by another process)."""
import os
import subprocess
import sys

import numpy as np

from mjflap.cli import main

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


_HOLD = "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDONLY); fcntl.flock(fd, fcntl.LOCK_EX); " \
        "print('held', flush=True); time.sleep(float(sys.argv[2]))"


def _hold_lock(path, seconds):
    p = subprocess.Popen([sys.executable, "-c", _HOLD, str(path), str(seconds)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p
