# %% [markdown]
# # A quick replay of one experiment
# Experiment 1 of the paper (the stroke amplitude Theta_f from 30 to 90 deg) on its coarse `quick` grid, with
# its figures, table and verdicts: what `mjflap experiment exp1 --quick --out DIR` does.

# %%
import json
import os
import shutil
import subprocess
import sys

from _common import figure_path, work_dir

# %% From the command line (the same as `mjflap.experiment("exp1", out=out, quick=True)` in a script whose
# top level is guarded by `if __name__ == "__main__":`, as any script that starts worker processes must be).
out = work_dir("quick_replay_one")
subprocess.run([sys.executable, "-m", "mjflap", "experiment", "exp1", "--quick", "--workers", "2", "--out", out],
               check=True)
with open(os.path.join(out, "summary.json"), encoding="utf-8") as fh:
    summary = json.load(fh)
for claim in summary["claims"]:
    print(f"{claim['verdict']:15s} {claim['id']}")

# %% The experiment's table: one row per flight, measured and model.
with open(os.path.join(out, "exp1.json"), encoding="utf-8") as fh:
    table = json.load(fh)
for point in table["points"]:
    print(point["id"], "C_L measured", round(point["measured"]["CL"], 4), "model", round(point["model"]["CL"], 4))

# %% The replay draws the paper's figures; keep Fig. 7 (Exp. 1) for the docs.
print(sorted(f for f in os.listdir(out) if f.endswith(".png")))
shutil.copyfile(os.path.join(out, "fig7.png"), figure_path("quick_replay_exp1.png"))
