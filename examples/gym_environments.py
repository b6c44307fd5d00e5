# %% [markdown]
# # The vehicle as a Gymnasium environment
# `mjflap/Recover-v0`: the paper-scale vehicle thrown off its hover orbit (up to 30 deg of tilt, 3 rad/s, 0.2 m/s)
# and controlled at 500 Hz through the wingbeat modulation (stroke amplitude, offset, differential amplitude,
# differential rotation phase, each in [-1, 1]). Flown open loop (action 0: the orbit's drive) it falls out of
# its box; flown by the per-beat LQR on the same four inputs as a policy on the action space (`BeatLqrPolicy`, a
# whole-state baseline) it returns to the hover. Any Gymnasium agent takes the place of the policy.

# %%
import matplotlib

matplotlib.use("Agg")
import math

import gymnasium
import matplotlib.pyplot as plt
import numpy as np
from _common import SMALL, figure_path

import mjflap.vehicle.env  # noqa: F401  (registers mjflap/Hover-v0 and mjflap/Recover-v0)
from mjflap.vehicle.env import BeatLqrPolicy

# %% The environment: its spaces, and one seeded start.
env = gymnasium.make("mjflap/Recover-v0")
print("action space:", env.action_space, " observation space:", env.observation_space)
obs, info = env.reset(seed=0)
print("start: attitude error {:.1f} deg, observation[:6] {}".format(math.degrees(info["attitude_error"]),
                                                                  np.round(obs[:6], 4)))
lqr = BeatLqrPolicy(env)


# %% Each seed flown by the LQR and open loop: position and attitude errors at every step.
def fly(seed, policy):
    env.reset(seed=seed)
    t, pos, att, total = [], [], [], 0.0
    while True:
        a = policy() if policy is not None else np.zeros(env.action_space.shape, dtype=np.float32)
        _, reward, terminated, truncated, info = env.step(a)
        total += reward
        if "position_error" in info:
            t.append(info["t"])
            pos.append(info["position_error"])
            att.append(math.degrees(info["attitude_error"]))
        if terminated or truncated:
            return np.array(t), np.array(pos), np.array(att), total, terminated


seeds = range(4 if SMALL else 20)
fig, ax = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
for seed in seeds:
    for policy, style, label in ((lqr, "-", "LQR"), (None, ":", "open loop")):
        t, pos, att, total, fell = fly(seed, policy)
        ax[0].semilogy(t, 1e3 * pos, style, color=f"C{seed % 10}")
        ax[1].plot(t, att, style, color=f"C{seed % 10}")
        print(f"seed {seed}, {label:9s}: {len(t)} steps, return {total:7.1f}, "
              + ("left the box" if fell else f"at the end {1e3 * pos[-1]:.2f} mm, {att[-1]:.2f} deg"))
ax[0].axhline(100.0, color="k", lw=0.5)
ax[0].set_ylabel("position error (mm)")
ax[1].set_ylabel("attitude error (deg)")
ax[1].set_xlabel("t (s)")
fig.suptitle("mjflap/Recover-v0: the per-beat LQR (solid) and open loop (dotted)")
fig.tight_layout()
fig.savefig(figure_path("gym_environments.png"), dpi=100)
print("wrote", figure_path("gym_environments.png"))
env.close()
