"""Each claim judged on made-up results: it must be able to fail, and be n/a where it cannot."""
import numpy as np
import pytest

from mjflap.paper import claims
from mjflap.paper.claims import NA, NOT, PARTLY, REPRODUCED, sweeps


def _pt(params, measured, model=None, physics="paper", model_name="paper", **extra):
    keys = ("CL", "CD", "L_over_D", "Fv", "Fh", "Fv_over_D", "P_rot", "P_flap", "P_total")
    m = {k: measured.get(k, 1.0) for k in keys}
    return {"params": params, "measured": m, "model": {k: (model or measured).get(k, 1.0) for k in keys},
            "physics": physics, "model_name": model_name, "K": 0.1, **extra}


def _verdict(cid, results):
    return claims.CLAIMS[cid][3](results)


def test_conclusion_8_is_na_when_the_air_is_the_model_and_can_fail_otherwise():
    def exp1(physics, err_small, err_large):
        return {"exp1": {"points": [
            _pt({"theta_f_deg": 30.0}, {"L_over_D": 1.0}, {"L_over_D": 1.0 + err_small}, physics=physics),
            _pt({"theta_f_deg": 90.0}, {"L_over_D": 1.0}, {"L_over_D": 1.0 + err_large}, physics=physics)]}}
    v, ev = _verdict("conclusion-8", exp1("paper", 0.2, 0.01))
    assert v == NA and "analysis model itself" in ev
    assert _verdict("conclusion-8", exp1("whitney-wood", 0.2, 0.01))[0] == REPRODUCED
    assert _verdict("conclusion-8", exp1("whitney-wood", 0.01, 0.2))[0] == NOT


def test_the_calibration_claim_is_na_and_reports_what_it_identified():
    cal = {"calibration": {"calibration": [{"physics": "paper", "dC1_dalpha": 1.9, "C2": 0.65, "C_my": 0.5},
                                           {"physics": "whitney-wood", "dC1_dalpha": 3.3, "C2": 0.1, "C_my": 0.4}]}}
    v, ev = _verdict("calibration-recovers-coefficients", cal)
    assert v == NA and "3.3000" in ev and "whitney-wood" in ev


def _exp2(ld, cl=lambda tf, dt, phi: 1.0 + 0.01 * phi):
    pts = []
    for tf in (40.0, 90.0):
        for dt in (90.0, 150.0, 3000.0):
            for phi in (-10.0, 0.0, 10.0, 20.0):
                pts.append(_pt({"theta_f_deg": tf, "delta_t": dt, "phi_r_deg": phi},
                               {"L_over_D": ld(tf, dt, phi), "CL": cl(tf, dt, phi)}))
    return {"exp2": {"points": pts}}


def test_conclusion_4_is_judged_per_stroke_amplitude():
    def ld(slow_at_40, slow_at_90):
        def f(tf, dt, phi):
            base = 1.0 - abs(phi - 10) * 0.01
            if dt == 90.0:
                return base * (slow_at_40 if tf == 40 else slow_at_90)
            return base
        return f
    assert _verdict("conclusion-4", _exp2(ld(1.2, 0.8)))[0] == REPRODUCED
    v, ev = _verdict("conclusion-4", _exp2(ld(0.8, 0.8)))     # slow flip worst at 40 deg: Sec. IV.C says best
    assert v == PARTLY and "slow flip highest: False" in ev
    # delta_T changing C_L a lot at 90 deg fails the C_L part
    cl = lambda tf, dt, phi: 1.0 + (0.3 if dt == 90.0 else 0.0)   # noqa: E731
    assert _verdict("conclusion-4", _exp2(ld(1.2, 0.8), cl))[0] == PARTLY


def test_exp2_ld_peak_uses_about_10_deg():
    at = lambda peak: (lambda tf, dt, phi: 1.0 - abs(phi - peak) * 0.01)   # noqa: E731
    assert _verdict("exp2-ld-peak", _exp2(at(10.0)))[0] == REPRODUCED
    assert _verdict("exp2-ld-peak", _exp2(at(20.0)))[0] == NOT      # inside the old 0-20 deg, not "about 10"


