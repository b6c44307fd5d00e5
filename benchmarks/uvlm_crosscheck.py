"""mjflap's attached vortex lattice against PteraSoftware's free-wake UVLM on the same flat plates and motions.

For a small family of attached-flow cases (flat plates of aspect ratio 2, 4 and 8 and one tapered plate,
sinusoidal sweep and pitch from rest, pitch about the leading edge or the quarter chord) it flies the plate
in PteraSoftware (its own environment, benchmarks/.venv-ptera, through ``uvlm_ptera_runner.py`` in a
subprocess that writes JSON) and in mjflap (``vortex_lattice.fly_rigid``: the kernel that ``mjflap
evaluate`` and the rig fly, along the same rigid motion), and prints mean lift and drag over the third beat
and the ratio mjflap / PteraSoftware. ``--diagnose`` adds the sensitivity studies of docs/validation-uvlm.md
(mjflap's public options, and monkeypatches of its compiled constants inside this process only).

Frames (docs/conventions.md): mjflap's stroke frame has z up; the wing frame has x_w normal, y_w along the
leading edge, the chord towards -z_w; the pose is R = R_z(theta_f) R_y(theta_r). PteraSoftware's plate lies
in its geometry x-y plane, chord along +x, span +y, normal +z; its motion is the wing's angles_Gs_to_Wn
(intrinsic x-y'-z'', active): sweep s about x, then pitch q about the swept span axis. The fixed map
w = P p, P = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]] (Ptera +x is mjflap's down) turns R_x(s) R_y(q) into
R_z(-s) R_y(q) P: theta_f = -s, theta_r = q. Lift = the vertical force (mjflap +z = Ptera -x), drag D = the
horizontal force along x_1 = R_z(theta_f) x (mjflap's D, docs/conventions.md), reported as mean |D| (mjflap's
C_D) and as the mean of the component opposing the sweep, sign(dtheta_f/dt) D. Both whole wing, rho 1.2.
PteraSoftware needs a freestream (vCg > 0): 0.05 m/s along its +x (a slow climb, < 1 % of the tip speed),
which mjflap flies too (the plate's origin moves at -vInf through its still air).

Run (idle cores; PteraSoftware ~0.5-2 min a case, so coarse meshes, 4 x 8 panels, 40 steps a beat):

    make uvlm-crosscheck [ARGS=--diagnose]     # installs benchmarks/.venv-ptera once, then the table
    .venv/bin/python benchmarks/uvlm_crosscheck.py [--diagnose] [--cases A,B] [--out FILE]
    .venv/bin/python benchmarks/uvlm_crosscheck.py --evidence --no-family --no-sanity --cases A,B [--steps 20,40,80]

``--evidence``: per case, which number is the better one (``evidence``): PteraSoftware at several steps a
beat, with its own and with mjflap's wake core, and mjflap refined in time, mesh and wake regularisation.

PteraSoftware results are cached in benchmarks/results/uvlm/ (keyed by the case's JSON), so a rerun only
flies mjflap; ``--fresh`` flies PteraSoftware again.
"""
from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import math
import os
import subprocess
import sys
import time

import numba
import numpy as np

from mjflap.aero import get_model
from mjflap.aero import uvlm_core as core
from mjflap.aero import vortex_lattice as vl
from mjflap.errors import SimulationError
from mjflap.geometry.wing import planform_from_table

HERE = os.path.dirname(os.path.abspath(__file__))
PTERA_PY = os.path.join(HERE, ".venv-ptera", "bin", "python")
RUNNER = os.path.join(HERE, "uvlm_ptera_runner.py")
CACHE = os.path.join(HERE, "results", "uvlm")
RHO, NU = 1.2, 1.5e-5
CBAR = 0.05          # m, mean chord of every plate
PERIOD = 0.1         # s, one beat (10 Hz)
V_INF = 0.05         # m/s, PteraSoftware's (necessary) freestream, flown by mjflap too
P = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])   # Ptera geometry -> mjflap stroke frame
MJ_SAMPLES_PER_BEAT = 1000
BEATS = 3

# name: aspect ratio R / cbar, taper c_tip / c_root, sweep and pitch amplitudes (deg), pitch axis (chords
# behind the leading edge). Pitch leads sweep by 90 deg: mid-stroke angle of attack 90 - pitch.
CASES = {
    "A": dict(AR=4, taper=1.0, sweep=60, pitch=45, axis=0.0),
    "B": dict(AR=2, taper=1.0, sweep=60, pitch=45, axis=0.0),
    "C": dict(AR=8, taper=1.0, sweep=60, pitch=45, axis=0.0),
    "D": dict(AR=4, taper=0.5, sweep=60, pitch=45, axis=0.0),
    "E": dict(AR=4, taper=1.0, sweep=30, pitch=20, axis=0.0),
    "F": dict(AR=4, taper=1.0, sweep=80, pitch=60, axis=0.0),
    "G": dict(AR=4, taper=1.0, sweep=60, pitch=45, axis=0.25),
    "H": dict(AR=8, taper=1.0, sweep=80, pitch=60, axis=0.25),
}
MJ_DEFAULT = "vortex-lattice-attached:friction=none"


