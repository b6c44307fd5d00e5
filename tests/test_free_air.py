"""The air on a moving body (kernel API 2): every quasi-steady model sees the wing's velocity relative to
the air, the body's translation and rotation included. Checked against what a fixed rig already flies (a
body turning about z_s is a flap; about y_w, a rotation), against the steady coefficients of a plate
translating through still air (analytic), and the moving-body path against the fixed rig's on a vanishing
body motion. The vortex lattice (stateful: its wake in an inertial frame the kernel carries the body
through) against the fixed rig's flight of the old code bit for bit, the same motion split between hinge
and body, a prescribed rigid motion, and a freestream's steady lattice (Galilean invariance)."""
import math

import numpy as np
import pytest

from mjflap.aero import STATE_FIELDS, get_model, uvlm_core
from mjflap.aero.base import BODY_MOTION, FREE_FLIGHT_API, KERNEL_API
from mjflap.aero.sane_dickinson import sane_dickinson_cd, sane_dickinson_cl
from mjflap.aero.vortex_lattice import VortexLatticeModel, fly_rigid, steady_lift_slope
from mjflap.geometry.wing import Strips, load_planform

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
    assert get_model("vortex-lattice").kernel_api >= FREE_FLIGHT_API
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


# --- the vortex lattice on a moving body ---

VL_T = np.arange(400) * 2e-4
"""s, the vortex-lattice flights' clock: 400 steps of 0.2 ms, about a seventh of a 20 rad/s flap."""
VL_STRIPS = load_planform().strips(40)


def _vl(u=None, w=None, theta_f=None, dtheta_f=None, model="vortex-lattice"):
    """(n, 6) the vortex lattice flown from rest along a flap theta_f = 0.5 sin(20 t) at theta_r = 0.6 (or the
    given theta_f, dtheta_f), the body's motion u, w (n, 3) or (3,) wing frame."""
    th_f = 0.5 * np.sin(20 * VL_T) if theta_f is None else theta_f
    dth_f = 10 * np.cos(20 * VL_T) if dtheta_f is None else dtheta_f
    out = get_model(model).wrench(VL_STRIPS, RHO, np.full(VL_T.size, 0.6), dth_f, np.zeros(VL_T.size),
                                  theta_f=th_f, t=VL_T, u=u, w=w)
    return np.concatenate([out.force, out.moment], axis=1)


def _assert_close_per_component(a, b, tol):
    """|a - b| <= tol x each column's largest |b|, (n, 6) wrenches; prints the measured ratio."""
    err = np.abs(a - b).max(axis=0) / np.maximum(np.abs(b).max(axis=0), 1e-9 * np.abs(b).max())
    print(f"largest difference / scale per component: {err.max():.2e}")
    assert np.all(err <= tol), err


def _digest(*arrays):
    import hashlib
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


OLD_VL_WRENCH = "7fba3d40d4b77bbcfb66511be07d7d2a481dffffa94072aced3d0220e633eedf"
OLD_VL_RIG = "e4d344aa488b869bce581c0b622f87005855d880b9879c0b22b3cf309deb0825"
"""sha256 of the vortex lattice's wrench along ``_vl()``'s flap, and of the fixed rig's one-cycle
vortex-lattice flight (``tests.test_rig._setup``), computed by these tests' own functions on the commit that
changed the default lattice (the unsteady load on the rings' areas, ``span_spacing=tip``). Before it, the
former default gave 27b99f51... and de99acc9..., the code's before the lattice read the body's motion
(commit c88045a), also with the wake sums of ``uvlm_core.grid_induce`` shared per vertex. IEEE round-off
of the same operations on x86-64 with this lock's numba; another platform's libm may differ in the last
bit, and then this test names that."""


def test_the_fixed_rigs_vortex_lattice_wrench_is_the_old_codes_bit_for_bit():
    a = _vl()
    assert _digest(a[:, :3], a[:, 3:]) == OLD_VL_WRENCH
    np.testing.assert_array_equal(_vl(u=np.zeros(3), w=np.zeros(3)), a)


