"""The ``calibration`` kind (Sec. III.C): the quasi-steady coefficients identified from the flights
of every air the file names (``physics``: a list of model names, or "all"), each from its own
beats. Its summary entry is the identified coefficients per air."""
from __future__ import annotations

from typing import ClassVar

from mjflap import records
from mjflap.aero import model_names
from mjflap.geometry.wing import AIR_DENSITY, DEFAULT_STRIPS, load_planform
from mjflap.paper.calibration import Beat, identify
from mjflap.paper.kinds.base import ExperimentKind, RunContext
from mjflap.paper.kinds.flights import fly, point_tasks


def calibration_physics(exp) -> list[str]:
    """The airs the calibration flies (the file's ``physics``)."""
    names = exp.extra.get("physics", "all")
    return model_names() if names == "all" else list(names)


class CalibrationKind(ExperimentKind):
    name = "calibration"
    summary_field = "calibration"
    summary_empty: ClassVar[list] = []

    def plan(self, exp, ctx: RunContext) -> list[dict]:
        # every air's flights; each point's id (and so its seed) names its air
        return [t for name in calibration_physics(exp)
                for t in point_tasks(exp, name, "paper", beats=True, lab_config=ctx.lab_config, prefix=f"{name}_")]

    def run(self, exp, ctx: RunContext) -> dict:
        tasks = self.plan(exp, ctx)
        res = fly(exp, tasks, ctx)
        strips = load_planform().strips(DEFAULT_STRIPS)
        cal = []
        for name in calibration_physics(exp):
            pts = [res[t["id"]] for t in tasks if t["physics"] == name]
            cal.append(records.to_json(identify([Beat.from_point(p) for p in pts], name, strips, AIR_DENSITY,
                                                exp.cycles).record()))
        return {"calibration": cal,
                "points": [{k: v for k, v in res[t["id"]].items() if k != "beat"} for t in tasks]}

    def summary(self, result: dict) -> list:
        return result["calibration"]
