# %% [markdown]
# # A custom planform
# A rectangular wing of the same span as the default, written as a planform table (r, c in m), flown beside
# the default. Its inertia becomes that planform's lamina (25.4 um thick); the lab's CAD errors carry over.

# %%
import matplotlib

matplotlib.use("Agg")
import os

import matplotlib.pyplot as plt
import numpy as np
from _common import SMALL, figure_path, work_dir

import mjflap

# %% Write the table: span R = 0.25 m, the default's mean chord (c / R = 0.2419), a straight root and tip.
folder = work_dir("custom_planform")
os.makedirs(folder)
R, chord = 0.25, 0.2419 * 0.25
r = np.linspace(0.0, R, 26)
path = os.path.join(folder, "rectangle.csv")
np.savetxt(path, np.column_stack([r, np.full_like(r, chord)]), delimiter=",", header="r,c", comments="")

# %% Fly both (the same kinematics, seed and lab).
cycles = 3 if SMALL else 10
default = mjflap.run(mjflap.KinematicParams(), config=mjflap.RunConfig(cycles=cycles))
rect = mjflap.run(mjflap.KinematicParams(), config=mjflap.RunConfig(cycles=cycles, planform=path))
for name, res in (("default", default), ("rectangle", rect)):
    print(f"{name:9s} C_L {res.measured.CL:.4f} L/D {res.measured.L_over_D:.4f} "
          f"F_v {res.measured.Fv:.4f} N  K {res.K:.4f}")

# %% The two planforms and their averaged lift.
from mjflap.geometry.wing import DEFAULT_PLANFORM  # noqa: E402  (the shipped wing.csv, wherever installed)

fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
for name, table in (("default", DEFAULT_PLANFORM), ("rectangle", path)):
    with open(table, encoding="utf-8") as fh:                  # '#' comment lines, then the header r,c
        rows = [line for line in fh if not line.startswith("#")][1:]
    rc = np.loadtxt(rows, delimiter=",")
    axes[0].fill_between(rc[:, 0], 0, -rc[:, 1], alpha=0.4, label=name)
axes[0].set_xlabel("r (m)")
axes[0].set_ylabel("chord, below the leading edge (m)")
axes[0].set_aspect("equal")
axes[0].legend(fontsize=8)
for name, res in (("default", default), ("rectangle", rect)):
    axes[1].plot(res.beat.t_over_T, res.beat.measured["L"], label=f"{name} (measured)")
axes[1].set_xlabel("t / T")
axes[1].set_ylabel("lift (N)")
axes[1].legend(fontsize=8)
fig.tight_layout()
fig.savefig(figure_path("custom_planform.png"), dpi=90)
