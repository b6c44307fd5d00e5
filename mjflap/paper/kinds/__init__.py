"""The registry of experiment kinds: the kind named by an experiment file, found by name.

A kind is one module holding an ``ExperimentKind`` subclass (mjflap/paper/kinds/base.py) and one
line in ``BUILT_IN``. A kind of one's own is registered in the process with ``register_kind``, or
by an installed package's entry point in the group ``mjflap.experiment_kinds`` (name = the kind's
name, value "module:Class"), which the command line finds too. Kind modules are imported when
first asked for, so the experiment files' reader can check a kind's name without importing the
science behind it.
"""
from __future__ import annotations

import importlib
from importlib import metadata

from mjflap.errors import InputError, shown
from mjflap.paper.experiments import FIELDS, Experiment, load_experiment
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
ENTRY_POINT_GROUP = "mjflap.experiment_kinds"
_REGISTERED: dict[str, ExperimentKind] = {}
_LOADED: dict[str, ExperimentKind] = {}


def _entry_points() -> dict:
    """{name: entry point} of the installed packages' kinds (built-in and registered names excluded)."""
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)
            if ep.name not in BUILT_IN and ep.name not in _REGISTERED}


def kind_names() -> list[str]:
    """Every kind an experiment file may name: the built-in ones, then those registered, then those
    of installed packages' entry points."""
    return [*BUILT_IN, *_REGISTERED, *sorted(_entry_points())]


def _checked(kind, where: str) -> ExperimentKind:
    if not isinstance(kind, ExperimentKind):
        raise InputError(f"{where}: {shown(kind)} is not an ExperimentKind instance")
    name = type(kind).name
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}: {type(kind).__name__} sets no name")
    if type(kind).summary_field is not None:
        raise InputError(f"{where}: kind {name!r} sets summary_field; the summary's fields are the paper's kinds' "
                         "(a kind of one's own speaks through its tables and its report section)")
    return kind


def register_kind(kind: ExperimentKind) -> None:
    """Make ``kind`` (an ExperimentKind instance whose class sets ``name``) available to experiment
    files by its name. Raises InputError for a name that is empty or already taken."""
    name = type(_checked(kind, "register_kind")).name
    if name in BUILT_IN or name in _REGISTERED:
        raise InputError(f"register_kind: the kind {name!r} is taken; choose another name")
    _REGISTERED[name] = kind


def get_kind(name: str) -> ExperimentKind:
    """The kind called ``name``. Raises InputError naming the kinds there are."""
    if not isinstance(name, str):
        raise InputError(f"kind {shown(name)} must be a string; choose one of {', '.join(kind_names())}")
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name in _LOADED:
        return _LOADED[name]
    if name in BUILT_IN:
        module, cls = BUILT_IN[name].split(":")
        _LOADED[name] = getattr(importlib.import_module(module), cls)()
        return _LOADED[name]
    ep = _entry_points().get(name)
    if ep is None:
        raise InputError(f"kind {shown(name)} is unknown; choose one of {', '.join(kind_names())}")
    where = f"experiment kind {name!r} (entry point {ep.value})"
    try:
        made = ep.load()()
    except Exception as e:  # noqa: BLE001 - a broken plugin is the user's package: say which, in one line
        raise InputError(f"{where} does not load: {type(e).__name__}: {e}") from None
    if type(_checked(made, where)).name != name:
        raise InputError(f"{where} is named {type(made).name!r}; its entry point's name must be the kind's")
    _LOADED[name] = made
    return made


def load(name: str, *, quick: bool = False) -> Experiment:
    """``experiments.load_experiment(name, quick=quick)`` with the experiment's kind found here and,
    for an experiment file of one's own, a kind that takes such files and only the fields it takes.

    Raises:
        InputError: as ``load_experiment``, an unknown kind, or a file of one's own of a kind of the
            paper's or with fields its kind does not take (one line, naming the file)."""
    exp = load_experiment(name, quick=quick)
    try:
        kind = get_kind(exp.kind)
    except InputError as e:
        raise InputError(f"experiment file {exp.path!r}: {e}") from None
    if exp.own:
        if not kind.own_files:
            raise InputError(f"experiment file {exp.path!r}: kind {exp.kind!r}; a file of your own is a sweep (kind "
                             "\"sweep\") or of a kind of your own, the other kinds are the paper's own analyses")
        takes = {*FIELDS, *type(kind).fields}
        unknown = sorted(set(exp.extra) - takes)
        if unknown:
            raise InputError(f"experiment file {exp.path!r}: unknown field(s) "
                             f"{', '.join(shown(k) for k in unknown[:5])}; a {exp.kind} of your own takes "
                             f"{', '.join(sorted(takes))}")
    return exp


__all__ = ["BUILT_IN", "ExperimentKind", "RunContext", "get_kind", "kind_names", "load", "register_kind"]
