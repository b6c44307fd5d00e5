"""Aero models of one's own (mjflap.aero.registry): the example plugin package found through its
entry point by every command and every worker process (local pool and Dask), models registered at
run time sent to a sweep's workers, instances in RunConfig, declared options, plain Python kernels.

The plugin is put on the path as an installed distribution would be (its package and a dist-info
folder holding its entry point), without installing anything into the test environment; CI
installs the real package into a fresh venv (.ci/run).
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import sweep_helpers

from mjflap.aero import PaperModel, get_model, model_names, register_model
from mjflap.aero.paper import paper_kernel
from mjflap.aero.registry import _REGISTERED, ModelOption
from mjflap.errors import InputError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLE = os.path.join(ROOT, "examples", "flat-plate-plugin")


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory):
    """A folder that holds the example plugin as pip would install it: the package and its dist-info."""
    site = tmp_path_factory.mktemp("site")
    shutil.copytree(os.path.join(EXAMPLE, "src", "mjflap_flat_plate"), site / "mjflap_flat_plate")
    info = site / "mjflap_flat_plate-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mjflap-flat-plate\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[mjflap.aero_models]\nflat-plate = mjflap_flat_plate:FlatPlateModel\n")
    return str(site)


def _mjflap(plugin_path, *argv, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([plugin_path, ROOT])}
    return subprocess.run([sys.executable, "-m", "mjflap", *map(str, argv)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.slow
def test_the_example_plugin_flies_by_name_in_run_and_is_listed(plugin_path, tmp_path):
    done = _mjflap(plugin_path, "run", "--physics", "flat-plate:cn_max=3.0", "--model", "flat-plate",
                   "--cycles", 1, "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    r = json.loads(done.stdout)
    assert r["physics"] == "flat-plate:cn_max=3.0" and r["model_name"] == "flat-plate"
    # the air's normal force scales with cn_max: the measured lift of 3.0 against the model's 3.4
    assert r["measured"]["CL"] == pytest.approx(r["model"]["CL"] * 3.0 / 3.4, rel=0.03)
    listed = _mjflap(plugin_path, "models", "--json", cwd=tmp_path)
    fp = next(d for d in json.loads(listed.stdout) if d["name"] == "flat-plate")
    assert fp["origin"] == "entry point mjflap-flat-plate" and [o["name"] for o in fp["options"]] == ["cn_max", "x_cp"]
    bad = _mjflap(plugin_path, "run", "--physics", "flat-plate:cn_max=99", cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "mjflap: error: flat-plate option cn_max = '99' is outside the allowed range [0, 10]"]


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["local", "dask"])
def test_the_example_plugin_flies_in_every_worker_of_a_sweep(plugin_path, tmp_path, engine):
    done = _mjflap(plugin_path, "experiment", "exp1", "--quick", "--physics", "flat-plate", "--engine", engine,
                   "--workers", 2, "--out", tmp_path / "r", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    table = json.loads((tmp_path / "r" / "exp1.json").read_text())
    assert len(table["points"]) == 3
    assert all(json.loads((tmp_path / "r" / "points" / "exp1" / f"{p['id']}.json").read_text())["physics"]
               == "flat-plate" for p in table["points"])


@pytest.mark.slow
def test_a_model_registered_at_run_time_reaches_the_pool_workers(tmp_path):
    from mjflap.engine.sweep import run_points
    from mjflap.paper.points import fly_point
    register_model("paper-copy", sweep_helpers.PaperCopy, replace=True)
    try:
        tasks = [{**t, "physics": "paper-copy"} for t in sweep_helpers.point_tasks(2)]
        got = run_points(tasks, None, fly_point, workers=2)
        ref = run_points([{**t, "physics": "paper"} for t in tasks], None, fly_point, workers=1)
        for k in ref:
            assert got[k]["measured"] == ref[k]["measured"]
    finally:
        _REGISTERED.pop("paper-copy", None)


def test_a_sweep_refuses_what_its_workers_cannot_receive(tmp_path):
    from mjflap.paper.replay import replay
    with pytest.raises(InputError, match="cannot receive a model instance"):
        replay(["exp1"], out=str(tmp_path / "a"), quick=True, physics=PaperModel(), workers=2)
    register_model("local-lambda", lambda: PaperModel(), replace=True)
    try:
        with pytest.raises(InputError, match="cannot be sent to worker processes"):
            replay(["exp1"], out=str(tmp_path / "b"), quick=True, physics="local-lambda", workers=2)
    finally:
        _REGISTERED.pop("local-lambda", None)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_register_model_refuses_bad_names_and_built_ins():
    for name, match in (("paper", "built-in"), ("a b", "letters"), ("", "letters")):
        with pytest.raises(InputError, match=match):
            register_model(name, PaperModel)
    register_model("twice", PaperModel, replace=True)
    try:
        with pytest.raises(InputError, match="registered already"):
            register_model("twice", PaperModel)
        assert "twice" in model_names()
    finally:
        _REGISTERED.pop("twice", None)


def test_declared_options_parse_and_check_a_spec():
    register_model("opt", sweep_helpers.PaperCopy, replace=True,
                   options=(ModelOption("c2", float, 0.65, 0.0, 1.0, doc="C2"),))
    try:
        assert get_model("opt:c2=0.3").c2 == 0.3
        for spec, match in (("opt:c2=2", r"outside the allowed range \[0, 1\]"), ("opt:c3=1", "KEY one of c2"),
                            ("opt:c2=x", "is not a number"), ("opt:c2=0.1,c2=0.2", "twice"),
                            ("opt:c2=٠.٣", "ASCII")):      # Arabic-Indic digits float() would take
            with pytest.raises(InputError, match=match):
                get_model(spec)
    finally:
        _REGISTERED.pop("opt", None)


class _PlainPaper(PaperModel):
    """The paper's model with its kernel as plain Python (numba's own ``py_func``)."""

    @staticmethod
    def kernel():
        return paper_kernel.py_func


def test_a_plain_python_kernel_flies_the_plain_loop_with_one_notice_and_the_same_numbers(capfd):
    from mjflap import KinematicParams, RunConfig
    from mjflap.lab.runner import run_flapper
    plain = run_flapper(KinematicParams(), config=RunConfig(cycles=1, settle_cycles=1, physics=_PlainPaper(),
                                                            model=_PlainPaper()))
    err = capfd.readouterr().err
    assert err.count("plain Python kernel") == 1, err
    compiled = run_flapper(KinematicParams(), config=RunConfig(cycles=1, settle_cycles=1))
    for key in ("CL", "CD", "P_total"):
        assert getattr(plain.measured, key) == pytest.approx(getattr(compiled.measured, key), rel=1e-9)
        assert getattr(plain.model, key) == pytest.approx(getattr(compiled.model, key), rel=1e-12)
    assert plain.record().physics == "paper (instance)"


def test_a_factory_that_returns_no_model_is_one_line():
    register_model("not-a-model", sweep_helpers.NotAModel, replace=True)
    try:
        with pytest.raises(InputError, match="returned NotAModel, not an AeroModel"):
            get_model("not-a-model")
    finally:
        _REGISTERED.pop("not-a-model", None)


def test_an_instance_is_flown_as_itself():
    m = PaperModel(c2=0.3)
    assert get_model(m) is m
    np.testing.assert_equal(get_model(m).coefficients(), [6 / np.pi, 0.3, 0.5])
