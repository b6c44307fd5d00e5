"""The MJCF rigs: they compile, step without MuJoCo warnings and state what the code assumes."""
import os

import mujoco
import numpy as np
import pytest

from mjflap.geometry.mass import lamina_mass_properties
from mjflap.geometry.wing import load_planform
from mjflap.lab.rig import FlapperRig
from mjflap.resources import MODELS_DIR

SCENES = [os.path.join(MODELS_DIR, d, "scene.xml") for d in sorted(os.listdir(MODELS_DIR))
          if os.path.isfile(os.path.join(MODELS_DIR, d, "scene.xml"))]


def _steps_without_warnings(m, steps=2000):
    """Step ``m`` from its rest keyframe; fail on any MuJoCo warning, counted or printed."""
    printed = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(printed.append)
    try:
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
        for _ in range(steps):
            mujoco.mj_step(m, d)
    finally:
        mujoco.set_mju_user_warning(previous)
    assert printed == []
    assert {mujoco.mjtWarning(i).name: d.warning[i].number for i in range(len(d.warning)) if d.warning[i].number} == {}
    assert np.all(np.isfinite(d.qpos))


@pytest.mark.parametrize("scene", SCENES, ids=os.path.dirname)
def test_every_scene_steps_without_warnings(scene):
    """Each model folder follows MuJoCo Menagerie's habits: README, scene.xml, a rest keyframe."""
    assert len(SCENES) == 3
    m = mujoco.MjModel.from_xml_path(scene)
    assert m.opt.density == 0 and m.opt.viscosity == 0  # our aero only, never MuJoCo's fluid model
    assert os.path.isfile(os.path.join(os.path.dirname(scene), "README.md"))
    _steps_without_warnings(m)


def test_exported_model_is_the_model_that_flies(tmp_path, capsys, monkeypatch):
    """`mjflap export-model` writes the compiled rig, membrane and beta included; it reloads alone."""
    from mjflap.cli import main
    planform = tmp_path / "rect.csv"
    planform.write_text("r,c\n" + "".join(f"{0.2 * k / 10:.3f},0.05\n" for k in range(11)))
    out = tmp_path / "flapper.xml"
    assert main(["export-model", "--planform", str(planform), "--beta", "30", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    monkeypatch.chdir(tmp_path.parent)                   # compiles on its own, from anywhere
    m = mujoco.MjModel.from_xml_path(str(out))
    rig = FlapperRig(np.radians(30), planform=load_planform(str(planform)))
    names = [m.geom(i).name for i in range(m.ngeom)]
    assert sum(n.startswith("membrane_") for n in names) == 10
    for field in ("body_mass", "body_inertia", "body_ipos", "body_quat", "geom_size", "geom_pos", "actuator_gainprm"):
        np.testing.assert_allclose(getattr(m, field), getattr(rig.model, field), rtol=1e-6, atol=1e-12, err_msg=field)
    assert m.opt.timestep == rig.model.opt.timestep
    _steps_without_warnings(m)
    assert main(["export-model", str(tmp_path / "x.txt")]) == 2


def test_flapper_names_and_frames():
    rig = FlapperRig()
    m = rig.model
    assert m.joint("flap").axis.tolist() == [0, 0, 1]
    assert m.joint("rotation").axis.tolist() == [0, 1, 0]
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert np.all(m.dof_damping == 0)  # Euler integrates joint damping implicitly: keep none
    # The wing's body origin is the base B at the hinge intersection.
    assert np.allclose(m.body("wing").pos, 0) and np.allclose(m.body("flap").pos, 0)
    # Membrane geoms come from wing.csv and span the wing.
    names = [m.geom(i).name for i in range(m.ngeom)]
    assert sum(n.startswith("membrane_") for n in names) == load_planform().r.size - 1


def test_wing_inertia_is_the_planform_lamina():
    p = lamina_mass_properties(load_planform(), FlapperRig().wing_mass_properties().mass)
    q = FlapperRig().wing_mass_properties()
    assert 0.010 <= q.mass <= 0.020
    assert np.allclose(q.com, p.com, rtol=1e-5, atol=1e-9)
    assert np.allclose(q.inertia, p.inertia, rtol=1e-4, atol=1e-10)


def test_beta_tilts_the_stroke_plane():
    rig = FlapperRig(beta=np.radians(30))
    d = mujoco.MjData(rig.model)
    mujoco.mj_forward(rig.model, d)
    R = d.xmat[rig.model.body("stroke_plane").id].reshape(3, 3)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    assert np.allclose(R, [[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_another_planform_brings_its_own_lamina(tmp_path):
    from mjflap.geometry.wing import load_planform as lp
    src = lp()
    path = tmp_path / "wide.csv"
    path.write_text("r,c\n" + "".join(f"{r!r},{1.3 * c!r}\n" for r, c in zip(src.r.tolist(), src.c.tolist())))
    wide = lp(str(path))
    q = FlapperRig(planform=wide).wing_mass_properties()
    p = lamina_mass_properties(wide, 0.012)
    assert np.allclose(q.com, p.com, rtol=1e-6) and np.allclose(q.inertia, p.inertia, rtol=1e-6, atol=1e-12)
    assert q.com[2] == pytest.approx(1.3 * FlapperRig().wing_mass_properties().com[2], rel=1e-4)


def test_the_model_file_states_the_default_lamina():
    import mujoco

    from mjflap.geometry.mass import lamina_mass_properties
    from mjflap.geometry.wing import load_planform
    from mjflap.lab.rig import DEFAULT_MODEL
    m = mujoco.MjModel.from_xml_path(DEFAULT_MODEL)     # the XML alone, as any MuJoCo tool sees it
    b = m.body("wing")
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, b.iquat)
    R = R.reshape(3, 3)
    lam = lamina_mass_properties(load_planform(), float(b.mass[0]))
    # flapper.xml states it to 7 digits (I_zz rounded up so that A + B >= C holds in them).
    assert np.allclose(b.ipos, lam.com, rtol=1e-7, atol=1e-9)
    assert np.allclose(R @ np.diag(b.inertia) @ R.T, lam.inertia, rtol=2e-7, atol=1e-12)
