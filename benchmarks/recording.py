"""What a rerun recording adds to a run's wall time (target: at most 20 %).

Runs the default `mjflap run` kinematics in one process, with and without recording to a .rrd
(batched send_columns), best of several, after a warm-up.

Run: python benchmarks/recording.py    (last line: recording overhead: X %)
"""
import os
import tempfile
import time

from mjflap import KinematicParams, RunConfig
from mjflap.lab.runner import run_flapper
from mjflap.output.recorder import save
from mjflap.present.recording import record_run, run_blueprint

REPEATS = 3


def main():
    run_flapper(KinematicParams(), config=RunConfig())                 # compile
    with tempfile.TemporaryDirectory() as tmp:
        plain, recorded, size = [], [], 0
        for i in range(REPEATS):
            t0 = time.perf_counter()
            run_flapper(KinematicParams(), config=RunConfig())
            plain.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            r = run_flapper(KinematicParams(), config=RunConfig())
            path = os.path.join(tmp, f"r{i}.rrd")
            save(path, lambda rec, r=r: record_run(r, rec), run_blueprint())
            recorded.append(time.perf_counter() - t0)
            size = os.path.getsize(path)
    a, b = min(plain), min(recorded)
    print(f"run: {a:.3f} s; run + recording: {b:.3f} s (best of {REPEATS}); file {size / 1e6:.1f} MB")
    print(f"recording overhead: {100 * (b / a - 1):.1f} %")


if __name__ == "__main__":
    main()
