# %% [markdown]
# # A new experiment kind: the lab's repeatability
#
# An experiment *kind* is what the replay does with an experiment file: plan its flights, run
# them, write its tables, draw its figures, write its report section. mjflap ships six (thorax,
# budget, calibration, sweep, power, optimisation). This example adds a seventh in one module
# and one registry line: ``repeat`` flies one point several times, each flight with its own
# F/T noise seed, and reports how much the measured C_L scatters from seed to seed.
#
# Run it with ``python examples/experiment_kind.py [OUT]`` (default OUT: a temporary folder).
# In a package of your own, the registry line is an entry point instead of ``register_kind``:
#
#     [project.entry-points."mjflap.experiment_kinds"]
#     repeat = "mypackage.repeat:RepeatKind"

# %%
import json
import os
import statistics
import sys
import tempfile

import mjflap
from mjflap.paper.kinds import ExperimentKind, RunContext, register_kind
from mjflap.paper.kinds.flights import fly, point_tasks


class RepeatKind(ExperimentKind):
    """The experiment's one point flown ``repeats`` times, each with its own noise seed."""
    name = "repeat"
    own_files = True            # a user's experiment file may be of this kind
    fields = ("repeats",)       # the file's own field, kept in Experiment.extra

    def plan(self, exp, ctx: RunContext) -> list[dict]:
        # one task per repeat; the prefix goes into each point's id and so into its noise seed
        n = exp.extra.get("repeats", 3)
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 100:
            raise mjflap.InputError(f"experiment file {exp.path!r}: repeats = {n!r} must be an integer in [1, 100]")
        return [t for i in range(n)
                for t in point_tasks(exp, ctx.physics, ctx.model, beats=False, lab_config=ctx.lab_config,
                                     prefix=f"r{i}_")]

    def run(self, exp, ctx: RunContext) -> dict:
        tasks = self.plan(exp, ctx)
        flown = fly(exp, tasks, ctx)              # the sweep engine: local pool or Dask, --resume included
        return {"points": [flown[t["id"]] for t in tasks]}

    # outputs(): the default writes NAME.json (a table record) and NAME.csv of the points

    def report(self, exp, result, entry) -> str:
        if result is None:
            return ""
        cl = [p["measured"]["CL"] for p in result["points"]]
        spread = statistics.stdev(cl) if len(cl) > 1 else 0.0
        model = result["points"][0]["model"]["CL"]
        return (f"## Repeatability ({exp.name})\n\nC_L measured over {len(cl)} noise seeds: mean "
                f"{statistics.fmean(cl):.4f}, standard deviation {spread:.2e} (model {model:.4f}).\n")


register_kind(RepeatKind())       # the one registry line

# %% [markdown]
# The experiment file names the kind, its point and its own field:

# %%
out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="mjflap-repeat-")
os.makedirs(out, exist_ok=True)
path = os.path.join(out, "repeatability.json")
with open(path, "w", encoding="utf-8") as fh:
    json.dump({"kind": "repeat", "re": 18326, "cycles": 2, "repeats": 3,
               "fixed": {"theta_f_deg": 70, "alpha_deg": 35}}, fh)

summary = mjflap.experiment(path, out=os.path.join(out, "results"), workers=1)

# %% [markdown]
# Its table is a table record like every sweep's, and report.md carries its section:

# %%
from mjflap import records  # noqa: E402
from mjflap.paper.tables import TableRecord  # noqa: E402

table = records.load(TableRecord, os.path.join(out, "results", "repeatability.json"))
print(f"{len(table.points)} flights, seeds {[p.seed for p in table.points]}")
report = open(os.path.join(out, "results", "report.md"), encoding="utf-8").read()
print(report[report.index("## Repeatability"):].split("\n\n")[1])
