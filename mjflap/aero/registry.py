"""Aero models by name: the built-in ones, those registered at run time (``register_model``) and
those of installed packages (the ``mjflap.aero_models`` entry-point group).

A model spec is ``NAME`` or ``NAME:key=value,...``; the keys are the model's declared options
(``ModelOption``), parsed and checked here, so every command and every worker process reads a
spec the same way. A plugin package declares its models in its ``pyproject.toml``::

    [project.entry-points."mjflap.aero_models"]
    flat-plate = "my_package.models:FlatPlateModel"

The entry point names a factory: a callable that takes the options as keywords and returns an
``AeroModel`` (a subclass itself will do); its ``options`` attribute, if any, declares them. Entry
points are found in every process (a sweep's workers, a Dask worker) as long as the package is
installed there. Names registered with ``register_model`` live in the process that registered
them; the sweep engines send them to their workers (their factories must pickle by reference:
defined at module level) and refuse, before any work, a factory that cannot be sent.
"""
from __future__ import annotations

import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import metadata

from mjflap.errors import InputError, shown

from .base import AeroModel, ModelOption

ENTRY_POINT_GROUP = "mjflap.aero_models"


@dataclass(frozen=True)
class _Entry:
    factory: object
    options: tuple
    origin: str                     # "built-in", "registered" or "entry point <dist>"


_BUILTIN: dict[str, _Entry] = {}
_REGISTERED: dict[str, _Entry] = {}
_LOADED: dict[str, _Entry] = {}     # entry points loaded in this process


def _options_of(factory, options) -> tuple:
    opts = tuple(getattr(factory, "options", ()) if options is None else options)
    for o in opts:
        if not isinstance(o, ModelOption):
            raise TypeError(f"a model's options must be ModelOption, got {type(o).__name__}")
    return opts


def builtin_model(name: str, factory, options=None) -> None:
    """Declare one of mjflap's own models (mjflap.aero does, on import)."""
    _BUILTIN[name] = _Entry(factory, _options_of(factory, options), "built-in")


def register_model(name: str, factory: Callable[..., AeroModel], *, options: Sequence[ModelOption] | None = None,
                   replace: bool = False) -> None:
    """Make ``name`` a model spec in this process (and in the workers of its sweeps).

    Args:
        name: the spec's name: letters, digits, ``-`` and ``_``; not a built-in model's.
        factory: ``factory(**options) -> AeroModel``; an ``AeroModel`` subclass will do.
        options: the ``ModelOption`` s a spec may give (default: ``factory.options``, else none).
        replace: allow a name registered before to be registered again.

    For a model that every process of a sweep must find without this call (a Dask cluster started
    elsewhere), declare it as an entry point instead (module docstring)."""
    if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise InputError(f"model name {shown(name)} must be letters, digits, '-' and '_'")
    if name in _BUILTIN:
        raise InputError(f"model name {name!r} is a built-in model's; choose another")
    if name in _REGISTERED and not replace:
        raise InputError(f"model name {name!r} is registered already; give replace=True to replace it")
    if not callable(factory):
        raise InputError(f"the factory of model {name!r} must be callable (an AeroModel subclass or a function)")
    _REGISTERED[name] = _Entry(factory, _options_of(factory, options), "registered")


def _entry_points() -> dict:
    """{name: entry point} of the installed packages' models (built-in names excluded)."""
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name not in _BUILTIN}


def _entry(name: str, spec: str) -> _Entry:
    if name in _BUILTIN:
        return _BUILTIN[name]
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name in _LOADED:
        return _LOADED[name]
    ep = _entry_points().get(name)
    if ep is None:
        raise InputError(f"aero model {shown(spec, 120)} is unknown; choose one of {', '.join(model_names())}")
    try:
        factory = ep.load()
    except Exception as e:  # noqa: BLE001 - a broken plugin is the user's package: say which, in one line
        raise InputError(f"aero model {name!r} (entry point {ep.value}) does not load: "
                         f"{type(e).__name__}: {e}") from None
    dist = getattr(getattr(ep, "dist", None), "name", None) or ep.value
    _LOADED[name] = _Entry(factory, _options_of(factory, None), f"entry point {dist}")
    return _LOADED[name]


