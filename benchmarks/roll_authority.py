"""Roll authority of wingbeat-modulation inputs about a vehicle's hover orbit: how much one beat of each
candidate input changes the body's roll rate, per degree and over the input's whole range, against how much
a side speed changes it (the coupling that rolls a side-slipping vehicle further into its tilt).

    python benchmarks/roll_authority.py [--vehicle paper-scale|hummingbird|both]

For each preset: trim the orbit, take its linear beat map (``mjflap.vehicle.stability``: Phi's row p,
column vy, the side-speed coupling), then fly one beat from the orbit's start with each candidate input
changed, left wing against right (a differential, so that a mirror-symmetric change cancels):

- differential amplitude: left Theta_f minus right (``WingDrive.differential_deg``, shipped);
- differential rotation phase: the left wing's rotation advance minus the right's, in deg of the beat's phase
  (``WingDrive.rotation_phase_differential_deg``, shipped);
- differential rotation amplitude: left Theta_r minus right, each wing's Eq. 18 clip levels raised by +-d/2,
  its angles of attack lowered by as much (built here from ``KinematicParams``);
- differential stroke offset: left offset minus right (built here);
- differential split-cycle: the left wing's downstroke share of the beat minus the right's, in % of the beat,
  each wing's flap and rotation flown on a phase warped piecewise linearly (built here).

Printed per input: the one-beat change of the roll rate p per degree (central difference, +-1e-3), of the
side speed vy and the yaw rate r; the change at the input's whole range (one beat from the orbit, nonlinear);
the same beat flown in vacuum (the wings' inertia alone, no air) at the whole range; and the side speed whose
coupling cancels the whole range's roll-rate change. Input ranges: each wing's amplitude within (0, 90] deg;
each wing's rotation advance within 30 deg (Eqs. 17-18's phi_r span); each wing's angle of attack within
[1, 69] deg about its 35 deg; each wing's stroke within +-90 deg; each wing's downstroke share within
40-60 %.
"""
from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from mjflap.geometry.kinematics import beat_reference
from mjflap.vehicle.model import MIRROR, ROTATION_PHASE_LIMIT_DEG, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, stability
from mjflap.vehicle.state import periodicity_error
from mjflap.vehicle.trim import trim

P, VY, R = (COORDINATES.index(c) for c in ("p", "vy", "r"))


def _wing(v: Vehicle, amp: float, off: float = 0.0, dalpha: float = 0.0, split: float = 0.0) -> tuple:
    """One wing's (theta_f, theta_r, dtheta_f, dtheta_r) on the physics grid, before the mirror: Eqs. 17-18 at
    Theta_f ``amp`` deg, offset ``off`` deg, angles of attack changed by ``dalpha`` deg, and the downstroke's
    share of the beat (1 + ``split``) / 2."""
    N, k = v.steps_per_beat, v.kinematics
    p = replace(k, theta_f_deg=amp, alpha_d_deg=k.alpha_d_deg + dalpha, alpha_u_deg=k.alpha_u_deg + dalpha)
    if split == 0.0:
        m = beat_reference(p, v.f, N, 0)
        return m.theta_f + math.radians(off), m.theta_r, m.dtheta_f, m.dtheta_r
    M = 16 * N
    fine = beat_reference(p, v.f, M, 0)       # the nominal beat on a fine phase grid
    # the downstroke is the nominal phase [-1/4, 1/4) (mid-downstroke at 0); flown in (1 + split) / 2 of the beat
    a = 0.25 * (1.0 + split)
    since = (np.arange(N) / N + a) % 1.0       # time since the downstroke began, in beats
    down = since < 2.0 * a
    phase = np.where(down, -0.25 + since * 0.25 / a, 0.25 + (since - 2.0 * a) * 0.5 / (1.0 - 2.0 * a))
    rate = np.where(down, 0.25 / a, 0.5 / (1.0 - 2.0 * a))
    at = lambda x: np.interp((phase % 1.0) * M, np.arange(M + 1), np.r_[x, x[0]])     # noqa: E731
    return (at(fine.theta_f) + math.radians(off), at(fine.theta_r), at(fine.dtheta_f) * rate,
            at(fine.dtheta_r) * rate)


