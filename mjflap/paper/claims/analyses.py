"""The claims of the power analysis (Sec. V), Exp. 4 (Sec. IV.E) and the thorax model (Sec. II.C),
with the conclusions of Sec. VI that rest on them."""
from __future__ import annotations

import math

import numpy as np

from mjflap.paper.claims.base import NA, NOT, PARTLY, REPRODUCED, claim, fmt, metric, points_of, score
from mjflap.paper.claims.sweeps import exp2_at_90, exp3_groups


# ----------------------------------------------------------------------------- power
@claim("power-rot-small", "The rotational power P_rot is a small fraction of the aerodynamic power P_a.", "Sec. V",
       ["exp2", "exp3"])
def _p_small(results):
    # the paper's Fig. 13 data: Exp. 2 at Theta_f = 90 deg and Exp. 3
    pts = [p for p in points_of(results, "exp2") if p["params"]["theta_f_deg"] == 90.0] + points_of(results, "exp3")
    frac = np.abs(metric(pts, "P_rot")) / np.abs(metric(pts, "P_total"))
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
    g = exp2_at_90(results)
    if len(g) < 3:
        return NOT, "Exp. 2 at Theta_f = 90 deg lacks one of the three flip durations"
    slow, nominal, fast = (g[k] for k in sorted(g))
    cross = {k: _zero_crossing(phi, metric(x, "P_rot")) for k, (phi, x) in sorted(g.items())}
    phi_s, xs = slow
    band = (phi_s >= 5) & (phi_s <= 15)
    ok_slow = bool(np.all(metric(xs, "P_rot")[band] < 0)) if band.any() else False
    c_nom, c_fast = cross[sorted(g)[1]], cross[sorted(g)[2]]
    ok_nom = (not math.isnan(c_nom)) and abs(c_nom - 12) <= 5       # paper: ~12 deg
    ok_fast = (not math.isnan(c_fast)) and abs(c_fast + 10) <= 5    # paper: ~-10 deg
    return score(int(ok_slow) + int(ok_nom) + int(ok_fast), 3), (
        "P_rot turns positive at phi_r = " + ", ".join(f"{k:g}: {v:.1f} deg" for k, v in cross.items()) +
        f" (delta_T: slow, nominal, fast; criteria: slow < 0 on all of 5-15 deg, nominal 12 +- 5, fast -10 +- 5); "
        f"slow flip P_rot < 0 on all of 5-15 deg: {ok_slow}")


@claim("power-pa-rises-with-alpha", "P_a rises monotonically with alpha*.", "Sec. V", ["exp3"])
def _p_alpha(results):
    g = exp3_groups(results)
    ok = sum(bool(np.all(np.diff(metric(x, "P_total")) > 0)) for x in g.values())
    return score(ok, len(g)), f"P_a rises at every alpha* step for {ok}/{len(g)} phases"


@claim("power-rot-positive-band", "P_rot > 0 for phi_r >= 10 deg when 25 < alpha* < 40 deg.", "Sec. V", ["exp3"])
def _p_band(results):
    pts = [p for p in points_of(results, "exp3")
           if p["params"]["phi_r_deg"] >= 10 and 25 < p["params"]["alpha_deg"] < 40]
    if not pts:
        return NOT, "no Exp. 3 flights with phi_r >= 10 and 25 < alpha* < 40 deg"
    pr = metric(pts, "P_rot")
    ok = int(np.sum(pr > 0))
    return score(ok, len(pts)), f"P_rot > 0 in {ok}/{len(pts)} flights (P_rot = {fmt(pr)} W)"


def _c9_rot_power(results):
    """Decisive: the measured P_rot < 0 at the optimal kinematics (the Exp. 4 optimum at beta = 0 when
    flown, else Exp. 2's nominal flip at Theta_f = 90 deg in 5 <= phi_r <= 12 deg, Sec. V)."""
    flights = [p for p in (results.get("exp4") or {}).get("points", []) if p["params"].get("beta_deg") == 0]
    if flights:
        p = flights[0]["params"]
        pr = metric(flights, "P_rot")
        where = (f"the Exp. 4 optimum at beta = 0 (Theta_f = {p['theta_f_deg']:.1f}, phi_r = {p['phi_r_deg']:.1f}, "
                 f"alpha_d = {p['alpha_d_deg']:.1f}, alpha_u = {p['alpha_u_deg']:.1f} deg)")
    else:
        nominal = exp2_at_90(results).get(150.0)
        if nominal is None:
            return NOT, "neither the Exp. 4 optimum nor the nominal flip at Theta_f = 90 deg was flown"
        phi, x = nominal
        band = (phi >= 5) & (phi <= 12)
        if not band.any():
            return NOT, "Exp. 2 flew no phi_r in 5-12 deg at Theta_f = 90 deg"
        pr = metric(x, "P_rot")[band]
        where = f"Theta_f = 90 deg, nominal flip, alpha* = 35 deg, phi_r = {fmt(phi[band])} deg (Exp. 4 not run)"
    ok = bool(np.all(pr < 0))
    return (REPRODUCED if ok else NOT), f"measured P_rot at {where}: {fmt(pr)} W (all negative: {ok})"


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
    return score(sum(ok), len(rows)), "; ".join(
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
        f"; converged beta = {fmt(b)}: Theta_f = {fmt(tf)}, phi_r = {fmt(phi)}, alpha_d = {fmt(ad)}, "
        f"alpha_u = {fmt(au)} deg (alpha_d fit R^2 {r2:.3f}){note}")


