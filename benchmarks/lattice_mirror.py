"""Where the paper-scale vehicle's left/right asymmetry in the vortex lattice comes from, and how fast it grows.

1. MuJoCo's kinematics at mirror-symmetric states (the orbit's beat): how far each right wing's world
   orientation is from the exact mirror of the left's, R_R = M R_L D (M = diag(1, -1, 1) the body's plane of
   symmetry, D = diag(-1, 1, 1) the wing frame's normal; ``models/vehicle/paper_scale.xml``).
2. The lattice kernel alone: one wing and its mirror fed exactly mirrored inputs (the joint angles, rates and
   accelerations negated, the body's velocity mirrored as a vector and its angular velocity as an axial one),
   each on its own buffer: their wrenches' departure from exact mirrors.
3. The vehicle's trimmed orbit flown open loop (no kick, mirror-symmetric drive) beat by beat, and the same
   with a deliberate roll of the start (1e-12 rad, 1e-9 rad and ``mjflap hover``'s default kick's 3 deg): the
   two wings' air wrenches' departure from mirrors (largest over the beat, of the largest wrench component),
   the body's roll, roll rate and lateral position at each beat's end.
4. One wing alone (no body, no mirror: the orbit's left-wing joint motion on the fixed rig's path), two buffers
   the second of which had its rotation angle moved by 1e-12 rad at the first step only: their forces'
   difference beat by beat, at the default lattice and with a larger core, a finer wake step and a short wake.
With ``--wake-lengths 4,8,12,24,48`` only 4. runs (after the trim), at the default lattice with each of these
kept wake lengths (``wake_chords``, mean chords), and then 5.: the same wing flown with the longest of them,
and at every 10th step of its second half the wash its wake induces at the lattice's collocation points
normal to the plate, all of it and that of the rings older than each shorter length (the rows past
round(W / wake_step)): their RMS over points and steps, over the whole wake's and over the fastest wing
corner's speed (what a wake cut at W leaves out, as the wake stood in the longer flight).

Growth per beat: the geometric mean of the beat-to-beat factors while the error lies within 1e-13 to 1e-3 of
its scale (before it saturates).

Run: python benchmarks/lattice_mirror.py [--beats N] [--wake-lengths W,...]
"""
import argparse
import math
import sys
import time

import mujoco
import numpy as np

from mjflap.aero import uvlm_core as core
from mjflap.aero.base import kernel_coeffs
from mjflap.aero.vortex_lattice import VortexLatticeModel
from mjflap.geometry.wing import AIR_DENSITY
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state
from mjflap.vehicle.trim import trim

MIRROR_WORLD = np.diag([1.0, -1.0, 1.0])
MIRROR_WING = np.diag([-1.0, 1.0, 1.0])
LINEAR = (1e-13, 1e-3)
SEEDS = (1e-12, 1e-9, math.radians(3.0))
WING_CASES = ({}, {"core": 0.5}, {"wake_step": 0.25}, {"wake_chords": 4.0})



def parse_wake_lengths(text: str) -> list | None:
    """``--wake-lengths W,...`` as floats (mean chords), or None if one is no number or outside [0.5, 200]."""
    try:
        lengths = [float(w) for w in text.split(",")]
    except ValueError:
        return None
    return lengths if all(0.5 <= w <= 200 for w in lengths) else None

def _growth(errors):
    """The geometric mean of the beat-to-beat factors of ``errors`` (relative) while within ``LINEAR``."""
    f = [b / a for a, b in zip(errors, errors[1:]) if LINEAR[0] <= a <= LINEAR[1] and LINEAR[0] <= b <= 10 * LINEAR[1]]
    return f"x{math.exp(np.mean(np.log(f))):.0f} per beat over {len(f)} beats" if f else "no growth measured"


def mirror_error(aero):
    """(n, 6) the right wing's wrench (wing frame) minus the left's mirrored: F a vector (x_w negated), the
    moment an axial one (y_w, z_w negated); ``aero`` (n, 2, 6) as ``FlightRecord.aero``."""
    left, right = aero[:, 0], aero[:, 1]
    return right - left * np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])


def mirrored_state(state):
    """The kernel state (13,) of the mirror wing: angles and their rates negated, the body's velocity a vector
    and its angular velocity an axial one under x_w -> -x_w."""
    out = state.copy()
    out[:6] = -state[:6]
    out[7], out[11], out[12] = -state[7], -state[11], -state[12]
    return out