def plate(AR, taper):
    """(c_root, c_tip, R) m of a plate with mean chord CBAR and a straight leading edge."""
    R = AR * CBAR
    c_root = 2.0 * CBAR / (1.0 + taper)
    return c_root, taper * c_root, R


def ptera_case(c, M=4, N=8, spacing="uniform", steps_per_beat=40, prescribed=False, wake_core_chords=None):
    """The runner's case dict (uvlm_ptera_runner.py). ``wake_core_chords``: the runner's diagnostic fixed wake
    core (mean chords); None keeps PteraSoftware's own (and the cache key of the cases flown without it)."""
    c_root, c_tip, R = plate(c["AR"], c["taper"])
    pc = dict(c_root=c_root, c_tip=c_tip, R=R, M=M, N=N, spacing=spacing, T=PERIOD, sweep_deg=c["sweep"],
              pitch_deg=c["pitch"], pitch_phase_deg=90.0, pitch_axis_chords=c["axis"],
              dt=PERIOD / steps_per_beat, steps=BEATS * steps_per_beat, v_inf=V_INF, rho=RHO, nu=NU,
              prescribed=prescribed)
    if wake_core_chords is not None:
        pc["wake_core_chords"] = float(wake_core_chords)
    return pc


def run_ptera(pc, fresh=False):
    """PteraSoftware's result for the case dict ``pc`` (cached by its JSON)."""
    key = hashlib.sha1(json.dumps(pc, sort_keys=True).encode()).hexdigest()[:16]
    os.makedirs(CACHE, exist_ok=True)
    cpath, opath = os.path.join(CACHE, f"{key}.case.json"), os.path.join(CACHE, f"{key}.ptera.json")
    if fresh or not os.path.exists(opath):
        if not os.path.exists(PTERA_PY):
            sys.exit(f"no PteraSoftware environment at {PTERA_PY}: run `make uvlm-ptera-env`")
        with open(cpath, "w") as fh:
            json.dump(pc, fh)
        subprocess.run([PTERA_PY, RUNNER, cpath, opath], check=True)
    with open(opath) as fh:
        return json.load(fh)


