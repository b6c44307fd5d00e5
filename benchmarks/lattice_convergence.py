"""Mesh convergence of the vortex lattice: mean lift and drag against M, N and the panel spacing.

The criterion (issue 27): doubling M and N moves mean lift and drag by at most 2 %. For each spacing
(``chordwise/spanwise``, the ``spacing`` and ``span_spacing`` options) this flies the base mesh M x N and
M x 2, N x 2 and both x 2, and prints each one's value, its change from the base in %, and the wall and
CPU time of the flight (CPU time: less sensitive than wall time to other jobs on a shared machine):

- ``--family``: the cross-check family of benchmarks/uvlm_crosscheck.py (its ``CASES``, flown as there
  through ``vortex_lattice.fly_rigid``, ``vortex-lattice-attached:friction=none``, 3 beats from rest):
  lift L and mean |D| over beat 3, N;
- ``--steady``: the steady lift slope of rectangular AR 4 and 8 plates (``vortex_lattice.steady_lift_slope``)
  at N = 8, 16, 32 for each spanwise spacing, and for uvlm_crosscheck's ``cosine_lattice`` (cosine edges
  both ways, collocation at mid-span), /rad;
- ``--rig``: the rig's own flight, as ``mjflap run --physics SPEC --cycles 10`` (``run_flapper``, 2
  settling + 10 measured beats), in ``vortex-lattice`` and ``vortex-lattice-attached``: the run's measured
  C_L and C_D (mean |drag| coefficient).

``--wake-lengths 4,8,12,24,48`` flies the default lattice instead with each kept wake length (the
``wake_chords`` option, mean chords of the fastest corner's travel) on the flights ``--family`` and ``--rig``
select (both without either), and prints each value, its change from the longest wake's in %, and the wall
and CPU time of the flight.

Without ``--family``, ``--steady`` or ``--rig`` all three run. The flights fly one after another (never
in parallel); numba's kernels are compiled (or loaded from its disk cache) by a short flight first, so
the times are the flights' own.

Run:  .venv/bin/python benchmarks/lattice_convergence.py [--family] [--steady] [--rig] [--cases A,E]
          [--spacings uniform/uniform,uniform/cosine] [--base 4x8] [--meshes M,N,MN] [--airs vortex-lattice]
      .venv/bin/python benchmarks/lattice_convergence.py --wake-lengths 4,8,12,24,48 [--family] [--rig]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import uvlm_crosscheck as xc  # noqa: E402
from lattice_mirror import parse_wake_lengths  # noqa: E402

from mjflap import KinematicParams, RunConfig  # noqa: E402
from mjflap.lab.runner import run_flapper  # noqa: E402

CRITERION = 2.0
"""%, the largest change of mean lift or drag that doubling M and N may make."""


MESHES = {"base": (1, 1), "M": (2, 1), "N": (1, 2), "MN": (2, 2)}
"""The meshes flown, as factors on the base mesh's (M, N): the base, M doubled, N doubled, both doubled."""


def meshes(M, N, which=tuple(MESHES)):
    """(label, M, N) of the meshes ``which`` (keys of MESHES; the base always first)."""
    return tuple((k, M * MESHES[k][0], N * MESHES[k][1]) for k in MESHES if k == "base" or k in which)


def spec_of(air, M, N, spacing, extra=""):
    chord, span = spacing.split("/")
    return f"{air}:M={M},N={N},spacing={chord},span_spacing={span}{extra}"


