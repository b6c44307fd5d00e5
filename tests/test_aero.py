"""The paper's blade-element model against closed forms (Eqs. 5-7, 9) and the analytic
square-wave case (docs/conventions.md, "Blade elements")."""
import math

import numpy as np
import pytest

from mjflap.aero import PaperModel, get_model, model_names
from mjflap.errors import InputError
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.wing import load_planform
from mjflap.lab import analysis

RHO = 1.2


def _closed_form(s, theta_r, dthf, dthr, dc1=6 / math.pi, c2=0.65, cmy=0.5):
    """Eqs. 5-7 and 9 written out: F_x = C1 F1 + F2 with per-strip C1(alpha_i)."""
    vx = -(c2 * s.c * dthr + s.r * dthf * math.cos(theta_r))
    vz = -s.r * dthf * math.sin(theta_r)
    C1 = dc1 * np.arctan2(np.abs(vx), np.abs(vz))
    # Eq. 4 expanded: |V|^2 = C2^2 c^2 dthr^2 + 2 C2 dthr dthf cos(theta_r) r c + r^2 dthf^2
    V2 = c2**2 * s.c**2 * dthr**2 + 2 * c2 * dthr * dthf * math.cos(theta_r) * s.r * s.c + s.r**2 * dthf**2
    dF = -np.sign(vx) * C1 * RHO / 2 * V2 * s.c * s.dr
    return dF.sum(), -cmy * np.sum(s.c * dF), -np.sum(s.r * dF)


@pytest.mark.parametrize("theta_r, dthf, dthr", [(0.96, -25.0, 0.0), (-0.96, 25.0, 3.0), (0.3, -5.0, -40.0),
                                                 (-0.1, 2.0, 60.0), (1.2, 0.0, 10.0)])
def test_kernel_equals_the_closed_form(theta_r, dthf, dthr):
    s = load_planform().strips()
    w = PaperModel().wrench(s, RHO, [theta_r], [dthf], [dthr])
    fx, my, mz = _closed_form(s, theta_r, dthf, dthr)
    assert w.force[0] == pytest.approx([fx, 0, 0], rel=1e-12, abs=1e-15)
    assert w.moment[0] == pytest.approx([0, my, mz], rel=1e-12, abs=1e-15)


def test_pitch_up_during_translation_adds_normal_force():
    """Downstroke (dtheta_f < 0, theta_r > 0): pitching up (alpha rising, dtheta_r < 0) adds
    rotational circulation, so |F_x| grows; pitching down removes it (docs/conventions.md)."""
    s = load_planform().strips()
    m = PaperModel()
    still, up, down = (m.wrench(s, RHO, [0.96], [-25.0], [w]).force[0, 0] for w in (0.0, -20.0, 20.0))
    assert abs(up) > abs(still) > abs(down)
    assert still < 0  # normal force opposes the normal velocity: lift up on the downstroke
    # Upstroke mirror: dtheta_f > 0, theta_r < 0, pitch-up is dtheta_r > 0.
    still_u, up_u = (m.wrench(s, RHO, [-0.96], [25.0], [w]).force[0, 0] for w in (0.0, 20.0))
    assert abs(up_u) > abs(still_u) and still_u > 0


def test_truncated_model_is_c1_f1():
    s = load_planform().strips()
    theta_r, dthf, dthr = 0.96, -25.0, 30.0
    w = get_model("paper-truncated").wrench(s, RHO, [theta_r], [dthf], [dthr])
    alpha = math.pi / 2 - theta_r
    F1 = RHO / 2 * dthf * abs(dthf) * np.sum(s.r**2 * s.c * s.dr)  # Eq. 6
    assert w.force[0, 0] == pytest.approx(6 / math.pi * alpha * F1, rel=1e-12)
    full = get_model("paper").wrench(s, RHO, [theta_r], [dthf], [dthr])
    assert abs(full.force[0, 0] - w.force[0, 0]) > 1e-3 * abs(w.force[0, 0])  # F2 matters here


@pytest.mark.parametrize("alpha_deg", [15, 35, 60])
def test_square_wave_rotation_with_sinusoidal_flap_is_analytic(alpha_deg):
    """C_L = C1(alpha) cos(alpha), L/D = cot(alpha) to 1e-6."""
    s = load_planform().strips()
    f, th, N = 3.0, math.radians(70), 512
    t = np.arange(4 * N) / (f * N)
    w = 2 * math.pi * f
    thf, dthf = th * np.cos(w * t + 0.3), -th * w * np.sin(w * t + 0.3)
    thr = np.where(dthf < 0, 1.0, -1.0) * math.radians(90 - alpha_deg)
    m = WingMotion(t=t, theta_f=thf, dtheta_f=dthf, ddtheta_f=0 * t, theta_r=thr, dtheta_r=0 * t,
                   ddtheta_r=0 * t, f=f, beta=0.0)
    for name in ("paper", "paper-truncated"):
        series = analysis.force_series(analysis.model_wrench(get_model(name), s, RHO, m), m)
        cm = analysis.cycle_metrics(series, s, RHO, f, th)
        a = math.radians(alpha_deg)
        assert cm.CL == pytest.approx(6 / math.pi * a * math.cos(a), rel=1e-6)
        assert cm.L_over_D == pytest.approx(1 / math.tan(a), rel=1e-6)
        assert np.all(series.L > -1e-12)  # lift on both half-strokes


def test_models_are_chosen_by_name():
    assert {"paper", "paper-truncated"} <= set(model_names())
    with pytest.raises(InputError, match="unknown"):
        get_model("nope")


def test_periodic_mean_abs_is_the_exact_mean_of_the_interpolant():
    """periodic_mean_abs equals the mean |y| of the periodic piecewise-linear interpolant (here integrated
    on a dense grid), where mean(abs(samples)) does not; with no sign change the two agree; and unlike
    mean(abs(samples)) it has no kink where a sample changes sign."""
    rng = np.random.default_rng(3)
    n = 40
    y = rng.normal(size=n)
    dense = np.interp(np.linspace(0, n, 400001)[:-1], np.arange(n + 1), np.append(y, y[0]))
    assert analysis.periodic_mean_abs(y) == pytest.approx(np.mean(np.abs(dense)), rel=1e-8)
    assert abs(np.mean(np.abs(y)) - analysis.periodic_mean_abs(y)) > 1e-3
    pos = 1.5 + np.sin(2 * np.pi * np.arange(n) / n)
    assert analysis.periodic_mean_abs(pos) == pytest.approx(np.mean(pos), rel=1e-14)
    shifts = np.linspace(-1e-3, 1e-3, 21)             # samples 0 and 20 of the sine change sign at 0
    for mean_abs, smooth in ((analysis.periodic_mean_abs, True), (lambda v: np.mean(np.abs(v)), False)):
        d2 = np.diff([mean_abs(np.sin(2 * np.pi * np.arange(n) / n) + e) for e in shifts], 2)
        assert (np.max(np.abs(d2)) < 1e-6) == smooth