def motion(pc, t):
    """mjflap's pose along the case's motion at times t: R (n,3,3), X0 (n,3), V0 (n,3) wing frame, om (n,3)
    wing frame, theta_f, dtheta_f (n,)."""
    w = 2.0 * math.pi / pc["T"]
    S, Q = math.radians(pc["sweep_deg"]), math.radians(pc["pitch_deg"])
    ph = math.radians(pc["pitch_phase_deg"])
    tf, dtf = -S * np.sin(w * t), -S * w * np.cos(w * t)
    tr, dtr = Q * np.sin(w * t + ph), Q * w * np.cos(w * t + ph)
    cf, sf, cr, sr = np.cos(tf), np.sin(tf), np.cos(tr), np.sin(tr)
    R = np.zeros((t.size, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = cf * cr, -sf, cf * sr
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = sf * cr, cf, sf * sr
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = -sr, 0.0, cr
    om_in = np.stack([-dtr * sf, dtr * cf, dtf], axis=1)           # dtheta_f z + dtheta_r R_z y
    a = np.array([0.0, 0.0, -pc["pitch_axis_chords"] * pc["c_root"]])   # the rotation point, wing frame
    Ra = R @ a
    v_cg = -P @ np.array(pc["vInf_G"])                             # the plate moves through still air
    X0 = a[None, :] - Ra + v_cg[None, :] * t[:, None]
    dX0 = -np.cross(om_in, Ra) + v_cg[None, :]
    V0 = np.einsum("nji,nj->ni", R, dX0)
    om = np.einsum("nji,nj->ni", R, om_in)
    return R, X0, V0, om, tf, dtf


def strips_of(pc, n=40):
    return planform_from_table([0.0, pc["R"]], [pc["c_root"], pc["c_tip"]], "plate").strips(n)


def loads(F, tf, dtf):
    """Lift (vertical), D (along x_1) and the drag opposing the sweep from inertial forces F (n, 3)."""
    L = F[:, 2]
    D = np.cos(tf) * F[:, 0] + np.sin(tf) * F[:, 1]
    return L, D, np.sign(dtf) * D


def beat_means(t, L, D, Dopp, beat):
    T = PERIOD
    sel = (t >= beat * T - 1e-12) & (t < (beat + 1) * T - 1e-12)
    return dict(L=float(np.mean(L[sel])), absD=float(np.mean(np.abs(D[sel]))), Dopp=float(np.mean(Dopp[sel])))


def ptera_series(pc, res):
    t = np.array(res["t"])
    F = np.array(res["F_G"]) @ P.T
    R, X0, V0, om, tf, dtf = motion(dict(pc, vInf_G=res["vInf_G"]), t)
    # the pose check: Ptera's tip trailing-edge corner against mjflap's pose of the same point (Ptera's
    # geometry stays put in its body frame, the air moves; mjflap's plate moves through still air)
    tip_w = np.array([0.0, pc["R"], -pc["c_tip"]])
    mine = np.einsum("nij,j->ni", R, tip_w) + X0 + (P @ np.array(res["vInf_G"]))[None, :] * t[:, None]
    theirs = np.array(res["tip_te_G"]) @ P.T
    pose_err = float(np.max(np.linalg.norm(mine - theirs, axis=1)))
    L, D, Dopp = loads(F, tf, dtf)
    return t, L, D, Dopp, pose_err


def fly_mjflap(pc, spec=MJ_DEFAULT, fly=None, lattice=None, samples_per_beat=None):
    """mjflap's series along the case: t, L, D, Dopp, wall s. ``fly``: a replacement of vl._fly (a
    recompiled kernel); ``lattice``: a replacement of vl.build_lattice (other panel spacing);
    ``samples_per_beat``: physics steps a beat (default MJ_SAMPLES_PER_BEAT)."""
    n = BEATS * (samples_per_beat or MJ_SAMPLES_PER_BEAT) + 1
    t = np.linspace(0.0, BEATS * pc["T"], n)
    R, X0, V0, om, tf, dtf = motion(pc, t)
    m = get_model(spec)
    s = strips_of(pc)
    with _replaced(vl, "build_lattice", lattice):
        buf = m.kernel_data(s)
    t0 = time.perf_counter()
    if fly is None:
        w = vl.fly_rigid(buf, R, X0, V0, om, t, RHO)
    else:
        vl.reset_buffer(buf)
        w = fly(buf, np.ascontiguousarray(R), np.ascontiguousarray(X0), np.ascontiguousarray(V0),
                np.ascontiguousarray(om), t, RHO)
        if vl.buffer_status(buf):
            raise RuntimeError(vl.buffer_status(buf))
    wall = time.perf_counter() - t0
    F = np.einsum("nij,nj->ni", R, w[:, :3])
    L, D, Dopp = loads(F, tf, dtf)
    return t, L, D, Dopp, wall


@contextlib.contextmanager
def _replaced(obj, name, value):
    if value is None:
        yield
        return
    old = getattr(obj, name)
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


def recompiled_fly(**constants):
    """vl._fly recompiled (not cached) with uvlm_core's module constants replaced (e.g.
    UNSTEADY_TAU_CHORDS=1e-9, FORMING_FRACTION=0.0): numba freezes globals at compile time, so the
    kernel's step and wake step are compiled afresh while the constants are set; restored afterwards."""
    old = {k: getattr(core, k) for k in constants}
    funcs = {k: getattr(core, k) for k in ("_wake_step", "step")}
    try:
        for k, v in constants.items():
            setattr(core, k, v)
        core._wake_step = numba.njit(funcs["_wake_step"].py_func)
        core.step = numba.njit(funcs["step"].py_func)
        fly = numba.njit(vl._fly_impl)
        # compile now, while the constants are set
        pc = dict(ptera_case(CASES["A"]), vInf_G=[V_INF, 0.0, 0.0], steps=4)
        fly_mjflap(pc, fly=fly)
    finally:
        for k, v in old.items():
            setattr(core, k, v)
        for k, v in funcs.items():
            setattr(core, k, v)
    return fly


def cosine_lattice(strips, M, N, *spacings):
    """vl.build_lattice with cosine chordwise and spanwise panel edges (PteraSoftware's default
    spacing), the same quarter-panel rule per panel (last ring's rear on the trailing edge) and the
    collocation points at mid-span (not at the mid-angles of ``span_spacing=cosine``); the
    ``spacings`` build_lattice is given are ignored."""
    from mjflap.aero.lattice import Lattice, chord_at
    R = float(strips.length)
    y = R * 0.5 * (1.0 - np.cos(np.pi * np.arange(N + 1) / N))
    c = np.maximum(chord_at(strips, y), 1e-4)
    xi = 0.5 * (1.0 - np.cos(np.pi * np.arange(M + 1) / M))
    dx = np.diff(xi)
    xr = np.concatenate([xi[:-1] + 0.25 * dx, [1.0]])
    corners = np.zeros((M + 1, N + 1, 3))
    corners[:, :, 1] = y[None, :]
    corners[:, :, 2] = -xi[:, None] * c[None, :]
    verts = np.zeros((M + 1, N + 1, 3))
    verts[:, :, 1] = y[None, :]
    verts[:, :, 2] = -xr[:, None] * c[None, :]
    xc = xi[:-1] + 0.75 * dx
    ym = 0.5 * (y[1:] + y[:-1])
    cm = 0.5 * (c[1:] + c[:-1])
    col = np.zeros((M, N, 3))
    col[:, :, 1] = ym[None, :]
    col[:, :, 2] = -xc[:, None] * cm[None, :]
    area = (dx[:, None] * (0.5 * (c[1:] + c[:-1]) * np.diff(y))[None, :])
    centre = 0.25 * (corners[:-1, :-1] + corners[1:, :-1] + corners[1:, 1:] + corners[:-1, 1:])
    return Lattice(M=int(M), N=int(N), vertices=verts, panel_corners=corners, collocation=col.reshape(-1, 3),
                   area=area.reshape(-1), centre=centre.reshape(-1, 3), chord_edges=c, span_edges=y)


def compare(name, pc, res, spec=MJ_DEFAULT, fly=None, lattice=None, label=""):
    tp, Lp, Dp, Op, pose_err = ptera_series(pc, res)
    last = tp >= (BEATS - 1) * PERIOD - 1e-12
    jitter = float(np.sqrt(np.mean(np.diff(Lp[last]) ** 2)))       # N, rms step-to-step change of Ptera's lift
    tm, Lm, Dm, Om, wall_m = fly_mjflap(dict(pc, vInf_G=res["vInf_G"]), spec, fly, lattice)
    mp, mm = beat_means(tp, Lp, Dp, Op, BEATS - 1), beat_means(tm, Lm, Dm, Om, BEATS - 1)
    mp2, mm2 = beat_means(tp, Lp, Dp, Op, BEATS - 2), beat_means(tm, Lm, Dm, Om, BEATS - 2)
    row = dict(case=name, label=label or spec, ptera=mp, mjflap=mm, ptera_beat2=mp2, mjflap_beat2=mm2,
               ratio={k: mm[k] / mp[k] for k in mp}, pose_err_m=pose_err, ptera_lift_jitter_N=jitter,
               wall_ptera_s=res["wall_s"],
               wall_mjflap_s=wall_m, ptera_case=pc,
               series=dict(ptera=dict(t=tp.tolist(), L=Lp.tolist(), D=Dp.tolist()),
                           mjflap=dict(t=tm[::10].tolist(), L=Lm[::10].tolist(), D=Dm[::10].tolist())))
    print(f"{name:<3} {row['label']:<58} L {mm['L']:8.4f} / {mp['L']:8.4f} = {row['ratio']['L']:6.3f}   "
          f"|D| {mm['absD']:8.4f} / {mp['absD']:8.4f} = {row['ratio']['absD']:6.3f}   "
          f"Dopp ratio {row['ratio']['Dopp']:6.3f}   pose {pose_err:.1e} m   wall {res['wall_s']:.0f} / {wall_m:.1f} s",
          flush=True)
    return row


def sanity(fresh=False):
    """Quasi-steady check of units and frames: the AR 8 plate translating at 5 deg, 20 chords, in both
    codes, against the steady lattice's lift slope (vl.steady_lift_slope) and Helmbold's estimate."""
    alpha, U = 5.0, 5.0
    c_root, c_tip, R = plate(8, 1.0)
    steps = 40
    pc = dict(c_root=c_root, c_tip=c_tip, R=R, M=4, N=8, spacing="uniform", T=PERIOD, sweep_deg=0.0,
              pitch_deg=0.0, pitch0_deg=alpha, pitch_phase_deg=90.0, pitch_axis_chords=0.0, dt=0.5 * CBAR / U,
              steps=steps, v_inf=U, rho=RHO, nu=NU, prescribed=False)
    res = run_ptera(pc, fresh)
    t = np.array(res["t"])
    F = np.array(res["F_G"]) @ P.T
    vinf = P @ np.array(res["vInf_G"])                 # air relative to the plate, mjflap frame
    ud = vinf / np.linalg.norm(vinf)
    # the plate is pitched by alpha (nose up) about its leading edge, the air comes along mjflap's -z
    # (Ptera +x), so lift (perpendicular to the air, in the x-z plane, along the normal's side) is along +x
    lift_dir = np.array([ud[2], 0.0, -ud[0]]) * (-1.0)
    lift_p = F @ lift_dir
    drag_p = F @ ud
    # mjflap: the same pitched plate moving at -vinf, held at theta_f = 0, theta_r = alpha
    n = 2001
    tm = np.linspace(0.0, t[-1], n)
    q = math.radians(alpha)
    Rq = np.array([[math.cos(q), 0, math.sin(q)], [0, 1, 0], [-math.sin(q), 0, math.cos(q)]])
    Rm = np.repeat(Rq[None], n, 0)
    X0 = -vinf[None, :] * tm[:, None]
    V0 = np.repeat((Rq.T @ -vinf)[None], n, 0)
    om = np.zeros((n, 3))
    m = get_model(MJ_DEFAULT)
    s = strips_of(pc)
    w = vl.fly_rigid(m.kernel_data(s), Rm, X0, V0, om, tm, RHO)
    Fm = w[:, :3] @ Rq.T
    qS = 0.5 * RHO * U**2 * s.area
    cl_p, cd_p = lift_p[-1] / qS, drag_p[-1] / qS
    cl_m, cd_m = float(Fm[-1] @ lift_dir) / qS, float(Fm[-1] @ ud) / qS
    A = R / CBAR
    helm = 2 * math.pi * A / (2 + math.sqrt(A * A + 4)) * math.radians(alpha)
    steady = vl.steady_lift_slope(s, 4, 8) * math.radians(alpha)
    print(f"sanity: AR 8 plate at {alpha:g} deg, 20 chords of travel: C_L Ptera {cl_p:.4f}, mjflap {cl_m:.4f} "
          f"(ratio {cl_m / cl_p:.3f}); steady 4x8 lattice (vl.steady_lift_slope) {steady:.4f}; Helmbold "
          f"{helm:.4f}; C_Di Ptera {cd_p:.5f}, mjflap {cd_m:.5f}, C_L^2/(pi A) {helm**2 / (math.pi * A):.5f}; "
          f"wall {res['wall_s']:.0f} s", flush=True)
    return dict(alpha_deg=alpha, CL_ptera=cl_p, CL_mjflap=cl_m, CL_steady_lattice=steady, CL_helmbold=helm,
                CDi_ptera=cd_p, CDi_mjflap=cd_m, wall_ptera_s=res["wall_s"],
                series=dict(t_ptera=t.tolist(), CL_ptera=(lift_p / qS).tolist(), t_mjflap=tm[::20].tolist(),
                            CL_mjflap=(Fm[::20] @ lift_dir / qS).tolist()))


def evaluate_check():
    """The path used here (vl.fly_rigid) against ``mjflap.evaluate`` on case A's motion (leading-edge pitch,
    no freestream), a KinematicTable and a planform CSV: evaluate flies 3 beats from rest at 2000 samples a
    beat and averages beats 2-3; the same here. Returns both (L, mean |D|) N."""
    import tempfile

    import mjflap
    from mjflap.geometry.kinematic_table import KinematicTable
    pc = dict(ptera_case(CASES["A"]), vInf_G=[0.0, 0.0, 0.0])
    n = 2000
    t = np.linspace(0.0, PERIOD, n + 1)
    w = 2.0 * math.pi / PERIOD
    table = KinematicTable(t=t, theta_f=-math.radians(pc["sweep_deg"]) * np.sin(w * t),
                           theta_r=math.radians(pc["pitch_deg"]) * np.cos(w * t), harmonics=None)
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as fh:
        fh.write(f"r,c\n0,{pc['c_root']}\n{pc['R']},{pc['c_tip']}\n")
    try:
        ev = mjflap.evaluate(table, model=MJ_DEFAULT, planform=fh.name, strips=40)
    finally:
        os.unlink(fh.name)
    global MJ_SAMPLES_PER_BEAT
    old, MJ_SAMPLES_PER_BEAT = MJ_SAMPLES_PER_BEAT, n
    try:
        tm, L, D, _, _ = fly_mjflap(pc)
    finally:
        MJ_SAMPLES_PER_BEAT = old
    sel = (tm >= PERIOD - 1e-12) & (tm < BEATS * PERIOD - 1e-12)
    here = (float(np.mean(L[sel])), float(np.mean(np.abs(D[sel]))))
    print(f"evaluate check (case A, no freestream, beats 2-3): mjflap.evaluate L {ev.metrics.L:.6f} N, |D| "
          f"{ev.metrics.D:.6f} N; fly_rigid L {here[0]:.6f} N, |D| {here[1]:.6f} N", flush=True)
    return dict(evaluate=(ev.metrics.L, ev.metrics.D), fly_rigid=here)


def diagnose(fresh=False):
    """Sensitivities on case A (AR 4, 60/45 deg, leading-edge pitch): what moves mjflap towards PteraSoftware."""
    rows = []
    pc = ptera_case(CASES["A"])
    res = run_ptera(pc, fresh)
    for spec in (MJ_DEFAULT, "vortex-lattice-attached", MJ_DEFAULT + ",core=0.05", MJ_DEFAULT + ",core=0.03",
                 MJ_DEFAULT + ",wake_step=0.25", MJ_DEFAULT + ",wake_chords=200",
                 MJ_DEFAULT + ",M=8,N=16"):
        rows.append(compare("A", pc, res, spec))
    rows.append(compare("A", pc, res, lattice=cosine_lattice, label="mjflap cosine spacing (monkeypatch)"))
    for consts, label in ((dict(UNSTEADY_TAU_CHORDS=1e-9), "mjflap dGamma/dt unfiltered (monkeypatch)"),
                          (dict(FORMING_FRACTION=0.0), "mjflap forming row held at release (monkeypatch)")):
        rows.append(compare("A", pc, res, fly=recompiled_fly(**consts), label=label))
    # PteraSoftware's own sensitivities, against mjflap's default
    for kw, label in ((dict(steps_per_beat=20), "Ptera dt x 2 (20 steps a beat)"),
                      (dict(steps_per_beat=80), "Ptera dt / 2 (80 steps a beat)"),
                      (dict(steps_per_beat=160), "Ptera dt / 4 (160 steps a beat)"),
                      (dict(spacing="cosine"), "Ptera cosine spacing (its default)"),
                      (dict(M=8, N=16), "Ptera 8 x 16 panels")):
        pc2 = ptera_case(CASES["A"], **kw)
        rows.append(compare("A", pc2, run_ptera(pc2, fresh), label=label + " vs mjflap default"))
    return rows


def family_table(rows):
    """Print the family's table: per case mjflap's and PteraSoftware's mean lift and |D| over the last beat,
    the difference mjflap - Ptera in % of Ptera's, both wall times and their ratio mjflap / Ptera."""
    print(f"\nfamily, mean over beat {BEATS} (N); difference = mjflap / Ptera - 1; wall: mjflap's kernel, "
          f"Ptera's run (a cached result keeps the wall of the run that made it, at its own load: --fresh "
          f"times both codes in this run)")
    print(f"{'case':<5}{'L mjflap':>10}{'L Ptera':>10}{'dL %':>8}{'|D| mjflap':>12}{'|D| Ptera':>11}{'d|D| %':>8}"
          f"{'wall mjflap s':>15}{'wall Ptera s':>14}{'ratio':>7}")
    for r in rows:
        m, p = r["mjflap"], r["ptera"]
        print(f"{r['case']:<5}{m['L']:10.4f}{p['L']:10.4f}{100 * (m['L'] / p['L'] - 1):+8.1f}{m['absD']:12.4f}"
              f"{p['absD']:11.4f}{100 * (m['absD'] / p['absD'] - 1):+8.1f}{r['wall_mjflap_s']:15.1f}"
              f"{r['wall_ptera_s']:14.1f}{r['wall_mjflap_s'] / r['wall_ptera_s']:7.2f}", flush=True)


EVIDENCE_STEPS = (20, 40, 80)
"""PteraSoftware's steps a beat in ``evidence``: its step halved twice from 20."""
EVIDENCE_CORE = 0.2
"""Mean chords, the fixed wake core PteraSoftware is also flown with in ``evidence``: mjflap's default core."""
UNSTABLE = 0.5
"""A refined mjflap flight whose mean |D| is off the default's by more than this fraction has gone unstable."""


def _means(t, L, D, Dopp):
    return beat_means(t, L, D, Dopp, BEATS - 1)


def evidence(names, fresh=False, steps=EVIDENCE_STEPS):
    """Which of the two numbers is the better one, per case: each code's convergence in time. mjflap at its
    default, with its physics step halved (2 MJ_SAMPLES_PER_BEAT samples a beat), its wake step halved, both,
    the wake step and the core halved together and quartered (the regularised sheet refined at its ratio
    core / spacing),
    M and N doubled, and PteraSoftware's release core (0.03 mean chords); PteraSoftware at ``steps`` steps
    a beat with its own wake core (0.03 mean chords, growing with age)
    and with a fixed wake core of EVIDENCE_CORE mean chords (the runner's diagnostic ``wake_core_chords``).
    Prints, per case, each variant's L and mean |D| over the last beat, its change from the coarser step, the
    rms step-to-step change of PteraSoftware's lift over that beat, and mjflap / each variant; returns rows
    ({case, mjflap, ptera, stopped}: ``stopped`` {variant: why} for each mjflap flight that stopped, the default's
    included, which the table then reports as its line)."""
    out = []
    for name in names:
        c = CASES[name]
        row = dict(case=name, mjflap={}, ptera={}, stopped={})
        print(f"\ncase {name} ({c}); mean over beat {BEATS}, N; change from the previous line in %")
        pcm = dict(ptera_case(c), vInf_G=[V_INF, 0.0, 0.0])
        for label, spec, spb in (("mjflap default", MJ_DEFAULT, MJ_SAMPLES_PER_BEAT),
                                 ("mjflap physics step / 2", MJ_DEFAULT, 2 * MJ_SAMPLES_PER_BEAT),
                                 ("mjflap wake step / 2", MJ_DEFAULT + ",wake_step=0.25", MJ_SAMPLES_PER_BEAT),
                                 ("mjflap both / 2", MJ_DEFAULT + ",wake_step=0.25", 2 * MJ_SAMPLES_PER_BEAT),
                                 ("mjflap wake step and core / 2", MJ_DEFAULT + ",wake_step=0.25,core=0.1",
                                  MJ_SAMPLES_PER_BEAT),
                                 ("mjflap wake step and core / 4", MJ_DEFAULT + ",wake_step=0.125,core=0.05",
                                  MJ_SAMPLES_PER_BEAT),
                                 ("mjflap M, N x 2", MJ_DEFAULT + ",M=8,N=16", MJ_SAMPLES_PER_BEAT),
                                 ("mjflap core 0.03 (Ptera's at release)", MJ_DEFAULT + ",core=0.03",
                                  MJ_SAMPLES_PER_BEAT)):
            try:
                t, L, D, Dopp, wall = fly_mjflap(pcm, spec, samples_per_beat=spb)
            except SimulationError as e:
                print(f"  {label:<40} stopped: {e}", flush=True)
                row["stopped"][label] = str(e)
                continue
            m = _means(t, L, D, Dopp)
            row["mjflap"][label] = dict(m, wall_s=wall)
            base = row["mjflap"].get("mjflap default")
            # a stopped default leaves nothing to take the changes from: the variant's numbers alone
            change = (("(default stopped)", "") if base is None else
                      (f"({100 * (m['L'] / base['L'] - 1):+6.2f} from default)",
                       f"({100 * (m['absD'] / base['absD'] - 1):+6.2f})"))
            print(f"  {label:<40} L {m['L']:8.4f} {change[0]}   |D| {m['absD']:8.4f} {change[1]}   "
                  f"wall {wall:6.1f} s", flush=True)
        mj = row["mjflap"].get("mjflap default")
        for core_c in (None, EVIDENCE_CORE):
            prev = None
            for spb in steps:
                pc = ptera_case(c, steps_per_beat=spb, wake_core_chords=core_c)
                res = run_ptera(pc, fresh)
                tp, Lp, Dp, Op, _ = ptera_series(pc, res)
                m = _means(tp, Lp, Dp, Op)
                last = tp >= (BEATS - 1) * PERIOD - 1e-12
                m["lift_jitter_N"] = float(np.sqrt(np.mean(np.diff(Lp[last]) ** 2)))
                m["wall_s"] = res["wall_s"]
                label = f"Ptera {spb} steps, " + ("own core" if core_c is None else f"fixed core {core_c:g}")
                row["ptera"][label] = m
                ch = ("" if prev is None else f"({100 * (m['L'] / prev['L'] - 1):+6.1f})")
                chd = ("" if prev is None else f"({100 * (m['absD'] / prev['absD'] - 1):+6.1f})")
                ratio = (f"mjflap / it: L {mj['L'] / m['L']:6.3f}, |D| {mj['absD'] / m['absD']:6.3f}" if mj is not None
                         else "mjflap / it: none (mjflap's default stopped)")
                print(f"  {label:<40} L {m['L']:8.4f} {ch:<9} |D| {m['absD']:8.4f} {chd:<9} jitter "
                      f"{m['lift_jitter_N']:.4f} N   {ratio}   wall {res['wall_s']:6.1f} s", flush=True)
                prev = m
        out.append(row)
    evidence_table(out, steps)
    return out


def evidence_table(rows, steps=EVIDENCE_STEPS):
    """Print one line a case: mjflap's L and |D| at its default and the largest change (in %) any of its
    refinements makes; PteraSoftware's (own core) at each step and its change over the last halving; and
    mjflap / PteraSoftware at its finest step, with its own core and with the fixed core."""
    fine, coarse = steps[-1], steps[-2]
    print(f"\nper case, mean over beat {BEATS}: mjflap's largest change under refinement, PteraSoftware's change "
          f"{coarse} -> {fine} steps a beat, and mjflap / PteraSoftware at {fine} steps (L, |D|)")
    for r in rows:
        mj = r["mjflap"]
        base = mj.get("mjflap default")
        if base is None:        # the default flight stopped (blew up): nothing to compare, the stop is the finding
            why = r.get("stopped", {}).get("mjflap default", "no result")
            print(f"{r['case']:<3} mjflap default stopped: {why}", flush=True)
            continue
        refine = [k for k in mj if k not in ("mjflap default", "mjflap core 0.03 (Ptera's at release)")]
        # a refinement whose |D| is off the default's by more than UNSTABLE is a sheet gone unstable (the
        # blow-up guard does not stop every one): named, and left out of the largest change
        unstable = [k for k in refine if abs(mj[k]["absD"] / base["absD"] - 1) > UNSTABLE]
        stable = [k for k in refine if k not in unstable]
        # nan when every refinement stopped or went unstable (the line then says which)
        big = {q: max((100 * (mj[k][q] / base[q] - 1) for k in stable), key=abs, default=math.nan)
               for q in ("L", "absD")}
        half = mj.get("mjflap wake step and core / 2")
        own = {k: r["ptera"][f"Ptera {k} steps, own core"] for k in steps}
        fixed = r["ptera"][f"Ptera {fine} steps, fixed core {EVIDENCE_CORE:g}"]
        line = (f"{r['case']:<3} mjflap L {base['L']:.4f} |D| {base['absD']:.4f} (refined: {big['L']:+5.1f}, "
                f"{big['absD']:+5.1f} %)   Ptera L " + "/".join(f"{own[k]['L']:.4f}" for k in steps)
                + f" ({100 * (own[fine]['L'] / own[coarse]['L'] - 1):+5.1f} %), |D| "
                + "/".join(f"{own[k]['absD']:.4f}" for k in steps)
                + f" ({100 * (own[fine]['absD'] / own[coarse]['absD'] - 1):+5.1f} %)   mjflap / Ptera {fine}: "
                f"{base['L'] / own[fine]['L']:.3f}, {base['absD'] / own[fine]['absD']:.3f}; fixed core: "
                f"{base['L'] / fixed['L']:.3f}, {base['absD'] / fixed['absD']:.3f}")
        if half is not None:
            line += (f"; mjflap wake step and core / 2 / Ptera {fine}: {half['L'] / own[fine]['L']:.3f}, "
                     f"{half['absD'] / own[fine]['absD']:.3f}")
        if unstable:
            line += "; unstable: " + ", ".join(unstable)
        print(line, flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated case names (default: all)")
    ap.add_argument("--diagnose", action="store_true", help="add the sensitivity studies on case A")
    ap.add_argument("--evidence", action="store_true",
                    help="per case, both codes' convergence in time and PteraSoftware with mjflap's fixed wake core")
    ap.add_argument("--steps", default=",".join(str(k) for k in EVIDENCE_STEPS),
                    help="PteraSoftware's steps a beat in --evidence (default %(default)s)")
    ap.add_argument("--no-family", action="store_true", help="skip the family's table (e.g. with --evidence)")
    ap.add_argument("--no-sanity", action="store_true", help="skip the quasi-steady sanity case")
    ap.add_argument("--fresh", action="store_true", help="fly PteraSoftware again (ignore its cache)")
    ap.add_argument("--out", default=os.path.join(CACHE, "uvlm_crosscheck.json"), help="JSON of the histories")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = {"mjflap_spec": MJ_DEFAULT, "beats": BEATS, "period_s": PERIOD, "mean_chord_m": CBAR, "rho": RHO,
           "v_inf": V_INF, "cases": CASES}
    if not a.no_sanity:
        out["sanity"] = sanity(a.fresh)
        out["evaluate_check"] = evaluate_check()
    # numba's kernels compiled (or loaded from its cache) before any flight is timed
    fly_mjflap(dict(ptera_case(CASES["A"]), vInf_G=[V_INF, 0.0, 0.0]), samples_per_beat=10)
    if not a.no_family:
        print(f"{'':<3} {'mjflap spec / variant':<58} mean over beat {BEATS}: mjflap / Ptera (N)")
        out["family"] = []
        for name in a.cases.split(","):
            pc = ptera_case(CASES[name])
            out["family"].append(compare(name, pc, run_ptera(pc, a.fresh)))
        family_table(out["family"])
    if a.evidence:
        out["evidence"] = evidence(a.cases.split(","), a.fresh, tuple(int(k) for k in a.steps.split(",")))
    if a.diagnose:
        out["diagnose"] = diagnose(a.fresh)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as fh:
        json.dump(out, fh)
    print(f"histories: {a.out}; total wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
