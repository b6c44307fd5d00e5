"""Speed of free flight: physics steps per second of the free-flight rig with both wings' air, environment
steps per second of its Gymnasium environment, and the time of a hover trim (and of its stability analysis),
for each vehicle preset in its own air; then the hover figures of each controller (10 s from ``mjflap
hover``'s default kick, ideal and noisy sensors) and the robustness and recovery trials
(``mjflap.vehicle.trials``: ``--trials`` of each, seeds from ``--seed``).

The step rate flies 200 beats of the nominal drive from the rest keyframe on one core, after a warm-up beat
(numba compilation excluded). The environment rate, per second of wall time and of process CPU time, is
mjflap/Hover-v0's (mjflap.vehicle.env: 500 Hz control, a step 2 ms of flight) from the orbit's start with the
orbit's drive (action 0), reset whenever the unstable orbit leaves the box (resets included), after a warm-up
step; it needs the gym extra. The trim and stability times are process CPU seconds, each from a fresh rig.
The trials are benchmark figures, not tests: 100 of each take minutes per vehicle and controller.

Run: python benchmarks/free_flight.py [--beats N] [--env-steps N] [--trials N] [--seed S] [--workers N]
     [--no-control]
"""
import argparse
import time

import numpy as np

from mjflap.vehicle.hover import hover
from mjflap.vehicle.model import PRESETS, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import stability
from mjflap.vehicle.trials import trials
from mjflap.vehicle.trim import trim


def _steps_per_second(rig: FreeFlightRig, beats: int) -> float:
    m, v = rig.model, rig.vehicle
    drive = v.nominal_drive()
    cmd = v.beat_commands(m, drive)
    th, dth, _ = v.beat_references(drive)
    q, qv = m.key("rest").qpos.copy(), np.zeros(m.nv)
    jq, jv = rig.joint_indices()
    q[jq], qv[jv] = th[0], dth[0]
    rig.set_state(q, qv)
    rig.fly(cmd)                                   # compiles (or loads) the loop
    rig.set_state(q, qv)
    many = np.tile(cmd, (beats, 1))
    t = time.perf_counter()
    rig.fly(many, every=v.steps_per_beat)
    return many.shape[0] / (time.perf_counter() - t)


def _env_steps_per_second(name: str, steps: int) -> tuple[float, float] | None:
    """(steps per second of wall time, per second of process CPU time), or None without the gym extra."""
    try:
        from mjflap.vehicle.env import HoverEnv
    except ImportError:                 # the gym extra is not installed
        return None
    env = HoverEnv(name, offset_mm=0.0, tilt_deg=0.0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)     # the orbit's drive
    env.reset(seed=0)
    env.step(action)
    t, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t), steps / (time.process_time() - cpu)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--beats", type=int, default=200)
    ap.add_argument("--env-steps", type=int, default=5000)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-control", action="store_true", help="speed and trim only")
    a = ap.parse_args()
    for name in PRESETS:
        rig = FreeFlightRig(Vehicle(name))
        rate = _steps_per_second(rig, a.beats)
        o = trim(rig=FreeFlightRig(Vehicle(name)))
        r = o.record
        cpu = time.process_time()
        s = stability(o, rig)
        stability_cpu = time.process_time() - cpu
        env_rate = _env_steps_per_second(name, a.env_steps)
        env_text = (f"{env_rate[0]:,.0f} ({env_rate[1]:,.0f} per CPU second; mjflap/Hover-v0, 500 Hz control: "
                    f"{1.0 / (500.0 * rig.timestep):.2f} physics steps each)" if env_rate is not None
                    else "(not measured: the gym extra, pip install '.[gym]', is not installed)")
        print(f"{name} ({rig.air.name} air, {rig.mass * 1e3:.2f} g, {rig.vehicle.f:.3f} Hz): "
              f"physics steps per second: {rate:,.0f}; environment steps per second: {env_text}")
        print(f"  trim: {r.cpu_s:.2f} s CPU, residual {r.residual:.2e}, {r.iterations} solver pass(es), "
              f"{r.beat_maps} beat maps; Theta_f {r.amplitude_deg:.3f} deg, offset {r.offset_deg:.4f} deg, "
              f"pitch {r.pitch_deg:.3f} deg; mean vertical force / weight - 1 = {r.vertical_force_over_weight - 1:.2e}")
        mu = np.abs(s.multipliers)
        print(f"  stability: {stability_cpu:.2f} s CPU, {s.record.beat_maps} beat maps; "
              f"|Floquet multipliers| > 1: {s.record.unstable} (largest {mu.max():.4f})")
    if a.no_control:
        return
    for name in PRESETS:
        for controller in ("lqr", "pid"):
            for sensors in ("ideal", "noisy"):
                h = hover(name, controller=controller, sensors=sensors).record
                print(f"{name} hover, {controller}, {sensors} sensors, 10 s from 3 mm and 3 deg: position RMS "
                      f"{1e3 * h.position_rms:.3f} mm, largest {1e3 * h.position_max:.3f} mm, tilt RMS "
                      f"{h.tilt_rms_deg:.3f} deg ({h.wall_s:.1f} s wall)")
            for kind in ("robustness", "recovery"):
                r = trials(kind, name, count=a.trials, seed=a.seed, controller=controller, workers=a.workers).record
                done = [t for t in r.trials if not t.diverged]
                worst = max((t.position_max_judged for t in done), default=float("nan"))
                print(f"{name} {kind}, {controller}, noisy sensors ({r.latency_ms:g} ms): {r.passed} of {r.count} "
                      f"passed, {r.diverged} diverged; largest judged position error {1e3 * worst:.1f} mm, tilt "
                      f"{max((t.tilt_max_judged_deg for t in done), default=float('nan')):.2f} deg "
                      f"({r.wall_s:.0f} s wall, {r.workers} workers)")


if __name__ == "__main__":
    main()
