# %% [markdown]
# # Hover from noisy sensors, robustness and recovery trials
# The paper-scale vehicle held in hover by the per-beat LQR and by the cascaded PID, each flying from the
# estimate of a 1 kHz IMU and 200 Hz motion capture with 5 ms of latency (`mjflap hover --sensors noisy
# --controller lqr|pid`); then a few robustness trials, each vehicle's mass, centre of mass and wings drawn
# off the model the controller was designed on (`mjflap trials robustness`), and recovery trials from a large
# kick under the LQR and the limited LQR (`mjflap trials recovery`). The sensors, the estimator,
# the PID's tuning rule and the trials' definitions are on [free flight](../background/free-flight.md).

# %%
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from _common import SMALL, figure_path, work_dir

from mjflap.vehicle.hover import hover
from mjflap.vehicle.trials import trials

# %% Two hovers from the default kick (3 mm along x, 3 deg of roll and of pitch), the same sensors' seed.
seconds = 2.0 if SMALL else 10.0
flights = {c: hover("paper-scale", seconds=seconds, controller=c, sensors="noisy", seed=1) for c in ("lqr", "pid")}
fig, ax = plt.subplots(figsize=(7, 3.5))
for c, r in flights.items():
    h, f = r.record, r.flight
    print(f"{c}: position RMS {1e3 * h.position_rms:.3f} mm, largest {1e3 * h.position_max:.3f} mm, tilt RMS "
          f"{h.tilt_rms_deg:.3f} deg; the estimate's position error RMS {1e3 * h.estimate_position_rms:.3f} mm")
    dist = np.linalg.norm(f.qpos[:, :3] - f.qpos[0, :3] + [h.offset_mm * 1e-3, 0.0, 0.0], axis=1)
    ax.plot(f.t, 1e3 * dist, label=c, lw=0.8)
ax.set_xlabel("t (s)")
ax.set_ylabel("distance from the hover point (mm)")
ax.legend()
fig.suptitle("paper-scale, noisy sensors with 5 ms latency")
fig.tight_layout()
fig.savefig(figure_path("hover_trials.png"), dpi=100)
print("wrote", figure_path("hover_trials.png"))

# %% Robustness trials: a few short ones here (the campaign is 100 trials of 10 s:
# `mjflap trials robustness --trials 100 --workers 2`); the folder holds trials.json and trials.csv.
result = trials("robustness", "paper-scale", count=2 if SMALL else 20, seconds=1.0 if SMALL else 10.0)
result.save(work_dir("robustness"))
r = result.record
print(f"{r.passed} of {r.count} passed ({r.criteria})")
for t in r.trials:
    print(f"  seed {t.seed}: mass x {t.mass_factor:.3f}, COM {np.round(t.com_shift_mm, 2)} mm, wing asymmetry "
          f"{100 * t.wing_asymmetry:+.1f} %: largest distance {1e3 * t.position_max:.1f} mm")

# %% Recovery trials: the vehicle starts 30 deg tilted, turning at 3 rad/s and moving at 0.2 m/s (random
# directions per seed). The LQR's linear law saturates on such a kick; `lqr-limited` is the same LQR with its
# position and velocity demand limited (`mjflap trials recovery --controller lqr-limited`). The small run flies
# seeds 104 and 105 (104 tilted mostly in roll: the LQR misses its attitude deadline), the full one 100-109;
# the campaign is 100 trials (`--trials 100`).
for c in ("lqr", "lqr-limited"):
    r = trials("recovery", "paper-scale", controller=c, count=2 if SMALL else 10, seed=104 if SMALL else 100).record
    print(f"recovery, {c}: {r.passed} of {r.count} passed")
    for t in r.trials:
        print(f"  seed {t.seed}: tilt after 0.5 s up to {t.tilt_max_judged_deg:.1f} deg, position after 2 s up to "
              f"{1e3 * t.position_max_judged:.1f} mm")
