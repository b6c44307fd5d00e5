"""The cross-check's third reference: mjflap's attached vortex lattice and PteraSoftware's UVLM against
Theodorsen's unsteady thin-airfoil theory on a flat plate in forward flight with small harmonic plunge.

A rectangular flat plate (mean chord CBAR, span AR chords, no image: both ends free) flies at U through
still air at zero mean angle and plunges normal to its chord, h(t) = h0 sin(omega t), at reduced frequency
k = omega c / (2 U), h0 chosen so that the effective angle alpha_e = -dh/dt / U has the amplitude
ALPHA_E_DEG at every k (small: linear theory). ``--pitch`` adds pitch about the quarter chord,
alpha(t) = ALPHA_E_DEG sin(omega t), flown alone.

References (both analytic, neither fitted here):
- Theodorsen (NACA Report 496, 1935), the 2-D flat plate: per rad of alpha_e, plunge C_L / alpha_e =
  2 pi C(k) + i pi k (circulatory and apparent mass), pitch about the quarter chord C_L / alpha =
  pi (i k - k^2 / 2) + 2 pi C(k) (1 + i k); C(k) = H1(k) / (H1(k) + i H0(k)), Hankel functions of the
  second kind (scipy.special.hankel2).
- the finite wing: R. T. Jones' modified Theodorsen function for an elliptic wing of aspect ratio A
  (NACA Report 681, 1940), in DeLaurier's fit (Aeronautical J. 97, 1993: C = A / (2 + A) (F + i G),
  F = 1 - C1 k^2 / (k^2 + C2^2), G = -C1 C2 k / (k^2 + C2^2), C1 = 0.5 A / (2.32 + A), C2 = 0.181 + 0.772 / A)
  in the circulatory term, the 2-D apparent mass kept. Its steady limit is the elliptic wing's lifting-line
  slope 2 pi A / (A + 2), which a rectangular plate does not reach (Helmbold's estimate and the lattice's
  steady slope are printed beside it), and the one-pole fit is itself off Theodorsen's C(k) in its 2-D
  limit (A -> infinity: |C_L| -7 to +7 %, phase -4.5 to +2 deg over k = 0.1-1, printed by ``--fit``); so it
  is a reference for the trend with A, not a bound. The exact reference is the nearly 2-D plate (A = 200:
  steady slope 0.99 x 2 pi) against Theodorsen's own function.

mjflap flies ``vortex_lattice.fly_rigid`` (the kernel of ``mjflap evaluate`` and the rig) along the rigid
motion (the plate's origin moves at U along +z, leading edge first, the lift along +x; wing frame as in
docs/conventions.md); PteraSoftware its own ``UnsteadyRingVortexLatticeMethodSolver`` through
``uvlm_ptera_runner.py`` (its environment, benchmarks/.venv-ptera; results cached as in uvlm_crosscheck.py),
its plunge a motion of the plate's leading-edge root along its geometry z, its free stream along +x. Both
fly NCYCLES cycles from an impulsive start; the lift's mean and first harmonic are fitted over the last
cycle (least squares on 1, cos, sin), and the change of the amplitude from the cycle before is printed,
the start transient's trace.

Run (2 shared cores, loaded: 6-20 minutes with PteraSoftware not yet cached; its results are cached after the
first run; the tables and their commands: docs/validation-uvlm.md, Third reference):

    .venv/bin/python benchmarks/uvlm_theodorsen.py [--k 0.1,0.25,0.5,1] [--ar 4,8,16] [--pitch] [--no-ptera]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np
from scipy.special import hankel2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from uvlm_crosscheck import CACHE, RHO, run_ptera  # noqa: E402

from mjflap.aero import get_model  # noqa: E402
from mjflap.aero import vortex_lattice as vl  # noqa: E402
from mjflap.geometry.wing import planform_from_table  # noqa: E402

CBAR = 0.05            # m, the plate's chord
U = 5.0                # m/s, forward speed
ALPHA_E_DEG = 2.0      # deg, amplitude of the effective angle (plunge) or of the pitch
STEPS_PER_CHORD = 40   # mjflap's physics steps per chord of travel
MJ_DEFAULT = "vortex-lattice-attached:friction=none"
MJ_REFINED = MJ_DEFAULT + ",M=8,N=16,span_spacing=cosine"
MJ_SHEET = (("mjflap wake step, core / 2", MJ_DEFAULT + ",wake_step=0.25,core=0.1"),
            ("mjflap wake step, core / 4", MJ_DEFAULT + ",wake_step=0.125,core=0.05"))
"""mjflap's regularised sheet refined at its ratio core / spacing (docs/validation-uvlm.md, case by case)."""


