"""Each literature model against something it did not write: published fit values, a steadily
revolving plate (analytic), added-mass symmetry, rotational circulation, and MuJoCo itself."""
import math

import mujoco
import numpy as np
import pytest

from mjflap import KinematicParams, RunConfig
from mjflap.aero import MujocoFluidModel, get_model, model_names
from mjflap.aero.mujoco_fluid import strip_boxes_spec
from mjflap.aero.sane_dickinson import sane_dickinson_cd, sane_dickinson_cl
from mjflap.geometry.frames import rot_y
from mjflap.geometry.wing import load_planform
from mjflap.lab.runner import run_flapper

RHO = 1.2
STRIPS = load_planform().strips()
BLADE_MODELS = ("paper", "paper-truncated", "sane-dickinson", "whitney-wood")


def _coefficients(name, alpha):
    """(C_L, C_D, normal coefficient) a model should show on a revolving plate at alpha (rad)."""
    if name.startswith("paper"):
        c1 = 6 / math.pi * alpha
        return c1 * math.cos(alpha), c1 * math.sin(alpha), c1
    if name == "sane-dickinson":
        cl, cd = sane_dickinson_cl(alpha), sane_dickinson_cd(alpha)
        return cl, cd, None
    cl, cd = 1.8 * math.sin(2 * alpha), 1.9 - 1.5 * math.cos(2 * alpha)
    cn = math.hypot(cl, cd)
    return cn * math.cos(alpha), cn * math.sin(alpha), cn


def test_published_fit_values():
    a = math.radians(45)
    assert sane_dickinson_cl(a) == pytest.approx(1.8046, abs=1e-4)
    assert sane_dickinson_cd(a) == pytest.approx(1.7037, abs=1e-4)
    # Dickinson et al. (1999): the lift peak lies near 45 deg, drag grows to ~3.4 at 90 deg.
    grid = np.radians(np.linspace(0, 90, 901))
    assert math.degrees(grid[np.argmax([sane_dickinson_cl(x) for x in grid])]) == pytest.approx(45.6, abs=0.5)
    assert sane_dickinson_cd(math.pi / 2) == pytest.approx(1.92 - 1.55 * math.cos(math.radians(2.04 * 90 - 9.82)))


@pytest.mark.parametrize("name", BLADE_MODELS)
@pytest.mark.parametrize("alpha_deg, omega", [(20, -12.0), (45, -30.0), (70, 8.0)])
def test_steadily_revolving_plate(name, alpha_deg, omega):
    """Constant alpha and rate: lift and drag (frame 1) equal the coefficients times
    0.5 rho omega^2 sum r^2 c dr, and the wing is pushed against its motion."""
    alpha = math.radians(alpha_deg)
    theta_r = math.copysign(math.pi / 2 - alpha, -omega)   # paper's convention: theta_r > 0 on the downstroke
    w = get_model(name).wrench(STRIPS, RHO, [theta_r], [omega], [0.0], [0.0], [0.0])
    q = 0.5 * RHO * omega ** 2 * np.sum(STRIPS.r ** 2 * STRIPS.c * STRIPS.dr)
    D, _, L = rot_y(np.array([theta_r]))[0] @ w.force[0]
    cl, cd, _ = _coefficients(name, alpha)
    assert L == pytest.approx(cl * q, rel=1e-9)
    assert abs(D) == pytest.approx(cd * q, rel=1e-9)
    # the leading edge moves along -omega x_1 (omega z_1 x r y_1 = -omega r x_1): drag opposes it
    assert D * omega > 0


@pytest.mark.parametrize("name", ("sane-dickinson", "whitney-wood"))
def test_added_mass_vanishes_at_constant_velocity_and_is_odd_in_acceleration(name):
    m = get_model(name)
    state = dict(theta_r=[0.8], dtheta_f=[-20.0], dtheta_r=[0.0])
    base = m.wrench(STRIPS, RHO, **state, ddtheta_f=[0.0], ddtheta_r=[0.0])
    for acc in ({"ddtheta_f": [500.0], "ddtheta_r": [0.0]}, {"ddtheta_f": [0.0], "ddtheta_r": [3000.0]}):
        plus = m.wrench(STRIPS, RHO, **state, **acc)
        minus = m.wrench(STRIPS, RHO, **state, **{k: [-v[0]] for k, v in acc.items()})
        added_p, added_m = plus.force - base.force, minus.force - base.force
        assert np.abs(added_p).max() > 1e-4 * np.abs(base.force).max()
        np.testing.assert_allclose(added_p, -added_m, rtol=1e-9, atol=1e-15)
    # at constant rates nothing but the quasi-steady terms remain: no acceleration, no added mass
    np.testing.assert_allclose(base.force, m.wrench(STRIPS, RHO, **state).force, rtol=0, atol=0)