def _commands(rig: FreeFlightRig, left: dict, right: dict) -> np.ndarray:
    """(N, nu) the servos' commands of a beat whose wings fly ``_wing(**left)`` and ``_wing(**right)``, as
    ``Vehicle.beat_commands`` makes them (theta + kv dtheta / kp, the right wing mirrored)."""
    v, m = rig.vehicle, rig.model
    g = v.servo_gains(m)
    cmd = np.zeros((v.steps_per_beat, m.nu))
    for w, (sign, args) in enumerate(zip(MIRROR, (left, right))):
        thf, thr, dthf, dthr = _wing(v, **args)
        for j, (th, dth) in enumerate(((thf, dthf), (thr, dthr))):
            jj = 2 * w + j
            cmd[:, m.actuator(v.joint_names()[jj]).id] = sign * (th + g[jj, 1] * dth / g[jj, 0])
    return cmd


def measure(name: str) -> None:
    v = Vehicle(name)
    rig, vacuum = FreeFlightRig(v), FreeFlightRig(v, None)
    t0 = time.perf_counter()
    orbit = trim(rig=rig)
    st = stability(orbit, rig)
    wall = time.perf_counter() - t0
    s0 = (orbit.qpos, orbit.qvel, orbit.joint_acc)
    A, O = orbit.drive.amplitude_deg, orbit.drive.offset_deg
    coupling = st.monodromy[P, VY]

    def beat(r, cmd):
        r.set_state(*s0)
        r.fly(cmd)
        return periodicity_error(s0, r.flight_state())

    def library(**fields):
        return lambda r: r.vehicle.beat_commands(r.model, replace(orbit.drive, **fields))

    room = 2.0 * min(90.0 - A, A) - 1e-3
    alpha = v.kinematics.alpha_d_deg
    candidates = [
        ("differential amplitude (deg)", room, lambda x: library(differential_deg=x)),
        ("differential rotation phase (deg of phase)", ROTATION_PHASE_LIMIT_DEG,
         lambda x: library(rotation_phase_differential_deg=x)),
        ("differential rotation amplitude (deg)", 2.0 * (alpha - 1.0),
         lambda x: lambda r: _commands(r, dict(amp=A, off=O, dalpha=-x / 2), dict(amp=A, off=O, dalpha=x / 2))),
        ("differential stroke offset (deg)", 2.0 * (90.0 - A),
         lambda x: lambda r: _commands(r, dict(amp=A, off=O + x / 2), dict(amp=A, off=O - x / 2))),
        ("differential split-cycle (% of the beat)", 20.0,
         lambda x: lambda r: _commands(r, dict(amp=A, off=O, split=x / 100), dict(amp=A, off=O, split=-x / 100))),
    ]
    print(f"{name} ({rig.air.name} air): Theta_f {A:.3f} deg; trim and stability {wall:.1f} s wall; side-speed "
          f"coupling Phi[p, vy] {coupling:+.3f} rad/s a beat per m/s")
    print(f"  {'input':44s} {'dp/deg':>9s} {'dvy/deg':>10s} {'dr/deg':>9s} {'range':>7s} {'dp(range)':>10s} "
          f"{'vacuum':>8s} {'cancelled by':>13s}")
    for label, full, make in candidates:
        h = 1e-3
        d = (beat(rig, make(h)(rig)) - beat(rig, make(-h)(rig))) / (2.0 * h)
        dp = beat(rig, make(full)(rig))[P]
        dv = beat(vacuum, make(full)(vacuum))[P]
        print(f"  {label:44s} {d[P]:+9.4f} {d[VY]:+10.2e} {d[R]:+9.4f} {full:7.2f} {dp:+10.3f} {dv:+8.3f} "
              f"{abs(dp / coupling):10.2f} m/s")
    both = beat(rig, library(differential_deg=room, rotation_phase_differential_deg=ROTATION_PHASE_LIMIT_DEG)(rig))
    print(f"  both shipped differentials at their whole range together: dp {both[P]:+.3f} rad/s a beat, cancelled "
          f"by {abs(both[P] / coupling):.2f} m/s of side speed")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="both", choices=("paper-scale", "hummingbird", "both"))
    a = ap.parse_args(argv)
    for name in (("paper-scale", "hummingbird") if a.vehicle == "both" else (a.vehicle,)):
        measure(name)


if __name__ == "__main__":
    main()