def theodorsen(k):
    """Theodorsen's C(k) = F + i G (NACA Report 496), k = omega b / U."""
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def jones(k, A):
    """R. T. Jones' modified Theodorsen function for an elliptic wing of aspect ratio A (NACA Report 681), in
    DeLaurier's fit (Aeronautical J. 97, 1993); A / (A + 2) at k = 0."""
    c1, c2 = 0.5 * A / (2.32 + A), 0.181 + 0.772 / A
    return A / (2.0 + A) * (1.0 - c1 * k**2 / (k**2 + c2**2) - 1j * c1 * c2 * k / (k**2 + c2**2))


def reference(k, mode, C):
    """Complex C_L per rad: plunge, per rad of the effective angle alpha_e = -dh/dt / U; pitch about the
    quarter chord, per rad of the pitch angle (Theodorsen's lift with the circulation function C)."""
    if mode == "plunge":
        return 2 * math.pi * C + 1j * math.pi * k
    return math.pi * (1j * k - 0.5 * k**2) + 2 * math.pi * C * (1 + 1j * k)


def ncycles(k):
    """Cycles flown: at least 2, and the last one at least 30 chords of travel after the start (the
    Wagner transient is within 2 % of its end after about 20 chords)."""
    travel_per_cycle = math.pi / k           # chords
    return max(2, 1 + math.ceil(30.0 / travel_per_cycle))


def harmonic(t, y, omega, t0, t1):
    """Mean and complex first harmonic Y of y over [t0, t1): y ~ mean + Re(Y exp(i omega t))."""
    sel = (t >= t0 - 1e-12) & (t < t1 - 1e-12)
    X = np.stack([np.ones(sel.sum()), np.cos(omega * t[sel]), np.sin(omega * t[sel])], axis=1)
    a, b, c = np.linalg.lstsq(X, y[sel], rcond=None)[0]
    return float(a), complex(b, -c)


def motion_complex(k, mode):
    """The motion's reference amplitude as a complex number (alpha_e for plunge, alpha for pitch), rad,
    for h = h0 sin(omega t) and alpha = alpha0 sin(omega t)."""
    a = math.radians(ALPHA_E_DEG)
    # h = h0 sin wt -> alpha_e = -h0 w cos(wt) / U = Re(-a e^{iwt}); alpha = a sin wt = Re(-i a e^{iwt})
    return -a + 0j if mode == "plunge" else -1j * a


def fly_mjflap(AR, k, mode, spec=MJ_DEFAULT):
    """mjflap's lift coefficient history: t (n,) s, C_L (n,), wall s (the kernel alone)."""
    omega = 2 * k * U / CBAR
    T = 2 * math.pi / omega
    n = int(round(ncycles(k) * T * U / CBAR * STEPS_PER_CHORD)) + 1
    t = np.linspace(0.0, ncycles(k) * T, n)
    a = math.radians(ALPHA_E_DEG)
    R = np.repeat(np.eye(3)[None], n, 0)
    X0 = np.zeros((n, 3))
    dX0 = np.zeros((n, 3))
    om = np.zeros((n, 3))
    X0[:, 2], dX0[:, 2] = U * t, U
    if mode == "plunge":
        h0 = a * U / omega
        X0[:, 0], dX0[:, 0] = h0 * np.sin(omega * t), h0 * omega * np.cos(omega * t)
    else:
        th, dth = a * np.sin(omega * t), a * omega * np.cos(omega * t)
        c, s = np.cos(th), np.sin(th)
        R[:, 0, 0], R[:, 0, 2], R[:, 2, 0], R[:, 2, 2] = c, s, -s, c
        p = np.array([0.0, 0.0, -0.25 * CBAR])          # the quarter chord, wing frame
        Rp = R @ p
        om_in = np.zeros((n, 3))
        om_in[:, 1] = dth
        X0 += p[None, :] - Rp
        dX0 += -np.cross(om_in, Rp)
        om = om_in                                       # about y: the same in the wing frame
    V0 = np.einsum("nji,nj->ni", R, dX0)
    strips = planform_from_table([0.0, AR * CBAR], [CBAR, CBAR], "plate").strips(40)
    buf = get_model(spec).kernel_data(strips)
    t0 = time.perf_counter()
    w = vl.fly_rigid(buf, R, X0, V0, om, t, RHO)
    wall = time.perf_counter() - t0
    F = np.einsum("nij,nj->ni", R, w[:, :3])
    return t, F[:, 0] / (0.5 * RHO * U**2 * strips.area), wall


