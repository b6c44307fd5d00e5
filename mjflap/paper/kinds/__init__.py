"""The registry of experiment kinds: the kind named by an experiment file, found by name.

A kind is one module holding an ``ExperimentKind`` subclass (mjflap/paper/kinds/base.py) and one
line in ``BUILT_IN``; a kind of one's own is registered at run time with ``register_kind``. Kind
modules are imported when first asked for, so the experiment files' reader can check a kind's
name without importing the science behind it.
"""
from __future__ import annotations

import importlib

from mjflap.errors import InputError, shown
from mjflap.paper.kinds.base import ExperimentKind, RunContext

BUILT_IN = {
    "thorax": "mjflap.paper.kinds.thorax:ThoraxKind",
    "budget": "mjflap.paper.kinds.budget:BudgetKind",
    "calibration": "mjflap.paper.kinds.calibration:CalibrationKind",
    "sweep": "mjflap.paper.kinds.sweep:SweepKind",
    "power": "mjflap.paper.kinds.power:PowerKind",
    "optimisation": "mjflap.paper.kinds.optimisation:OptimisationKind",
}
"""{kind name: "module:class"} of the kinds mjflap ships."""
_REGISTERED: dict[str, ExperimentKind] = {}
_LOADED: dict[str, ExperimentKind] = {}


def kind_names() -> list[str]:
    """Every kind an experiment file may name: the built-in ones, then those registered."""
    return [*BUILT_IN, *(n for n in _REGISTERED if n not in BUILT_IN)]


def register_kind(kind: ExperimentKind) -> None:
    """Make ``kind`` (an ExperimentKind instance whose class sets ``name``) available to experiment
    files by its name. Raises InputError for a name that is empty or already taken."""
    if not isinstance(kind, ExperimentKind):
        raise InputError(f"register_kind: {shown(kind)} is not an ExperimentKind instance")
    name = type(kind).name
    if not isinstance(name, str) or not name:
        raise InputError(f"register_kind: {type(kind).__name__} sets no name")
    if name in BUILT_IN or name in _REGISTERED:
        raise InputError(f"register_kind: the kind {name!r} is taken; choose another name")
    _REGISTERED[name] = kind


def get_kind(name: str) -> ExperimentKind:
    """The kind called ``name``. Raises InputError naming the kinds there are."""
    if not isinstance(name, str):
        raise InputError(f"kind {shown(name)} must be a string, one of {', '.join(kind_names())}")
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name not in BUILT_IN:
        raise InputError(f"kind {shown(name)} is unknown; choose one of {', '.join(kind_names())}")
    if name not in _LOADED:
        module, cls = BUILT_IN[name].split(":")
        _LOADED[name] = getattr(importlib.import_module(module), cls)()
    return _LOADED[name]


__all__ = ["BUILT_IN", "ExperimentKind", "RunContext", "get_kind", "kind_names", "register_kind"]