@pytest.mark.parametrize("name", ("paper", "sane-dickinson", "whitney-wood"))
def test_pitch_up_during_translation_adds_force(name):
    """Downstroke (dtheta_f < 0, theta_r > 0): pitching up (dtheta_r < 0, alpha rising) adds
    normal force through rotational circulation (paper, Sane & Dickinson) or damping (W&W)."""
    m = get_model(name)
    f0 = m.wrench(STRIPS, RHO, [0.9], [-20.0], [0.0]).force[0, 0]
    up = m.wrench(STRIPS, RHO, [0.9], [-20.0], [-15.0]).force[0, 0]
    down = m.wrench(STRIPS, RHO, [0.9], [-20.0], [15.0]).force[0, 0]
    assert f0 < 0 and up < f0 and down > f0


def test_mujoco_fluid_port_equals_qfrc_fluid():
    """The port's wrench about B, mapped through the hinge axes (the body Jacobian of the two
    hinges through B), equals MuJoCo's own qfrc_fluid on the same state to 1e-9 relative."""
    model = MujocoFluidModel()
    for strips in (load_planform().strips(10), STRIPS):
        spec = strip_boxes_spec(strips)
        spec.option.density, spec.option.viscosity = RHO, model.viscosity
        m = spec.compile()
        d = mujoco.MjData(m)
        rng = np.random.default_rng(7)
        for _ in range(25):
            thf, thr = rng.uniform(-1.5, 1.5, 2)
            dthf, dthr = rng.uniform(-40, 40), rng.uniform(-120, 120)
            d.qpos[:] = thf, thr
            d.qvel[:] = dthf, dthr
            mujoco.mj_forward(m, d)
            M = model.wrench(strips, RHO, [thr], [dthf], [dthr]).moment[0]
            q = np.array([-math.sin(thr) * M[0] + math.cos(thr) * M[2], M[1]])
            np.testing.assert_allclose(q, d.qfrc_fluid, rtol=1e-9, atol=1e-9 * np.abs(d.qfrc_fluid).max())


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if get_model(n).stateful else n
                                  for n in model_names()])
def test_every_model_flies_the_rig_and_the_pipeline_recovers_it(name):
    """Swapping the physics changes no other code path: the same rig, sensor and analysis;
    measured against the same model as the analysis within 2.5 % (the paper's model within
    0.5 %; Sane & Dickinson's force steps at broadside, which the 15 f filter smooths, are the
    largest gap, ~1.8 %)."""
    r = run_flapper(KinematicParams(), config=RunConfig(cycles=2, physics=name, model=name))
    assert r.config.physics == name and r.config.model == name
    tol = 0.005 if name.startswith("paper") else 0.025
    assert r.measured.CL == pytest.approx(r.model.CL, rel=tol)
    # The vortex lattice's loads carry content above the lab's 15 f low-pass (the jumps of its
    # wake steps), which mean |D| and the power feel and the measurement does not: measured
    # L/D +1.0 % / +4.2 %, P_total -0.5 % / -0.7 %, C_L +0.1 % / -0.9 % (vortex-lattice / -attached).
    tol = 0.1 if get_model(name).stateful else tol
    assert r.measured.L_over_D == pytest.approx(r.model.L_over_D, rel=tol)
    assert r.measured.P_total == pytest.approx(r.model.P_total, rel=tol)


def test_models_describe_their_source_and_coefficients():
    for name in model_names():
        d = get_model(name).describe()
        assert d["name"] == name and len(d["source"]) > 20 and d["coefficients"]


def test_models_command_and_truncated_flag_gone(capsys):
    import json

    from mjflap.cli import main
    assert main(["models", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in listed] == model_names()
    assert main(["run", "--truncated"]) == 2      # replaced by --model paper-truncated
    assert "unrecognized arguments: --truncated" in capsys.readouterr().err
    assert main(["run", "--physics", "warp"]) == 2
    assert "aero model 'warp' is unknown" in capsys.readouterr().err


@pytest.mark.parametrize("name", ("sane-dickinson", "whitney-wood"))
def test_centre_of_pressure_is_measured_from_the_edge_that_leads(name):
    """Same inflow angle, once leading edge first and once trailing edge first (theta_r mirrored):
    the force is the same, and its chordwise point moves from x_cp to c - x_cp."""
    m = get_model(name)
    alpha = math.radians(30)
    le = m.wrench(STRIPS, RHO, [math.pi / 2 - alpha], [-20.0], [0.0])      # Vz > 0: leading edge first
    te = m.wrench(STRIPS, RHO, [-(math.pi / 2 - alpha)], [-20.0], [0.0])   # Vz < 0: trailing edge first
    x = 0.05 + 0.82 * alpha / math.pi
    s = STRIPS
    q = 0.5 * RHO * 400.0 * s.r ** 2 * s.c * s.dr
    fx = le.force[0, 0]
    # M_y = -sum x_i dF_i with the strip loads proportional to q
    assert le.moment[0, 1] == pytest.approx(-np.sum(x * s.c * q) / np.sum(q) * fx, rel=1e-9)
    assert te.moment[0, 1] == pytest.approx(-np.sum((1 - x) * s.c * q) / np.sum(q) * te.force[0, 0], rel=1e-9)
