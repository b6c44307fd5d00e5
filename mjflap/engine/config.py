"""Where a sweep's flights run: the engine's settings (``EngineConfig``) and their checks.

Nothing here starts a pool or contacts a cluster; mjflap/engine/sweep.py opens the engine a
config names (engine/local.py, engine/dask.py).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from mjflap.errors import InputError, require_int

ENGINES = ("local", "dask")
JOBQUEUES = ("slurm", "pbs", "sge", "lsf")
MAX_JOBS = 10000


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def check_workers(workers) -> int:
    """The worker count to use (None: all local cores); InputError unless an integer in [1, 256]."""
    return default_workers() if workers is None else require_int("workers", workers, 1, 256)


HOST_PORT_SCHEMES = ("tcp", "tls", "ws", "wss")
"""Dask address schemes whose location is host:port."""


def check_scheduler(address) -> None:
    """InputError (one line) unless ``address`` parses as a Dask scheduler address (e.g.
    tcp://10.0.0.1:8786, or host:8786): a known scheme and, for tcp, tls, ws and wss, a host and a
    port in [1, 65535]. Nothing is contacted. Without distributed installed only emptiness is
    checked (``--engine dask`` then says what to install)."""
    text = str(address).strip()
    hint = "give an address such as tcp://host:8786"
    if not text:
        raise InputError(f"--scheduler {address!r} is empty; {hint}")
    try:
        from distributed.comm import parse_address
        from distributed.comm.addressing import get_address_host_port
        from distributed.comm.registry import backends
    except ImportError:
        return
    try:
        scheme, _ = parse_address(text)
        if scheme not in backends:
            raise ValueError(f"unknown scheme {scheme!r}; known: {', '.join(sorted(backends))}")
        if scheme == "inproc":
            # A scheduler inside this very process: mjflap starts none there, so nothing would answer.
            raise ValueError("inproc:// names a scheduler inside this process, and there is none")
        if scheme in HOST_PORT_SCHEMES:
            host, port = get_address_host_port(text)
            if not host or not 1 <= int(port) <= 65535:
                raise ValueError("it needs a host and a port in [1, 65535]")
    except (ValueError, TypeError) as e:
        raise InputError(f"--scheduler {address!r} is not a Dask scheduler address ({e}); {hint}") from None


@dataclass(frozen=True)
class EngineConfig:
    """Where a sweep's flights run.

    Attributes:
        kind: "local" (a process pool on this machine) or "dask" (a Dask cluster).
        workers: worker processes of the local pool or of the Dask LocalCluster (None: all local cores);
            refused with ``scheduler`` or ``jobqueue``, whose clusters have workers of their own.
        scheduler: with "dask", the address of a running scheduler (e.g. tcp://10.0.0.1:8786) instead of a
            LocalCluster.
        jobqueue: with "dask", a dask-jobqueue batch system (slurm, pbs, sge, lsf) configured by Dask's
            configuration files, instead of a LocalCluster.
        jobs: with ``jobqueue``, the batch jobs to request (default 1).
    """
    kind: str = "local"
    workers: int | None = None
    scheduler: str | None = None
    jobqueue: str | None = None
    jobs: int | None = None

    def __post_init__(self):
        if self.kind not in ENGINES:
            raise InputError(f"engine {self.kind!r} is unknown; choose one of {', '.join(ENGINES)}")
        check_workers(self.workers)
        if self.kind != "dask" and (self.scheduler is not None or self.jobqueue is not None):
            raise InputError("--scheduler and --jobqueue need --engine dask")
        if self.scheduler is not None and self.jobqueue is not None:
            raise InputError("--scheduler and --jobqueue exclude each other: give one")
        if self.scheduler is not None:
            check_scheduler(self.scheduler)
        if self.workers is not None and (self.scheduler is not None or self.jobqueue is not None):
            flag = "--scheduler" if self.scheduler is not None else "--jobqueue"
            raise InputError(f"--workers {self.workers} sets the processes of a cluster started here; with {flag} "
                             "the cluster's own workers fly the points: drop --workers"
                             + (" (--jobs sets how many batch jobs)" if self.jobqueue is not None else ""))
        if self.jobqueue is not None and self.jobqueue not in JOBQUEUES:
            raise InputError(f"jobqueue {self.jobqueue!r} is unknown; choose one of {', '.join(JOBQUEUES)}")
        if self.jobs is not None:
            if self.jobqueue is None:
                raise InputError("--jobs needs --engine dask --jobqueue SYSTEM")
            if not 1 <= int(self.jobs) <= MAX_JOBS:
                raise InputError(f"jobs = {self.jobs} is outside the allowed range [1, {MAX_JOBS}]")


def engine_config(engine: str | EngineConfig | None = None, workers: int | None = None) -> EngineConfig:
    """An EngineConfig from a name ("local", "dask"), an EngineConfig, or None (local).

    Returns:
        ``engine`` itself when it is an EngineConfig, else a new one with ``workers``.

    Raises:
        InputError: an unknown engine name or an invalid worker count."""
    if isinstance(engine, EngineConfig):
        return engine
    return EngineConfig(kind="local" if engine is None else engine, workers=workers)