def model_names() -> list[str]:
    """Every model name this process can fly, sorted: built-in, registered and installed."""
    return sorted({*_BUILTIN, *_REGISTERED, *_entry_points()})


def model_origin(name: str) -> str:
    """Where the model ``name`` comes from: built-in, registered, or the entry point's package."""
    return _entry(name, name).origin


def model_options(name: str) -> tuple:
    """The ``ModelOption`` s the model ``name`` declares."""
    return _entry(name, name).options


def parse_model_spec(spec: str) -> tuple[str, dict]:
    """``spec`` checked and split into the model's name and its options: ``(name, options)``, the
    options parsed by the model's declared ``ModelOption`` s, in the order given. Raises InputError
    (one line) naming ``spec`` as written."""
    spec = str(spec)
    name, _, text = spec.partition(":")
    entry = _entry(name, spec)
    if not text:
        return name, {}
    declared = {o.name: o for o in entry.options}
    if not declared:
        raise InputError(f"aero model {name!r} takes no options")
    kw = {}
    for item in text.split(","):
        key, eq, val = item.partition("=")
        key = key.strip()
        if not eq or key not in declared:
            raise InputError(f"{name} option {shown(item)} must be KEY=VALUE with KEY one of {', '.join(declared)}")
        if key in kw:
            raise InputError(f"{name} option {key} is given twice in {shown(spec, 120)}")
        kw[key] = declared[key].parse(val, name)
    return name, kw


def get_model(spec: str | AeroModel) -> AeroModel:
    """A fresh model for the spec ``spec`` (``NAME`` or ``NAME:key=value,...``), or ``spec`` itself
    when it is an ``AeroModel`` instance. Raises InputError (one line) for an unknown name, a bad
    option or a factory that returns no ``AeroModel``."""
    if isinstance(spec, AeroModel):
        return spec
    name, kw = parse_model_spec(spec)
    model = _entry(name, str(spec)).factory(**kw)
    if not isinstance(model, AeroModel):
        raise InputError(f"aero model {name!r}: its factory returned {type(model).__name__}, not an AeroModel")
    return model


def check_model(spec, what: str = "aero model"):
    """``spec`` if ``get_model`` builds a model from it (which checks every option); else InputError,
    one line (prefixed by ``what`` unless it is the default). For the checks made before any work."""
    try:
        get_model(spec)
    except InputError as e:
        if what == "aero model":
            raise
        raise InputError(f"{what} {shown(spec)}: {e}") from None
    return spec


def model_label(spec) -> str:
    """What outputs record for the model ``spec``: the spec itself, or an instance's ``name`` with
    `` (instance)`` (its settings are the instance's, which no name can carry)."""
    if isinstance(spec, AeroModel):
        return f"{spec.name or type(spec).__name__} (instance)"
    return str(spec)


def check_sweep_model(spec, what: str = "aero model") -> str:
    """``spec`` checked for a sweep, whose points name their model to worker processes: a name (a
    registered one only if its factory can be sent to them), not an instance. InputError otherwise."""
    if isinstance(spec, AeroModel):
        raise InputError(f"{what}: a sweep's workers cannot receive a model instance "
                         f"({model_label(spec)}); register its class with mjflap.aero.register_model and give "
                         f"the name")
    check_model(spec)
    name = str(spec).partition(":")[0]
    if name in _REGISTERED:
        try:
            pickle.dumps(_REGISTERED[name].factory)
        except Exception:  # noqa: BLE001 - any pickling failure means the same: it cannot be sent
            raise InputError(f"{what} {name!r}: its factory ({shown(_REGISTERED[name].factory)}) cannot be sent to "
                             f"worker processes; define it at module level, or install it as an entry point "
                             f"({ENTRY_POINT_GROUP})") from None
    return spec


def registrations() -> dict:
    """The models registered in this process (``register_model``), as the engines send them to their
    workers: {name: (factory, options)}."""
    return {n: (e.factory, e.options) for n, e in _REGISTERED.items()}


def install_registrations(regs: dict) -> None:
    """In a worker: register what ``registrations()`` gave the driver (idempotent)."""
    for name, (factory, options) in regs.items():
        _REGISTERED[name] = _Entry(factory, tuple(options), "registered")
