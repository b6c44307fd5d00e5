# %% [markdown]
# # A first flight
# One virtual experiment on the flapper at the paper's nominal kinematics, measured through the honest
# lab (CAD belief of the wing, tare, F/T offset, drift and noise), and its averaged beat plotted.

# %%
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from _common import SMALL, figure_path, work_dir

import mjflap

# %% Fly it: Theta_f = 70 deg, alpha = 35 deg, phi_r = 0, delta_T = 150, Re = 18,326 (the defaults).
result = mjflap.run(mjflap.KinematicParams(), config=mjflap.RunConfig(cycles=4 if SMALL else 10, seed=0))
print(f"f = {result.f:.4f} Hz, Re = {result.Re:.0f}, K = {result.K:.4f}")
for name in ("CL", "CD", "L_over_D", "P_total"):
    m, q = getattr(result.measured, name), getattr(result.model, name)
    print(f"{name:9s} measured {m:.5g}  model {q:.5g}  diff {100 * (m / q - 1):+.2f} %")

# %% What `mjflap run --out DIR` writes: run.json, encoder.csv, cycle.csv.
out = work_dir("first_flight")
result.save(out)
print("wrote", out)

# %% The averaged beat: lift and drag, measured (the simulated sensor) against the model.
beat = result.beat
fig, ax = plt.subplots(figsize=(7, 3.6))
for key, colour in (("L", "C0"), ("D", "C3")):
    ax.plot(beat.t_over_T, beat.measured[key], colour, lw=1.2, label=f"{key} measured")
    ax.plot(beat.t_over_T, beat.model[key], colour + "--", lw=1.2, label=f"{key} model")
ax.set_xlabel("t / T")
ax.set_ylabel("force (N)")
ax.set_title("Nominal kinematics: the averaged beat")
ax.legend(ncol=2, fontsize=8)
fig.tight_layout()
fig.savefig(figure_path("first_flight.png"), dpi=90)
print("figure", figure_path("first_flight.png"))
