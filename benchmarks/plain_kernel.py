"""What a plugin without a numba kernel costs: one `run_flapper` flight (1 settling and 2 measured
beats at the nominal point) with the paper's model compiled, and with the same kernel as plain
Python (numba's ``py_func``), which flies through the plain step loop. Both in one process, best of
REPEATS after a warm-up; the numbers agree to ~1e-9 (tests/test_plugins.py).

Run: python benchmarks/plain_kernel.py    (last line: plain/compiled wall time ratio: X)
"""
import contextlib
import io
import time

from mjflap import KinematicParams, RunConfig
from mjflap.aero import PaperModel
from mjflap.aero.paper import paper_kernel
from mjflap.lab.runner import run_flapper

REPEATS = 3


class PlainPaper(PaperModel):
    @staticmethod
    def kernel():
        return paper_kernel.py_func


def best_wall(model) -> float:
    config = RunConfig(cycles=2, settle_cycles=1, physics=model, model=model)
    with contextlib.redirect_stderr(io.StringIO()):       # the plain kernel's one-line notice
        run_flapper(KinematicParams(), config=config)
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        run_flapper(KinematicParams(), config=config)
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    compiled, plain = best_wall(PaperModel()), best_wall(PlainPaper())
    print(f"compiled kernel: {compiled:.2f} s per flight (3 beats)")
    print(f"plain Python kernel: {plain:.2f} s per flight (3 beats)")
    print(f"plain/compiled wall time ratio: {plain / compiled:.1f}")


if __name__ == "__main__":
    main()