def kinematics(rig, orbit):
    poses = rig.poses(orbit.beat.qpos, bodies=("left_wing", "right_wing"))
    worst, exact = 0.0, 0
    L, R = np.zeros(9), np.zeros(9)
    for ql, qr in zip(poses["left_wing"][1], poses["right_wing"][1]):
        mujoco.mju_quat2Mat(L, ql)
        mujoco.mju_quat2Mat(R, qr)
        e = np.abs(R.reshape(3, 3) - MIRROR_WORLD @ L.reshape(3, 3) @ MIRROR_WING).max()
        worst, exact = max(worst, e), exact + (e == 0.0)
    q = orbit.beat.qpos
    print(f"1. MuJoCo's kinematics along the orbit's beat ({q.shape[0]} states, the joints mirrored to "
          f"{max(np.abs(q[:, 7] + q[:, 9]).max(), np.abs(q[:, 8] + q[:, 10]).max()):.1e} rad): the right wing's "
          f"orientation departs from the left's mirror by up to {worst:.2e}, exact at {exact} states")


def kernel(rig, orbit, beats=3):
    st = rig.vehicle.strips
    geo = [np.ascontiguousarray(x, float) for x in (st.r, st.c, st.dr)]
    a, b = (kernel_coeffs(VortexLatticeModel(), st) for _ in range(2))
    q, v, dt = orbit.beat.qpos, orbit.beat.qvel, rig.timestep
    s, wa, wb, worst, scale = np.zeros(13), np.zeros(6), np.zeros(6), 0.0, 0.0
    n = q.shape[0]
    for i in range(beats * n):
        k = i % n
        s[0], s[1], s[2], s[5], s[6] = q[k, 8], v[k, 6], v[k, 7], q[k, 7], i * dt
        s[7:10], s[10:13] = (0.01, 0.02, -0.03), (0.3, -0.5, 0.2)       # any body motion, wing frame
        core.vortex_lattice_kernel(s, *geo, AIR_DENSITY, a, wa)
        core.vortex_lattice_kernel(mirrored_state(s), *geo, AIR_DENSITY, b, wb)
        worst = max(worst, np.abs(mirror_error(np.array([[wa, wb]]))).max())
        scale = max(scale, np.abs(wa).max())
    print(f"2. the lattice kernel, {beats} beats of one wing and its mirror on exactly mirrored inputs: wrench "
          f"departure from the mirror {worst:.1e} (of {scale:.3f} N)")


def vehicle(rig, orbit, beats):
    cmd = rig.vehicle.beat_commands(rig.model, orbit.drive)
    start = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    for seed in (0.0, *SEEDS):
        t = time.perf_counter()
        d = np.zeros(len(COORDINATES))
        d[COORDINATES.index("roll")] = seed
        rig.set_state(*(perturbed_state(start, d) if seed else start))
        errors, rows = [], []
        for b in range(beats):
            rec = rig.fly(cmd)
            errors.append(np.abs(mirror_error(rec.aero)).max() / np.abs(rec.aero).max())
            qpos, qvel = rig.state()
            roll = math.atan2(2 * (qpos[3] * qpos[4] + qpos[5] * qpos[6]), 1 - 2 * (qpos[4] ** 2 + qpos[5] ** 2))
            rows.append(f"   beat {b:2d}: wrench {errors[-1]:.1e}, roll {roll:+.1e} rad, p {qvel[3]:+.1e} rad/s, "
                        f"y {qpos[1]:+.1e} m")
        what = "no seed" if not seed else f"a roll of {seed:.3g} rad at the start"
        print(f"3. the vehicle's orbit, open loop, {what}: {_growth(errors)} "
              f"({time.perf_counter() - t:.1f} s wall)")
        print("\n".join(rows))