def ptera_case(AR, k, mode, steps_per_chord, M=4, N=8, prescribed=True):
    """The runner's case dict (uvlm_ptera_runner.py) for the plate in forward flight."""
    omega = 2 * k * U / CBAR
    T = 2 * math.pi / omega
    dt = CBAR / U / steps_per_chord
    a = math.radians(ALPHA_E_DEG)
    pc = dict(c_root=CBAR, c_tip=CBAR, R=AR * CBAR, M=M, N=N, spacing="uniform", T=T, sweep_deg=0.0,
              pitch_deg=ALPHA_E_DEG if mode == "pitch" else 0.0, pitch_phase_deg=0.0,
              pitch_axis_chords=0.25, dt=dt, steps=int(round(ncycles(k) * T / dt)) + 1, v_inf=U, rho=RHO,
              nu=1.5e-5, prescribed=prescribed)
    if mode == "plunge":
        pc["plunge_m"] = a * U / omega
    return pc


def ptera_series(pc, res):
    """PteraSoftware's lift coefficient history: its force along its geometry +z (the plate's normal at
    zero angle, perpendicular to the free stream along +x)."""
    t = np.array(res["t"])
    F = np.array(res["F_G"])
    return t, F[:, 2] / (0.5 * RHO * U**2 * pc["R"] * CBAR)


def measure(t, cl, k, mode):
    """Mean, |C_L| / amplitude (per rad), phase (deg) against the motion's reference over the last cycle,
    and the change (%) of |C_L| from the cycle before."""
    omega = 2 * k * U / CBAR
    T = 2 * math.pi / omega
    end = ncycles(k) * T
    ref = motion_complex(k, mode)
    mean, Y = harmonic(t, cl, omega, end - T, end)
    _, Yp = harmonic(t, cl, omega, end - 2 * T, end - T)
    Z = Y / ref
    return dict(mean=mean, amp=abs(Z), phase=math.degrees(np.angle(Z)), drift=100 * (abs(Y) / abs(Yp) - 1))


def steady(AR, spec=MJ_DEFAULT, ptera_steps=None):
    """The k -> 0 limit: C_L / alpha of the plate at a fixed ALPHA_E_DEG after 30 chords from an impulsive
    start, mjflap (``spec``) or PteraSoftware (``ptera_steps`` steps per chord, prescribed wake); and wall s."""
    a = math.radians(ALPHA_E_DEG)
    if ptera_steps is None:
        n = 30 * STEPS_PER_CHORD + 1
        t = np.linspace(0.0, 30 * CBAR / U, n)
        V = U * np.array([-math.sin(a), 0.0, math.cos(a)])     # leading edge first, through the plate at a
        strips = planform_from_table([0.0, AR * CBAR], [CBAR, CBAR], "plate").strips(40)
        buf = get_model(spec).kernel_data(strips)
        t0 = time.perf_counter()
        w = vl.fly_rigid(buf, np.repeat(np.eye(3)[None], n, 0), t[:, None] * V, np.repeat(V[None], n, 0),
                         np.zeros((n, 3)), t, RHO)
        wall = time.perf_counter() - t0
        lift = w[-1, :3] @ np.array([math.cos(a), 0.0, math.sin(a)])
        return lift / (0.5 * RHO * U**2 * strips.area) / a, wall
    dt = CBAR / U / ptera_steps
    pc = dict(c_root=CBAR, c_tip=CBAR, R=AR * CBAR, M=4, N=8, spacing="uniform", T=1.0, sweep_deg=0.0,
              pitch_deg=0.0, pitch0_deg=ALPHA_E_DEG, pitch_phase_deg=0.0, pitch_axis_chords=0.0, dt=dt,
              steps=30 * ptera_steps + 1, v_inf=U, rho=RHO, nu=1.5e-5, prescribed=True)
    res = run_ptera(pc)
    F = np.array(res["F_G"][-1])
    lift = F[2] * math.cos(a) - F[0] * math.sin(a)      # normal to the free stream along geometry +x
    return lift / (0.5 * RHO * U**2 * AR * CBAR**2) / a, res["wall_s"]


