# %% [markdown]
# # A vehicle driven by the thorax, trimmed in hover
# The paper-scale vehicle with each wing driven through the paper's thorax (the shipped design,
# `models/thorax/designed.json`): the drive turns the excitation hinge, the flapping spring pulls the flap
# and the wing's rotation is passive, held by its spring, damper and clamp. The trim finds the excitation's
# amplitude and bias and the start state whose beat returns the vehicle to where it began, as
# `mjflap trim --actuation thorax --out runs/thorax-trim` does; the figure is the orbit's beat of the left
# wing: the commanded excitation, the flap it drives and the rotation no actuator turns. Then the orbit's
# stability in the vehicle's own 28 coordinates (its stability.png), and the per-beat LQR on the thorax
# drive's amplitude and bias per wing holding it after a 3 mm kick along x, as
# `mjflap hover --actuation thorax --tilt 0` does (a roll kick it does not hold: see the docs page).
# Last, the same orbit in the Gymnasium environment `mjflap/Hover-v0` with `actuation="thorax"` (the action:
# the thorax drive's four inputs), flown by the LQR as a policy and open loop.

# %%
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from _common import figure_path

from mjflap.vehicle.control import beat_lqr, fly_hover
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import perturbed_state, stability
from mjflap.vehicle.stability_figure import save_stability_figure
from mjflap.vehicle.trim import trim

# %% The thorax vehicle in the paper's air, and its hover orbit.
rig = FreeFlightRig(Vehicle("paper-scale", actuation="thorax"))
orbit = trim(rig=rig)
r = orbit.record
print(f"{r.thorax_design}: Theta_e {r.excitation_amplitude_deg:.4f} deg (the design drives "
      f"{rig.vehicle.thorax.theta_e_deg:.4f}), bias {r.excitation_bias_deg:.4f} deg; flap amplitude "
      f"{r.amplitude_deg:.3f} deg; passive rotation {r.rotation_range_deg[0]:.2f} to {r.rotation_range_deg[1]:.2f} deg")
print(f"residual {r.residual:.2e} in {r.beat_maps} beat maps ({r.cpu_s:.1f} s CPU); mean lift / weight "
      f"{r.vertical_force_over_weight:.6f}")

# %% The orbit's beat: excitation, flap and passive rotation of the left wing.
b = orbit.beat
phase = (b.t - b.t[0]) * rig.vehicle.f
fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(phase, np.degrees(b.qpos[:, orbit.excitation_qpos[0]]), label="excitation theta_e (driven)")
ax.plot(phase, np.degrees(b.qpos[:, orbit.joint_qpos[0]]), label="flap theta_f")
ax.plot(phase, np.degrees(b.qpos[:, orbit.joint_qpos[1]]), label="rotation theta_r (passive)")
star = rig.vehicle.thorax.theta_r_star_deg
for s in (-star, star):
    ax.axhline(s, color="0.6", lw=0.8, ls="--")
ax.set_xlabel("t / T")
ax.set_ylabel("angle (deg)")
ax.set_title(f"The thorax vehicle's hover orbit (Theta_e {r.excitation_amplitude_deg:.2f} deg; dashed: clamp "
             f"angle {star:.1f} deg)", fontsize=10)
ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3)
fig.tight_layout()
fig.savefig(figure_path("thorax_hover_trim.png"), dpi=100)
print("wrote", figure_path("thorax_hover_trim.png"))

# %% The orbit's stability: Floquet multipliers and damping derivatives (stability.json's figure).
s = stability(orbit, rig)
grows = [f"{m.modulus:.4f}" for m in s.record.multipliers if m.modulus > 1.0 + 1e-6]
print(f"{len(s.record.coordinates)} coordinates, drive inputs {', '.join(s.record.drive_inputs)}; multipliers "
      f"outside the unit circle: {', '.join(grows)} ({s.record.cpu_s:.1f} s CPU, step {s.record.step:g})")
print("wrote", save_stability_figure(s, figure_path("thorax_hover_stability.png")))

# %% The LQR on the thorax's four inputs, from 3 mm off the orbit along x, for 40 beats (2.1 s).
lqr = beat_lqr(orbit, s)
d = np.zeros(orbit.scales.size)
d[0] = 3e-3
flight = fly_hover(orbit, rig, perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d), 40, lqr)
att = np.degrees(flight.attitude_error)
print(f"LQR: position error {1e3 * flight.position_error[0]:.2f} mm -> {1e3 * flight.position_error[-1]:.3f} mm "
      f"in 40 beats; attitude RMS {math.sqrt(np.mean(att ** 2)):.3f} deg; Theta_e "
      f"{flight.drive[:, 0].min():.3f} to {flight.drive[:, 0].max():.3f} deg, bias {flight.drive[:, 1].min():.3f} "
      f"to {flight.drive[:, 1].max():.3f} deg")

# %% The same orbit as a Gymnasium environment (the `gym` extra): Hover-v0 on the thorax drive's four inputs,
# from up to 3 mm off the orbit in each axis and no tilt, under the LQR as a policy and open loop.
try:
    import gymnasium
except ImportError:
    gymnasium = None
    print("gymnasium is not installed (the gym extra): the environment is left out")
if gymnasium is not None:
    from mjflap.vehicle import env as E
    E.hover_orbit(rig, "paper-scale", rig.vehicle.preset.air, orbit=orbit)   # the environments reuse this trim
    env = gymnasium.make("mjflap/Hover-v0", actuation="thorax", tilt_deg=0.0).unwrapped
    policy = E.BeatLqrPolicy(env)
    for name, act in (("LQR", policy), ("open loop", None)):
        obs, info = env.reset(seed=0)
        first = None
        for _ in range(1000):                                  # 2 s
            obs, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32) if act is None else act())
            first = info["position_error"] if first is None else first
            if terminated:
                break
        print(f"Hover-v0 (thorax), {name}: action {env.action_space.shape}, observation "
              f"{env.observation_space.shape}; position error {1e3 * first:.2f} mm -> "
              f"{1e3 * info['position_error']:.2f} mm after {info['t']:.2f} s")
