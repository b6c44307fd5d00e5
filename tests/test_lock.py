"""The tested versions are stated in one set of numbers: the lock (requirements/test.lock), the
README's "Tested versions" table and pyproject.toml's comment agree, and the lock's mujoco is one
the compiled step loop was tested with."""
import os
import re

from mjflap.lab.mujoco_native import TESTED_MUJOCO

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("mujoco", "numpy", "scipy", "numba")


def _read(name):
    with open(os.path.join(ROOT, name), encoding="utf-8") as fh:
        return fh.read()


def _locked() -> dict:
    pins = dict(re.findall(r"^([A-Za-z0-9_.-]+)==([^\s\\]+)", _read("requirements/test.lock"), re.M))
    return {p: pins[p] for p in PACKAGES}


def test_the_lock_pins_every_package_with_hashes():
    text = _read("requirements/test.lock")
    blocks = [b for b in re.split(r"\n(?=[A-Za-z0-9])", text) if re.match(r"[A-Za-z0-9_.-]+==", b)]
    assert len(blocks) > 40 and all("--hash=sha256:" in b for b in blocks)
    assert "setuptools==" in text and "pytest-xdist==" in text
    assert "file://" not in text and "--extra-index-url" not in text      # nothing of this machine's


def test_readme_and_pyproject_state_the_locked_versions():
    lock = _locked()
    row = next(line for line in _read("README.md").splitlines() if line.startswith("| the lock"))
    assert [c.strip() for c in row.strip("|").split("|")[1:]] == [lock[p] for p in PACKAGES], row
    stated = re.search(r"holds mujoco (\S+), numpy (\S+), scipy (\S+), numba ([^;\s]+);", _read("pyproject.toml"))
    assert stated and list(stated.groups()) == [lock[p] for p in PACKAGES]


def test_the_locked_mujoco_is_in_the_compiled_loops_tested_range():
    major, minor = (int(x) for x in _locked()["mujoco"].split(".")[:2])
    assert TESTED_MUJOCO[0] <= (major, minor) <= TESTED_MUJOCO[1]
    assert f"{TESTED_MUJOCO[0][0]}.{TESTED_MUJOCO[0][1]} to {TESTED_MUJOCO[1][0]}.{TESTED_MUJOCO[1][1]}" \
        in _read("README.md")


def test_the_version_is_stated_once():
    """pyproject.toml holds the version; CITATION.cff and the CHANGELOG's newest release must say the same."""
    import re
    import tomllib
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "pyproject.toml"), "rb") as fh:
        version = tomllib.load(fh)["project"]["version"]
    cff = open(os.path.join(root, "CITATION.cff"), encoding="utf-8").read()
    assert re.search(rf"^version: {re.escape(version)}$", cff, re.M)
    log = open(os.path.join(root, "CHANGELOG.md"), encoding="utf-8").read()
    releases = [v for v in re.findall(r"^## \[([^\]]+)\]", log, re.M) if v != "Unreleased"]
    assert releases[0] == version
