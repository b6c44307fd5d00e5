"""Flying many points: the driver of a sweep, on whichever engine runs the flights.

Every point is an independent, seeded flight, so results do not depend on the engine, the
worker count or the order points finish in. The engines (``local``: a process pool on this
machine, engine/local.py; ``dask``: a Dask cluster, engine/dask.py) only fly tasks and hand
back results; this driver alone touches the disk. Each finished point goes to ``DIR/ID.json`` by
write-then-rename, so a point file is either complete or absent; ``resume`` reads the finished
ones back and flies only the rest (an interrupted or killed sweep loses nothing and repeats
nothing, whichever engine flew it and whichever continues it).
"""
from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Iterator

from mjflap.engine.config import (  # noqa: F401 - the sweep's settings, importable from here too
    ENGINES,
    JOBQUEUES,
    EngineConfig,
    check_workers,
    default_workers,
    engine_config,
)
from mjflap.errors import InputError, SimulationError, UnavailableError
from mjflap.input_files import read_stored_json
from mjflap.output.atomic import write_text
from mjflap.output.versions import check_same_mjflap, input_hash, versions


def check_engine(engine: str | EngineConfig | None = None, workers: int | None = None) -> EngineConfig:
    """``engine_config``, and for Dask that its packages are installed: for callers to refuse
    before any work.

    Returns:
        the EngineConfig.

    Raises:
        InputError: as ``engine_config``, or Dask asked for without its packages (naming them)."""
    config = engine_config(engine, workers)
    if config.kind == "dask":
        from mjflap.engine.dask import check_available
        check_available(config)
    return config


@contextlib.contextmanager
def open_engine(engine: str | EngineConfig | None = None, workers: int | None = None,
                notice: Callable[[str], None] | None = None) -> Iterator:
    """The engine ``engine`` (a name or an EngineConfig) for one or many sweeps, closed on exit.

    Cheap until its first flight: a pool or cluster starts only when there is work. ``notice(text)``
    receives one-line messages (the Dask dashboard's address). An exception or interrupt stops
    its workers at once instead of waiting for the flights in progress.

    Returns:
        a context manager yielding the engine (``LocalEngine`` or ``DaskEngine``; ``map`` flies tasks).

    Raises:
        InputError: as ``engine_config``."""
    config = engine_config(engine, workers)
    if config.kind == "dask":
        from mjflap.engine.dask import DaskEngine
        eng = DaskEngine(config, notice=notice)
    else:
        from mjflap.engine.local import LocalEngine
        eng = LocalEngine(config)
    try:
        yield eng
    except BaseException:
        eng.close(abort=True)
        raise
    eng.close(abort=False)


def _outcome(task: dict, out) -> dict:
    if out[0] == "ok":
        return out[1]
    kind = InputError if out[1] == "InputError" else SimulationError
    raise kind(f"point {task['id']}: {out[2]}")


def _check_same_code(task: dict, result: dict, own: dict) -> None:
    """UnavailableError (one line) if a worker stamped ``result`` with other code than this
    driver's (``versions()`` but the git commit, which a worker from a wheel lacks): a cluster
    worker with another mjflap, mujoco, numba or numpy must never mix its results into a sweep.
    Results without ``versions`` (a fly function that stamps none) pass."""
    theirs = result.get("versions") if isinstance(result, dict) else None
    if not isinstance(theirs, dict):
        return
    for k in sorted(set(own) | set(theirs)):
        if k != "git_commit" and theirs.get(k) != own.get(k):
            raise UnavailableError(f"point {task['id']}: its worker runs {k} {theirs.get(k)}, this driver {k} "
                                   f"{own.get(k)}: results of different code are never mixed; install the same "
                                   "versions on every worker (the finished points are kept)")
    # The worker hashes the task with its own model files: a worker whose models differ from the
    # driver's (same versions, edited models/) flew other inputs.
    if "input_hash" in result and result["input_hash"] != input_hash(task):
        raise UnavailableError(f"point {task['id']}: its worker flew other inputs than this driver plans (its "
                               "model files or task differ: input_hash mismatch); give every worker the same "
                               "mjflap install (the finished points are kept)")


def _read_point(path: str):
    d = read_stored_json(path)
    return d if isinstance(d, dict) and "measured" in d else None


