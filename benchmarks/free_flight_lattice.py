"""The paper-scale vehicle in the vortex lattice, against the issue's target (1 s of hover within 5 mm RMS, in
at most 10 min): the hover trim (every beat map from rest), the mean vertical force of the beats flown on from
the orbit as the wake grows, 1 s of hover from ``mjflap hover``'s default kick under the LQR of that orbit's beat
map (``mjflap hover --air vortex-lattice --seconds 1 --set-point orbit``), and the explicit coupling's ringing:
10 beats from the orbit's own start under the same LQR, and the same hover, on the plain coupling and with the
rotation hinges' added inertia split (``FreeFlightRig(split_added_inertia=True)``, with its own trim, stability
and LQR: ``mjflap hover ... --set-point orbit --split-added-inertia``), with wall and CPU times; and
the same LQR about the orbit's set point in its own grown wake (``wake_set_point``: its beats 4-16 flown with
the body put back each beat, one Newton step, or ``--iterations N``), its mean periodicity error before and
after, and its hover from the default kick; the LQR's linear closed loop driven by the orbit's grown-wake beat
errors (with and without their mean, the body's lateral part and the rest). ``--kicks`` also flies the default
kick's five sign changes about both set points (plain coupling); ``--position-scale`` weighs the LQR's position
error against another scale than ``control.POSITION_SCALE``.

Run: python benchmarks/free_flight_lattice.py [--beats N] [--iterations N] [--kicks] [--position-scale M]
"""
import argparse
import math
import time

import numpy as np

from mjflap.errors import SimulationError
from mjflap.vehicle.control import POSITION_SCALE, _clipped, beat_lqr, fly_hover
from mjflap.vehicle.hover import PATH_EVERY
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, DRIVE_INPUTS, perturbed_state, stability
from mjflap.vehicle.trim import periodicity_error, trim
from mjflap.vehicle.wake_set_point import LATERAL, WakeLqr, wake_set_point

TARGET_MM = 5.0
KICKS = ((1, 1, 1), (-1, 1, 1), (1, -1, 1), (1, 1, -1), (-1, -1, -1), (1, -1, -1))
"""The signs of the default kick's offset, roll and pitch: the default first."""


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    return f"{time.perf_counter() - t[0]:.1f} s wall, {time.process_time() - t[1]:.1f} s CPU"


def _hover_figures(orbit, flight):
    dist = np.linalg.norm(flight.qpos[:, :3] - orbit.qpos[:3], axis=1)
    tilt = np.degrees(np.linalg.norm(flight.deviation[:, 3:5], axis=1))
    return 1e3 * float(np.sqrt(np.mean(dist ** 2))), 1e3 * float(dist.max()), float(np.sqrt(np.mean(tilt ** 2)))


def _errors(errors, first):
    """The grown wake's beats' periodicity errors, ``first`` on: mean and standard deviation of the body's."""
    e = errors[first - 1:]
    m, sd = e.mean(axis=0), e.std(axis=0)
    return (f"x {1e3 * m[0]:+.3f} mm, z {1e3 * m[2]:+.3f} mm, pitch {math.degrees(m[4]):+.3f} deg, vx "
            f"{1e3 * m[10]:+.1f} mm/s, vz {1e3 * m[12]:+.1f} mm/s, q {m[14]:+.3f} rad/s (beat to beat: pitch "
            f"{math.degrees(sd[4]):.3f} deg, q {sd[14]:.3f} rad/s)")


def _floor(st, law, errors, beats):
    """(least, greatest) beat-start position RMS, mm, of the LQR's linear closed loop on the orbit's beat map
    driven by the grown wake's beat errors ``errors`` (k, n) in turn over ``beats`` beats from the orbit, each of
    the k cyclic orderings: what that disturbance alone leaves the per-beat controller."""
    keep, n = law.kept, law.kept.size
    A = np.block([[st.monodromy[np.ix_(keep, keep)], np.zeros((n, 3))], [np.eye(3, n), np.eye(3)]])
    B = np.vstack([st.drive[keep], np.zeros((3, st.drive.shape[1]))])
    closed = A - B @ np.hstack([law.gain, law.integral_gain])
    out = []
    for shift in range(len(errors)):
        x, pos = np.zeros(n + 3), []
        for k in range(beats):
            x = closed @ x + np.r_[errors[(k + shift) % len(errors)][keep], np.zeros(3)]
            pos.append(np.linalg.norm(x[:3]))
        out.append(1e3 * math.sqrt(np.mean(np.square(pos))))
    return min(out), max(out)


