"""The paper-scale vehicle in the vortex lattice, against the issue's target (1 s of hover within 5 mm RMS, in
at most 10 min): the hover trim (every beat map from rest), the mean vertical force of the beats flown on from
the orbit as the wake grows, 1 s of hover from ``mjflap hover``'s default kick under the LQR of that orbit's beat
map (the flight ``mjflap hover --air vortex-lattice --seconds 1`` flies), and the explicit coupling's ringing:
10 beats from the orbit's own start under the same LQR, and the same hover, on the plain coupling and with the
rotation hinges' added inertia split (``FreeFlightRig(split_added_inertia=True)``, with its own trim, stability
and LQR: ``mjflap hover --air vortex-lattice --seconds 1 --split-added-inertia``), with wall and CPU times.

Run: python benchmarks/free_flight_lattice.py [--beats N]
"""
import argparse
import math
import time

import numpy as np

from mjflap.errors import SimulationError
from mjflap.vehicle.control import beat_lqr, fly_hover
from mjflap.vehicle.hover import PATH_EVERY
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state, stability
from mjflap.vehicle.trim import trim

TARGET_MM = 5.0


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    return f"{time.perf_counter() - t[0]:.1f} s wall, {time.process_time() - t[1]:.1f} s CPU"


def _hover_figures(orbit, flight):
    dist = np.linalg.norm(flight.qpos[:, :3] - orbit.qpos[:3], axis=1)
    tilt = np.degrees(np.linalg.norm(flight.deviation[:, 3:5], axis=1))
    return 1e3 * float(np.sqrt(np.mean(dist ** 2))), 1e3 * float(dist.max()), float(np.sqrt(np.mean(tilt ** 2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beats", type=int, default=3, help="beats flown on from the orbit (default 3)")
    a = ap.parse_args()
    total = _clock()
    rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    t = _clock()
    orbit = trim(rig=rig)
    r = orbit.record
    print(f"trim: residual {r.residual:.2e}, {r.iterations} solver passes, {r.beat_maps} beat maps, {_since(t)}; "
          f"amplitude {r.amplitude_deg:.3f} deg, offset {r.offset_deg:.3f} deg")
    rig.set_state(orbit.qpos, orbit.qvel, orbit.joint_acc)
    cmd = rig.vehicle.beat_commands(rig.model, orbit.drive)
    for b in range(a.beats):
        t = _clock()
        rec = rig.fly(cmd)
        drift = 1e3 * np.linalg.norm(rig.state()[0][:3] - orbit.qpos[:3])
        print(f"beat {b}: mean vertical force / weight {rec.mean_force[2] / rig.weight:.4f}, mean pitch moment "
              f"{rec.mean_moment[1]:+.2e} N m, {drift:.2f} mm from the start, {_since(t)}")
    t = _clock()
    law = beat_lqr(orbit, stability(orbit, rig))
    print(f"stability and LQR: {_since(t)}")
    s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    kick = np.zeros(len(COORDINATES))
    kick[0], kick[3], kick[4] = 3e-3, math.radians(3.0), math.radians(3.0)      # mjflap hover's default
    beats = int(round(rig.vehicle.f))
    for name, split in (("plain coupling", False), ("split added inertia", True)):
        flier = rig
        if split:
            flier = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice", split_added_inertia=True)
            t = _clock()
            orbit = trim(rig=flier)
            r = orbit.record
            law = beat_lqr(orbit, stability(orbit, flier))
            s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
            print(f"{name}: trim (from the plain coupling's orbit, trimmed again) residual {r.residual:.2e}, "
                  f"{r.beat_maps} beat maps, amplitude {r.amplitude_deg:.3f} deg, offset {r.offset_deg:.3f} deg; "
                  f"with its stability and LQR {_since(t)}")
        t = _clock()
        try:
            fly_hover(orbit, flier, s_star, 10, law)
            print(f"{name}: 10 beats from the orbit's start under its LQR flew, {_since(t)}")
        except SimulationError as e:
            print(f"{name}: 10 beats from the orbit's start under its LQR: {e} ({_since(t)})")
        t = _clock()
        try:
            flight = fly_hover(orbit, flier, perturbed_state(s_star, kick), beats, law, every=PATH_EVERY)
        except SimulationError as e:
            print(f"{name}: hover 1 s: {e} ({_since(t)})")
            continue
        rms, big, tilt = _hover_figures(orbit, flight)
        verdict = "met" if rms <= TARGET_MM else "NOT met"
        print(f"{name}: hover {beats} beats: position error RMS {rms:.2f} mm, largest {big:.2f} mm, tilt RMS "
              f"{tilt:.2f} deg; differential {flight.drive[:, 2].min():+.1f} to {flight.drive[:, 2].max():+.1f} deg; "
              f"{_since(t)}; target RMS <= {TARGET_MM:g} mm {verdict}")
    print(f"total: {_since(total)} (coupling sub-iterations: none, the coupling is explicit)")


if __name__ == "__main__":
    main()
