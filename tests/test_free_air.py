"""The air on a moving body (kernel API 2): every quasi-steady model sees the wing's velocity relative to
the air, the body's translation and rotation included. Checked against what a fixed rig already flies (a
body turning about z_s is a flap; about y_w, a rotation), against the steady coefficients of a plate
translating through still air (analytic), and the moving-body path against the fixed rig's on a vanishing
body motion."""
import math

import numpy as np
import pytest

from mjflap.aero import STATE_FIELDS, get_model
from mjflap.aero.base import BODY_MOTION, FREE_FLIGHT_API, KERNEL_API
from mjflap.aero.sane_dickinson import sane_dickinson_cd, sane_dickinson_cl
from mjflap.geometry.wing import load_planform

RHO = 1.2
STRIPS = load_planform().strips(20)
QUASI_STEADY = ("paper", "paper-truncated", "sane-dickinson", "whitney-wood", "mujoco-fluid")


def _wrench(name, theta_r=0.3, dthf=0.0, dthr=0.0, ddthf=0.0, ddthr=0.0, u=(0, 0, 0), w=(0, 0, 0)):
    """(6,) one state's wrench (F N, M N m about B, wing frame)."""
    out = get_model(name).wrench(STRIPS, RHO, [theta_r], [dthf], [dthr], [ddthf], [ddthr], [0.0], [0.0],
                                 u=np.array([u], float), w=np.array([w], float))
    return np.concatenate([out.force[0], out.moment[0]])


def test_the_state_layout_appends_the_body_motion():
    assert KERNEL_API == FREE_FLIGHT_API == 2
    assert STATE_FIELDS[BODY_MOTION:] == ("u_x", "u_y", "u_z", "w_x", "w_y", "w_z")
    for name in QUASI_STEADY:
        assert get_model(name).kernel_api >= FREE_FLIGHT_API, name
    assert get_model("vortex-lattice").kernel_api < FREE_FLIGHT_API     # its wake is not yet a free body's
    from mjflap.aero import AeroModel
    assert AeroModel.kernel_api < FREE_FLIGHT_API     # a plugin that states no version reads no body motion


@pytest.mark.parametrize("name", QUASI_STEADY)
def test_a_body_turning_about_the_stroke_axis_is_a_flap(name):
    """The wing's angular velocity is w + dtheta_f z_s + dtheta_r y_w: the same total, split differently
    between the hinge and the body, is the same air (z_s = (-sin theta_r, 0, cos theta_r) in the wing frame)."""
    th, om = 0.4, 55.0
    dthr = 0.0 if name in ("sane-dickinson", "whitney-wood") else 30.0   # their added mass has dthf dthr
    hinge = _wrench(name, th, dthf=om, dthr=dthr)
    body = _wrench(name, th, dthr=dthr, w=(-om * math.sin(th), 0.0, om * math.cos(th)))
    assert np.abs(hinge).max() > 1e-3
    np.testing.assert_allclose(body, hinge, rtol=1e-10, atol=1e-12 * np.abs(hinge).max())


@pytest.mark.parametrize("name", QUASI_STEADY)
def test_a_body_pitching_about_the_span_is_a_wing_rotation(name):
    u = (1.5, 0.0, -2.0)
    hinge = _wrench(name, 0.2, dthr=40.0, u=u)
    body = _wrench(name, 0.2, u=u, w=(0.0, 40.0, 0.0))
    assert np.abs(hinge).max() > 1e-4
    np.testing.assert_allclose(body, hinge, rtol=1e-10, atol=1e-12 * np.abs(hinge).max())


def _expected_translation(name, ux, uz):
    """(F_x, F_z) N of the whole wing translating at (ux, 0, uz) m/s through still air, wing frame:
    the model's steady coefficients at alpha = atan2(|ux|, |uz|) on q S."""
    U2, S = ux * ux + uz * uz, STRIPS.area
    alpha = math.atan2(abs(ux), abs(uz))
    q = 0.5 * RHO * U2 * S
    if name.startswith("paper"):
        return -math.copysign(1.0, ux) * 6 / math.pi * alpha * q, 0.0
    if name == "whitney-wood":
        cn = math.hypot(1.8 * math.sin(2 * alpha), 1.9 - 1.5 * math.cos(2 * alpha))
        return -math.copysign(1.0, ux) * cn * q, 0.0
    # sane-dickinson: drag against the motion, lift perpendicular to it on the normal force's side
    cl, cd = sane_dickinson_cl(alpha), sane_dickinson_cd(alpha)
    U = math.sqrt(U2)
    drag = (-cd * q * ux / U, -cd * q * uz / U)
    n = -math.copysign(1.0, ux)
    lift_dir = np.array([uz, -ux]) / U * (1.0 if n * uz > 0 else -1.0)
    return drag[0] + cl * q * lift_dir[0], drag[1] + cl * q * lift_dir[1]


@pytest.mark.parametrize("name", ("paper", "paper-truncated", "sane-dickinson", "whitney-wood"))
@pytest.mark.parametrize("ux, uz", ((-2.0, 3.0), (1.0, 1.0), (0.5, -2.5)))
def test_a_wing_carried_through_still_air_feels_its_steady_coefficients(name, ux, uz):
    """No hinge moves, the body carries the wing at u: every strip sees the same inflow, so the wing's
    force is the model's coefficient on q S and its moment about z_w is -F_x times the area's centroid."""
    got = _wrench(name, 0.3, u=(ux, 0.0, uz))
    fx, fz = _expected_translation(name, ux, uz)
    assert got[0] == pytest.approx(fx, rel=1e-12)
    assert got[2] == pytest.approx(fz, rel=1e-12, abs=1e-15)
    centroid = float(np.sum(STRIPS.r * STRIPS.c * STRIPS.dr) / STRIPS.area)
    assert got[5] == pytest.approx(-fx * centroid, rel=1e-12)


@pytest.mark.parametrize("name", ("sane-dickinson", "whitney-wood"))
def test_the_moving_body_path_meets_the_fixed_rig_path(name):
    """These two share one inflow direction over the span on a fixed rig and compute each strip's own on a
    moving body: at a body speed of 1e-12 m/s the two paths give the same wrench."""
    kw = dict(theta_r=0.5, dthf=60.0, dthr=-25.0, ddthf=3e3, ddthr=-2e3)
    fixed = _wrench(name, **kw)
    moving = _wrench(name, **kw, u=(1e-12, 0.0, 0.0))
    np.testing.assert_allclose(moving, fixed, rtol=1e-9, atol=1e-12 * np.abs(fixed).max())