def err(m, ref):
    """Amplitude error (%) and phase error (deg) of a measurement against a complex reference."""
    return 100 * (m["amp"] / abs(ref) - 1), m["phase"] - math.degrees(np.angle(ref))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", default="0.1,0.25,0.5,1", help="reduced frequencies omega c / (2 U)")
    ap.add_argument("--ar", default="4,8,16,200",
                    help="aspect ratios (span / chord) mjflap flies at its default (200: nearly 2-D)")
    ap.add_argument("--ptera-ar", type=float, default=8.0, help="the aspect ratio both codes fly")
    ap.add_argument("--ptera-steps", default="4,8,16", help="PteraSoftware's steps per chord of travel")
    ap.add_argument("--pitch", action="store_true", help="pitch about the quarter chord instead of plunge")
    ap.add_argument("--no-ptera", action="store_true", help="mjflap alone")
    ap.add_argument("--no-refined", action="store_true", help="skip mjflap's refined lattice")
    ap.add_argument("--fresh", action="store_true", help="fly PteraSoftware again (ignore its cache)")
    ap.add_argument("--fit", action="store_true", help="print Jones' fit in its 2-D limit against Theodorsen, stop")
    ap.add_argument("--out", default=os.path.join(CACHE, "uvlm_theodorsen.json"))
    a = ap.parse_args(argv)
    mode = "pitch" if a.pitch else "plunge"
    ks = [float(x) for x in a.k.split(",")]
    if a.fit:
        for k in ks:
            e = reference(k, mode, jones(k, 1e9)) / reference(k, mode, theodorsen(k))
            print(f"k {k:g}: Jones' fit at A = 1e9 / Theodorsen, {mode}: |C_L| {100 * (abs(e) - 1):+.1f} %, "
                  f"phase {math.degrees(np.angle(e)):+.2f} deg")
        return
    ars = sorted({float(x) for x in a.ar.split(",")} | {a.ptera_ar})
    psteps = [] if a.no_ptera else [int(x) for x in a.ptera_steps.split(",")]
    t_start = time.perf_counter()
    fly_mjflap(4, 1.0, mode)                    # numba's kernels loaded before any flight is timed
    out = dict(mode=mode, alpha_deg=ALPHA_E_DEG, U=U, chord=CBAR, rows=[], steady=[])
    what = "effective angle" if mode == "plunge" else "pitch about the quarter chord"
    print(f"{mode}: amplitude {ALPHA_E_DEG:g} deg of the {what}; U {U:g} m/s, chord {CBAR:g} m; C_L per rad of "
          f"it and its phase against it, the mean and first harmonic over the last cycle", flush=True)

    print(f"\nsteady limit (k -> 0): C_L / alpha after 30 chords at {ALPHA_E_DEG:g} deg")
    for AR in ars:
        hd = 2 * math.pi * AR / (2 + math.sqrt(AR**2 + 4))
        line = (f"  AR {AR:g}: Jones k = 0 (elliptic lifting line) {2 * math.pi * AR / (AR + 2):.3f}, Helmbold "
                f"{hd:.3f}, steady 4 x 8 lattice {vl.steady_lift_slope(_strips(AR), 4, 8, span_spacing='tip'):.3f}")
        s_m, w_m = steady(AR)
        line += f"; mjflap default {s_m:.3f} ({w_m:.1f} s)"
        row = dict(AR=AR, helmbold=hd, jones0=2 * math.pi * AR / (AR + 2), mjflap=s_m)
        if AR == a.ptera_ar:
            for spc in psteps:
                s_p, w_p = steady(AR, ptera_steps=spc)
                line += f"; Ptera {spc} steps/chord {s_p:.3f} ({w_p:.1f} s)"
                row[f"ptera_{spc}"] = s_p
        out["steady"].append(row)
        print(line, flush=True)

    for k in ks:
        th = reference(k, mode, theodorsen(k))
        print(f"\nk = {k:g} ({ncycles(k)} cycles): Theodorsen 2-D |C_L|/a {abs(th):.3f}, phase "
              f"{math.degrees(np.angle(th)):+.2f} deg", flush=True)
        for AR in ars:
            jo = reference(k, mode, jones(k, AR))
            flights = [("mjflap default 4 x 8", "mjflap", MJ_DEFAULT)]
            if AR == a.ptera_ar:
                if not a.no_refined:
                    flights.append(("mjflap 8 x 16, cosine span", "mjflap", MJ_REFINED))
                    flights += [(label, "mjflap", spec) for label, spec in MJ_SHEET]
                flights += [(f"Ptera 4 x 8, {spc} steps/chord", "ptera", spc) for spc in psteps]
            for label, code, what in flights:
                if code == "mjflap":
                    t, cl, wall = fly_mjflap(AR, k, mode, what)
                else:
                    pc = ptera_case(AR, k, mode, what)
                    res = run_ptera(pc, a.fresh)
                    (t, cl), wall = ptera_series(pc, res), res["wall_s"]
                m = measure(t, cl, k, mode)
                ej, pj = err(m, jo)
                et, pt = err(m, th)
                print(f"  AR {AR:<5g} {label:<30} |C_L|/a {m['amp']:6.3f} phase {m['phase']:+7.2f}  vs Jones "
                      f"{abs(jo):6.3f} {math.degrees(np.angle(jo)):+7.2f}: {ej:+6.1f} % {pj:+6.2f} deg  vs 2-D "
                      f"{et:+6.1f} % {pt:+6.2f} deg  mean {m['mean']:+.1e}  last cycle {m['drift']:+5.2f} %  "
                      f"wall {wall:6.1f} s", flush=True)
                out["rows"].append(dict(k=k, AR=AR, code=code, label=label, wall_s=wall, **m,
                                        theodorsen=[th.real, th.imag], jones=[jo.real, jo.imag]))
    summary(out, a.ptera_ar)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as fh:
        json.dump(out, fh)
    print(f"\nresults: {a.out}; total wall {time.perf_counter() - t_start:.0f} s")


