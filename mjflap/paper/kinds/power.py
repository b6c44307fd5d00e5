"""The ``power`` kind (Sec. V): the power analysis of the flights of the sweeps it ``uses`` (their
results in this run, or their tables in --out); it flies nothing and writes no table of its own.
With two sweeps it draws Fig. 13 from them."""
from __future__ import annotations

from mjflap.paper.kinds.base import ExperimentKind, RunContext
from mjflap.paper.tables import table_on_disk


class PowerKind(ExperimentKind):
    name = "power"

    def run(self, exp, ctx: RunContext) -> dict:
        uses = exp.extra.get("uses", [])
        points = []
        for u in uses:
            table = ctx.results.get(u) or table_on_disk(ctx.out, u)
            points += table["points"]
            ctx.results.setdefault(u, {"points": table["points"]})
        return {"points": points, "uses": uses}

    def outputs(self, exp, result: dict, *, versions: dict, lab: dict) -> dict[str, str]:
        return {}

    def figures(self, exp, results: dict) -> dict[str, bytes]:
        from mjflap.paper.figures import fig13
        uses = exp.extra.get("uses", [])
        if len(uses) != 2 or not all(results.get(u, {}).get("points") for u in uses):
            return {}
        return {"fig13.png": fig13(results[uses[0]]["points"], results[uses[1]]["points"])}
