# %% [markdown]
# # Evaluating an encoder log
# The analysis model alone on recorded kinematics: here the encoder log a flight wrote (`encoder.csv`:
# t, theta_f, theta_r raw quantised readings, and the pipeline's rates), as `mjflap evaluate FILE.csv` reads it.
# The same call takes any log of at least two whole beats, a `KinematicTable` or a dict of arrays.

# %%
import matplotlib

matplotlib.use("Agg")
import os

import matplotlib.pyplot as plt
import numpy as np
from _common import SMALL, figure_path, work_dir

import mjflap

# %% Record a log: a flight at Theta_f = 80 deg, saved as `mjflap run --out` would.
folder = work_dir("evaluate_log")
flight = mjflap.run(mjflap.KinematicParams(theta_f_deg=80), config=mjflap.RunConfig(cycles=3 if SMALL else 10))
flight.save(folder)
log = os.path.join(folder, "encoder.csv")

# %% Evaluate it with two analysis models; f and Theta_f come from the data.
for model in ("paper", "sane-dickinson"):
    ev = mjflap.evaluate(log, beta_deg=0, model=model)
    print(f"{model:15s} f {ev.f:.4f} Hz  Theta_f {np.degrees(ev.theta_f):.2f} deg  "
          f"C_L {ev.metrics.CL:.4f}  L/D {ev.metrics.L_over_D:.4f}")
print(f"the flight's own sensor: C_L {flight.measured.CL:.4f}  L/D {flight.measured.L_over_D:.4f}")

# %% The log itself.
data = np.genfromtxt(log, delimiter=",", names=True)
t, thf, thr = (data[n] for n in data.dtype.names[:3])
fig, ax = plt.subplots(figsize=(7, 3.2))
ax.plot(t, np.degrees(thf), label="theta_f (encoder)")
ax.plot(t, np.degrees(thr), label="theta_r (encoder)")
ax.set_xlabel("t (s)")
ax.set_ylabel("deg")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(figure_path("evaluate_log.png"), dpi=90)
