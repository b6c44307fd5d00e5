"""The ``sweep`` kind: every grid point flown, measured and tabulated beside the analysis model.

The paper's Exps. 1-3 and every experiment file of one's own. A paper sweep's file may list
``figures`` by name (``figures.SWEEP_FIGURES``), drawn from its points; a file of one's own gets a
report section with each point measured beside the model.
"""
from __future__ import annotations

from mjflap.engine.sweep import results_in_order
from mjflap.paper.experiments import experiment_names
from mjflap.paper.kinds.base import ExperimentKind, RunContext
from mjflap.paper.kinds.flights import fly, point_tasks


class SweepKind(ExperimentKind):
    name = "sweep"
    own_files = True
    fields = ("harmonics",)

    def plan(self, exp, ctx: RunContext) -> list[dict]:
        return point_tasks(exp, ctx.physics, ctx.model, beats=bool(exp.extra.get("beats")), lab_config=ctx.lab_config)

    def run(self, exp, ctx: RunContext) -> dict:
        tasks = self.plan(exp, ctx)
        return {"points": results_in_order(tasks, fly(exp, tasks, ctx))}

    def figures(self, exp, results: dict) -> dict[str, bytes]:
        from mjflap.paper.figures import SWEEP_FIGURES
        points = results[exp.name]["points"]
        out = {}
        for name in exp.extra.get("figures", []):
            draw, needs_beats = SWEEP_FIGURES[name]
            if points and (not needs_beats or all("beat" in p for p in points)):
                out[f"{name}.png"] = draw(points)
        return out

    def report(self, exp, result: dict | None, entry) -> str:
        from mjflap.paper.tables import sweep_markdown
        if exp.name in experiment_names() or result is None:
            return ""                   # the paper's sweeps speak through their claims
        return sweep_markdown(exp, result["points"])
