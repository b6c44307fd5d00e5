"""What a new process pays before it flies: the import of the flight's code (``mjflap.lab.runner``,
as each worker of a sweep does) and of the pieces it is made of, each in a fresh interpreter, best
of REPEATS (the disk cache warm after the first). ``scipy.signal`` is timed alone for comparison:
the lab's filters (mjflap/lab/iir.py) replace it because of this cost.

``mjflap --help`` (which builds no command's arguments and loads none of the science) and each
command's ``--help`` (which builds that command's arguments, with their defaults from the library)
are timed whole, the interpreter's start included: what a user waits.

Run: python benchmarks/startup.py    (one line per import or command: best wall time in s)
"""
import subprocess
import sys
import time

REPEATS = 5
IMPORTS = ["numpy", "numba", "mujoco", "scipy.optimize", "scipy.signal", "mjflap", "mjflap.lab.runner",
           "mjflap.cli"]


def best_import_s(module: str) -> float:
    best = float("inf")
    for _ in range(REPEATS):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", f"import {module}"], check=True)
        best = min(best, time.perf_counter() - t)
    return best


def main():
    empty = best_import_s("sys")
    print(f"interpreter start alone: {empty:.3f} s (subtracted below)")
    for module in IMPORTS:
        print(f"import {module}: {best_import_s(module) - empty:.3f} s")
    from mjflap.cli.commands import COMMANDS
    for words in [[]] + [[c.name] for c in COMMANDS]:
        t = min(_timed([sys.executable, "-m", "mjflap", *words, "--help"]) for _ in range(REPEATS))
        print(f"mjflap {' '.join(words + ['--help'])}: {t:.3f} s")


def _timed(cmd) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
