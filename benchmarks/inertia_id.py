"""How much air load leaks into the identification flight's inertia (mjflap/lab/inertia_id.py), and
what the flight costs.

For each excitation amplitude (deg) and multi-sine period (s), the identification flight is flown
in the rig at the nominal point's timing (Re 18,326, Theta_f = 70 deg) three times, with the true
mass and COM and no F/T offset, so that only the air and the sensor differ: in vacuum, and in
each air given. The lab sees only the residual ratio; the truth columns (identified / true - 1
of the diagonal about B, and the leak: the identification in air minus the one in vacuum, both
relative to the truth) are what the residual should bound. Last, the wall time of the default
identification flight (median of 5, after one that compiles) and of a nominal run with and
without it.

Run: python benchmarks/inertia_id.py [--amplitudes 0.25,0.5,1,2,4,8] [--periods 0.05,0.1,0.2] [--airs paper]
"""
import argparse
import statistics
import time

import numpy as np

from mjflap.aero import get_model
from mjflap.geometry.kinematics import KinematicParams
from mjflap.geometry.wing import AIR_DENSITY, AIR_VISCOSITY, DEFAULT_PLANFORM, frequency_for_reynolds, load_planform
from mjflap.lab import imperfections
from mjflap.lab import inertia_id as ii
from mjflap.lab.rig import FlapperRig, timing_for
from mjflap.lab.runner import RunConfig, run_flapper


def _floats(s):
    return [float(v) for v in s.split(",")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--amplitudes", default="0.25,0.5,1,2,4,8")
    ap.add_argument("--periods", default="0.05,0.1,0.2")
    ap.add_argument("--airs", default="paper")
    a = ap.parse_args()
    planform = load_planform(DEFAULT_PLANFORM)
    strips = planform.strips(RunConfig().strips)
    f = frequency_for_reynolds(18326.0, KinematicParams().theta_f, strips, AIR_VISCOSITY)
    timing = timing_for(f)
    rig = FlapperRig(0.0, timestep=timing.timestep, planform=planform)
    truth = rig.wing_mass_properties()
    T = truth.inertia_about_origin()
    no_bias = imperfections.FTBias(0, enabled=False)

    def fly(air, ex):
        return ii.identify(rig, air, strips, AIR_DENSITY, timing.substeps, no_bias, np.zeros(6), truth.mass,
                           truth.com, 0, 0.0, excitation=ex)

    print("| air | amplitude deg | period s | residual ratio % | diag error % (xx, yy, zz) | leak % (xx, yy, zz) "
          "| condition |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for period in _floats(a.periods):
        for amp in _floats(a.amplitudes):
            ex = ii.Excitation(amplitude_deg=amp, period_s=period)
            vac = fly(None, ex)
            for name in ["vacuum"] + a.airs.split(","):
                r = vac if name == "vacuum" else fly(get_model(name), ex)
                err = 100 * (np.diag(r.inertia_B) / np.diag(T) - 1)
                leak = 100 * (np.diag(r.inertia_B) - np.diag(vac.inertia_B)) / np.diag(T)
                print(f"| {name} | {amp:g} | {period:g} | {100 * r.residual_ratio:.3f} | "
                      + ", ".join(f"{v:+.3f}" for v in err) + " | "
                      + ("-" if name == "vacuum" else ", ".join(f"{v:+.3f}" for v in leak))
                      + f" | {r.condition:.3f} |", flush=True)
    paper = get_model("paper")
    walls = []
    for _ in range(6):
        t0 = time.perf_counter()
        fly(paper, ii.Excitation())
        walls.append(time.perf_counter() - t0)
    runs = {}
    for label, kw in (("with", {}), ("without", {"inertia_id": False})):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            run_flapper(config=RunConfig(**kw))
            times.append(time.perf_counter() - t0)
        runs[label] = statistics.median(times)
    print(f"identification flight (default, paper air): median {statistics.median(walls[1:]):.3f} s wall; "
          f"nominal run (10 beats) with it {runs['with']:.2f} s, without {runs['without']:.2f} s")


if __name__ == "__main__":
    main()
