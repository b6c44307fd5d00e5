"""Library first: the Python API writes exactly the files the CLI writes."""
import json
import os

import pytest

from mjflap import KinematicParams, RunConfig
from mjflap.cli import main
from mjflap.errors import InputError
from mjflap.lab.runner import run_flapper


def _same_folder(a, b):
    """Every file equal, apart from the wall times (s) in the JSON documents."""
    assert sorted(os.listdir(a)) == sorted(os.listdir(b))
    for name in os.listdir(a):
        x, y = (a / name).read_bytes(), (b / name).read_bytes()
        if name.endswith(".json"):
            dx, dy = json.loads(x), json.loads(y)
            for d in (dx, dy):
                d.pop("wall_s", None)
            assert dx == dy, name
        elif not name.endswith(".png"):       # PNGs carry no wall time, but matplotlib stamps nothing stable
            assert x == y, name


def test_run_result_save_writes_what_run_out_writes(tmp_path, capsys):
    r = run_flapper(KinematicParams(), config=RunConfig(cycles=2))
    assert r.save(str(tmp_path / "api")) == str(tmp_path / "api")
    assert main(["run", "--cycles", "2", "--out", str(tmp_path / "cli")]) == 0
    _same_folder(tmp_path / "api", tmp_path / "cli")
    assert json.loads((tmp_path / "api" / "run.json").read_text())["versions"]["mjflap"]
    (tmp_path / "user").mkdir()
    (tmp_path / "user" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="did not make"):
        r.save(str(tmp_path / "user"))


def test_thorax_result_save_writes_what_thorax_out_writes(tmp_path, thorax_default, capsys):
    thorax_default.save(str(tmp_path / "api"))
    assert main(["thorax", "--out", str(tmp_path / "cli")]) == 0
    _same_folder(tmp_path / "api", tmp_path / "cli")


def test_write_harmonics_takes_a_path_and_never_writes_the_installed_package(tmp_path, thorax_default,
                                                                             monkeypatch, capsys):
    from mjflap.resources import MODELS_DIR, PACKAGE_DIR
    from mjflap.thorax import steady_state
    target = tmp_path / "h.json"
    assert main(["thorax", "--write-harmonics", str(target)]) == 0
    assert json.loads(target.read_text())["harmonics"] and str(target) in capsys.readouterr().out
    monkeypatch.setattr(steady_state, "checkout_root", lambda: None)     # as from an installed wheel
    with pytest.raises(InputError, match="read-only"):
        steady_state.write_harmonics(thorax_default, os.path.join(MODELS_DIR, "flapper", "flap_harmonics.json"))
    with pytest.raises(InputError, match="read-only"):
        steady_state.check_harmonics_path(os.path.join(PACKAGE_DIR, "thorax", "h.json"))


def test_an_installed_package_keeps_numbas_cache_out_of_its_folder(tmp_path, monkeypatch):
    from mjflap import resources
    digest = resources.kernel_digest()
    root = resources.checkout_root()
    assert resources.numba_cache_dir() == os.path.join(root, ".numba_cache", digest)    # a checkout
    monkeypatch.setattr(resources, "checkout_root", lambda: None)     # as from an installed wheel
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert resources.numba_cache_dir() == str(tmp_path / "mjflap" / "numba" / digest)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv(resources.CACHE_ENV, raising=False)
    import numba
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)
    resources.use_user_numba_cache()
    assert os.environ["NUMBA_CACHE_DIR"] == numba.config.CACHE_DIR == str(tmp_path / "mjflap" / "numba" / digest)


def test_a_users_numba_cache_folder_is_keyed_by_the_kernels(tmp_path, monkeypatch):
    """A NUMBA_CACHE_DIR of the user's holds a folder per kernel digest (numba alone would keep flying a
    stale callee of a kernel after an upgrade); the workers this process starts inherit the folder as it
    is; one inside mjflap's own files is never used."""
    import numba

    from mjflap import resources
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)
    monkeypatch.delenv(resources.CACHE_ENV, raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    resources.use_user_numba_cache()
    folder = str(tmp_path / "mine" / f"mjflap-{resources.kernel_digest()}")
    assert os.environ["NUMBA_CACHE_DIR"] == numba.config.CACHE_DIR == folder
    resources.use_user_numba_cache()                     # a worker: the environment its driver set
    assert os.environ["NUMBA_CACHE_DIR"] == folder
    for inside in (resources.MODELS_DIR, os.path.join(resources.PACKAGE_DIR, "aero")):
        monkeypatch.delenv(resources.CACHE_ENV, raising=False)
        monkeypatch.setenv("NUMBA_CACHE_DIR", inside)
        resources.use_user_numba_cache()
        assert not resources._inside(os.environ["NUMBA_CACHE_DIR"], (resources.PACKAGE_DIR, resources.MODELS_DIR))


def test_the_numba_cache_folder_follows_every_kernel_source(tmp_path):
    """Numba checks a cached function against its own file only: a change to any kernel source must
    name a new cache folder, or a cached caller keeps a stale callee."""
    from mjflap import resources
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    (tmp_path / "notes.txt").write_text("not a source\n")
    d0 = resources.kernel_digest((str(tmp_path),))
    (tmp_path / "notes.txt").write_text("changed\n")
    assert resources.kernel_digest((str(tmp_path),)) == d0
    (tmp_path / "b.py").write_text("y = 3\n")
    d1 = resources.kernel_digest((str(tmp_path),))
    assert d1 != d0 and len(d1) == 16
    (tmp_path / "c.py").write_text("")
    assert resources.kernel_digest((str(tmp_path),)) != d1
    assert resources.kernel_digest() == resources.kernel_digest(resources.KERNEL_SOURCES)
    assert resources.kernel_digest((str(tmp_path), str(tmp_path / "a.py"))) != resources.kernel_digest((str(tmp_path),))


@pytest.mark.parametrize("setting", ["NUMBA_CACHE_DIR", "XDG_CACHE_HOME"])
def test_an_unwritable_cache_folder_never_sends_numba_into_the_package(tmp_path, monkeypatch, setting):
    """With XDG_CACHE_HOME read-only or NUMBA_CACHE_DIR unwritable, numba fell back without a word to the
    __pycache__ beside the kernels, inside the installed package: the cache now goes to a temporary folder."""
    import numba

    from mjflap import resources
    blocked = tmp_path / "file"
    blocked.write_text("a file, so no folder can be made below it")
    monkeypatch.setattr(resources, "checkout_root", lambda: None)     # as from an installed wheel
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv(resources.CACHE_ENV, raising=False)
    monkeypatch.setenv(setting, str(blocked / "cache"))
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)
    resources.use_user_numba_cache()
    folder = os.environ["NUMBA_CACHE_DIR"]
    assert numba.config.CACHE_DIR == folder and not folder.startswith(str(blocked))
    assert not os.path.realpath(folder).startswith(os.path.realpath(resources.PACKAGE_DIR))
    assert resources._writable(folder)


def test_the_thorax_verb_survives_its_subpackages_import():
    """Python binds mjflap.thorax to the subpackage once any of its modules is imported (a replay, a
    design, ``import mjflap.thorax.params``): ``mjflap.thorax(params)`` still runs the verb."""
    import inspect
    import subprocess
    import sys
    code = ("import mjflap, mjflap.thorax.params\n"
            "r = mjflap.thorax(mjflap.ThoraxParams(), max_cycles=150)\n"
            "print(type(r).__name__, 'params' in str(__import__('inspect').signature(mjflap.thorax)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["ThoraxResult", "True"]
    assert "params" in str(inspect.signature(__import__("mjflap").thorax))