@claim("exp4-fv-over-d-max-at-0", "The maximum F_v/D occurs at beta = 0.", "Sec. IV.E; Sec. VI (7)", ["exp4"])
def _e4_max(results):
    rows = _exp4(results)
    fvd = np.array([r["measured"]["Fv_over_D"] for r in rows])
    best = rows[int(np.nanargmax(fvd))]["beta_deg"]
    return (REPRODUCED if best == 0 else NOT), (f"measured F_v/D by beta: {fmt(fvd)}; maximum at beta = {best:g} deg")


@claim("conclusion-7", "Maximum L/D occurs at beta = 0 (horizontal stroke plane).", "Sec. VI (7)", ["exp4"])
def _c7(results):
    return _e4_max(results)


@claim("exp4-fv-constant", "The mean vertical force F_v is nearly the same for all beta.", "Sec. IV.E", ["exp4"])
def _e4_fv(results):
    fv = np.array([r["measured"]["Fv"] for r in _exp4(results)])
    spread = float((fv.max() - fv.min()) / fv.mean())
    verdict = REPRODUCED if spread < 0.2 else (PARTLY if spread < 0.4 else NOT)
    return verdict, f"measured F_v by beta: {fmt(fv)} N; (max - min)/mean = {100 * spread:.0f} % (criterion 20 %)"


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
    return score(ok, 3), numbers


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
    return score(ok, len(checks)), (", ".join(f"{k}: {v}" for k, v in checks.items()) +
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
    pts = [p for p in points_of(results, "exp2") if p["params"]["theta_f_deg"] == 90.0] + points_of(results, "exp3")
    if not pts or any("inertial" not in p for p in pts):
        return NOT, "the flights lack the inertial power (point files from before it was computed: fly them again)"
    aero = metric(pts, "P_rot")
    total = np.array([p["inertial"]["P_rot_with_inertia"] for p in pts])
    inert = np.array([p["inertial"]["P_rot_inertial"] for p in pts])
    before, after = aero < 0, total < 0
    lost = int(np.sum(before & ~after))
    gained = int(np.sum(after & ~before))
    parts = []
    for dt, (phi, x) in sorted(exp2_at_90(results).items()):
        a = metric(x, "P_rot")
        t = np.array([p["inertial"]["P_rot_with_inertia"] for p in x])
        za, zt = (_zero_crossing(phi, y) for y in (a, t))
        parts.append(f"delta_T = {dt:g}: P_rot < 0 for phi_r = {_feasible_range(phi, a)} from the air alone, "
                     f"{_feasible_range(phi, t)} with inertia (P_rot turns positive at "
                     + " / ".join("never" if math.isnan(z) else f"{z:.1f} deg" for z in (za, zt)) + ")")
    e3 = points_of(results, "exp3")
    n3a = int(np.sum(metric(e3, "P_rot") < 0))
    n3t = int(sum(p["inertial"]["P_rot_with_inertia"] < 0 for p in e3))
    verdict = REPRODUCED if gained > 0 and lost == 0 else (PARTLY if gained > lost else NOT)
    return verdict, (f"the wing's rotational inertial power (encoder kinematics, the lab's belief of the wing's mass "
                     f"properties after the tare; "
                     f"cycle mean "
                     f"{fmt([float(np.min(inert)), float(np.median(inert)), float(np.max(inert))])} W min/median/max) "
                     f"makes P_rot + P_inertial < 0 in {int(after.sum())} of {len(pts)} flights against "
                     f"{int(before.sum())} from the air alone ({gained} gained, {lost} lost). Exp. 2 at Theta_f = "
                     f"90 deg: " + "; ".join(parts) + f". Exp. 3: {n3a} -> {n3t} of {len(e3)} flights feasible")
