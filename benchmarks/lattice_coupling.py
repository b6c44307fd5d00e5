"""The paper-scale vehicle's 1 s hover in the vortex lattice on the explicit and the iterated coupling
(``FreeFlightRig(coupling=)``), against the issue's target (RMS position error <= 5 mm in <= 10 min): for each
coupling asked, the trim (the iterated rig's from the explicit orbit), the stability and the per-beat LQR of its
own orbit (``--position-scale`` weighs its position error against another scale than ``control.POSITION_SCALE``),
about the orbit's start or its set point in its own grown wake (``--set-point wake``), flown from
``mjflap hover``'s default kick and its sign changes (``--kicks N``: the first N of the six), each with its RMS and
largest position error or the line it failed with, the air evaluations per physics step, the steps above the
tolerance, wall and CPU times. ``--design explicit`` designs the iterated rig's LQR (and set point) on the
explicit rig's orbit instead (its own trim still flown).

Run: python benchmarks/lattice_coupling.py [--couplings explicit,iterated] [--set-point orbit|wake]
     [--kicks N] [--position-scale M] [--design own|explicit]
"""
import argparse
import math
import os
import sys

import numpy as np

from mjflap.errors import SimulationError
from mjflap.vehicle.control import POSITION_SCALE, beat_lqr, fly_hover
from mjflap.vehicle.hover import PATH_EVERY
from mjflap.vehicle.model import Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import COORDINATES, perturbed_state, stability
from mjflap.vehicle.trim import trim
from mjflap.vehicle.wake_set_point import WakeLqr, wake_set_point

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from free_flight_lattice import KICKS, TARGET_MM, _clock, _since  # noqa: E402  (the same kicks and clocks)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--couplings", default="explicit,iterated")
    ap.add_argument("--set-point", default="orbit", choices=("orbit", "wake"))
    ap.add_argument("--kicks", type=int, default=6)
    ap.add_argument("--position-scale", type=float, default=POSITION_SCALE)
    ap.add_argument("--design", default="own", choices=("own", "explicit"))
    a = ap.parse_args()
    total = _clock()
    kick = np.zeros(len(COORDINATES))
    kick[0], kick[3], kick[4] = 3e-3, math.radians(3.0), math.radians(3.0)      # mjflap hover's default
    designed = None
    for coupling in a.couplings.split(","):
        t = _clock()
        rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice", coupling=coupling)
        orbit = trim(rig=rig)
        r = orbit.record
        print(f"{coupling}: trim residual {r.residual:.2e}, {r.beat_maps} beat maps, amplitude "
              f"{r.amplitude_deg:.3f} deg, offset {r.offset_deg:.3f} deg; {_since(t)}", flush=True)
        t = _clock()
        if a.design == "explicit" and designed is not None:
            law = designed
            print(f"{coupling}: the explicit rig's LQR{' and set point' if a.set_point == 'wake' else ''}", flush=True)
        else:
            st = stability(orbit, rig)
            law = beat_lqr(orbit, st, position_scale=a.position_scale)
            if a.set_point == "wake":
                law = WakeLqr(law, wake_set_point(orbit, rig, st))
            print(f"{coupling}: stability, LQR (position scale {a.position_scale:g} m)"
                  f"{' and wake set point' if a.set_point == 'wake' else ''}: {_since(t)}", flush=True)
        if coupling == "explicit":
            designed = law
        s_star = (orbit.qpos, orbit.qvel, orbit.joint_acc)
        beats = int(round(rig.vehicle.f))
        rms_all = []
        for signs in KICKS[:a.kicks]:
            d = kick.copy()
            d[0], d[3], d[4] = signs[0] * d[0], signs[1] * d[3], signs[2] * d[4]
            t = _clock()
            before = rig.coupling_counts()
            try:
                flight = fly_hover(orbit, rig, perturbed_state(s_star, d), beats, law, every=PATH_EVERY)
                dist = np.linalg.norm(flight.qpos[:, :3] - orbit.qpos[:3], axis=1)
                rms = 1e3 * float(np.sqrt(np.mean(dist ** 2)))
                rms_all.append(rms)
                verdict = f"{rms:.2f} mm RMS, largest {1e3 * dist.max():.2f} mm"
            except SimulationError as e:
                verdict = str(e)
            c = rig.coupling_counts().since(before)
            print(f"  {coupling}, kick signs {signs}: {verdict}; {c.mean:.2f} air evaluations a step (most "
                  f"{c.most}), {c.unconverged} steps above the tolerance; {_since(t)}", flush=True)
        if rms_all:
            print(f"{coupling}: {len(rms_all)} of {a.kicks} flew, RMS {min(rms_all):.2f}-{max(rms_all):.2f} mm, "
                  f"mean {np.mean(rms_all):.2f} mm; {sum(x <= TARGET_MM for x in rms_all)} within {TARGET_MM:g} mm",
                  flush=True)
    print(f"total: {_since(total)}")


if __name__ == "__main__":
    main()
