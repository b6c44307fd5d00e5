"""Speed of `mjflap design`: thorax candidates evaluated per second by a small search.

A 3-generation search (popsize 10, every Fig. 4 parameter free, paper air, the default
constraints) on all local cores, without the final flapper check and Exp. 4 comparison; the rate
counts every evaluation, infeasible ones included, against the search's wall time (process
start-up of the workers and numba compilation included, as in a real search).

Run: python benchmarks/design.py [--workers N]   (last line: design evaluations per second: X)
"""
import argparse
import tempfile

from mjflap.paper.design import DesignConfig, design


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--budget", type=int, default=30)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        r = design(DesignConfig(budget=a.budget, popsize=10, seed=1), out=tmp + "/d", workers=a.workers,
                   check_flapper=False, exp4=False)
    n = len(r.evaluations)
    sim = sum(e["wall_s"] for e in r.evaluations)
    print(f"{n} evaluations ({r.infeasible} infeasible) in {r.wall_s:.1f} s wall; {sim / n:.2f} s per evaluation "
          "inside the workers")
    print(f"design evaluations per second: {n / r.wall_s:.3f}")


if __name__ == "__main__":
    main()