def one_wing(rig, orbit, beats, eps=1e-12, cases=WING_CASES):
    st = rig.vehicle.strips
    geo = [np.ascontiguousarray(x, float) for x in (st.r, st.c, st.dr)]
    q, v, dt = orbit.beat.qpos, orbit.beat.qvel, rig.timestep
    n = q.shape[0]
    for opts in cases:
        t = time.perf_counter()
        a, b = (kernel_coeffs(VortexLatticeModel(**opts), st) for _ in range(2))
        sa, wa, wb = np.zeros(13), np.zeros(6), np.zeros(6)
        diff, scale = np.zeros(beats), 0.0
        for i in range(beats * n):
            k = i % n
            sa[0], sa[1], sa[2], sa[5], sa[6] = q[k, 8], v[k, 6], v[k, 7], q[k, 7], i * dt
            sb = sa.copy()
            if i == 0:
                sb[0] += eps
            core.vortex_lattice_kernel(sa, *geo, AIR_DENSITY, a, wa)
            core.vortex_lattice_kernel(sb, *geo, AIR_DENSITY, b, wb)
            scale = max(scale, np.abs(wa[:3]).max())
            diff[i // n] = max(diff[i // n], np.abs(wa[:3] - wb[:3]).max())
        rel = diff / scale
        name = ", ".join(f"{k}={x:g}" for k, x in opts.items()) or "the default lattice"
        print(f"4. one wing, {name}, its rotation moved {eps:g} rad at the first step: {_growth(list(rel))}; "
              f"force difference by beat {' '.join(f'{x:.0e}' for x in rel)} of the largest force "
              f"({time.perf_counter() - t:.1f} s wall)")


def old_wash(rig, orbit, beats, lengths):
    st = rig.vehicle.strips
    geo = [np.ascontiguousarray(x, float) for x in (st.r, st.c, st.dr)]
    q, v, dt = orbit.beat.qpos, orbit.beat.qvel, rig.timestep
    n, longest = q.shape[0], max(lengths)
    t = time.perf_counter()
    model = VortexLatticeModel(wake_chords=longest)
    buf = kernel_coeffs(model, st)
    view = core.views(buf)
    s, w, Rs = np.zeros(13), np.zeros(6), np.zeros((3, 3))
    cuts = sorted(W for W in lengths if W < longest)
    rows = [int(round(W / model.wake_step)) for W in cuts]
    sq = np.zeros(len(cuts) + 1)
    speed2, samples = 0.0, 0
    for i in range(beats * n):
        k = i % n
        s[0], s[1], s[2], s[5], s[6] = q[k, 8], v[k, 6], v[k, 7], q[k, 7], i * dt
        core.vortex_lattice_kernel(s, *geo, AIR_DENSITY, buf, w)
        if i < beats * n // 2 or i % 10:
            continue
        core.flapper_pose(s[5], s[0], Rs)
        pts = np.ascontiguousarray(view.col @ Rs.T)                 # the body never moves: inertial = Rs p
        normal = Rs[:, 0]                                           # the plate's normal, x_w
        K = int(buf[core.I_K])
        X, G = np.ascontiguousarray(view.te[:K + 1]), np.ascontiguousarray(view.te_gamma[:K])
        for j, a in enumerate([0, *rows]):
            u = np.zeros_like(pts)
            core.grid_induce(X, G, int(buf[core.I_N]), a, K, pts, pts.shape[0], buf[core.I_CORE2], u)
            sq[j] += np.sum((u @ normal) ** 2)
        speed2 += buf[core.I_VMAX] ** 2 * pts.shape[0]
        samples += pts.shape[0]
    rms = np.sqrt(sq / samples)
    print(f"5. one wing, wake_chords={longest:g}, {beats} beats: the normal wash of its whole wake at the lattice "
          f"{rms[0]:.3f} m/s RMS ({rms[0] / math.sqrt(speed2 / samples):.3f} of the fastest corner's speed, "
          f"{time.perf_counter() - t:.1f} s wall); of the rings older than")
    for W, r, x in zip(cuts, rows, rms[1:]):
        print(f"   {W:g} mean chords (rows {r} on): {x:.4f} m/s RMS, {x / rms[0]:.3f} of the whole wake's, "
              f"{x / math.sqrt(speed2 / samples):.4f} of the corner's speed")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beats", type=int, default=10, help="beats flown in 3. and 4. (default 10)")
    ap.add_argument("--wake-lengths", metavar="W,...",
                    help="only 4., at each of these kept wake lengths (wake_chords, mean chords)")
    a = ap.parse_args()
    lengths = parse_wake_lengths(a.wake_lengths) if a.wake_lengths else []
    if lengths is None:
        print(f"--wake-lengths {a.wake_lengths}: each must lie in [0.5, 200] mean chords", file=sys.stderr)
        sys.exit(2)
    total = time.perf_counter()
    rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    t = time.perf_counter()
    orbit = trim(rig=rig)
    print(f"trim: residual {orbit.record.residual:.2e} ({time.perf_counter() - t:.1f} s wall)")
    if lengths:
        one_wing(rig, orbit, a.beats, cases=[{"wake_chords": w} for w in lengths])
        old_wash(rig, orbit, a.beats, lengths)
    else:
        kinematics(rig, orbit)
        kernel(rig, orbit)
        vehicle(rig, orbit, a.beats)
        one_wing(rig, orbit, a.beats)
    print(f"total: {time.perf_counter() - total:.1f} s wall")


if __name__ == "__main__":
    main()
