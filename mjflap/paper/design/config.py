"""A design search's settings and their file, search.json, which a resumed search is held to.

Inputs: the settings (``search_settings``'s keywords). Outputs: search.json's text
(``search_text``, checked against ``SearchRecord``), the stored settings of a folder
(``stored_search``), and the resume check (``check_same_search``): every setting equal, the budget
allowed to grow and never to shrink. Every refusal is an InputError of one line.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, ClassVar

from mjflap import records
from mjflap.errors import InputError
from mjflap.output.versions import check_same_mjflap, versions
from mjflap.paper.design.candidate import OBJECTIVES
from mjflap.paper.design.space import SEARCH_SPACE
from mjflap.thorax.params import ThoraxParams

SEARCH_FILE = "search.json"
CARRY_OVER_TOLERANCE = 0.01
"""|model F_v/D on the fitted Eq. 17-18 kinematics / the thorax's own - 1| of a verifiable design.
The flapper adds its measurement chain's ~1 % to this, within the 2 % its check asks for."""
VERIFY_WEIGHT = 5.0
"""Carry-over penalty of the fitness told to CMA-ES, per unit of |carry-over error| beyond the
tolerance, in units of the baseline's |objective| (``candidate``). Measured over seeds 1-5
(README: Designing the thorax): elitist, 5 met the target on three seeds and lost on none, 3 met it
on three and lost 1.7 % on one, 1 lost 13.6 % on seed 1; not elitist, 10 met it on one seed."""
ELITIST = True
"""cma's ``CMA_elitist``: the best candidate told so far joins every generation, so the search
stays near the best design it has found instead of drifting off the thin verifiable set (README:
Designing the thorax, where seeds 1-5 are measured with and without it)."""
SIGMA0 = 0.1
"""Initial CMA-ES step size on the scaled variables. The search starts from Fig. 4's parameters,
a working design on the Theta_f = 90 deg boundary, so it explores locally: a tenth of each range
(a factor of ~1.5-2 in the log-scaled stiffnesses). With 0.2 a 200-evaluation search spent its
budget on far-off candidates (a fifth of them never settling) and did not improve."""
DESIGN_MAX_CYCLES = 150
"""Beats a candidate may take to settle (``max_cycles``). Half the thorax command's 300: in a
200-evaluation search no candidate that settled needed more than 87 beats, and each one that
never settles costs the whole limit."""


@dataclass(frozen=True)
class SearchBound:
    """One searched parameter's box (SEARCH_SPACE), in its ThoraxParams unit."""
    lo: float = records.quantity("", "lower bound, in the parameter's unit")
    hi: float = records.quantity("", "upper bound, in the parameter's unit")
    log: bool = records.quantity("", "searched on a log scale")


@dataclass(frozen=True)
class SearchRecord(records.Record):
    """search.json: a design search's settings, which --resume holds a continued search to."""
    SCHEMA: ClassVar[str] = "search"
    TITLE: ClassVar[str] = "search.json: the settings of a thorax design search (mjflap design --out)"
    budget: int = records.quantity("", "candidates to evaluate")
    popsize: int = records.quantity("", "candidates per generation")
    seed: int = records.quantity("", "CMA-ES seed")
    physics: str = records.quantity("", "the air")
    beta_deg: float = records.quantity("deg", "stroke-plane inclination")
    objective: str = records.quantity("", "the objective minimised (" + ", ".join(OBJECTIVES) + ")")
    min_fv: float | None = records.quantity("N", "the least mean vertical force of a feasible candidate, or null")
    carry_over: float | None = records.quantity("-", "the carry-over tolerance of a verifiable design, or null")
    fixed: dict[str, float] = records.quantity("", "parameters held fixed, in their ThoraxParams units")
    searched: list[str] = records.quantity("", "the parameters searched")
    verify_weight: float | None = records.quantity("-", "weight of the carry-over penalty, or null")
    elitist: bool = records.quantity("", "CMA-ES keeps its best")
    sigma0: float = records.quantity("-", "CMA-ES's initial step in the scaled space")
    max_cycles: int = records.quantity("", "cycle limit of a candidate's flight to steady state")
    base: ThoraxParams = records.quantity("", "the parameters the search starts from")
    cma: str = records.quantity("", "the cma package's version")
    bounds: dict[str, SearchBound] = records.quantity("", "each searched parameter's box")
    versions: dict[str, str] = records.quantity("", "the code of the search")


def search_text(settings: dict) -> str:
    """search.json's text for the settings ``settings``, checked against ``SearchRecord``."""
    return records.dumps(records.from_json(SearchRecord, {"schema_version": records.SCHEMA_VERSION, **settings,
                                                          "versions": versions()}))


def stored_search(directory: str, resume: bool) -> dict | None:
    """The settings of the search stored in ``directory`` (None when it holds none). InputError
    (one line) if it holds one and ``resume`` is off, if its settings file is unreadable, or if
    another mjflap version made it: a search is never continued by other code."""
    path = os.path.join(directory, SEARCH_FILE)
    if not os.path.isfile(path):
        return None
    if not resume:
        raise InputError(f"{directory!r} already holds a design search; use --resume to continue it, or another --out")
    try:
        with open(path, encoding="utf-8") as fh:
            stored = json.load(fh)
    except (OSError, ValueError):
        stored = None
    if not isinstance(stored, dict):
        raise InputError(f"{path!r} is not a design search's settings file; use another --out")
    check_same_mjflap(stored, path)
    try:
        records.from_json(SearchRecord, stored)
    except InputError as e:
        raise InputError(f"{path!r} is not a design search's settings file this mjflap wrote ({e}); use another "
                         "--out") from None
    return stored


def search_settings(*, budget: int, popsize: int, seed: int, physics: str, beta_deg: float, objective: str,
                    min_fv: Any, carry_over: float | None, fix: dict, names: list[str],
                    verify_weight: float | None, elitist: bool, sigma0: float, max_cycles: int,
                    base: ThoraxParams, cma_version: str) -> dict:
    """search.json's settings (without versions)."""
    return {"budget": budget, "popsize": popsize, "seed": seed, "physics": physics, "beta_deg": float(beta_deg),
            "objective": objective, "min_fv": min_fv, "carry_over": carry_over, "fixed": fix, "searched": names,
            "verify_weight": verify_weight, "elitist": elitist, "sigma0": sigma0,
            "max_cycles": max_cycles, "base": records.to_json(base), "cma": cma_version,
            "bounds": {k: {"lo": SEARCH_SPACE[k].lo, "hi": SEARCH_SPACE[k].hi, "log": SEARCH_SPACE[k].log}
                       for k in names}}


def check_same_search(stored: dict, settings: dict, directory: str, skip: tuple[str, ...] = ()) -> None:
    """InputError (one line) unless the stored search has these settings. The budget may grow on
    resume (the generations before it are the same search), never shrink: a resume continues a
    search and never drops evaluations it holds."""
    ignore = {"budget", "versions", "schema_version", *skip}
    diff = sorted(k for k in {*settings, *stored} if k not in ignore and stored.get(k) != settings.get(k))
    if diff:
        raise InputError(f"{directory!r} holds a search with other settings ({', '.join(diff)}); resume with the "
                         "same settings or use another --out")
    held = stored.get("budget")
    if isinstance(held, int) and settings["budget"] < held:
        raise InputError(f"--budget {settings['budget']} is smaller than the {held} of the search stored in "
                         f"{directory!r}: a resume continues a search, it never shortens one; give --budget {held} or "
                         "more, or another --out")
