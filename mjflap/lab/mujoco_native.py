"""MuJoCo's C step functions for the compiled step loop: the one place mjflap leaves the bindings.

The compiled loop (``mjflap/lab/step_loop.py``) runs ``mj_step1`` -> aero -> ``mj_step2`` inside numba,
so it needs MuJoCo's C entry points and the raw ``mjModel``/``mjData`` pointers, which the Python
bindings expose only through the private ``MjModel._address`` / ``MjData._address``. Everything
that depends on that lives here, and nowhere else:

- **Lazily**: nothing is loaded when mjflap is imported; the first compiled run calls ``load()``.
- **The bindings' own library**: the ``libmujoco`` this process already has mapped (the one the
  bindings loaded), else the one the ``mujoco`` wheel ships beside its modules. Whichever it is,
  its ``mj_version()`` must equal the bindings' ``mujoco.mj_version()``, so the raw calls and the
  bindings share one library (one set of globals, one struct layout).
- **Version-checked**: ``mj_step1``/``mj_step2``/``mj_inverse`` taking ``(const mjModel*, mjData*)``
  and ``_address`` the struct pointer, as in the mujoco releases ``TESTED_MUJOCO`` spans; any other
  release is refused (the plain loop then runs, after the notice).
- **Falling back**: when any of that fails, ``load()`` raises ``NativeUnavailable`` and the rig runs
  the plain Python loop (same results, at a fraction of the step rate: docs/developers/compiled-loop.md)
  after a one-line notice on stderr.

Fatal MuJoCo errors (``mju_error``): the bindings trap them per call with setjmp/longjmp around
each bound function; a raw call has no such frame, and the public ``mujoco.set_mju_user_error``
only replaces the Python-side handler of bound calls, so no scoped handler can catch an error
raised inside the compiled loop. What keeps that safe: when it sets a flight's initial state the
rig runs ``mj_forward`` through the bindings (trapped), and the rigs have no contacts, so every step
needs the same arena and stack as that call. The errors ``mj_step`` can raise for a compiled model
(arena exhaustion, a bad model) therefore surface there, as a Python exception, first.
"""
from __future__ import annotations

import ctypes
import os
import sys
from typing import NamedTuple

import mujoco
import numba

TESTED_MUJOCO = ((4, 0), (4, 2))
"""The mujoco (major, minor) releases, first and last, that the compiled loop was tested with
(docs/getting-started.md, "Tested versions"): outside them it is not used."""


class NativeUnavailable(RuntimeError):
    """The compiled loop's MuJoCo entry points cannot be used here (the reason is the message)."""


STEP_SIGNATURE = numba.types.void(numba.types.intp, numba.types.intp)
"""``void f(const mjModel*, mjData*)`` as numba sees it (the pointers as addresses)."""


class CFunction(numba.types.WrapperAddressProtocol):
    """One of MuJoCo's C functions ``f(mjModel*, mjData*)`` as a numba first-class function: the
    compiled loops take it as an argument, so its address (another in every process) is not baked
    into their machine code and numba can cache that code on disk. Callable from Python too."""

    def __init__(self, fn: ctypes._CFuncPtr):
        self._fn = fn
        self._address = ctypes.cast(fn, ctypes.c_void_p).value

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self):
        return STEP_SIGNATURE

    def __call__(self, model_address: int, data_address: int) -> None:
        self._fn(model_address, data_address)


class NativeFunctions(NamedTuple):
    """MuJoCo's C functions, each ``f(mjModel*, mjData*) -> None`` (``CFunction``)."""
    mj_step1: CFunction
    mj_step2: CFunction
    mj_inverse: CFunction


_loaded: NativeFunctions | None = None
_failure: str | None = None
_notified = False


def _version_tuple(text: str) -> tuple:
    try:
        return tuple(int(x) for x in text.split(".")[:2])
    except ValueError:
        return ()


def _mapped_library() -> str | None:
    """The libmujoco file this process has already mapped (Linux), i.e. the bindings' own."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            for line in fh:
                path = line.rsplit(" ", 1)[-1].strip()
                if "/libmujoco." in path and os.path.isfile(path):
                    return path
    except OSError:
        pass
    return None


def _packaged_library() -> str | None:
    """The libmujoco the mujoco wheel ships beside its modules (.so.X on Linux, .dylib, .dll)."""
    pkg = os.path.dirname(mujoco.__file__)
    names = sorted(n for n in os.listdir(pkg)
                   if n.startswith("libmujoco.so") or (n.startswith("libmujoco.") and n.endswith(".dylib"))
                   or n == "mujoco.dll")
    return os.path.join(pkg, names[0]) if names else None


def _load() -> NativeFunctions:
    major_minor = _version_tuple(mujoco.__version__)
    (lo, hi) = TESTED_MUJOCO
    if not major_minor or not lo <= major_minor <= hi:
        raise NativeUnavailable(f"mujoco {mujoco.__version__} is outside the releases it was tested with, "
                                f"{lo[0]}.{lo[1]} to {hi[0]}.{hi[1]}")
    path = _mapped_library() or _packaged_library()
    if path is None:
        raise NativeUnavailable("the libmujoco the bindings use was not found")
    try:
        lib = ctypes.CDLL(path)
        lib.mj_version.restype = ctypes.c_int
        lib.mj_version.argtypes = []
        if lib.mj_version() != mujoco.mj_version():
            raise NativeUnavailable(f"{path} is MuJoCo {lib.mj_version()}, the bindings are {mujoco.mj_version()}")
        fns = []
        for name in NativeFunctions._fields:
            fn = getattr(lib, name)
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            fn.restype = None
            fns.append(CFunction(fn))
    except (OSError, AttributeError) as e:
        raise NativeUnavailable(f"{path}: {e}") from None
    # The bindings' pointer attribute must exist and be an address (its name is private).
    probe = mujoco.MjModel.from_xml_string("<mujoco/>")
    if not isinstance(getattr(probe, "_address", None), int):
        raise NativeUnavailable("MjModel._address is not a pointer in this mujoco")
    return NativeFunctions(*fns)


def load() -> NativeFunctions:
    """MuJoCo's C step functions (loaded once). Raises NativeUnavailable with the reason."""
    global _loaded, _failure
    if _loaded is None and _failure is None:
        try:
            _loaded = _load()
        except NativeUnavailable as e:
            _failure = str(e)
    if _loaded is None:
        raise NativeUnavailable(_failure)
    return _loaded


def available() -> bool:
    """Whether the compiled loop can run here; prints the one-line fallback notice (once) if not."""
    global _notified
    try:
        load()
        return True
    except NativeUnavailable as e:
        if not _notified:
            print(f"mjflap: note: compiled step loop unavailable ({e}); using the plain Python loop",
                  file=sys.stderr)
            _notified = True
        return False


def addresses(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """(mjModel*, mjData*) of the bindings' objects, for the C functions of ``load()``."""
    return model._address, data._address
