"""The claims of the calibration (Sec. III.C) and of Exps. 1-3 (Secs. IV.B-D), with the
conclusions of Sec. VI that rest on them."""
from __future__ import annotations

import math

import numpy as np

from mjflap.paper.claims.base import NA, NOT, PARTLY, REPRODUCED, claim, fmt, groups, metric, param, points_of, score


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
    pts = sorted(points_of(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    tf, cl, ld = param(pts, "theta_f_deg"), metric(pts, "CL"), metric(pts, "L_over_D")
    (a, n), (b, _) = _rising(cl), _rising(ld)
    verdict = REPRODUCED if a == n and b == n else (PARTLY if cl[-1] > cl[0] or ld[-1] > ld[0] else NOT)
    return verdict, (f"measured over Theta_f = {fmt(tf)} deg: C_L = {fmt(cl)}; L/D = {fmt(ld)} "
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
    pts = sorted(points_of(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    if any("beat" not in p for p in pts):
        return NOT, "the Exp. 1 points hold no averaged beats"
    tf = param(pts, "theta_f_deg")
    ex = np.array([_beat_excess(p) for p in pts])
    falling = int(np.sum(np.diff(ex) < 0))
    n = ex.size - 1
    verdict = REPRODUCED if falling == n else (PARTLY if ex[0] > ex[-1] else NOT)
    return verdict, (f"max |F_x - C1 F1| / max |F_x| (measured F_x) at Theta_f = {fmt(tf)} deg: {fmt(ex)} "
                     f"({falling}/{n} steps fall as Theta_f rises; K = {fmt([p['K'] for p in pts])})")


@claim("exp1-truncated-at-90", "At Theta_f = 90 deg the rotational peaks vanish and C1 F1 alone predicts the force.",
       "Sec. IV.B", ["exp1"])
def _exp1_trunc(results):
    pts = sorted(points_of(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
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
    pts = sorted(points_of(results, "exp1"), key=lambda p: p["params"]["theta_f_deg"])
    err = np.abs(metric(pts, "L_over_D", "model") / metric(pts, "L_over_D") - 1)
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
def exp2_groups(results):
    return groups(points_of(results, "exp2"), ("theta_f_deg", "delta_t"))


def by_phi(group):
    g = sorted(group, key=lambda p: p["params"]["phi_r_deg"])
    return param(g, "phi_r_deg"), g


def exp2_at_90(results):
    return {dt: by_phi(g) for (tf, dt), g in exp2_groups(results).items() if tf == 90.0}


@claim("exp2-advanced-flip", "An advanced flip (phi_r > 0) raises C_L and L/D, at both stroke amplitudes.",
       "Sec. IV.C, Fig. 10", ["exp2"])
def _exp2_adv(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(exp2_groups(results).items()):
        phi, g = by_phi(g)
        for key in ("CL", "L_over_D"):
            v = metric(g, key)
            up, down = np.mean(v[phi > 0]), np.mean(v[phi < 0])
            n += 1
            ok += int(up > down)
            parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: mean {key} {down:.3g} (phi_r < 0) -> {up:.3g} (phi_r > 0)")
    return score(ok, n), f"{ok}/{n} cases rise. " + "; ".join(parts)


@claim("exp2-cl-linear", "C_L rises almost linearly with phi_r.", "Sec. IV.C", ["exp2"])
def _exp2_lin(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(exp2_groups(results).items()):
        phi, g = by_phi(g)
        cl = metric(g, "CL")
        a, b = np.polyfit(phi, cl, 1)
        r2 = 1 - np.sum((cl - (a * phi + b)) ** 2) / np.sum((cl - cl.mean()) ** 2)
        n += 1
        ok += int(a > 0 and r2 >= 0.95)
        parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: slope {a:.4g}/deg, R^2 {r2:.3f}")
    return score(ok, n), f"{ok}/{n} fits rise with R^2 >= 0.95. " + "; ".join(parts)


@claim("exp2-ld-peak", "The maximum L/D occurs at phi_r ~ 10 deg (Sec. IV.C: between 0 and 20 deg).",
       "Sec. VI (3); Sec. IV.C", ["exp2"])
def _exp2_peak(results):
    ok, n, parts = 0, 0, []
    for (tf, dt), g in sorted(exp2_groups(results).items()):
        phi, g = by_phi(g)
        best = phi[int(np.nanargmax(metric(g, "L_over_D")))]
        n += 1
        ok += int(LD_PEAK_DEG[0] <= best <= LD_PEAK_DEG[1])
        parts.append(f"Theta_f {tf:g}, delta_T {dt:g}: max L/D at phi_r = {best:g} deg")
    return score(ok, n), (f"{ok}/{n} peaks in [{LD_PEAK_DEG[0]:g}, {LD_PEAK_DEG[1]:g}] deg (\"about 10 deg\"). "
                           + "; ".join(parts))


LD_PEAK_DEG = (5.0, 15.0)
"""deg, the range "about 10 deg" of the claim is judged on (the paper's optimal phase range, Sec. V)."""


def _max_ld(results, tf):
    out = {}
    for (t, dt), g in exp2_groups(results).items():
        if t == tf:
            out[dt] = float(np.nanmax(metric(g, "L_over_D")))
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
    groups = exp2_at_90(results)
    if len(groups) < 2:
        return math.nan
    cl = np.array([metric(g, "CL") for _, (phi, g) in sorted(groups.items())])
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
    return score(ok, 2), (f"C_L spread across delta_T, averaged over phi_r: {100 * spread:.2f} % (criterion 5 %); "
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
    return score(sum(checks), len(checks)), "; ".join(parts)


@claim("conclusion-5", "Aerodynamic performance is more sensitive to rotational motion at smaller stroke amplitudes.",
       "Sec. VI (5)", ["exp2"])
def _c5(results):
    spread = {}
    for tf in sorted({k[0] for k in exp2_groups(results)}):
        pts = [p for p in points_of(results, "exp2") if p["params"]["theta_f_deg"] == tf]
        spread[tf] = {k: float(np.nanmax(metric(pts, k)) / np.nanmin(metric(pts, k)) - 1) for k in ("CL", "L_over_D")}
    if len(spread) < 2:
        return NOT, "only one stroke amplitude was flown"
    small, large = min(spread), max(spread)
    ok = sum(spread[small][k] > spread[large][k] for k in ("CL", "L_over_D"))
    return score(ok, 2), ("max/min - 1 over delta_T and phi_r: " + "; ".join(
        f"Theta_f {tf:g}: C_L {100 * s['CL']:.0f} %, L/D {100 * s['L_over_D']:.0f} %" for tf, s in spread.items()))


# ----------------------------------------------------------------------------- Exp. 3
def exp3_groups(results):
    return {phi: sorted(g, key=lambda p: p["params"]["alpha_deg"])
            for (phi,), g in groups(points_of(results, "exp3"), ("phi_r_deg",)).items()}


def _argmax_alpha(g, key):
    return param(g, "alpha_deg")[int(np.nanargmax(metric(g, key)))]


def _peak_alpha(results, key, lo, hi, margin):
    """Verdict on where ``key`` peaks over alpha*, for every phi_r: within [lo, hi] deg, or within
    ``margin`` of it for "partly"."""
    at = {phi: _argmax_alpha(g, key) for phi, g in sorted(exp3_groups(results).items())}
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
    g = exp3_groups(results)
    neg = [phi for phi in g if phi < 0]
    ref = [phi for phi in g if phi >= 0]
    if not neg or not ref:
        return NOT, "no delayed and advanced phases to compare"
    lo, hi = max(neg), min(ref)
    frac = {}
    for key in ("CL", "L_over_D"):
        frac[key] = float(np.mean(metric(g[lo], key) < metric(g[hi], key)))
    ok = min(frac.values())
    verdict = REPRODUCED if ok >= 0.9 else (PARTLY if max(frac.values()) >= 0.5 else NOT)
    return verdict, (f"phi_r = {lo:g} deg below phi_r = {hi:g} deg at {100 * frac['CL']:.0f} % of alpha* for C_L and "
                     f"{100 * frac['L_over_D']:.0f} % for L/D")


@claim("conclusion-1", "Maximum C_L and maximum L/D do not occur at the same parameter values.", "Sec. VI (1)",
       ["exp3"])
def _c1(results):
    g = exp3_groups(results)
    diff = {phi: (_argmax_alpha(x, "CL"), _argmax_alpha(x, "L_over_D")) for phi, x in sorted(g.items())}
    ok = sum(a != b for a, b in diff.values())
    return score(ok, len(diff)), "alpha* of max C_L vs max L/D by phi_r: " + ", ".join(
        f"{k:g}: {a:g} vs {b:g} deg" for k, (a, b) in diff.items())


@claim("conclusion-6", "Maximum C_L occurs close to alpha* = 55 deg and maximum L/D at alpha* ~ 20 deg; a good "
       "compromise lies in 25 < alpha* < 40 deg.", "Sec. VI (6)", ["exp3"])
def _c6(results):
    v1, e1 = _exp3_cl(results)
    v2, e2 = _exp3_ld(results)
    g = exp3_groups(results)
    # The paper states no criterion for its "good compromise": only the two peaks decide. The
    # product C_L x L/D is this project's own reading, reported and not counted.
    comp = {phi: param(x, "alpha_deg")[int(np.nanargmax(metric(x, "CL") * metric(x, "L_over_D")))]
            for phi, x in g.items()}
    verdicts = [v1, v2]
    verdict = REPRODUCED if all(v == REPRODUCED for v in verdicts) else (
        PARTLY if any(v != NOT for v in verdicts) else NOT)
    return verdict, (f"{e1}; {e2}; the compromise range has no criterion in the paper and is not judged (this "
                     "project's reading, not counted: alpha* maximising C_L x L/D by phi_r: " +
                     ", ".join(f"{k:g}: {v:g} deg" for k, v in sorted(comp.items())) + ")")
