"""Point flights shared by the kinds that fly: one sweep-engine task per point, and the flying of
a list of them into out/points/NAME with --resume's checks."""
from __future__ import annotations

from mjflap.engine.sweep import run_points
from mjflap.lab.imperfections import point_seed
from mjflap.paper.experiments import TABLE_KEY
from mjflap.paper.kinds.base import RunContext, points_folder
from mjflap.paper.points import check_point_lab, fly_point, is_point, lab_task


def point_tasks(exp, physics: str, model: str, beats: bool, lab_config=None, prefix: str = "") -> list[dict]:
    """One task per grid point of ``exp``; each point's noise seed comes from its experiment and id,
    and its lab entries from ``lab_task`` (the seed and the lab are inputs ``input_hash`` covers).
    ``prefix`` goes before each point's id (and so into its seed)."""
    lab = lab_task(lab_config)
    return [{"id": prefix + pid, "params": p, "re": exp.re, "cycles": exp.cycles, "physics": physics, "model": model,
             "beats": beats, "seed": point_seed(f"{exp.name}/{prefix}{pid}"), **lab,
             **({"table": exp.tables[p[TABLE_KEY]]} if TABLE_KEY in p else {})}
            for pid, p in exp.points()]


def fly(exp, tasks: list[dict], ctx: RunContext) -> dict:
    """{id: point} of ``tasks`` flown into out/points/NAME by the sweep engine (each finished point
    read back where ``ctx.resume`` allows it, checked for its lab and seed)."""
    return run_points(tasks, points_folder(exp, ctx.out), fly_point, valid=is_point, workers=ctx.workers,
                      resume=ctx.resume, progress=ctx.progress, label=exp.name, check=check_point_lab,
                      engine=ctx.engine)
