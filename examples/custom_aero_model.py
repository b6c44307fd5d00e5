# %% [markdown]
# # A custom aero model
# The example plugin's flat plate (examples/flat-plate-plugin: an `mjflap.AeroModel` subclass with a numba
# kernel and two declared options) registered by name in this process, then flown as the rig's air and
# analysed with the paper's model. Installed as a package (`pip install ./examples/flat-plate-plugin`) its
# entry point makes the name known everywhere, sweep and Dask workers included, with no call at all.

# %%
import matplotlib

matplotlib.use("Agg")
import os
import sys

import matplotlib.pyplot as plt
from _common import HERE, SMALL, figure_path

import mjflap

sys.path.insert(0, os.path.join(HERE, "flat-plate-plugin", "src"))
from mjflap_flat_plate import FlatPlateModel  # noqa: E402

if "flat-plate" not in mjflap.model_names():          # already known where the plugin is installed
    mjflap.register_model("flat-plate", FlatPlateModel)

# %% The same kinematics in three airs: the paper's model, the flat plate, and the plate with options.
cycles = 3 if SMALL else 10
airs = ["paper", "flat-plate", "flat-plate:cn_max=3.0,x_cp=0.3"]
runs = {air: mjflap.run(mjflap.KinematicParams(), config=mjflap.RunConfig(cycles=cycles, physics=air)) for air in airs}
for air, r in runs.items():
    print(f"{air:32s} measured C_L {r.measured.CL:.4f} L/D {r.measured.L_over_D:.4f} | "
          f"paper model C_L {r.model.CL:.4f}")

# %% The averaged normal force F_x of each air.
fig, ax = plt.subplots(figsize=(7, 3.4))
for air, r in runs.items():
    ax.plot(r.beat.t_over_T, r.beat.measured["F_x"], label=air)
ax.set_xlabel("t / T")
ax.set_ylabel("F_x, wing normal (N)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(figure_path("custom_aero_model.png"), dpi=90)