def _kicked(orbit, rig, law, kick, beats, signs):
    """(RMS, largest mm, tilt RMS deg) of a hover from ``kick`` with its offset, roll and pitch signed ``signs``,
    or the SimulationError's line."""
    d = kick.copy()
    d[0], d[3], d[4] = signs[0] * d[0], signs[1] * d[3], signs[2] * d[4]
    try:
        flight = fly_hover(orbit, rig, perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), d), beats, law,
                           every=PATH_EVERY)
    except SimulationError as e:
        return str(e)
    rms, big, tilt = _hover_figures(orbit, flight)
    return f"{rms:.2f} mm RMS, largest {big:.2f} mm, tilt RMS {tilt:.2f} deg"


def _wake_set_point(orbit, rig, st, law, kick, beats, a):
    """The LQR about the orbit's set point in its grown wake, against the orbit's own (plain coupling)."""
    t = _clock()
    sp = wake_set_point(orbit, rig, st, iterations=a.iterations)
    first, last = sp.beats
    print(f"wake set point ({a.iterations} Newton step(s), beats {first}-{last}): drive change "
          f"{', '.join(f'{math.degrees(x):+.3f}' for x in sp.drive)} deg ({', '.join(DRIVE_INPUTS)}), "
          f"start pitch {math.degrees(sp.state[4]):+.3f} deg; {_since(t)}")
    once = wake_set_point(orbit, rig, st, first=first, last=last) if a.iterations > 1 else None
    grown = (once or sp).errors[first - 1:]
    print(f"  the orbit's grown wake, mean error: {_errors((once or sp).errors, first)}")
    lateral = np.isin(np.arange(grown.shape[1]), [COORDINATES.index(c) for c in LATERAL])
    random = grown - grown.mean(axis=0)
    for what, e in (("its errors", grown), ("their mean removed", random),
                    ("the body's lateral part of that (y, roll, yaw, vy, p, r)", np.where(lateral, random, 0.0)),
                    ("the rest of it", np.where(lateral, 0.0, random))):
        lo, hi = _floor(st, law, e, beats)
        print(f"  the orbit's LQR, linear, driven by {what}: beat-start position RMS {lo:.2f}-{hi:.2f} mm over "
              f"{beats} beats ({len(e)} orderings)")
    t = _clock()
    start = perturbed_state((orbit.qpos, orbit.qvel, orbit.joint_acc), sp.state)
    rig.wake_start = None
    errors = []
    cmd = rig.vehicle.beat_commands(rig.model, _clipped(orbit.drive, sp.drive))
    for _ in range(last):
        rig.set_state(*start)
        rig.fly(cmd)
        errors.append(periodicity_error(start, rig.flight_state()))
        rig.wake_start = rig.wake_here()
    rig.wake_start = None
    print(f"  the set point's grown wake, mean error: {_errors(np.array(errors), first)} ({_since(t)})")
    t = _clock()
    verdict = _kicked(orbit, rig, WakeLqr(law, sp), kick, beats, KICKS[0])
    print(f"  hover {beats} beats about it from the default kick: {verdict}; {_since(t)}")
    if a.kicks:
        for signs in KICKS:
            t = _clock()
            print(f"  kick signs {signs}: orbit's set point {_kicked(orbit, rig, law, kick, beats, signs)}; wake set "
                  f"point {_kicked(orbit, rig, WakeLqr(law, sp), kick, beats, signs)} ({_since(t)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beats", type=int, default=3, help="beats flown on from the orbit (default 3)")
    ap.add_argument("--iterations", type=int, default=1, help="the wake set point's Newton steps (default 1)")
    ap.add_argument("--kicks", action="store_true", help="fly the six kicks about both set points")
    ap.add_argument("--position-scale", type=float, default=POSITION_SCALE,
                    help=f"m, the LQR's position scale (default {POSITION_SCALE:g}, the LQR's)")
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
    st = stability(orbit, rig)
    law = beat_lqr(orbit, st, position_scale=a.position_scale)
    print(f"stability and LQR: {_since(t)}")
    s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    kick = np.zeros(len(COORDINATES))
    kick[0], kick[3], kick[4] = 3e-3, math.radians(3.0), math.radians(3.0)      # mjflap hover's default
    beats = int(round(rig.vehicle.f))
    _wake_set_point(orbit, rig, st, law, kick, beats, a)
    for name, split in (("plain coupling", False), ("split added inertia", True)):
        flier = rig
        if split:
            flier = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice", split_added_inertia=True)
            t = _clock()
            orbit = trim(rig=flier)
            r = orbit.record
            law = beat_lqr(orbit, stability(orbit, flier), position_scale=a.position_scale)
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
