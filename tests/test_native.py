"""The compiled loop's one isolated use of MuJoCo's C API (mjflap/lab/mujoco_native.py)."""
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjflap.lab import mujoco_native
from mjflap.lab.rig import FlapperRig


def test_importing_mjflap_loads_no_native_library():
    code = ("import mjflap, mjflap.cli, mjflap.lab.rig, mjflap.paper.replay\n"
            "from mjflap.lab import mujoco_native\n"
            "assert mujoco_native._loaded is None and mujoco_native._failure is None\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def _locked_mujoco() -> str:
    import os
    import re
    lock = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "requirements", "test.lock")
    with open(lock, encoding="utf-8") as fh:
        return re.search(r"^mujoco==(\S+)", fh.read(), re.M).group(1)


TESTED = mujoco_native.TESTED_MUJOCO[0] <= tuple(int(x) for x in mujoco.__version__.split(".")[:2]) \
    <= mujoco_native.TESTED_MUJOCO[1]


@pytest.mark.skipif(not TESTED, reason=f"mujoco {mujoco.__version__} is outside the compiled loop's tested releases: "
                                       "the plain loop runs instead")
def test_the_loaded_library_is_the_bindings_own():
    fns = mujoco_native.load()
    assert set(fns._fields) == {"mj_step1", "mj_step2", "mj_inverse"}
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody>"
                                       "</mujoco>")
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    for _ in range(10):
        mujoco.mj_step(m, d1)
        fns.mj_step1(*mujoco_native.addresses(m, d2))
        fns.mj_step2(*mujoco_native.addresses(m, d2))
    assert np.array_equal(d1.qpos, d2.qpos)


@pytest.mark.parametrize("version", ["5.0.0", "4.3.0", "3.17.0"])
def test_a_release_outside_the_tested_range_is_refused_with_a_notice(monkeypatch, capsys, version):
    monkeypatch.setattr(mujoco_native, "_loaded", None)
    monkeypatch.setattr(mujoco_native, "_failure", None)
    monkeypatch.setattr(mujoco_native, "_notified", False)
    monkeypatch.setattr(mujoco_native.mujoco, "__version__", version)
    assert not mujoco_native.available()
    assert not mujoco_native.available()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"mujoco {version} is outside" in err[0] and "4.0 to 4.2" in err[0], err
    assert "plain Python loop" in err[0]


@pytest.mark.skipif(mujoco.__version__ != _locked_mujoco(),
                    reason="not the lock's mujoco (CI's newest-versions stage): outside the tested releases the plain "
                           "loop runs, after its notice")
def test_the_locked_mujoco_runs_the_compiled_loop():
    assert mujoco_native.available(), "the lock's mujoco must be one the compiled loop was tested with"


def test_compiled_falls_back_to_the_python_loop(monkeypatch):
    """Where the C functions cannot load, loop='compiled' still runs (the plain loop, same numbers)."""
    from tests.test_rig import _setup
    rig, ref, s, tm = _setup(cycles=1)
    from mjflap.aero import get_model
    a = rig.run(ref, get_model("paper"), s, 1.2, substeps=tm.substeps, loop="compiled")
    monkeypatch.setattr(mujoco_native, "available", lambda: False)
    b = rig.run(ref, get_model("paper"), s, 1.2, substeps=tm.substeps, loop="compiled")
    assert isinstance(rig, FlapperRig)
    assert np.allclose(a.sensor_force, b.sensor_force, rtol=1e-9, atol=1e-12)
    assert np.allclose(a.theta, b.theta, rtol=1e-9, atol=1e-12)
