# %% [markdown]
# # A small design search
# `mjflap design` searches the thorax's parameters with CMA-ES for the best passive hover. Here a tiny
# budget (one generation of two candidates, most parameters fixed at Fig. 4's) just to show the run and
# its outputs; a real search takes `--budget 200` (about two minutes on two cores; see the design page).

# %%
import json
import os
import shutil
import subprocess
import sys

from _common import SMALL, figure_path, work_dir

out = work_dir("design_search")
fixed = {"kf1": 0.016, "kf2": 0.016, "kr1": 1e-4, "kr2": 1e-4, "mu_r": 1e-5, "theta_e": 30, "omega_e": 57,
         "jyz": 8.82e-7}
budget = ["--budget", "2", "--popsize", "2", "--max-cycles", "60"] if SMALL else ["--budget", "40"]
cmd = [sys.executable, "-m", "mjflap", "design", *budget, "--workers", "2", "--min-fv", "none", "--out", out]
for name, value in fixed.items():
    cmd += ["--fix", f"{name}={value}"]
print(" ".join(cmd[2:]))
subprocess.run(cmd, check=True)

# %% design.json: the best design, its metrics and the baseline (Fig. 4), every evaluation counted.
with open(os.path.join(out, "design.json"), encoding="utf-8") as fh:
    design = json.load(fh)
print("evaluations", design["evaluations"], "infeasible", design["infeasible"])
print("baseline F_v/D", design["baseline"]["metrics"]["Fv_over_D"])
best = design["best"] or design["best_unverified"]
if best:
    print("best F_v/D", best["metrics"]["Fv_over_D"], "with K_r3", best["params"]["kr3"],
          "theta_r*", best["params"]["theta_r_star_deg"], "deg")
shutil.copyfile(os.path.join(out, "design.png"), figure_path("design_search.png"))