def timed(fn, *args):
    """(result, wall s, CPU s) of fn(*args)."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn(*args)
    return out, time.perf_counter() - w0, time.process_time() - c0


def family_case(name, spec):
    """(L, mean |D|) N over beat 3 of the cross-check case ``name`` flown with ``spec``."""
    pc = dict(xc.ptera_case(xc.CASES[name]), vInf_G=[xc.V_INF, 0.0, 0.0])
    t, L, D, Dopp, _ = xc.fly_mjflap(pc, spec)
    m = xc.beat_means(t, L, D, Dopp, xc.BEATS - 1)
    return m["L"], m["absD"]


def steady(aspects=(4, 8), M=4, Ns=(8, 16, 32)):
    """Print the steady lift slope (/rad) against N for each spanwise spacing and the mid-span cosine lattice."""
    import numpy as np

    from mjflap.aero import vortex_lattice as vl
    from mjflap.geometry.wing import Strips
    print(f"\nsteady lift slope (/rad), rectangular plates, M = {M}; Helmbold 2 pi A / (2 + sqrt(A^2 + 4))")
    for A in aspects:
        st = Strips(r=(np.arange(40) + 0.5) * A / 40, c=np.ones(40), dr=np.full(40, A / 40))
        print(f"AR {A}: Helmbold {2 * np.pi * A / (2 + np.sqrt(A * A + 4)):.4f}")
        for span in ("uniform", "tip", "cosine"):
            a = [vl.steady_lift_slope(st, M, n, span_spacing=span) for n in Ns]
            print(f"  span_spacing={span:<8} " + "  ".join(f"N={n}: {v:.4f}" for n, v in zip(Ns, a)), flush=True)
        with xc._replaced(vl, "build_lattice", xc.cosine_lattice):
            a = [vl.steady_lift_slope(st, M, n) for n in Ns]
        print("  cosine both ways, mid-span collocation (uvlm_crosscheck.cosine_lattice) "
              + "  ".join(f"N={n}: {v:.4f}" for n, v in zip(Ns, a)), flush=True)


def rig_flight(spec, cycles=10):
    """(C_L, C_D) measured on the rig's nominal flight in ``spec``."""
    m = run_flapper(KinematicParams(), config=RunConfig(physics=spec, cycles=cycles)).measured
    return m.CL, m.CD


def study(label, names, flight, spacings, M, N, value_names, which=tuple(MESHES)):
    """Fly every mesh of every spacing for each name; print a table; return the rows."""
    rows = []
    print(f"\n{label}: change from the base mesh in %; wall / CPU s per flight")
    print(f"{'case':<24} {'spacing':<16} {'mesh':<7} {value_names[0]:>9} {'%':>7} {value_names[1]:>9} {'%':>7} "
          f"{'wall s':>7} {'CPU s':>7}")
    for name in names:
        for spacing in spacings:
            base = None
            for mesh, m, n in meshes(M, N, which):
                (a, b), wall, cpu = timed(flight, name, m, n, spacing)
                base = (a, b) if base is None else base
                da, db = 100 * (a / base[0] - 1), 100 * (b / base[1] - 1)
                rows.append(dict(case=name, spacing=spacing, mesh=f"{m}x{n}", label=mesh, values=(a, b),
                                 change=(da, db), wall_s=wall, cpu_s=cpu))
                print(f"{name:<24} {spacing:<16} {f'{m}x{n}':<7} {a:9.4f} {da:+7.2f} {b:9.4f} {db:+7.2f} {wall:7.1f} "
                      f"{cpu:7.1f}", flush=True)
    return rows


def wake_study(label, names, flight, lengths, value_names):
    """Fly every kept wake length of ``lengths`` (mean chords), the longest first, for each name; print each
    value's change from the longest's; return the rows."""
    rows = []
    print(f"\n{label}: change from the longest wake's in %; wall / CPU s per flight")
    print(f"{'case':<24} {'wake_chords':>11} {value_names[0]:>9} {'%':>7} {value_names[1]:>9} {'%':>7} "
          f"{'wall s':>7} {'CPU s':>7}")
    for name in names:
        ref = None
        for W in sorted(lengths, reverse=True):
            (a, b), wall, cpu = timed(flight, name, W)
            ref = (a, b) if ref is None else ref
            da, db = 100 * (a / ref[0] - 1), 100 * (b / ref[1] - 1)
            rows.append(dict(case=name, wake_chords=W, values=(a, b), change=(da, db), wall_s=wall, cpu_s=cpu))
            print(f"{name:<24} {W:11g} {a:9.4f} {da:+7.2f} {b:9.4f} {db:+7.2f} {wall:7.1f} {cpu:7.1f}", flush=True)
    print("largest |change| from the longest wake's, over " + ", ".join(names) + ":")
    for W in sorted(lengths, reverse=True)[1:]:
        worst = max((max(abs(c) for c in r["change"]), r["case"]) for r in rows if r["wake_chords"] == W)
        print(f"  wake_chords {W:g}: {worst[0]:.2f} % ({worst[1]})")
    return rows