def _exp4(rows):
    return {"exp4": {"exp4": rows, "points": []}}


def _row(beta, tf, phi, ad, au, converged=True):
    return {"beta_deg": beta, "Theta_f_deg": tf, "phi_r_deg": phi, "alpha_d_deg": ad, "alpha_u_deg": au,
            "converged": converged, "fh_residual": 1e-6 if converged else 0.3, "iterations": 10}


def test_exp4_measured_matches_model_is_na_when_the_air_is_the_model_and_can_fail_otherwise():
    def res(physics, err):
        side = {"Fv": 0.1, "Fh": 0.0, "Fv_over_D": 2.0}
        rows = [{**_row(b, 90, 5, 20, 20), "model": side, "measured": {**side, "Fv": 0.1 * (1 + err)}}
                for b in (0, 30)]
        return {"exp4": {"exp4": rows, "points": [{"physics": physics, "model_name": "paper"}] * 2}}
    verdict, evidence = _verdict("exp4-measured-matches-model", res("paper", 0.0))
    assert verdict == NA and "analysis model itself" in evidence
    assert _verdict("exp4-measured-matches-model", res("whitney-wood", 0.0))[0] == REPRODUCED
    assert _verdict("exp4-measured-matches-model", res("whitney-wood", 0.2))[0] != REPRODUCED


def test_exp4_trends_leave_an_unconverged_point_out_of_every_sub_check():
    good = [_row(b, 90 - b / 3, 9 - b / 5, 24 + b * 0.7, 24 - b / 4) for b in (0, 30, 60)]
    wild = _row(90, 95, 30, 10, 80, converged=False)     # would break every trend if counted
    v, ev = _verdict("exp4-trends", _exp4(good + [wild]))
    assert v == REPRODUCED and "left out of every sub-check" in ev and "beta = 90: alpha_d" not in ev
    # a converged beta = 90 that misses the end point is counted and fails
    bad90 = _row(90, 60, -9, 70, 5)
    v, ev = _verdict("exp4-trends", _exp4(good + [bad90]))
    assert v == PARTLY and "beta = 90: alpha_d ~ 90, alpha_u ~ 0: False" in ev
    rising = [_row(b, 60 + b / 3, 9 - b / 5, 24 + b * 0.7, 24 - b / 4) for b in (0, 30, 60)]
    assert "Theta_f falls (slope < 0): False" in _verdict("exp4-trends", _exp4(rising))[1]


def test_conclusion_9_needs_negative_rotational_power_at_the_optimum():
    exp2 = _exp2(lambda tf, dt, phi: 1.0)
    for p in exp2["exp2"]["points"]:
        p["measured"]["P_rot"] = -0.001
    thorax = {"rotation": {"phi_r_deg": 5.0}}

    def results(p_rot_opt, flips=True):
        opt = _pt({"beta_deg": 0.0, "theta_f_deg": 90.0, "phi_r_deg": 9.3, "alpha_d_deg": 24.3,
                   "alpha_u_deg": 24.3}, {"P_rot": p_rot_opt})
        return {**exp2, "exp4": {"exp4": [], "points": [opt]},
                "thorax": thorax if flips else {"rotation": None}}
    assert _verdict("conclusion-9", results(-0.002))[0] == REPRODUCED
    v, ev = _verdict("conclusion-9", results(+0.002))      # the thorax flipping does not rescue it
    assert v == NOT and "decisive" in ev and "separate" in ev
    assert _verdict("conclusion-9", results(-0.002, flips=False))[0] == PARTLY
    # without Exp. 4, Exp. 2's nominal flip in the optimal phase range decides
    for p in exp2["exp2"]["points"]:
        p["measured"]["P_rot"] = 0.001
    assert _verdict("conclusion-9", {**exp2})[0] == NOT


