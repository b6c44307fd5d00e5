# %% [markdown]
# # From the thorax to the flapper
# The insect-thorax model (Fig. 4 parameters) flown to its periodic steady state, with a passive wing
# rotation; its steady beat handed to the flapper as a kinematics table and flown there, as
# `mjflap thorax --write-kinematics fig4.csv` then `mjflap run --kinematics fig4.csv --re 18326` do.

# %%
import matplotlib

matplotlib.use("Agg")
import os

import matplotlib.pyplot as plt
import numpy as np
from _common import SMALL, figure_path, work_dir

import mjflap

# %% The thorax to steady state (Fig. 4).
th = mjflap.thorax(mjflap.ThoraxParams(), physics="paper")
print(f"steady after {th.cycles} beats: Theta_f {th.theta_f_deg:.2f} deg, phi_r {th.rotation.phi_r_deg:.2f} deg, "
      f"energy mismatch {100 * th.energy.mismatch:+.2f} %")

# %% Its steady beat as a kinematics table (what `mjflap thorax --write-kinematics FILE` writes).
from mjflap.geometry.wing import DEFAULT_PLANFORM  # noqa: E402  (the flapper's shipped wing)
from mjflap.thorax.steady_state import write_kinematics  # noqa: E402

path = os.path.join(work_dir("thorax_to_flapper"), "fig4.csv")
os.makedirs(os.path.dirname(path))
write_kinematics(th, path)
table = mjflap.read_kinematics_table(path)

# %% Flown on the flapper at the paper's Reynolds number (the frequency that gives Re 18,326 with its Theta_f).
table = table.at_reynolds(18326.0, mjflap.load_planform(DEFAULT_PLANFORM).strips(40))
flight = mjflap.run(kinematics=table, config=mjflap.RunConfig(cycles=3 if SMALL else 10))
print(f"flapper: f {flight.f:.4f} Hz, C_L measured {flight.measured.CL:.4f}, model {flight.model.CL:.4f}, "
      f"L/D {flight.measured.L_over_D:.4f}")

# %% The thorax's passive beat.
t, theta = th.steady.t, th.steady.theta
fig, ax = plt.subplots(figsize=(7, 3.2))
phase = (t - t[0]) * th.f
ax.plot(phase, np.degrees(theta[:, 0]), label="theta_f")
ax.plot(phase, np.degrees(theta[:, 1]), label="theta_r (passive)")
ax.set_xlabel("t / T")
ax.set_ylabel("deg")
ax.set_title("The thorax's steady beat (Fig. 4 parameters)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(figure_path("thorax_to_flapper.png"), dpi=90)