def _strips(AR):
    return planform_from_table([0.0, AR * CBAR], [CBAR, CBAR], "plate").strips(40)


def summary(out, ptera_ar):
    """The table of docs/validation-uvlm.md: per k at the shared aspect ratio, the references and each
    flight's |C_L| / a, phase and errors against Jones (Theodorsen's 2-D in brackets), wall s."""
    print(f"\nsummary at AR {ptera_ar:g}: |C_L|/a, phase deg; error against Jones (against Theodorsen 2-D)")
    for r in out["rows"]:
        if r["AR"] != ptera_ar:
            continue
        th, jo = complex(*r["theodorsen"]), complex(*r["jones"])
        ej, pj = err(r, jo)
        et, pt = err(r, th)
        print(f"| {r['k']:g} | {abs(th):.3f}, {math.degrees(np.angle(th)):+.1f} | {abs(jo):.3f}, "
              f"{math.degrees(np.angle(jo)):+.1f} | {r['label']} | {r['amp']:.3f}, {r['phase']:+.1f} | "
              f"{ej:+.1f} % ({et:+.1f} %) | {pj:+.1f} ({pt:+.1f}) | {r['wall_s']:.1f} s |")
    print("\naspect-ratio trend, mjflap default: amplitude error against Jones (against Theodorsen 2-D), %")
    for r in out["rows"]:
        if r["label"].startswith("mjflap default"):
            th, jo = complex(*r["theodorsen"]), complex(*r["jones"])
            print(f"  k {r['k']:<5g} AR {r['AR']:<5g} {err(r, jo)[0]:+6.1f} ({err(r, th)[0]:+6.1f})   phase "
                  f"{err(r, jo)[1]:+6.2f} ({err(r, th)[1]:+6.2f}) deg")


if __name__ == "__main__":
    main()