@pytest.mark.slow
def test_the_fixed_rigs_vortex_lattice_flight_is_the_old_codes_bit_for_bit():
    from tests.test_rig import _setup
    rig, ref, s, tm = _setup(cycles=1)
    a = rig.run(ref, get_model("vortex-lattice"), s, 1.2, substeps=tm.substeps, loop="compiled")
    assert _digest(*(getattr(a, n) for n in ("theta", "dtheta", "sensor_force", "sensor_torque", "aero_force",
                                             "aero_moment"))) == OLD_VL_RIG


def test_a_lattice_on_a_body_turning_about_the_stroke_axis_flies_as_a_faster_flap():
    """A body turning at a constant 6 rad/s about z_s through B carries the wing as a flap 6 rad/s faster
    does on the fixed rig (the old path): the same wing motion in the same inertial frame, so the same wake
    and loads to round-off (the body's turn is a product of 400 Rodrigues steps)."""
    om = 6.0
    body = _vl(w=om * np.array([-math.sin(0.6), 0.0, math.cos(0.6)]))
    hinge = _vl(theta_f=0.5 * np.sin(20 * VL_T) + om * VL_T, dtheta_f=10 * np.cos(20 * VL_T) + om)
    assert np.abs(hinge[:, 0]).max() > 0.01
    _assert_close_per_component(body, hinge, 1e-9)


def _rot(axis, a):
    c, s = math.cos(a), math.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[i, j], R[j, i] = -s, s
    return R


def test_a_lattice_on_a_moving_body_flies_the_prescribed_rigid_motion():
    """A body translating at a constant 2 m/s (world frame) while turning at a constant 5 rad/s about x_s
    through B: the kernel (the body's pose integrated from u and w) against ``fly_rigid`` along the
    exact pose R(t) = R_x(5 t) R_z(theta_f) R_y(theta_r), B(t) = V t, flown by the same compiled step.
    Equal to 1e-9 of each component's scale: the integration is exact for constant rates up to round-off."""
    n, th_r = VL_T.size, 0.6
    th_f, dth_f = 0.5 * np.sin(20 * VL_T), 10 * np.cos(20 * VL_T)
    V, om = np.array([2.0, -0.5, 1.0]), 5.0
    R = np.empty((n, 3, 3))
    u, w, om_w = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        Rs = np.empty((3, 3))
        uvlm_core.flapper_pose(th_f[k], th_r, Rs)
        R[k] = _rot(0, om * VL_T[k]) @ Rs
        u[k] = R[k].T @ V
        w[k] = Rs.T @ np.array([om, 0.0, 0.0])
        om_w[k] = w[k] + dth_f[k] * np.array([-math.sin(th_r), 0.0, math.cos(th_r)])
    m = VortexLatticeModel()
    out = m.wrench(VL_STRIPS, RHO, np.full(n, th_r), dth_f, np.zeros(n), theta_f=th_f, t=VL_T, u=u, w=w)
    kernel = np.concatenate([out.force, out.moment], axis=1)
    rigid = fly_rigid(m.kernel_data(VL_STRIPS), R, VL_T[:, None] * V, u, om_w, VL_T, RHO)
    assert np.abs(rigid[:, 0]).max() > 0.01
    _assert_close_per_component(kernel, rigid, 1e-9)


