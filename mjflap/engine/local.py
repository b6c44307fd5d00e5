"""The local engine: a pool of worker processes on this machine.

The pool starts at the first sweep with more than one point to fly and is kept for the sweeps
after it (a replay's experiments), so processes and their compiled kernels are paid for once.
One worker (or one point) flies in the driver's own process. Workers never outlive the driver:
each asks the kernel to kill it when its parent dies (Linux), and watches its parent otherwise;
they ignore Ctrl-C, which the driver alone answers by stopping them.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
from concurrent.futures.process import BrokenProcessPool

from mjflap.engine.config import check_workers
from mjflap.engine.worker import registered_models, run_task
from mjflap.errors import UnavailableError

PARENT_POLL_S = 0.5
"""How often a worker without the Linux parent-death signal checks that its parent lives, s."""


def tie_to_parent(parent: int | None = None) -> None:
    """Make this (worker) process die with its parent: the Linux parent-death signal, and a
    watcher thread for other systems. ``parent``: the PID of the process that started this one
    (default: the current parent). Given by the driver, it also catches a driver killed before this
    runs (a worker still importing): its parent is then already another process, and it exits now."""
    parent = os.getppid() if parent is None else int(parent)
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # orphaned before the death signal was armed
        os._exit(1)

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(1)
            threading.Event().wait(PARENT_POLL_S)
    threading.Thread(target=watch, name="mjflap-parent-watch", daemon=True).start()


def _worker_init(driver: int) -> None:
    # Ctrl-C reaches the whole process group; the driver answers it for everyone.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    tie_to_parent(driver)


class SigintIgnored:
    """SIGINT ignored while worker processes are spawned: they inherit SIG_IGN, so a Ctrl-C that
    lands while they are still importing cannot print their tracebacks (milliseconds for the pool,
    the cluster's start-up for Dask). Only the main thread may change signal handlers."""

    def __enter__(self):
        self.old = None
        if threading.current_thread() is threading.main_thread():
            self.old = signal.signal(signal.SIGINT, signal.SIG_IGN)

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)


class LocalEngine:
    """Flies tasks in a process pool of ``config.workers`` processes (spawned, one flight each at a time)."""

    name = "local"

    def __init__(self, config):
        self.workers = check_workers(config.workers)
        self._pool = None

    def map(self, fly, tasks):
        """Yield (task, run_task outcome) for every task, in completion order."""
        if self.workers == 1 or len(tasks) <= 1:
            for t in tasks:
                yield t, run_task(fly, t)
            return
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, initializer=_worker_init,
                                                initargs=(os.getpid(),),
                                                mp_context=multiprocessing.get_context("spawn"))
        with SigintIgnored():   # the pool spawns its processes inside submit()
            models = registered_models()
            futures = {self._pool.submit(run_task, fly, t, models): t for t in tasks}
        try:
            for fut in cf.as_completed(futures):
                try:
                    out = fut.result()
                except BrokenProcessPool:
                    self._pool = None
                    raise UnavailableError("a worker process died mid-flight (killed, or out of memory); the finished "
                                           "points are kept: continue with --resume") from None
                yield futures[fut], out
        finally:
            for f in futures:
                f.cancel()

    def close(self, abort: bool = False) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if not abort:
            pool.shutdown(wait=True)
            return
        # An error or an interrupt: stop the flights in progress now rather than wait for them.
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.kill()
        for p in procs:
            p.join(timeout=5)
