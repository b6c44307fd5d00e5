"""Where the shipped data lives: the MJCF rigs (``models/``) and the experiment files
(``experiments/``).

Both folders sit at the top level of the repository and are shipped inside the wheel as the
package data ``mjflap/models`` and ``mjflap/experiments`` (pyproject.toml maps them). They are
found through ``importlib.resources``: in an installed wheel that is the package data, in an
editable install or a plain checkout it is the repository's own folders. MuJoCo's compiler
needs real file paths (an MJCF includes its neighbours by relative path), so a zipped install,
whose resources are not on the file system, is refused with a clear error.

Nothing ever writes here: the package data is read-only by contract.
"""
from __future__ import annotations

import importlib.resources
import os

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
"""The mjflap package's own folder (site-packages/mjflap in an installed wheel)."""
_CHECKOUT_ROOT = os.path.dirname(PACKAGE_DIR)


def _data_dir(name: str) -> str:
    """The real folder of the shipped data ``name`` ("models" or "experiments")."""
    packaged = importlib.resources.files("mjflap").joinpath(name)
    if isinstance(packaged, os.PathLike) and os.path.isdir(packaged):
        return os.fspath(packaged)          # an installed wheel
    path = os.path.join(_CHECKOUT_ROOT, name)
    if os.path.isdir(path):
        return path                         # an editable install or a plain checkout
    raise RuntimeError(f"mjflap's {name}/ data is missing: neither {packaged} nor {path} is a folder "
                       "(a zipped install is not supported: MuJoCo needs real files); reinstall mjflap")


MODELS_DIR = _data_dir("models")
"""The MJCF rigs: one folder per rig (``flapper``, ``thorax``), each with README and scene.xml."""
EXPERIMENTS_DIR = _data_dir("experiments")
"""The paper's experiments, one JSON file each."""


def checkout_root() -> str | None:
    """The repository root when mjflap runs from a checkout (editable install or source tree), else None."""
    return _CHECKOUT_ROOT if MODELS_DIR == os.path.join(_CHECKOUT_ROOT, "models") else None


def protected_folders() -> tuple:
    """The shipped data's folders (models/, experiments/): read-only, wherever they live."""
    return (MODELS_DIR, EXPERIMENTS_DIR)


def model_file(*parts: str) -> str:
    """Path of a shipped model file, e.g. ``model_file("flapper", "wing.csv")``."""
    return os.path.join(MODELS_DIR, *parts)


KERNEL_SOURCES = (os.path.join(PACKAGE_DIR, "aero"), os.path.join(PACKAGE_DIR, "lab", "step_loop.py"),
                  os.path.join(PACKAGE_DIR, "lab", "iir.py"), os.path.join(PACKAGE_DIR, "vehicle", "rig.py"))
"""The compiled (numba, on-disk cached) kernels' sources: the aero package's files, the step loop's,
the lab's filters' and the free-flight loop's."""


def kernel_digest(sources: tuple = KERNEL_SOURCES) -> str:
    """16 hex digits of a SHA-256 over the ``.py`` files of ``sources`` (folders and files; names and
    contents), which names the numba cache folder. Numba checks a cached function against its own
    source file only, so a cached kernel that calls a jitted function of another module (the
    vortex-lattice flight loop calling ``uvlm_core.step``, the blade-element kernels calling
    ``blade.py``) would run a stale copy of the callee after that module alone changed. A folder
    per digest cannot go stale."""
    import hashlib
    h = hashlib.sha256()
    files = []
    for src in sources:
        files += ([os.path.join(src, n) for n in sorted(os.listdir(src)) if n.endswith(".py")]
                  if os.path.isdir(src) else [src])
    for path in files:
        h.update(os.path.relpath(path, PACKAGE_DIR).encode() + b"\0")
        with open(path, "rb") as f:
            h.update(f.read() + b"\0")
    return h.hexdigest()[:16]


def numba_cache_dir() -> str:
    """Where numba's on-disk cache of the compiled kernels goes: a folder named by ``kernel_digest``,
    under ``.numba_cache`` in a checkout (git-ignored), else under a per-user folder
    (``$XDG_CACHE_HOME/mjflap/numba``, ``~/.cache/mjflap/numba``), so that nothing writes into an
    installed package. Folders of older kernels are left in place (a few MB each)."""
    if checkout_root() is not None:
        return os.path.join(checkout_root(), ".numba_cache", kernel_digest())
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "mjflap", "numba", kernel_digest())


def _writable(folder: str) -> bool:
    """Whether a file can really be created in ``folder`` (made if missing)."""
    import tempfile
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _inside(path: str, folders) -> bool:
    real = os.path.realpath(path)
    return any(os.path.commonpath([real, os.path.realpath(f)]) == os.path.realpath(f) for f in folders)


CACHE_ENV = "MJFLAP_NUMBA_CACHE_DIR"
"""Where this process pointed numba's cache: its worker processes inherit it and use it as it is."""


def use_user_numba_cache() -> None:
    """Point numba's cache at ``numba_cache_dir()``, or, where the user chose a NUMBA_CACHE_DIR, at a
    folder inside it named by ``kernel_digest`` (so that no upgrade runs a stale kernel from it).
    Where that folder lies inside mjflap's installed files, or cannot be written (a read-only
    XDG_CACHE_HOME, an unusable NUMBA_CACHE_DIR), a folder under the system's temporary folder is used
    instead: numba would otherwise fall back, without a word, to the ``__pycache__`` beside the
    kernels' sources, i.e. into the installed package. Called when ``mjflap.aero`` (the kernels'
    package, which every compiled loop imports first) is imported, before any kernel is defined; numba
    reads the setting when a cached function first compiles, so this works even when numba was
    imported first."""
    import tempfile
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen and chosen == os.environ.get(CACHE_ENV):
        folder = chosen                       # set by the mjflap process that started this one
    elif chosen:
        folder = os.path.join(chosen, f"mjflap-{kernel_digest()}")
    else:
        folder = numba_cache_dir()
    if _inside(folder, (PACKAGE_DIR, *protected_folders())) or not _writable(folder):
        folder = os.path.join(tempfile.gettempdir(), f"mjflap-numba-{os.getuid()}", kernel_digest())
        if not _writable(folder):
            folder = tempfile.mkdtemp(prefix="mjflap-numba-")
    os.environ["NUMBA_CACHE_DIR"] = os.environ[CACHE_ENV] = folder
    import sys
    if "numba" in sys.modules:
        sys.modules["numba"].config.CACHE_DIR = folder