def _check_resumable(task: dict, stored: dict, path: str, check=None) -> None:
    """Refuse (InputError, one line) to reuse a finished point made by other code or other inputs:
    the point file's ``versions`` must name this mjflap and its ``input_hash`` must be this task's
    (the task, the mjflap version and the model files' content; mjflap/output/versions.py).
    ``check(task, stored, path)``, when given, runs before the hash test: the caller's own refusal
    with a message that names what differs (the hash only says that something does)."""
    if (stored.get("physics"), stored.get("model_name"), stored.get("cycles")) != (
            task["physics"], task["model"], task["cycles"]):
        raise InputError(f"{path!r} was flown with physics {stored.get('physics')!r}, model "
                         f"{stored.get('model_name')!r}, {stored.get('cycles')} beats; this run asks for "
                         f"{task['physics']!r}, {task['model']!r}, {task['cycles']}: resume with the same settings "
                         "or use another --out")
    check_same_mjflap(stored, path)
    if check is not None:
        check(task, stored, path)
    if stored.get("input_hash") != input_hash(task):
        raise InputError(f"{path!r} was made from other inputs (task or model files differ from this run's): "
                         "resume with the same settings and models, or use another --out")


def run_points(tasks: list, directory: str | None, fly, *, workers: int | None = None, resume: bool = False,
               progress=None, label: str = "", check=None, engine=None, valid=None) -> dict:
    """Fly ``tasks`` (plain dicts with a unique ``id``) with ``fly(task) -> dict`` (a module-level
    function, so worker processes can import it) and return {id: result}.

    Finished points are written to ``directory/ID.json`` as they finish (``directory`` None: kept in
    memory only). With ``resume`` the ones already there are read back instead of flown, each
    refused (before anything flies) unless ``_check_resumable`` passes it, ``check(task, stored,
    path)`` included; ``valid(task, stored) -> bool`` says whether a point file read back is a
    result of ``fly`` for that task at all (one that is not is corrupted: flown again, as one that does
    not parse). ``progress(done, total, text)`` after each point. ``engine``: "local"
    (default), "dask", an EngineConfig, or an engine opened with ``open_engine`` (shared by several
    sweeps). A point that fails deterministically stops the sweep with InputError /
    SimulationError naming it."""
    ids = [t["id"] for t in tasks]
    if len(set(ids)) != len(ids):
        raise ValueError("point ids must be unique")
    if hasattr(engine, "map"):
        return _run_points(tasks, directory, fly, resume, progress, label, check, engine, valid)
    check_workers(workers)
    with open_engine(engine, workers) as eng:
        return _run_points(tasks, directory, fly, resume, progress, label, check, eng, valid)


def finished_points(tasks: list, directory: str | None, *, resume: bool, check=None, valid=None) -> dict:
    """{id: stored result} of the ``tasks`` already finished in ``directory`` (a missing folder
    holds none), after every refusal ``run_points`` would make (InputError, one line): finished
    points without ``resume``, or points it may not reuse (``_check_resumable``). A file that does
    not parse, or one of this code and these inputs that ``valid(task, stored)`` rejects, is not a
    finished point (it is flown again). Reads, never writes: for callers to refuse before they make
    any folder."""
    results = {}
    if directory is None:
        return results
    for t in tasks:
        path = os.path.join(directory, f"{t['id']}.json")
        if os.path.exists(path):
            if not resume:
                raise InputError(f"{directory!r} already holds finished points of an earlier run; "
                                 "use --resume to continue it, or another --out")
            d = _read_point(path)
            if d is not None:
                _check_resumable(t, d, path, check)       # another code's point is refused, never overwritten
                if valid is None or valid(t, d):
                    results[t["id"]] = d
    return results


def _run_points(tasks, directory, fly, resume, progress, label, check, eng, valid=None) -> dict:
    results = finished_points(tasks, directory, resume=resume, check=check, valid=valid)
    todo = [t for t in tasks if t["id"] not in results]
    if directory is not None:
        os.makedirs(directory, exist_ok=True)
    total, done = len(tasks), len(results)
    if progress is not None and done:
        progress(done, total, f"{label}: {done} finished points read back")
    own = versions()
    for t, out in eng.map(fly, todo):
        d = _outcome(t, out)
        _check_same_code(t, d, own)
        if directory is not None:
            write_text(os.path.join(directory, f"{t['id']}.json"), json.dumps(d) + "\n")
        results[t["id"]] = d
        done += 1
        if progress is not None:
            progress(done, total, f"{label} {t['id']}")
    return results


def results_in_order(tasks: list, results: dict) -> list:
    return [results[t["id"]] for t in tasks]
