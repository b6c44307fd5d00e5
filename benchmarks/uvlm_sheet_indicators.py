"""Instability indicators of the vortex lattice's free wake, beat by beat, on the crosscheck's flat plates.

With the wake step and the core quartered (wake_step 0.125, core 0.05 mean chords) the sheet of some of the
cross-check's cases goes unstable without tripping the blow-up guard (a wake point faster than
``blowup_factor`` times the fastest wing corner; docs/validation-uvlm.md). This flies those flights, their
default and their halved twins step by step through ``uvlm_core.step`` (the kernel ``fly_rigid``
runs), and prints, per beat, the largest value of each candidate indicator:

- ``guard``: the guard's own ratio, the fastest wake point / the fastest wing corner (at every wake step;
  the wake's velocities recomputed on the wake just shed, bound lattice included, as ``_wake_step`` does);
- ``G_wake/G_bound``: the largest |wake ring strength| / the largest |bound ring strength|, at every step;
- ``dF``: the largest step-to-step change of the force |F_k - F_k-1|, over the beat's rms |F|;
- ``KE``: the wake's kinetic-energy proxy, the mean squared wake-point speed / the fastest corner's squared;
- ``stretch``: the longest wake filament (chordwise or spanwise segment) over its spacing at release
  (``wake_step`` mean chords), at every wake step;
- ``wash``: the wake's largest normal wash at the collocation points / the fastest corner's speed, at every
  wake step;
and the beat's mean |D| against the default flight's. ``--rig``: the guard's ratio and KE on the rig's nominal
flight instead. What they say: docs/background/vortex-lattice.md (An unstable refined sheet that the guard
does not stop).

Run (one core; wall times measured: the docs page above):

    .venv/bin/python benchmarks/uvlm_sheet_indicators.py [--cases A,D,F] [--variants default,half,quarter]
    .venv/bin/python benchmarks/uvlm_sheet_indicators.py --rig
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import uvlm_crosscheck as xc  # noqa: E402

from mjflap.aero import get_model  # noqa: E402
from mjflap.aero import uvlm_core as core  # noqa: E402
from mjflap.aero import vortex_lattice as vl  # noqa: E402

VARIANTS = {
    "default": (xc.MJ_DEFAULT, 1000),
    "half": (xc.MJ_DEFAULT + ",wake_step=0.25,core=0.1", 1000),
    "quarter": (xc.MJ_DEFAULT + ",wake_step=0.125,core=0.05", 1000),
    "quarter2000": (xc.MJ_DEFAULT + ",wake_step=0.125,core=0.05", 2000),
    "quarter4000": (xc.MJ_DEFAULT + ",wake_step=0.125,core=0.05", 4000),
    "quarterN16": (xc.MJ_DEFAULT + ",wake_step=0.125,core=0.05,N=16", 1000),
}
NAMES = ("guard", "G_wake/G_bound", "dF", "KE", "stretch", "wash")


def wake_speeds(buf, Rm, X0):
    """(K (N+1),) m/s: the induced speed at every free wake point (bound lattice and wake), as _wake_step."""
    M, N, K = int(buf[core.I_M]), int(buf[core.I_N]), int(buf[core.I_K])
    v = core.views(buf)
    np1 = N + 1
    pts = np.ascontiguousarray(v.te[1:K + 1].reshape(-1, 3))
    vel = np.zeros_like(pts)
    bv = (v.verts.reshape(-1, 3) @ Rm.T + X0).reshape(M + 1, np1, 3)
    core.grid_induce(bv, v.gamma.reshape(M, N).copy(), N, 0, M, pts, pts.shape[0], buf[core.I_CORE2], vel)
    core.grid_induce(v.te, v.te_gamma, N, 0, K, pts, pts.shape[0], buf[core.I_CORE2], vel)
    return np.sqrt(np.sum(vel * vel, axis=1))


def wake_wash(buf, Rm, X0):
    """The largest |normal velocity| the whole wake induces at the collocation points, m/s."""
    N, K = int(buf[core.I_N]), int(buf[core.I_K])
    v = core.views(buf)
    pts = np.ascontiguousarray(v.col @ Rm.T + X0)
    vel = np.zeros_like(pts)
    core.grid_induce(v.te, v.te_gamma, N, 0, K, pts, pts.shape[0], buf[core.I_CORE2], vel)
    return float(np.max(np.abs(vel @ Rm[:, 0])))


def fly(case, spec, spb):
    """Fly ``spec`` along ``case``'s motion at ``spb`` samples a beat; per beat, each indicator's largest
    value and the mean |D|. Returns (rows, status, wall s)."""
    pc = dict(xc.ptera_case(xc.CASES[case]), vInf_G=[xc.V_INF, 0.0, 0.0])
    n = xc.BEATS * spb + 1
    t = np.linspace(0.0, xc.BEATS * xc.PERIOD, n)
    R, X0, V0, om, tf, dtf = xc.motion(pc, t)
    R, X0, V0, om = (np.ascontiguousarray(a) for a in (R, X0, V0, om))
    buf = get_model(spec).kernel_data(xc.strips_of(pc))
    vl.reset_buffer(buf)
    ds = buf[core.I_DS]
    w = np.zeros((n, 6))
    ind = np.full((n, len(NAMES)), np.nan)
    sheds = 0
    t0 = time.perf_counter()
    for k in range(n):
        core.step(buf, R[k], X0[k], V0[k], om[k], t[k], xc.RHO, w[k])
        if buf[core.I_STATUS] != core.STATUS_OK:
            break
        v = core.views(buf)
        K = int(buf[core.I_K])
        gb = np.max(np.abs(v.gamma))
        ind[k, 1] = np.max(np.abs(v.te_gamma[:K])) / max(gb, 1e-300)
        if int(buf[core.I_NSHED]) != sheds:
            sheds = int(buf[core.I_NSHED])
            sp = wake_speeds(buf, R[k], X0[k])
            vmax = max(buf[core.I_VMAX], 1e-3)
            ind[k, 0] = sp.max() / vmax
            ind[k, 3] = float(np.mean(sp * sp)) / vmax ** 2
            te = v.te[1:K + 1]
            seg = max(np.max(np.linalg.norm(np.diff(te, axis=0), axis=2)) if K > 1 else 0.0,
                      np.max(np.linalg.norm(np.diff(te, axis=1), axis=2)))
            ind[k, 4] = seg / ds
            ind[k, 5] = wake_wash(buf, R[k], X0[k]) / vmax
    wall = time.perf_counter() - t0
    F = np.einsum("nij,nj->ni", R, w[:, :3])
    L, D, _ = xc.loads(F, tf, dtf)
    fn = np.linalg.norm(F, axis=1)
    dF = np.r_[np.nan, np.linalg.norm(np.diff(F, axis=0), axis=1)]
    rows = []
    for b in range(xc.BEATS):
        sel = (t >= b * xc.PERIOD - 1e-12) & (t < (b + 1) * xc.PERIOD - 1e-12)
        row = {nm: float(np.nanmax(ind[sel, i])) if np.any(np.isfinite(ind[sel, i])) else float("nan")
               for i, nm in enumerate(NAMES)}
        row["dF"] = float(np.nanmax(dF[sel]) / np.sqrt(np.nanmean(fn[sel] ** 2)))
        row["absD"] = float(np.nanmean(np.abs(D[sel])))
        rows.append(row)
    return rows, vl.buffer_status(buf), wall


def fly_rig(spec="vortex-lattice", cycles=10):
    """The rig's nominal flight (``run_flapper``, ``KinematicParams()``, ``cycles`` beats) with ``spec``; then its
    recorded (true) motion flown again by the kernel, once a sample, through ``uvlm_core.step`` (as
    benchmarks/vortex_lattice.py times it); per beat, each indicator's largest value. Returns (rows, wall s)."""
    from mjflap import KinematicParams, RunConfig
    from mjflap.lab.runner import run_flapper
    r = run_flapper(KinematicParams(), config=RunConfig(physics=spec, cycles=cycles))
    tr = r.trace
    buf = get_model(spec).kernel_data(tr.strips)
    vl.reset_buffer(buf)
    n = tr.t.size
    Rm, X0, V0, om, w = np.empty((3, 3)), np.zeros(3), np.zeros(3), np.empty(3), np.zeros(6)
    ind = np.full((n, len(NAMES)), np.nan)
    sheds = 0
    t0 = time.perf_counter()
    for k in range(n):
        tf, trr = tr.theta[k]
        dtf, dtr = tr.dtheta[k]
        core.flapper_pose(tf, trr, Rm)
        om[:] = -dtf * np.sin(trr), dtr, dtf * np.cos(trr)
        core.step(buf, Rm, X0, V0, om, tr.t[k], 1.2, w)
        if buf[core.I_STATUS] != core.STATUS_OK:
            break
        if int(buf[core.I_NSHED]) != sheds:
            sheds = int(buf[core.I_NSHED])
            sp = wake_speeds(buf, Rm, X0)
            vmax = max(buf[core.I_VMAX], 1e-3)
            ind[k, 0], ind[k, 3] = sp.max() / vmax, float(np.mean(sp * sp)) / vmax ** 2
    wall = time.perf_counter() - t0
    T = 1.0 / r.f
    beats = int(round((tr.t[-1] - tr.t[0]) / T))
    rows = []
    for b in range(beats):
        sel = (tr.t >= tr.t[0] + b * T - 1e-12) & (tr.t < tr.t[0] + (b + 1) * T - 1e-12)
        rows.append({"guard": float(np.nanmax(ind[sel, 0])), "KE": float(np.nanmax(ind[sel, 3]))})
    return rows, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="A,D,F,B,E,G,H")
    ap.add_argument("--variants", default="default,half,quarter")
    ap.add_argument("--rig", action="store_true", help="the rig's nominal flight (vortex-lattice) instead")
    a = ap.parse_args(argv)
    if a.rig:
        rows, wall = fly_rig()
        print("rig's nominal flight, vortex-lattice, its motion flown again by the kernel once a sample; per beat "
              "the largest guard ratio and KE proxy:")
        for b, r in enumerate(rows):
            print(f"  beat {b + 1:>2}: guard {r['guard']:.4g}, KE {r['KE']:.4g}")
        print(f"wall {wall:.0f} s, load {os.getloadavg()[0]:.1f}")
        return
    fly("A", xc.MJ_DEFAULT, 10)             # compile (or load numba's cache) before any flight is timed
    print(f"per beat, the largest value of each indicator; |D| the beat's mean, N, and / the default's "
          f"(1-minute load average {os.getloadavg()[0]:.1f} at the start)")
    print(f"{'case':<5}{'variant':<13}{'beat':>5}" + "".join(f"{nm:>16}" for nm in NAMES)
          + f"{'|D| N':>10}{'/ default':>10}")
    for case in a.cases.split(","):
        base = None
        for var in a.variants.split(","):
            spec, spb = VARIANTS[var]
            rows, status, wall = fly(case, spec, spb)
            if var == "default":
                base = rows
            for b, r in enumerate(rows):
                rel = r["absD"] / base[b]["absD"] if base else float("nan")
                print(f"{case:<5}{var:<13}{b + 1:>5}" + "".join(f"{r[nm]:16.4g}" for nm in NAMES)
                      + f"{r['absD']:10.4f}{rel:10.2f}", flush=True)
            print(f"{case:<5}{var:<13} wall {wall:.0f} s, load {os.getloadavg()[0]:.1f}"
                  + (f"; stopped: {status}" if status else ""), flush=True)


if __name__ == "__main__":
    main()
