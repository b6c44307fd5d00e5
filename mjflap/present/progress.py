"""Progress on stderr while the library works: a sweep's points, a design search's generations.
Each reporter is the callable the library's ``progress=`` takes; nothing here changes a result."""
from __future__ import annotations

import sys
import time
from collections.abc import Callable


def sweep_progress() -> Callable[[int, int, str], None]:
    """A sweep's progress (``run_points(progress=)``): a bar on a terminal, one line per point otherwise."""
    tty = sys.stderr.isatty()
    start = time.perf_counter()

    def report(done, total, text):
        el = time.perf_counter() - start
        if tty:
            bar = "#" * int(30 * done / max(total, 1))
            print(f"\r  [{bar:<30}] {done}/{total} {el:6.1f} s {text[:48]:<48}", end="", file=sys.stderr, flush=True)
            if done >= total:
                print(file=sys.stderr)
        else:
            print(f"  {done}/{total} {el:.1f} s {text}", file=sys.stderr, flush=True)
    return report


def design_progress() -> Callable[..., None]:
    """A ``design`` progress (``search.Progress``) drawing a bar per generation with the best so far:
    redrawn on a terminal, one line per finished generation otherwise."""
    tty = sys.stderr.isatty()
    start = time.perf_counter()

    def report(g, G, done, pop, best_text, finished=False):
        el = time.perf_counter() - start
        if tty:
            bar = "#" * int(20 * done / max(pop, 1))
            print(f"\r  generation {g + 1}/{G} [{bar:<20}] {done}/{pop} {el:6.1f} s {best_text[:40]:<40}",
                  end="", file=sys.stderr, flush=True)
            if finished:
                print(file=sys.stderr)
        elif finished:
            print(f"  generation {g + 1}/{G} {el:.1f} s {best_text}", file=sys.stderr, flush=True)
    return report