def test_a_plate_carried_through_still_air_meets_the_freestream_lattice():
    """Galilean invariance: a flat plate (AR 8, chord 1 m) carried by the body at 1 m/s, 1 deg, leading edge
    first, through still air, no hinge moving (the kernel's moving-body path, its wake left behind in the
    inertial frame), reaches the lift of the same plate held fixed in a freestream of -1 m/s
    (``steady_lift_slope``: the classical steady lattice, a flat wake 2000 chords along the freestream, an
    independent code path) within 1 % once it has travelled 30-40 chords (attached flow, no friction; the
    unsteady wake keeps 60 chords) on average, and within 2 % at every step: the lift has a sawtooth of a
    wake step's period (8 physics steps), 1.0 % peak to peak at the default lattice. At larger angles and
    AR 4 the free wake's roll-up, which the flat steady wake lacks, moves it by 2-3 % (4 deg, AR 4)."""
    alpha = math.radians(1.0)
    b, n_s = 8.0, 16
    st = Strips(r=(np.arange(n_s) + 0.5) * b / n_s, c=np.ones(n_s), dr=np.full(n_s, b / n_s))
    m = VortexLatticeModel("none", M=4, N=8, wake_step=0.5, wake_chords=60.0, friction="none")
    dt = 0.5 / 8
    t = np.arange(int(40.0 / dt) + 1) * dt
    n = t.size
    # wing frame: the plate's normal x_w, chord from leading to trailing edge along -z_w
    u = np.array([-math.sin(alpha), 0.0, math.cos(alpha)])
    out = m.wrench(st, RHO, np.zeros(n), np.zeros(n), np.zeros(n), theta_f=np.zeros(n), t=t, u=u)
    lift = out.force @ np.array([math.cos(alpha), 0.0, math.sin(alpha)]) / (0.5 * RHO * st.area)
    steady = steady_lift_slope(st, 4, 8, alpha=alpha, span_spacing=m.span_spacing) * alpha     # the same lattice
    late = t >= 30.0
    print(f"C_L at 30-40 chords / the freestream lattice's - 1: mean {lift[late].mean() / steady - 1:+.4f}, "
          f"{lift[late].min() / steady - 1:+.4f} to {lift[late].max() / steady - 1:+.4f}")
    assert lift[late].mean() == pytest.approx(steady, rel=0.01)
    np.testing.assert_allclose(lift[late], steady, rtol=0.02)


def _mirror_flight(polar_w=False):
    """(left, right) (n, 6) wrenches of one wing and its mirror image through the wing's plane (x_w -> -x_w)
    flown from rest on two instances: the angles, their rates and accelerations negated, the body's velocity
    mirrored as a vector (u_x negated) and its angular velocity as an axial vector (w_y, w_z negated; with
    ``polar_w`` wrongly as a vector instead, w_x negated)."""
    t = np.arange(1200) * 2e-4
    th_r, dth_r = 0.6 * np.cos(20 * t), -12 * np.sin(20 * t)
    ddth_r, ddth_f = -240 * np.cos(20 * t), -200 * np.sin(20 * t)
    th_f, dth_f = 0.5 * np.sin(20 * t), 10 * np.cos(20 * t)
    u = np.stack([0.2 * np.sin(7 * t), 0.1 + 0 * t, -0.3 * np.cos(5 * t)], axis=1)
    w = np.stack([1.5 * np.cos(3 * t), -0.8 + 0 * t, 2.0 * np.sin(4 * t)], axis=1)
    mu, mw = u * [-1.0, 1.0, 1.0], w * ([-1.0, 1.0, 1.0] if polar_w else [1.0, -1.0, -1.0])
    out = []
    for s, uu, ww in ((1.0, u, w), (-1.0, mu, mw)):
        r = VortexLatticeModel().wrench(VL_STRIPS, RHO, s * th_r, s * dth_f, s * dth_r, s * ddth_f, s * ddth_r,
                                        theta_f=s * th_f, t=t, u=uu, w=ww)
        out.append(np.concatenate([r.force, r.moment], axis=1))
    return out


def test_the_lattice_on_mirrored_inputs_gives_the_mirrored_wrench_bit_for_bit():
    """The kernel's arithmetic is mirror-exact: on exactly mirrored inputs (``_mirror_flight``), with a wake of
    a dozen wake steps and the body moving, the mirror wing's wrench is the mirror of the wing's (F_x and the
    moment's y, z negated), to the last bit (IEEE negation is exact and every sum runs in the same order). So
    the vehicle's left/right asymmetry in this air is seeded outside the kernel (docs/background/vortex-
    lattice.md, Mirror symmetry). A symmetry check of the arithmetic, not of the physics; the wrongly mirrored
    angular velocity shows it can fail."""
    left, right = _mirror_flight()
    assert np.abs(left[:, 4]).max() > 1e-4 and np.abs(left[:, 0]).max() > 1e-2
    np.testing.assert_array_equal(right, left * [-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
    left, wrong = _mirror_flight(polar_w=True)
    assert np.abs(wrong - left * [-1.0, 1.0, 1.0, 1.0, -1.0, -1.0]).max() > 1e-3 * np.abs(left).max()
