"""Every refusal a replay into an output folder can meet, checked before anything is flown or
written (a refused command writes nothing).

The sweep engine checks the same rules point by point as it goes (``_check_resumable`` in
mjflap/engine/sweep.py: the same settings, the same mjflap version, the same ``input_hash``);
these checks read the folder once up front, with that same function wherever the points an
experiment will fly are known, so that no experiment runs (and no point, optimum or thorax
result is rewritten) before a later one would be refused.
"""
from __future__ import annotations

import os

from mjflap.engine.sweep import _check_resumable
from mjflap.errors import InputError
from mjflap.input_files import read_stored_json
from mjflap.output.versions import check_same_mjflap
from mjflap.paper.kinds import get_kind


def _point(path: str):
    d = read_stored_json(path)              # unreadable: flown again
    return d if isinstance(d, dict) and "measured" in d else None


def check_points(exps, out: str, *, physics: str, model: str, resume: bool, tasks: dict | None = None,
                 check=None, lab_of=None) -> None:
    """InputError if ``out`` holds finished work of these experiments and ``resume`` is off, or
    holds results this run may not reuse: points flown with other settings (physics, model,
    beats), by another mjflap, or from other inputs, and a thorax result or optimum made by
    another mjflap (the results that are not flight points are each kind's ``saved`` files).

    ``tasks``: {experiment name: {point id: task}} of the points each experiment will fly
    (``replay.planned_tasks``), or None for an experiment whose points are not known before it
    runs (Exp. 4's follow its optimum): then any point file in its folder must have this run's
    settings and mjflap version.

    ``check(task, stored, path)``: the sweep engine's hook (``run_points(check=)``, the point's lab
    and seed), applied as the engine will apply it; for a point whose task is not known, to the
    partial task ``lab_of(exp, point_id)`` (its seed and lab entries)."""
    tasks = tasks or {}
    for exp in exps:
        d = os.path.join(out, "points", exp.name)
        try:
            files = sorted(f for f in os.listdir(d) if f.endswith(".json") and not f.startswith("."))
        except OSError:
            continue
        planned = tasks.get(exp.name)
        saved = get_kind(exp.kind).saved
        ours = [f for f in files if f in saved or planned is None or f[:-len(".json")] in planned]
        if not ours:
            continue
        if not resume:
            raise InputError(f"{d!r} already holds finished points of an earlier run; use --resume to continue it, "
                             "or another --out")
        for f in files:
            path = os.path.join(d, f)
            if f in saved:
                d = read_stored_json(path)
                if saved[f](d):              # one a resume would reuse (else it is computed again)
                    check_same_mjflap(d, path)
                continue
            if planned is not None and f[:-len(".json")] not in planned:
                continue                     # not a point of this run: the sweep never reads it
            p = _point(path)
            if p is None:
                continue
            if planned is not None:
                _check_resumable(planned[f[:-len(".json")]], p, path, check)
                continue
            want = (physics, model, exp.cycles)
            got = (p.get("physics"), p.get("model_name"), p.get("cycles"))
            if got != want:
                raise InputError(f"{path!r} was flown with physics {got[0]!r}, model {got[1]!r}, "
                                 f"{got[2]} beats; this run asks for {want[0]!r}, {want[1]!r}, {want[2]}: resume with "
                                 "the same settings or use another --out")
            check_same_mjflap(p, path)
            if check is not None and lab_of is not None:
                check(lab_of(exp, f[:-len(".json")]), p, path)