def verdict(rows, spacings):
    """Print, per spacing, the largest change of both doublings together and whether it meets CRITERION."""
    print(f"\nlargest |change| with M and N doubled together (criterion {CRITERION:g} %), and with each alone:")
    for spacing in spacings:
        sel = [r for r in rows if r["spacing"] == spacing]
        worst = {lab: max((max(abs(c) for c in r["change"]), r["case"]) for r in sel if r["label"] == lab)
                 for lab in ("M", "N", "MN") if any(r["label"] == lab for r in sel)}
        line = f"  {spacing:<16}"
        if "MN" in worst:
            line += (f" M, N x 2: {worst['MN'][0]:5.2f} % ({worst['MN'][1]}) -> "
                     f"{'meets' if worst['MN'][0] <= CRITERION else 'misses'} it;")
        for lab in ("M", "N"):
            if lab in worst:
                line += f" {lab} x 2 alone {worst[lab][0]:.2f} % ({worst[lab][1]})"
        print(line)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", action="store_true", help="the cross-check family (fly_rigid)")
    ap.add_argument("--steady", action="store_true", help="the steady lift slope against N and the spacing")
    ap.add_argument("--rig", action="store_true", help="the rig's own 10-beat flight (run_flapper)")
    ap.add_argument("--cases", default=",".join(xc.CASES), help="family cases (default: all)")
    ap.add_argument("--airs", default="vortex-lattice,vortex-lattice-attached", help="airs of the rig flights")
    ap.add_argument("--spacings", default="uniform/tip,uniform/cosine,uniform/uniform",
                    help="chordwise/spanwise spacings (the spacing and span_spacing options; the default lattice's "
                         "is uniform/tip)")
    ap.add_argument("--base", default="4x8", help="the base mesh MxN")
    ap.add_argument("--meshes", default=",".join(MESHES),
                    help="which meshes besides the base: M (M x 2), N (N x 2), MN (both x 2); default all")
    ap.add_argument("--wake-lengths", metavar="W,...",
                    help="fly the default lattice at each kept wake length (wake_chords, mean chords) instead")
    a = ap.parse_args(argv)
    if a.wake_lengths:
        lengths = parse_wake_lengths(a.wake_lengths)
        if lengths is None:
            print(f"--wake-lengths {a.wake_lengths}: each must lie in [0.5, 200] mean chords", file=sys.stderr)
            return 2
    M, N = (int(v) for v in a.base.split("x"))
    spacings, which = a.spacings.split(","), tuple(a.meshes.split(","))
    every = not (a.family or a.steady or a.rig)
    load = os.getloadavg()[0]
    print(f"machine: {os.cpu_count()} cores, 1-minute load average {load:.2f} at the start")
    t0 = time.perf_counter()
    if a.wake_lengths:
        if a.family or not a.rig:
            family_case("A", "vortex-lattice-attached:M=2,N=2,friction=none")                      # compile
            wake_study("family (fly_rigid, vortex-lattice-attached:friction=none,wake_chords=W, beat 3)",
                       a.cases.split(","),
                       lambda name, W: family_case(name, f"vortex-lattice-attached:friction=none,wake_chords={W:g}"),
                       lengths, ("L N", "|D| N"))
        if a.rig or not a.family:
            rig_flight("vortex-lattice", cycles=1)                                               # compile
            wake_study("rig flight (mjflap run --physics AIR:wake_chords=W --cycles 10, measured)", a.airs.split(","),
                       lambda air, W: rig_flight(f"{air}:wake_chords={W:g}"), lengths, ("C_L", "C_D"))
        print(f"\ntotal wall {time.perf_counter() - t0:.0f} s; 1-minute load average "
              f"{os.getloadavg()[0]:.2f} at the end")
        return 0
    if a.family or every:
        family_case("A", spec_of("vortex-lattice-attached", 2, 2, spacings[0], ",friction=none"))   # compile
        rows = study("family (fly_rigid, vortex-lattice-attached:friction=none, beat 3)", a.cases.split(","),
                     lambda name, m, n, sp: family_case(name, spec_of("vortex-lattice-attached", m, n, sp,
                                                                      ",friction=none")),
                     spacings, M, N, ("L N", "|D| N"), which)
        verdict(rows, spacings)
    if a.steady or every:
        steady()
    if a.rig or every:
        rig_flight("vortex-lattice", cycles=1)                                                   # compile
        rows = study("rig flight (mjflap run --physics SPEC --cycles 10, measured)", a.airs.split(","),
                     lambda air, m, n, sp: rig_flight(spec_of(air, m, n, sp)), spacings, M, N, ("C_L", "C_D"), which)
        verdict(rows, spacings)
    print(f"\ntotal wall {time.perf_counter() - t0:.0f} s; 1-minute load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
