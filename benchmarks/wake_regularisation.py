"""The vortex lattice's wake regularisation, parameter by parameter (docs/background/vortex-lattice.md,
Regularising the old wake).

Each ``--variants`` entry is a set of vortex-lattice options added to each flight's own spec ("" the
default; e.g. ``wake_step=0.25``, ``core=0.1``, ``viscous_core=100``), flown on:

- ``--theodorsen``: the nearly 2-D plunging plate of benchmarks/uvlm_theodorsen.py (AR 200, attached, no
  friction, 4 x 8): |C_L| and phase over the last cycle against Theodorsen's 2-D function, at ``--k``;
- ``--wing``: benchmarks/lattice_mirror.py's one-wing growth (4.): the paper-scale vehicle's trimmed beat on
  one wing, two buffers of which the second had its rotation moved 1e-12 rad at the first step, the growth
  per beat of their force difference (``--beats``);
- ``--family``: the cross-check family's cases (benchmarks/uvlm_crosscheck.py ``CASES``, ``--cases``) as
  benchmarks/lattice_convergence.py flies them: beat-3 lift L and mean |D|, N;
- ``--rig``: ``mjflap run --physics AIR:VARIANT --cycles 10``'s measured C_L and C_D, AIR ``--rig-air``
  (``vortex-lattice`` or ``vortex-lattice-attached``).

Every flight prints its wall and CPU time (the machine is shared: CPU time is the steadier of the two); a
blow-up prints as such. Flights run one after another; numba's kernels are loaded by a short flight first.

Run:  .venv/bin/python benchmarks/wake_regularisation.py --variants ",wake_step=0.25" [--theodorsen] [--wing]
          [--family] [--rig] [--rig-air vortex-lattice-attached] [--k 0.25,0.5,1] [--cases A] [--beats 10]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import lattice_convergence as lc  # noqa: E402
import uvlm_crosscheck as xc  # noqa: E402
import uvlm_theodorsen as th  # noqa: E402

from mjflap.errors import SimulationError  # noqa: E402


def _spec(base, variant):
    return f"{base},{variant}" if variant else base


def _options(variant):
    """{name: value} of a variant string ``a=1,b=2``: the panel counts M and N as int (the lattice takes
    only whole counts), every other option as float."""
    return {k: int(v) if k in ("M", "N") else float(v) for k, v in (p.split("=") for p in variant.split(",") if p)}


def theodorsen(variants, ks):
    print("\nTheodorsen: AR 200 plunging plate, vortex-lattice-attached:friction=none 4 x 8; |C_L| and phase "
          "against Theodorsen's 2-D function over the last cycle")
    print(f"{'variant':<36} {'k':>5} {'|C_L| %':>8} {'phase deg':>9} {'wall s':>7} {'CPU s':>7}")
    th.fly_mjflap(4, 1.0, "plunge")
    for variant in variants:
        for k in ks:
            ref = th.reference(k, "plunge", th.theodorsen(k))
            try:
                (t, cl, _), wall, cpu = lc.timed(th.fly_mjflap, 200.0, k, "plunge", _spec(th.MJ_DEFAULT, variant))
            except SimulationError as e:
                print(f"{variant or 'default':<36} {k:5g} blew up: {e}", flush=True)
                continue
            ea, ep = th.err(th.measure(t, cl, k, "plunge"), ref)
            print(f"{variant or 'default':<36} {k:5g} {ea:+8.1f} {ep:+9.2f} {wall:7.1f} {cpu:7.1f}", flush=True)


def wing(variants, beats):
    import lattice_mirror as lm

    from mjflap.vehicle.model import Vehicle
    from mjflap.vehicle.rig import FreeFlightRig
    from mjflap.vehicle.trim import trim
    rig = FreeFlightRig(Vehicle("paper-scale"), "vortex-lattice")
    orbit = trim(rig=rig)
    print(f"\none wing (lattice_mirror 4.), trim residual {orbit.record.residual:.1e}:")
    for variant in variants:
        c0 = time.process_time()
        lm.one_wing(rig, orbit, beats, cases=[_options(variant)])
        print(f"   ({time.process_time() - c0:.1f} s CPU)", flush=True)


def family(variants, cases):
    print("\nfamily (uvlm_crosscheck CASES, vortex-lattice-attached:friction=none, beat 3): L, mean |D| N")
    lc.family_case(cases[0], xc.MJ_DEFAULT)
    print(f"{'variant':<36} {'case':<5} {'L N':>9} {'|D| N':>9} {'wall s':>7} {'CPU s':>7}")
    for variant in variants:
        for name in cases:
            try:
                (L, D), wall, cpu = lc.timed(lc.family_case, name,
                                             _spec(xc.MJ_DEFAULT, variant))
            except SimulationError as e:
                print(f"{variant or 'default':<36} {name:<5} blew up: {e}", flush=True)
                continue
            print(f"{variant or 'default':<36} {name:<5} {L:9.4f} {D:9.4f} {wall:7.1f} {cpu:7.1f}", flush=True)


def rig(variants, cycles, air="vortex-lattice"):
    print(f"\nrig: mjflap run --physics {air}:VARIANT --cycles {cycles}, measured C_L, C_D")
    print(f"{'variant':<36} {'C_L':>8} {'C_D':>8} {'wall s':>7} {'CPU s':>7}")
    for variant in variants:
        spec = f"{air}:{variant}" if variant else air
        try:
            (CL, CD), wall, cpu = lc.timed(lc.rig_flight, spec, cycles)
        except SimulationError as e:
            print(f"{variant or 'default':<36} blew up: {e}", flush=True)
            continue
        print(f"{variant or 'default':<36} {CL:8.4f} {CD:8.4f} {wall:7.1f} {cpu:7.1f}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", default="", help="';'-separated option sets (an empty one: the default)")
    ap.add_argument("--theodorsen", action="store_true")
    ap.add_argument("--wing", action="store_true")
    ap.add_argument("--family", action="store_true")
    ap.add_argument("--rig", action="store_true")
    ap.add_argument("--rig-air", default="vortex-lattice", choices=("vortex-lattice", "vortex-lattice-attached"),
                    help="the rig's air for --rig")
    ap.add_argument("--k", default="0.25,0.5,1")
    ap.add_argument("--cases", default="A")
    ap.add_argument("--beats", type=int, default=10)
    ap.add_argument("--cycles", type=int, default=10)
    a = ap.parse_args(argv)
    variants = a.variants.split(";")
    t0 = time.perf_counter()
    if a.theodorsen:
        theodorsen(variants, [float(k) for k in a.k.split(",")])
    if a.wing:
        wing(variants, a.beats)
    if a.family:
        family(variants, a.cases.split(","))
    if a.rig:
        rig(variants, a.cycles, a.rig_air)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s wall", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
