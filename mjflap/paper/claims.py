"""The paper's claims, checked against a replay's results: each a small function that computes
its evidence from the tables and returns a verdict (reproduced / partly / not reproduced, or n/a
with the reason where the evidence could not fail: e.g. the rig's air is the analysis model itself).

The experiment files list which claims they provide evidence for; a claim whose experiments did
not run is left out. Measured metrics (the simulated sensor) are the evidence, as the lab's
were; the analysis model's numbers appear only where the paper compares against the model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REPRODUCED, PARTLY, NOT, NA = "reproduced", "partly", "not reproduced", "n/a"


@dataclass(frozen=True)
class Verdict:
    """One claim's outcome.

    Attributes:
        id: claim id.  text: the paper's claim.  verdict: REPRODUCED, PARTLY, NOT or NA (the evidence
            cannot test the claim; the evidence says why).
        evidence: what the replay measured, in words and numbers.  source: where the paper says it.
    """
    id: str
    text: str
    verdict: str
    evidence: str
    source: str


CLAIMS = {}


def claim(cid, text, source, needs):
    def deco(fn):
        CLAIMS[cid] = (text, source, tuple(needs), fn)
        return fn
    return deco


def _score(n_ok, n):
    return REPRODUCED if n_ok == n else (PARTLY if n_ok > 0 else NOT)


def _pts(results, name):
    return results[name]["points"]


def _m(points, key, side="measured"):
    return np.array([np.nan if p[side][key] is None else p[side][key] for p in points], dtype=float)


def _par(points, key):
    return np.array([p["params"][key] for p in points], dtype=float)


def _groups(points, keys):
    out = {}
    for p in points:
        out.setdefault(tuple(p["params"][k] for k in keys), []).append(p)
    return out


def _fmt(xs, nd=3):
    return ", ".join(f"{x:.{nd}g}" for x in xs)


# ----------------------------------------------------------------------------- calibration
@claim("calibration-recovers-coefficients",
       "dC1/dalpha = 6/pi, C2 = 0.65 and C_my = 0.5 give the best fit of the model to the sensor data.",
       "Sec. III.C", ["calibration"])
def _calibration(results):
    cal = results["calibration"]["calibration"]
    found = "; ".join(f"{c['physics']}: dC1/dalpha = {c['dC1_dalpha']:.4f}, C2 = {c['C2']:.4f}, "
                      f"C_my = {c['C_my']:.4f}" for c in cal)
    # The paper's claim is about its lab's real air. With the paper's model as the virtual air the
    # calibration can only give back the coefficients that air was built with (a test of the
    # sensor chain, not of the claim); any other air has its own coefficients, which says nothing
    # about the paper's. No virtual air can fail or pass it.
    return NA, (f"no virtual air can test this: the paper's model as the air gives back its own coefficients "
                f"(6/pi = {6 / math.pi:.4f}, 0.65, 0.5) and any other air its own. Identified from the simulated "
                f"sensor: {found or 'nothing run'}")


# ----------------------------------------------------------------------------- Exp. 1
def _rising(x):
    d = np.diff(x)
    return int(np.sum(d > 0)), d.size


@claim("exp1-cl-ld-rise", "C_L and L/D rise as Theta_f increases (f Theta_f constant).", "Sec. IV.B, Fig. 7", ["exp1"])
def _exp1_rise(results):
    pts = sorted(_pts(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    tf, cl, ld = _par(pts, "theta_f_deg"), _m(pts, "CL"), _m(pts, "L_over_D")
    (a, n), (b, _) = _rising(cl), _rising(ld)
    verdict = REPRODUCED if a == n and b == n else (PARTLY if cl[-1] > cl[0] or ld[-1] > ld[0] else NOT)
    return verdict, (f"measured over Theta_f = {_fmt(tf)} deg: C_L = {_fmt(cl)}; L/D = {_fmt(ld)} "
                     f"({a}/{n} and {b}/{n} steps rise)")


@claim("conclusion-2", "Large Theta_f increases both C_L and L/D.", "Sec. VI (2)", ["exp1"])
def _c2(results):
    return _exp1_rise(results)


def _beat_excess(point):
    """The largest measured normal force C1 F1 does not explain (the rotational peaks, which sit at
    the flips), relative to the beat's peak force; C1 F1 on the point's own planform, strips and
    air density (the defaults for point files that predate them)."""
    from mjflap.aero import PaperModel
    from mjflap.geometry.wing import AIR_DENSITY, DEFAULT_PLANFORM, DEFAULT_STRIPS, load_planform
    b = point["beat"]
    fx = np.array(b["measured"]["F_x"])
    s = load_planform(point.get("planform", DEFAULT_PLANFORM)).strips(int(point.get("strips", DEFAULT_STRIPS)))
    rho = float(point.get("rho", AIR_DENSITY))
    trunc = PaperModel(truncated=True).wrench(s, rho, b["theta_r"], b["dtheta_f"], b["dtheta_r"]).force[:, 0]
    return float(np.max(np.abs(fx - trunc)) / np.max(np.abs(fx)))


@claim("exp1-peaks-grow", "Rotational force peaks grow as Theta_f falls (K rises).", "Sec. IV.B, Fig. 8", ["exp1"])
def _exp1_peaks(results):
    pts = sorted(_pts(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    if any("beat" not in p for p in pts):
        return NOT, "the Exp. 1 points hold no averaged beats"
    tf = _par(pts, "theta_f_deg")
    ex = np.array([_beat_excess(p) for p in pts])
    falling = int(np.sum(np.diff(ex) < 0))
    n = ex.size - 1
    verdict = REPRODUCED if falling == n else (PARTLY if ex[0] > ex[-1] else NOT)
    return verdict, (f"max |F_x - C1 F1| / max |F_x| (measured F_x) at Theta_f = {_fmt(tf)} deg: {_fmt(ex)} "
                     f"({falling}/{n} steps fall as Theta_f rises; K = {_fmt([p['K'] for p in pts])})")


@claim("exp1-truncated-at-90", "At Theta_f = 90 deg the rotational peaks vanish and C1 F1 alone predicts the force.",
       "Sec. IV.B", ["exp1"])
def _exp1_trunc(results):
    pts = sorted(_pts(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    if any("beat" not in p for p in pts):
        return NOT, "the Exp. 1 points hold no averaged beats"
    ex = [_beat_excess(p) for p in pts]
    lo, hi = pts[0]["params"]["theta_f_deg"], pts[-1]["params"]["theta_f_deg"]
    verdict = REPRODUCED if ex[-1] < 0.1 else (PARTLY if ex[-1] < 0.5 * ex[0] else NOT)
    phase = (pts[-1].get("rotation_phase") or {}).get("measured_deg")
    lag = (f"the rotation crosses zero {-phase:.1f} deg of phase ({-phase / 360:.3f} T) after the actual stroke "
           "reversal (measured on the encoders)" if phase is not None and phase < 0 else
           "the flip is not early enough to be over by the reversal")
    return verdict, (f"the largest part of the measured normal force that C1 F1 misses is {100 * ex[-1]:.1f} % of the "
                     f"beat's peak force at Theta_f = {hi:g} deg against {100 * ex[0]:.1f} % at {lo:g} deg (in the "
                     f"paper's model the rotational term F2 stays large at 90 deg: at phi_r = 0 {lag}, so the wing "
                     "is still rotating while it accelerates)")


@claim("conclusion-8", "The quasi-steady model becomes less accurate at smaller stroke amplitudes, where K is large.",
       "Sec. VI (8)", ["exp1"])
def _c8(results):
    pts = sorted(_pts(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    err = np.abs(_m(pts, "L_over_D", "model") / _m(pts, "L_over_D") - 1)
    lo, hi = err[0], err[-1]
    physics = pts[0]["physics"]
    if physics == pts[0]["model_name"]:
        return NA, (f"the rig's air is the analysis model itself ({physics}): the model's accuracy cannot be tested "
                    f"against itself; the remaining |model/measured - 1| of L/D ({100 * lo:.2f} % at Theta_f = "
                    f"{pts[0]['params']['theta_f_deg']:g} deg, {100 * hi:.2f} % at "
                    f"{pts[-1]['params']['theta_f_deg']:g} deg) is the lab's (sensor chain, mass properties); "
                    "run with another --physics to see model error")
    if lo > hi and lo > 0.02:
        verdict = REPRODUCED
    elif lo > hi:
        verdict = PARTLY
    else:
        verdict = NOT
    return verdict, (f"|model/measured - 1| of L/D: {100 * lo:.2f} % "
                     f"at Theta_f = {pts[0]['params']['theta_f_deg']:g} deg "
                     f"(K = {pts[0]['K']:.4f}) vs {100 * hi:.2f} % at {pts[-1]['params']['theta_f_deg']:g} deg "
                     f"(K = {pts[-1]['K']:.4f}); physics {physics}, model {pts[0]['model_name']}")


# ----------------------------------------------------------------------------- Exp. 2
def _exp2(results):
    return _groups(_pts(results, "exp2"), ("theta_f_deg", "delta_t"))


def _by_phi(group):
    g = sorted(group, key=lambda p: p["params"]["phi_r_deg"])
    return _par(g, "phi_r_deg"), g


@claim("exp2-advanced-flip", "An advanced flip (phi_r > 0) raises C_L and L/D, at both stroke amplitudes.",
       "Sec. IV.C, Fig. 10", ["exp2"])
def _exp2_adv(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(_exp2(results).items()):
        phi, g = _by_phi(g)
        for key in ("CL", "L_over_D"):
            v = _m(g, key)
            up, down = np.mean(v[phi > 0]), np.mean(v[phi < 0])
            n += 1
            ok += int(up > down)
            parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: mean {key} {down:.3g} (phi_r < 0) -> {up:.3g} (phi_r > 0)")
    return _score(ok, n), f"{ok}/{n} cases rise. " + "; ".join(parts)


@claim("exp2-cl-linear", "C_L rises almost linearly with phi_r.", "Sec. IV.C", ["exp2"])
def _exp2_lin(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(_exp2(results).items()):
        phi, g = _by_phi(g)
        cl = _m(g, "CL")
        a, b = np.polyfit(phi, cl, 1)
        r2 = 1 - np.sum((cl - (a * phi + b)) ** 2) / np.sum((cl - cl.mean()) ** 2)
        n += 1
        ok += int(a > 0 and r2 >= 0.95)
        parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: slope {a:.4g}/deg, R^2 {r2:.3f}")
    return _score(ok, n), f"{ok}/{n} fits rise with R^2 >= 0.95. " + "; ".join(parts)


@claim("exp2-ld-peak", "The maximum L/D occurs at phi_r ~ 10 deg (Sec. IV.C: between 0 and 20 deg).",
       "Sec. VI (3); Sec. IV.C", ["exp2"])
def _exp2_peak(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(_exp2(results).items()):
        phi, g = _by_phi(g)
        best = phi[int(np.nanargmax(_m(g, "L_over_D")))]
        n += 1
        ok += int(LD_PEAK_DEG[0] <= best <= LD_PEAK_DEG[1])
        parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: max L/D at phi_r = {best:g} deg")
    return _score(ok, n), (f"{ok}/{n} peaks in [{LD_PEAK_DEG[0]:g}, {LD_PEAK_DEG[1]:g}] deg (\"about 10 deg\"). "
                           + "; ".join(parts))


LD_PEAK_DEG = (5.0, 15.0)
"""deg, the range "about 10 deg" of the claim is judged on (the paper's optimal phase range, Sec. V)."""


def _max_ld(results, tf):
    out = {}
    for (t, dt), g in _exp2(results).items():
        if t == tf:
            out[dt] = float(np.nanmax(_m(g, "L_over_D")))
    return out


@claim("exp2-40-slow-best", "At Theta_f = 40 deg the slow flip gives the highest L/D.", "Sec. IV.C", ["exp2"])
def _exp2_40(results):
    best = _max_ld(results, 40.0)
    if not best:
        return NOT, "Theta_f = 40 deg was not flown"
    top = max(best, key=best.get)
    verdict = REPRODUCED if top == min(best) else NOT
    return verdict, "max L/D over phi_r by delta_T: " + ", ".join(f"{k:g}: {v:.4g}" for k, v in sorted(best.items()))


def _cl_spread_90(results):
    """Mean over phi_r of the C_L spread across delta_T at Theta_f = 90 deg (nan if not flown)."""
    groups = _exp2_at_90(results)
    if len(groups) < 2:
        return math.nan
    cl = np.array([_m(g, "CL") for _, (phi, g) in sorted(groups.items())])
    return float(np.mean((cl.max(0) - cl.min(0)) / np.abs(cl.mean(0))))


@claim("exp2-90-delta-t", "At Theta_f = 90 deg delta_T barely changes C_L, and the slow flip lowers L/D.",
       "Sec. IV.C", ["exp2"])
def _exp2_90(results):
    spread = _cl_spread_90(results)
    if math.isnan(spread):
        return NOT, "Theta_f = 90 deg was not flown at several delta_T"
    best = _max_ld(results, 90.0)
    slow_low = best[min(best)] < min(v for k, v in best.items() if k != min(best))
    ok = int(spread < 0.05) + int(slow_low)
    return _score(ok, 2), (f"C_L spread across delta_T, averaged over phi_r: {100 * spread:.2f} % (criterion 5 %); "
                           "max L/D by delta_T: " + ", ".join(f"{k:g}: {v:.4g}" for k, v in sorted(best.items())))


@claim("conclusion-3", "Advanced flip increases both L/D and C_L; C_L rises almost linearly with phi_r, while the "
       "maximum L/D occurs at phi_r ~ 10 deg.", "Sec. VI (3)", ["exp2"])
def _c3(results):
    parts = [_exp2_adv(results), _exp2_lin(results), _exp2_peak(results)]
    ok = sum(v == REPRODUCED for v, _ in parts)
    verdict = REPRODUCED if ok == 3 else (PARTLY if any(v != NOT for v, _ in parts) else NOT)
    return verdict, " | ".join(f"{name}: {v}"
                               for name, (v, _) in zip(("advanced flip", "linear C_L", "L/D peak"), parts))


@claim("conclusion-4", "There is an optimal flip duration that increases the maximum L/D, but delta_T has little "
       "effect on C_L.", "Sec. VI (4)", ["exp2"])
def _c4(results):
    # Sec. IV.C states the optimum per stroke amplitude: at 40 deg the slow flip gives the highest
    # max L/D; at 90 deg the slow flip the lowest, fast and nominal above it; and at 90 deg delta_T
    # barely changes C_L.
    checks, parts = [], []
    for tf, want in ((40.0, "highest"), (90.0, "lowest")):
        best = _max_ld(results, tf)
        if len(best) < 2:
            parts.append(f"Theta_f {tf:g}: fewer than two flip durations flown")
            checks.append(False)
            continue
        slow = min(best)
        others = [v for k, v in best.items() if k != slow]
        ok = best[slow] > max(others) if want == "highest" else best[slow] < min(others)
        checks.append(ok)
        by_dt = ", ".join(f"{k:g}: {v:.4g}" for k, v in sorted(best.items()))
        parts.append(f"Theta_f {tf:g}: max L/D by delta_T {by_dt} (slow flip {want}: {ok})")
    spread = _cl_spread_90(results)
    cl_ok = not math.isnan(spread) and spread < 0.05
    checks.append(cl_ok)
    parts.append(f"at Theta_f = 90 deg the C_L spread across delta_T is {100 * spread:.2f} % (criterion 5 %)")
    return _score(sum(checks), len(checks)), "; ".join(parts)


@claim("conclusion-5", "Aerodynamic performance is more sensitive to rotational motion at smaller stroke amplitudes.",
       "Sec. VI (5)", ["exp2"])
def _c5(results):
    spread = {}
    for tf in sorted({k[0] for k in _exp2(results)}):
        pts = [p for p in _pts(results, "exp2") if p["params"]["theta_f_deg"] == tf]
        spread[tf] = {k: float(np.nanmax(_m(pts, k)) / np.nanmin(_m(pts, k)) - 1) for k in ("CL", "L_over_D")}
    if len(spread) < 2:
        return NOT, "only one stroke amplitude was flown"
    small, large = min(spread), max(spread)
    ok = sum(spread[small][k] > spread[large][k] for k in ("CL", "L_over_D"))
    return _score(ok, 2), ("max/min - 1 over delta_T and phi_r: " + "; ".join(
        f"Theta_f {tf:g}: C_L {100 * s['CL']:.0f} %, L/D {100 * s['L_over_D']:.0f} %" for tf, s in spread.items()))


# ----------------------------------------------------------------------------- Exp. 3
def _exp3(results):
    return {phi: sorted(g, key=lambda p: p["params"]["alpha_deg"])
            for (phi,), g in _groups(_pts(results, "exp3"), ("phi_r_deg",)).items()}


def _argmax_alpha(g, key):
    return _par(g, "alpha_deg")[int(np.nanargmax(_m(g, key)))]


def _peak_alpha(results, key, lo, hi, margin):
    """Verdict on where ``key`` peaks over alpha*, for every phi_r: within [lo, hi] deg, or within
    ``margin`` of it for "partly"."""
    at = {phi: _argmax_alpha(g, key) for phi, g in sorted(_exp3(results).items())}
    ok = sum(lo <= a <= hi for a in at.values())
    near = sum(lo - margin <= a <= hi + margin for a in at.values())
    verdict = REPRODUCED if ok == len(at) else (PARTLY if near > 0 else NOT)
    label = "L/D" if key == "L_over_D" else "C_L"
    return verdict, f"alpha* of max measured {label} by phi_r: " + ", ".join(f"{k:g}: {v:g} deg" for k, v in at.items())


@claim("exp3-ld-max", "The maximum L/D occurs between alpha* = 15 and 20 deg.", "Sec. IV.D, Fig. 11", ["exp3"])
def _exp3_ld(results):
    return _peak_alpha(results, "L_over_D", 15, 20, 5)


@claim("exp3-cl-max", "The maximum C_L occurs at alpha* = 55 deg.", "Sec. IV.D, Fig. 11", ["exp3"])
def _exp3_cl(results):
    return _peak_alpha(results, "CL", 50, 60, 5)


@claim("exp3-delayed-flip", "A delayed flip (phi_r < 0) lowers both L/D and C_L.", "Sec. IV.D", ["exp3"])
def _exp3_delay(results):
    g = _exp3(results)
    neg = [phi for phi in g if phi < 0]
    ref = [phi for phi in g if phi >= 0]
    if not neg or not ref:
        return NOT, "no delayed and advanced phases to compare"
    lo, hi = max(neg), min(ref)
    frac = {}
    for key in ("CL", "L_over_D"):
        frac[key] = float(np.mean(_m(g[lo], key) < _m(g[hi], key)))
    ok = min(frac.values())
    verdict = REPRODUCED if ok >= 0.9 else (PARTLY if max(frac.values()) >= 0.5 else NOT)
    return verdict, (f"phi_r = {lo:g} deg below phi_r = {hi:g} deg at {100 * frac['CL']:.0f} % of alpha* for C_L and "
                     f"{100 * frac['L_over_D']:.0f} % for L/D")


@claim("conclusion-1", "Maximum C_L and maximum L/D do not occur at the same parameter values.", "Sec. VI (1)",
       ["exp3"])
def _c1(results):
    g = _exp3(results)
    diff = {phi: (_argmax_alpha(x, "CL"), _argmax_alpha(x, "L_over_D")) for phi, x in sorted(g.items())}
    ok = sum(a != b for a, b in diff.values())
    return _score(ok, len(diff)), "alpha* of max C_L vs max L/D by phi_r: " + ", ".join(
        f"{k:g}: {a:g} vs {b:g} deg" for k, (a, b) in diff.items())


@claim("conclusion-6", "Maximum C_L occurs close to alpha* = 55 deg and maximum L/D at alpha* ~ 20 deg; a good "
       "compromise lies in 25 < alpha* < 40 deg.", "Sec. VI (6)", ["exp3"])
def _c6(results):
    v1, e1 = _exp3_cl(results)
    v2, e2 = _exp3_ld(results)
    g = _exp3(results)
    # The paper states no criterion for its "good compromise": only the two peaks decide. The
    # product C_L x L/D is this project's own reading, reported and not counted.
    comp = {phi: _par(x, "alpha_deg")[int(np.nanargmax(_m(x, "CL") * _m(x, "L_over_D")))] for phi, x in g.items()}
    verdicts = [v1, v2]
    verdict = REPRODUCED if all(v == REPRODUCED for v in verdicts) else (
        PARTLY if any(v != NOT for v in verdicts) else NOT)
    return verdict, (f"{e1}; {e2}; the compromise range has no criterion in the paper and is not judged (this "
                     "project's reading, not counted: alpha* maximising C_L x L/D by phi_r: " +
                     ", ".join(f"{k:g}: {v:g} deg" for k, v in sorted(comp.items())) + ")")


# ----------------------------------------------------------------------------- power
def _exp2_at_90(results):
    return {dt: _by_phi(g) for (tf, dt), g in _exp2(results).items() if tf == 90.0}


@claim("power-rot-small", "The rotational power P_rot is a small fraction of the aerodynamic power P_a.", "Sec. V",
       ["exp2", "exp3"])
def _p_small(results):
    # the paper's Fig. 13 data: Exp. 2 at Theta_f = 90 deg and Exp. 3
    pts = [p for p in _pts(results, "exp2") if p["params"]["theta_f_deg"] == 90.0] + _pts(results, "exp3")
    frac = np.abs(_m(pts, "P_rot")) / np.abs(_m(pts, "P_total"))
    worst, med = float(np.nanmax(frac)), float(np.nanmedian(frac))
    verdict = REPRODUCED if worst < 0.1 else (PARTLY if med < 0.1 else NOT)
    return verdict, (f"|P_rot| / P_a over {len(pts)} flights (Exp. 2 at Theta_f = 90 deg, Exp. 3): median "
                     f"{100 * med:.1f} %, largest {100 * worst:.1f} % (criterion: largest < 10 %)")


def _zero_crossing(phi, y):
    """phi where y first turns from negative to positive (nan if never)."""
    for i in range(len(phi) - 1):
        if y[i] < 0 <= y[i + 1]:
            return float(phi[i] - y[i] * (phi[i + 1] - phi[i]) / (y[i + 1] - y[i]))
    return math.nan


@claim("power-rot-negative", "In the optimal phase range 5 < phi_r < 15 deg, P_rot < 0 for the slow flip and for the "
       "nominal flip below phi_r ~ 12 deg; for the fast flip only below phi_r ~ -10 deg.", "Sec. V, Fig. 13",
       ["exp2"])
def _p_neg(results):
    g = _exp2_at_90(results)
    if len(g) < 3:
        return NOT, "Exp. 2 at Theta_f = 90 deg lacks one of the three flip durations"
    slow, nominal, fast = (g[k] for k in sorted(g))
    cross = {k: _zero_crossing(phi, _m(x, "P_rot")) for k, (phi, x) in sorted(g.items())}
    phi_s, xs = slow
    band = (phi_s >= 5) & (phi_s <= 15)
    ok_slow = bool(np.all(_m(xs, "P_rot")[band] < 0)) if band.any() else False
    c_nom, c_fast = cross[sorted(g)[1]], cross[sorted(g)[2]]
    ok_nom = (not math.isnan(c_nom)) and abs(c_nom - 12) <= 5       # paper: ~12 deg
    ok_fast = (not math.isnan(c_fast)) and abs(c_fast + 10) <= 5    # paper: ~-10 deg
    return _score(int(ok_slow) + int(ok_nom) + int(ok_fast), 3), (
        "P_rot turns positive at phi_r = " + ", ".join(f"{k:g}: {v:.1f} deg" for k, v in cross.items()) +
        f" (delta_T: slow, nominal, fast; criteria: slow < 0 on all of 5-15 deg, nominal 12 +- 5, fast -10 +- 5); "
        f"slow flip P_rot < 0 on all of 5-15 deg: {ok_slow}")


@claim("power-pa-rises-with-alpha", "P_a rises monotonically with alpha*.", "Sec. V", ["exp3"])
def _p_alpha(results):
    g = _exp3(results)
    ok = sum(bool(np.all(np.diff(_m(x, "P_total")) > 0)) for x in g.values())
    return _score(ok, len(g)), f"P_a rises at every alpha* step for {ok}/{len(g)} phases"


@claim("power-rot-positive-band", "P_rot > 0 for phi_r >= 10 deg when 25 < alpha* < 40 deg.", "Sec. V", ["exp3"])
def _p_band(results):
    pts = [p for p in _pts(results, "exp3") if p["params"]["phi_r_deg"] >= 10 and 25 < p["params"]["alpha_deg"] < 40]
    if not pts:
        return NOT, "no Exp. 3 flights with phi_r >= 10 and 25 < alpha* < 40 deg"
    pr = _m(pts, "P_rot")
    ok = int(np.sum(pr > 0))
    return _score(ok, len(pts)), f"P_rot > 0 in {ok}/{len(pts)} flights (P_rot = {_fmt(pr)} W)"


def _c9_rot_power(results):
    """Decisive: the measured P_rot < 0 at the optimal kinematics (the Exp. 4 optimum at beta = 0 when
    flown, else Exp. 2's nominal flip at Theta_f = 90 deg in 5 <= phi_r <= 12 deg, Sec. V)."""
    flights = [p for p in (results.get("exp4") or {}).get("points", []) if p["params"].get("beta_deg") == 0]
    if flights:
        p = flights[0]["params"]
        pr = _m(flights, "P_rot")
        where = (f"the Exp. 4 optimum at beta = 0 (Theta_f = {p['theta_f_deg']:.1f}, phi_r = {p['phi_r_deg']:.1f}, "
                 f"alpha_d = {p['alpha_d_deg']:.1f}, alpha_u = {p['alpha_u_deg']:.1f} deg)")
    else:
        nominal = _exp2_at_90(results).get(150.0)
        if nominal is None:
            return NOT, "neither the Exp. 4 optimum nor the nominal flip at Theta_f = 90 deg was flown"
        phi, x = nominal
        band = (phi >= 5) & (phi <= 12)
        if not band.any():
            return NOT, "Exp. 2 flew no phi_r in 5-12 deg at Theta_f = 90 deg"
        pr = _m(x, "P_rot")[band]
        where = f"Theta_f = 90 deg, nominal flip, alpha* = 35 deg, phi_r = {_fmt(phi[band])} deg (Exp. 4 not run)"
    ok = bool(np.all(pr < 0))
    return (REPRODUCED if ok else NOT), f"measured P_rot at {where}: {_fmt(pr)} W (all negative: {ok})"


def _c9_thorax(results):
    """Separate evidence: the thorax model's wing flips passively (Sec. II.C)."""
    thorax = results.get("thorax")
    if thorax is None:
        return None
    flips = thorax.get("rotation") is not None
    return (REPRODUCED if flips else NOT), (f"the thorax model's wing flips passively: {flips}"
                                             + _thorax_flip_text(thorax))


C9_EVIDENCE = [("rotational power", _c9_rot_power, True), ("thorax", _c9_thorax, False)]
"""conclusion-9's evidence: (label, fn(results) -> (verdict, text) or None when absent, decisive).
The verdict is reproduced only if every decisive part is; a failing separate part makes it partly."""


@claim("conclusion-9", "Passive wing rotation is feasible for the optimal kinematics.", "Sec. VI (9)", ["exp2"])
def _c9(results):
    parts = [(label, fn(results), decisive) for label, fn, decisive in C9_EVIDENCE]
    parts = [(label, r, decisive) for label, r, decisive in parts if r is not None]
    if not all(r[0] == REPRODUCED for _, r, decisive in parts if decisive):
        verdict = NOT
    elif all(r[0] == REPRODUCED for _, r, _ in parts):
        verdict = REPRODUCED
    else:
        verdict = PARTLY
    return verdict, "; ".join(f"{label} ({'decisive' if decisive else 'separate'}): {r[1]}"
                              for label, r, decisive in parts)


# ----------------------------------------------------------------------------- Exp. 4
def _exp4(results):
    return sorted(results["exp4"]["exp4"], key=lambda r: r["beta_deg"])


@claim("exp4-sqp-converges", "SQP converges for every beta with mean F_h = 0 (|F_h| < 1e-3 F_v).", "Sec. IV.E",
       ["exp4"])
def _e4_conv(results):
    rows = _exp4(results)
    ok = [r["converged"] and r["fh_residual"] < 1e-3 for r in rows]
    return _score(sum(ok), len(rows)), "; ".join(
        f"beta {r['beta_deg']:g}: {'converged' if r['converged'] else 'NOT converged'} "
        f"in {r['iterations']} iterations, "
        f"|F_h|/F_v = {r['fh_residual']:.1e}" for r in rows)


@claim("exp4-beta0-optimum",
       "At beta = 0 the optimum is Theta_f = 90 deg, phi_r = 9.3 deg, alpha_u = alpha_d = 24.3 deg.",
       "Sec. IV.E, Fig. 12", ["exp4"])
def _e4_b0(results):
    r = _exp4(results)[0]
    if r["beta_deg"] != 0:
        return NOT, "beta = 0 was not optimised"
    e = [abs(r["Theta_f_deg"] - 90) / 2, abs(r["phi_r_deg"] - 9.3) / 3, abs(r["alpha_d_deg"] - 24.3) / 3,
         abs(r["alpha_u_deg"] - 24.3) / 3]
    verdict = REPRODUCED if max(e) <= 1 else (PARTLY if max(e) <= 2 else NOT)
    return verdict, (f"optimum at beta = 0: Theta_f = {r['Theta_f_deg']:.2f}, phi_r = {r['phi_r_deg']:.2f}, "
                     f"alpha_d = {r['alpha_d_deg']:.2f}, alpha_u = {r['alpha_u_deg']:.2f} deg "
                     "(tolerances 2, 3, 3, 3 deg)")


@claim("exp4-trends",
       "As beta grows Theta_f falls, phi_r goes from positive to negative, alpha_d rises almost linearly "
       "and alpha_u falls; at beta = 90 deg alpha_d ~ 90 and alpha_u ~ 0 deg.", "Sec. IV.E, Fig. 12", ["exp4"])
def _e4_trend(results):
    every = _exp4(results)
    rows = [r for r in every if r["converged"] and r["fh_residual"] < 1e-3]
    if len(rows) < 3:
        return NOT, "fewer than three beta converged"
    b = np.array([r["beta_deg"] for r in rows])
    tf, phi = np.array([r["Theta_f_deg"] for r in rows]), np.array([r["phi_r_deg"] for r in rows])
    ad, au = np.array([r["alpha_d_deg"] for r in rows]), np.array([r["alpha_u_deg"] for r in rows])
    a, c = np.polyfit(b, ad, 1)
    r2 = 1 - np.sum((ad - (a * b + c)) ** 2) / np.sum((ad - ad.mean()) ** 2)
    checks = {"Theta_f falls (slope < 0)": np.polyfit(b, tf, 1)[0] < 0,
              "phi_r from + to -": phi[0] > 0 and np.any(phi < 0),
              "alpha_d rises linearly (R^2 > 0.95)": a > 0 and r2 > 0.95,
              "alpha_u falls (slope < 0)": np.polyfit(b, au, 1)[0] < 0}
    # Only converged optima are evidence, in every sub-check: the beta = 90 deg check needs a
    # converged beta = 90 deg optimum and is dropped (not counted) without one.
    at90 = [r for r in rows if r["beta_deg"] == 90]
    if at90:
        checks["beta = 90: alpha_d ~ 90, alpha_u ~ 0"] = at90[0]["alpha_d_deg"] > 80 and at90[0]["alpha_u_deg"] < 10
    left = [r for r in every if r not in rows]
    note = "".join(
        f" (beta = {r['beta_deg']:g} is not a converged optimum: |F_h|/F_v = {r['fh_residual']:.2g} at the closest "
        "point; it is left out of every sub-check)" for r in left)
    ok = sum(bool(v) for v in checks.values())
    return (REPRODUCED if ok == len(checks) else (PARTLY if ok >= 3 else NOT)), (
        ", ".join(f"{k}: {bool(v)}" for k, v in checks.items()) +
        f"; converged beta = {_fmt(b)}: Theta_f = {_fmt(tf)}, phi_r = {_fmt(phi)}, alpha_d = {_fmt(ad)}, "
        f"alpha_u = {_fmt(au)} deg (alpha_d fit R^2 {r2:.3f}){note}")


@claim("exp4-fv-over-d-max-at-0", "The maximum F_v/D occurs at beta = 0.", "Sec. IV.E; Sec. VI (7)", ["exp4"])
def _e4_max(results):
    rows = _exp4(results)
    fvd = np.array([r["measured"]["Fv_over_D"] for r in rows])
    best = rows[int(np.nanargmax(fvd))]["beta_deg"]
    return (REPRODUCED if best == 0 else NOT), (f"measured F_v/D by beta: {_fmt(fvd)}; maximum at beta = {best:g} deg")


@claim("conclusion-7", "Maximum L/D occurs at beta = 0 (horizontal stroke plane).", "Sec. VI (7)", ["exp4"])
def _c7(results):
    return _e4_max(results)


@claim("exp4-fv-constant", "The mean vertical force F_v is nearly the same for all beta.", "Sec. IV.E", ["exp4"])
def _e4_fv(results):
    fv = np.array([r["measured"]["Fv"] for r in _exp4(results)])
    spread = float((fv.max() - fv.min()) / fv.mean())
    verdict = REPRODUCED if spread < 0.2 else (PARTLY if spread < 0.4 else NOT)
    return verdict, f"measured F_v by beta: {_fmt(fv)} N; (max - min)/mean = {100 * spread:.0f} % (criterion 20 %)"


@claim("exp4-measured-matches-model", "The flapper's measured F_v, F_h and F_v/D closely match the optimisation, and "
       "F_h = 0 is nearly satisfied.", "Sec. IV.E, Fig. 12b-c", ["exp4"])
def _e4_match(results):
    rows = _exp4(results)
    e_fv = max(abs(r["measured"]["Fv"] / r["model"]["Fv"] - 1) for r in rows)
    e_fvd = max(abs(r["measured"]["Fv_over_D"] / r["model"]["Fv_over_D"] - 1) for r in rows)
    fh = max(abs(r["measured"]["Fh"]) / r["measured"]["Fv"] for r in rows)
    numbers = (f"largest |measured/model - 1|: F_v {100 * e_fv:.2f} %, F_v/D {100 * e_fvd:.2f} %; largest "
               f"measured |F_h|/F_v {100 * fh:.2f} % (criteria 5 %)")
    flights = results["exp4"].get("points") or []
    if flights and flights[0].get("physics") == flights[0].get("model_name"):
        # The optimum was found on the model and flown in the same model's air: agreement is by
        # construction, up to the lab's own error, as for conclusion-8.
        return NA, (f"the rig's air is the analysis model itself ({flights[0]['physics']}): the optimisation's "
                    f"predictions cannot be tested against the air they were computed in; {numbers} is the lab's "
                    "error (sensor chain, mass properties); run with another --physics to test it")
    ok = int(e_fv < 0.05) + int(e_fvd < 0.05) + int(fh < 0.05)
    return _score(ok, 3), numbers


# ----------------------------------------------------------------------------- thorax
@claim("thorax-fig4",
       "The thorax model gives insect-like kinematics: Theta_f ~ 90 deg, theta_r flat near +-60 deg with "
       "a passive flip at each stroke end, theta_f not a pure sinusoid.", "Sec. II.C, Fig. 4", ["thorax"])
def _thorax(results):
    t = results["thorax"]
    rot = t.get("rotation")
    h = t["harmonics"]["c_over_c1"]
    checks = {"Theta_f in 80-100 deg": 80 <= t["Theta_f_deg"] <= 100,
              "plateaus within 3 deg of +-60": rot is not None and abs(rot["theta_r_down_deg"] - 60) < 3
              and abs(rot["theta_r_up_deg"] + 60) < 3 and rot["flatness_deg"] < 3,
              "higher harmonics": max(h[1], h[2]) > 0.02}
    ok = sum(checks.values())
    return _score(ok, len(checks)), (", ".join(f"{k}: {v}" for k, v in checks.items()) +
                                     f"; Theta_f = {t['Theta_f_deg']:.2f} deg, c2/c1 = {h[1]:.4f}, c3/c1 = {h[2]:.4f}"
                                     + _thorax_flip_text(t))


def _thorax_flip_phase(thorax) -> float:
    """deg, the thorax's measured flip phase at the actual stroke reversals (kinematic_fit.reversal_phase_deg
    on its steady beat), nan without one."""
    from mjflap.geometry.kinematic_fit import reversal_phase_deg
    st = thorax.get("steady")
    if not st or thorax.get("rotation") is None:
        return math.nan
    try:
        return reversal_phase_deg(np.radians(st["theta_f_deg"]), np.radians(st["theta_r_deg"]))
    except ValueError:
        return math.nan


def _thorax_flip_text(thorax) -> str:
    ph = _thorax_flip_phase(thorax)
    if math.isnan(ph):
        return ""
    return (f"; its rotation crosses zero {abs(ph):.1f} deg of phase {'before' if ph > 0 else 'after'} the actual "
            "stroke reversal (measured at the reversals)")


# ----------------------------------------------------------------------------- inertial power (Sec. V)
def _feasible_range(phi, p):
    """'a to b deg' spans of phi where p < 0 (the grid points), or 'none'."""
    neg = [float(x) for x, y in zip(phi, p) if y < 0]
    return f"{neg[0]:g} to {neg[-1]:g} deg ({len(neg)} of {len(phi)})" if neg else "none"


@claim("conclusion-9-inertial", "Furthermore, the feasible region extends further if inertial effects are included.",
       "Sec. VI (9), Sec. V", ["exp2", "exp3"])
def _c9_inertial(results):
    pts = [p for p in _pts(results, "exp2") if p["params"]["theta_f_deg"] == 90.0] + _pts(results, "exp3")
    if not pts or any("inertial" not in p for p in pts):
        return NOT, "the flights lack the inertial power (point files from before it was computed: fly them again)"
    aero = _m(pts, "P_rot")
    total = np.array([p["inertial"]["P_rot_with_inertia"] for p in pts])
    inert = np.array([p["inertial"]["P_rot_inertial"] for p in pts])
    before, after = aero < 0, total < 0
    lost = int(np.sum(before & ~after))
    gained = int(np.sum(after & ~before))
    parts = []
    for dt, (phi, x) in sorted(_exp2_at_90(results).items()):
        a = _m(x, "P_rot")
        t = np.array([p["inertial"]["P_rot_with_inertia"] for p in x])
        za, zt = (_zero_crossing(phi, y) for y in (a, t))
        parts.append(f"delta_T = {dt:g}: P_rot < 0 for phi_r = {_feasible_range(phi, a)} from the air alone, "
                     f"{_feasible_range(phi, t)} with inertia (P_rot turns positive at "
                     + " / ".join("never" if math.isnan(z) else f"{z:.1f} deg" for z in (za, zt)) + ")")
    e3 = _pts(results, "exp3")
    n3a = int(np.sum(_m(e3, "P_rot") < 0))
    n3t = int(sum(p["inertial"]["P_rot_with_inertia"] < 0 for p in e3))
    verdict = REPRODUCED if gained > 0 and lost == 0 else (PARTLY if gained > lost else NOT)
    return verdict, (f"the wing's rotational inertial power (encoder kinematics, the lab's belief of the wing's mass "
                     f"properties after the tare; "
                     f"cycle mean "
                     f"{_fmt([float(np.min(inert)), float(np.median(inert)), float(np.max(inert))])} W min/median/max) "
                     f"makes P_rot + P_inertial < 0 in {int(after.sum())} of {len(pts)} flights against "
                     f"{int(before.sum())} from the air alone ({gained} gained, {lost} lost). Exp. 2 at Theta_f = "
                     f"90 deg: " + "; ".join(parts) + f". Exp. 3: {n3a} -> {n3t} of {len(e3)} flights feasible")


def evaluate(results: dict, ids) -> list:
    """Verdicts for the claim ids whose experiments are in ``results`` (in the given order, unique)."""
    out, seen = [], set()
    for cid in ids:
        if cid in seen or cid not in CLAIMS:
            continue
        seen.add(cid)
        text, source, needs, fn = CLAIMS[cid]
        if not all(n in results for n in needs):
            continue
        verdict, evidence = fn(results)
        out.append(Verdict(id=cid, text=text, verdict=verdict, evidence=evidence, source=source))
    return out


def compare_verdicts(mine: list, other: list) -> list:
    """Claim by claim, this replay's verdict beside another replay's (summary.json ``claims`` lists).

    Returns [{id, verdict, other_verdict (None where the other replay has no such claim), differs,
    evidence, other_evidence}], in this replay's order."""
    theirs = {c["id"]: c for c in other}
    rows = []
    for c in mine:
        o = theirs.get(c["id"])
        rows.append({"id": c["id"], "verdict": c["verdict"], "other_verdict": None if o is None else o["verdict"],
                     "differs": o is None or o["verdict"] != c["verdict"], "evidence": c["evidence"],
                     "other_evidence": None if o is None else o["evidence"]})
    return rows


def comparison_markdown(rows: list, label: str, other_label: str) -> str:
    """report.md's section of ``compare_verdicts``: the claims whose verdict differs, with both evidences."""
    differ = [r for r in rows if r["differs"]]
    lines = [f"## Against {other_label}", "",
             f"{len(differ)} of {len(rows)} verdicts differ between {label} and {other_label}"
             + (":" if differ else "."), ""]
    for r in differ:
        lines += [f"- `{r['id']}`: **{r['verdict']}** here, **{r['other_verdict'] or 'absent'}** there",
                  f"  - here: {r['evidence']}"]
        if r["other_evidence"] is not None:
            lines.append(f"  - there: {r['other_evidence']}")
    lines.append("")
    return "\n".join(lines)


def report_markdown(verdicts, exps, timings, physics, model, quick) -> str:
    """report.md: every claim with its evidence and verdict, then the time each experiment took."""
    lines = ["# mjflap replay: the paper's claims against the virtual flapper", "",
             f"Physics (the rig's air): `{physics}`; analysis model: `{model}`" + ("; quick mode (coarse grids, "
             "few beats: a regression check, not the replay)" if quick else "") + ".", "",
             "Verdicts are computed from this replay's tables (`summary.json` holds the same).", ""]
    counts = {v: sum(x.verdict == v for x in verdicts) for v in (REPRODUCED, PARTLY, NOT, NA)}
    lines += [f"**{counts[REPRODUCED]} reproduced, {counts[PARTLY]} partly, {counts[NOT]} not reproduced** "
              f"out of {len(verdicts)} claims" + (f"; {counts[NA]} n/a (the evidence cannot test them: see each)"
                                                 if counts[NA] else "") + ".", ""]
    by_id = {v.id: v for v in verdicts}
    for exp in exps:
        mine = [by_id[c] for c in exp.claims if c in by_id and not c.startswith("conclusion-")]
        if not mine:
            continue
        lines += [f"## {exp.title} (Sec. {exp.section})", "", exp.description, ""]
        for v in mine:
            lines += [f"- **{v.verdict}**: {v.text} ({v.source})", f"  - {v.evidence}"]
        lines.append("")
    concl = sorted((v for v in verdicts if v.id.startswith("conclusion-")), key=lambda v: int(v.id.split("-")[1]))
    if concl:
        lines += ["## Conclusions of Sec. VI", ""]
        for v in concl:
            lines += [f"- **{v.verdict}**: ({v.id.split('-')[1]}) {v.text}", f"  - {v.evidence}"]
        lines.append("")
    lines += ["## Time per experiment", "", "| experiment | wall time, s |", "| --- | --- |"]
    lines += [f"| {k} | {v:.1f} |" for k, v in timings.items()]
    lines += [f"| total | {sum(timings.values()):.1f} |", ""]
    return "\n".join(lines)