def _exp3(cl_peak, ld_peak):
    pts = []
    for phi in (-5.0, 5.0):
        for a in (10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 55.0, 60.0):
            cl = 1.0 - abs(a - cl_peak) * 0.01
            ld = 2.0 - abs(a - ld_peak) * 0.05
            pts.append(_pt({"phi_r_deg": phi, "alpha_deg": a}, {"CL": cl, "L_over_D": ld}))
    return {"exp3": {"points": pts}}


def test_conclusion_6_counts_only_what_the_paper_states():
    # the peaks where the paper has them; C_L x L/D peaks outside 25-40 deg: not a criterion of the paper
    r = _exp3(55.0, 15.0)
    from mjflap.paper.claims.base import metric, param
    from mjflap.paper.claims.sweeps import exp3_groups
    comp = {phi: param(x, "alpha_deg")[int(np.nanargmax(metric(x, "CL") * metric(x, "L_over_D")))]
            for phi, x in exp3_groups(r).items()}
    assert not all(25 <= a <= 40 for a in comp.values())
    v, ev = _verdict("conclusion-6", r)
    assert v == REPRODUCED and "this project's reading, not counted" in ev
    assert _verdict("conclusion-6", _exp3(30.0, 40.0))[0] == NOT


def test_beat_excess_uses_the_points_planform_and_air_density():
    from mjflap.aero import PaperModel
    from mjflap.geometry.wing import load_planform
    n = 200
    s = np.arange(n) / n
    dthf = -2 * np.pi * 3 * np.cos(2 * np.pi * s)
    thr = np.full(n, 0.5) * np.sign(np.cos(2 * np.pi * s))
    dthr = np.zeros(n)
    fx = PaperModel(truncated=True).wrench(load_planform().strips(40), 2.4, thr, dthf, dthr).force[:, 0]
    point = {"rho": 2.4, "strips": 40, "beat": {"measured": {"F_x": fx.tolist()}, "theta_r": thr.tolist(),
                                                "dtheta_f": dthf.tolist(), "dtheta_r": dthr.tolist()}}
    assert sweeps._beat_excess(point) == pytest.approx(0.0, abs=1e-9)
    assert sweeps._beat_excess({**point, "rho": 1.2}) == pytest.approx(0.5, rel=1e-6)


def test_lab_budget_arithmetic_on_made_up_points():
    """The budget's effects are relative changes of the lab's measurement when one imperfection is
    removed (P_rot: the difference, W), its measured-vs-model per lab; made-up numbers, exact answers."""
    from mjflap.paper.kinds.budget import CASES, budget

    def point(cl, ld, pt, prot, model_cl=1.0):
        return {"measured": {"CL": cl, "L_over_D": ld, "P_total": pt, "P_rot": prot},
                "model": {"CL": model_cl, "L_over_D": 2.0, "P_total": 0.1, "P_rot": 0.0},
                "lab": {"tare": {"mass_error": 1e-3, "com_error_norm_m": 1e-4}, "inertia_error": [0.05, -0.05, 0.03]},
                "seed": 7, "params": {}}
    pts = {cid: point(1.0, 2.0, 0.1, 0.0) for cid, _, _ in CASES}
    pts["lab"] = point(1.1, 1.8, 0.1, 0.004)
    pts["no_noise"] = point(1.0, 2.0, 0.08, 0.001)
    b = budget(pts)
    assert b["effects"]["no_noise"]["CL"] == pytest.approx(0.1)
    assert b["effects"]["no_noise"]["L_over_D"] == pytest.approx(-0.1)
    assert b["effects"]["no_noise"]["P_total"] == pytest.approx(0.25)
    assert b["effects"]["no_noise"]["P_rot"] == pytest.approx(0.003)           # absolute, W
    assert b["measured_vs_model"]["lab"]["CL"] == pytest.approx(0.1)
    assert b["measured_vs_model"]["ideal"]["CL"] == pytest.approx(0.0)
    assert b["seed"] == 7 and b["tare"] == {"mass_error": 1e-3, "com_error_norm_m": 1e-4}
