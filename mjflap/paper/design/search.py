"""The design search: CMA-ES over the thorax's parameters (``space``) for the best passive hover.

Input: the search's settings (``design``'s keywords; units there) and where it runs. Output: a
``DesignResult``; with a folder, every evaluation is written there as it finishes and the result
at the end. The search is a deterministic function of its settings and seed: CMA-ES (the ``cma``
package, box-bounded on the scaled variables) is told each generation's fitnesses
(``candidate``), and a resumed search re-derives its state by replaying ask/tell over the stored
evaluations, checking every re-derived candidate against the stored one, so it equals an
uninterrupted search bit for bit. ``best`` is the best feasible candidate that is verifiable
(``candidate``; any feasible one when the carry-over rule is off), ``best_unverified`` the best
feasible candidate of all when it is another; infeasible candidates are counted and never become
the best.
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable

import numpy as np

from mjflap import records
from mjflap.engine.sweep import EngineConfig, check_engine, open_engine, run_points
from mjflap.errors import InputError, SimulationError, require_int, require_range
from mjflap.output.atomic import check_out_dir, claim_dir, write_text
from mjflap.paper.design.candidate import (
    FH_TOLERANCE,
    OBJECTIVES,
    eligible_as_best,
    evaluate_candidate,
    evaluation_id,
    id_parts,
    is_evaluation,
    objective_value,
)
from mjflap.paper.design.config import (
    CARRY_OVER_TOLERANCE,
    DESIGN_MAX_CYCLES,
    ELITIST,
    SEARCH_FILE,
    SIGMA0,
    VERIFY_WEIGHT,
    check_same_search,
    search_settings,
    search_text,
    stored_search,
)
from mjflap.paper.design.drawing import generation_progress
from mjflap.paper.design.flapper import flapper_check
from mjflap.paper.design.result import (
    EVALUATIONS,
    MARKER,
    DesignResult,
    baseline_label,
    candidate_summary,
    steady_curves,
)
from mjflap.paper.design.space import SEARCH_SPACE, decode, encode
from mjflap.thorax.params import ThoraxParams
from mjflap.thorax.steady_state import NO_AERO, simulate_thorax


def design(*, budget: int = 200, popsize: int | None = None, seed: int = 1, workers: int | None = None,
           physics: str = "paper", beta_deg: float = 0.0, fix: dict | None = None, objective: str = "cost",
           min_fv: float | str | None = "baseline", carry_over: float | None = CARRY_OVER_TOLERANCE,
           verify_weight: float | None = VERIFY_WEIGHT, elitist: bool = ELITIST, sigma0: float = SIGMA0,
           base: ThoraxParams | None = None,
           max_cycles: int = DESIGN_MAX_CYCLES, lab_config: dict | None = None, directory: str | None = None,
           resume: bool = False, progress: Callable[..., None] | None = None, check_flapper: bool = True,
           exp4: bool = True, engine: str | EngineConfig | None = None,
           notice: Callable[[str], None] | None = None) -> DesignResult:
    """Search the thorax's parameters with CMA-ES for the best passive hover (module docstring).

    Args:
        budget: evaluations (rounded down to whole generations, at least one).
        popsize: candidates per generation (default cma's 4 + 3 ln n).
        seed: CMA-ES seed (> 0); the search is a deterministic function of it.
        workers: parallel evaluations per generation (sweep engine; default all cores).
        physics: aero model acting on the wing.
        beta_deg: stroke-plane inclination, deg.
        fix: {name: value} parameters held fixed (SEARCH_SPACE names), in ThoraxParams units.
        objective: ``cost`` (Eq. 22, w2/w1 = 3000, w1 = 1 N^2), ``fv-over-d`` (maximise mean F_v /
            mean |D|) or ``power-per-lift`` (mean drive power / mean F_v, W/N).
        min_fv: N, lower bound on mean F_v; ``"baseline"`` (default): the baseline's F_v; None:
            none.
        carry_over: tolerance of the carry-over selection (module docstring); None: ``best`` is
            the best feasible candidate, verifiable or not.
        verify_weight: carry-over penalty of the fitness told to CMA-ES, per unit of carry-over
            error beyond ``carry_over``, in units of the baseline's |objective| (module docstring);
            None or 0: the carry-over rule only selects. Never changes ``objective`` or ``best``'s rule.
        elitist: cma's ``CMA_elitist`` (ELITIST): the best candidate told so far joins every generation.
        sigma0: initial step size on the scaled [0, 1] variables.
        base: parameters of everything not searched, the start point and the baseline
            (default: Fig. 4's).
        max_cycles: the thorax's cycle limit for settling.
        lab_config: RunConfig keywords of the lab that flies the flapper check (``paper.points.LAB_KEYS``;
            default the honest lab: the lab file's CAD belief, the tare, F/T offset, drift and noise).
            It never changes the search; design.json's ``config.flapper_lab`` and
            ``flapper_check.lab`` say which lab it was.
        directory: the search's folder: every evaluation is written there as it finishes
            (DIR/evaluations/gGGGG-KK.json) with the search's settings (DIR/search.json), and the
            result (``DesignResult.save``: design.json, history.csv, design.png) at the end. The
            folder is claimed for the search (``.mjflap-output``, made for design.json) and locked
            for the whole run: a second search of it is refused at once (one line), and a refused
            search leaves no folder behind. Default: a temporary folder, removed afterwards.
        resume: continue the search stored in ``directory``.
        progress: ``progress(generation, generations, done, popsize, best_text, finished=False)``
            after each evaluation of a generation (0-based), and with ``finished=True`` once the
            generation has been told to CMA-ES.
        check_flapper, exp4: compute ``flapper_check`` and ``exp4_optimum``.
        engine: where the evaluations run ("local", "dask" or an EngineConfig; default local
            processes, ``workers`` of them); one pool or cluster for the whole search. The search does
            not depend on it.
        notice: ``notice(text)`` receives the engine's one-line messages (the Dask dashboard).

    Returns:
        DesignResult.

    Raises:
        InputError: a setting outside its range; ``directory`` holds a search and ``resume`` is
            off, or holds one of other settings, of another mjflap version, or evaluations that
            do not belong to it; ``resume`` with a smaller ``budget`` than the stored search's.
        OutputError: another mjflap process is writing ``directory``, or a write failed.
        SimulationError: the baseline or a flapper check diverges.
    """
    settings = {k: v for k, v in locals().items() if k != "directory"}    # first: the arguments only
    if directory is None:
        return _search(directory=None, **settings)
    from mjflap.output.locking import folder_lock
    path = check_out_dir(directory, MARKER)
    created = not os.path.isdir(path)
    os.makedirs(path, exist_ok=True)
    try:
        with folder_lock(path, wait_s=0.0):
            result = _search(directory=path, **settings)
            result.save(path)
            return result
    except BaseException:
        if created and os.path.isdir(path) and not os.listdir(path):
            os.rmdir(path)              # refused or failed before writing anything: leave no empty folder
        raise


def _search(*, budget: int = 200, popsize: int | None = None, seed: int = 1, workers: int | None = None,
           physics: str = "paper", beta_deg: float = 0.0, fix: dict | None = None, objective: str = "cost",
           min_fv: float | str | None = "baseline", carry_over: float | None = CARRY_OVER_TOLERANCE,
           verify_weight: float | None = VERIFY_WEIGHT, elitist: bool = ELITIST, sigma0: float = SIGMA0,
           base: ThoraxParams | None = None,
           max_cycles: int = DESIGN_MAX_CYCLES, lab_config: dict | None = None, directory: str | None = None,
           resume: bool = False, progress=None, check_flapper: bool = True, exp4: bool = True,
           engine=None, notice=None) -> DesignResult:
    """``design`` itself, into ``directory`` as given (``design`` claims and locks it)."""
    from mjflap.paper.figures import without_mplbackend
    with without_mplbackend():
        import cma
    t0 = time.perf_counter()
    require_int("budget", budget, 1, 100000)
    if objective not in OBJECTIVES:
        raise InputError(f"objective = {objective!r} is unknown; choose one of {', '.join(OBJECTIVES)}")
    require_int("seed", seed, 1, 2**31 - 1)
    require_range("beta", beta_deg, 0.0, 90.0, "deg")
    if math.tan(math.radians(beta_deg)) > FH_TOLERANCE:
        # One theta_r* for both half-strokes makes every beat symmetric: its mean force is normal
        # to the stroke plane, so |F_h| / F_v = tan(beta) for every candidate (tested).
        raise InputError(f"beta = {beta_deg:g} deg: the thorax's beat is symmetric, so |F_h| / F_v = tan(beta) = "
                         f"{math.tan(math.radians(beta_deg)):.3g} > {FH_TOLERANCE:g} for every design and none can "
                         f"hover; the allowed range is [0, {math.degrees(math.atan(FH_TOLERANCE)):.3g}] deg (balancing "
                         "F_h needs an asymmetric clamp, which the thorax does not have)")
    require_range("sigma0", sigma0, 0.0, 1.0, lo_open=True)
    if not isinstance(elitist, bool):
        raise InputError(f"elitist = {elitist!r} must be True or False")
    if min_fv is not None and min_fv != "baseline":
        require_range("min_fv", min_fv, 0.0, 1e6, "N", lo_open=True)
    if carry_over is not None:
        require_range("carry_over", carry_over, 0.0, 1.0, lo_open=True)
    if verify_weight is not None:
        require_range("verify_weight", verify_weight, 0.0, 1e6)
    from mjflap.aero import check_sweep_model
    if physics != NO_AERO:
        check_sweep_model(physics, "physics")
    from mjflap.paper.points import lab_task
    flapper_lab = lab_task(lab_config)      # validates the lab keywords before any work
    engine = check_engine(engine, workers)  # and the engine (Dask installed where asked for)
    fix = dict(fix or {})
    base = (base or ThoraxParams()).with_(beta_deg=float(beta_deg), **fix)   # validates the fixed values
    names = [n for n in SEARCH_SPACE if n not in fix]
    if not names:
        raise InputError("every searched parameter is fixed; leave at least one free")
    n = len(names)
    if popsize is None:
        popsize = 4 + int(3 * math.log(n))
    require_int("popsize", popsize, 2, 1000)
    generations = max(1, budget // popsize)
    # The output folder is judged before any work (a stored search of other code is refused at once).
    stored = None
    if directory is not None:
        directory = check_out_dir(directory, MARKER)
        stored = stored_search(directory, resume)
    config = search_settings(budget=budget, popsize=popsize, seed=seed, physics=physics, beta_deg=beta_deg,
                            objective=objective, min_fv=min_fv, carry_over=carry_over, fix=fix, names=names,
                            verify_weight=verify_weight, elitist=elitist, sigma0=sigma0, max_cycles=max_cycles,
                            base=base, cma_version=cma.__version__)
    if stored is not None:   # judged before the baseline flies; min_fv is judged again once known
        check_same_search(stored, config, directory, skip=("min_fv",) if min_fv == "baseline" else ())
    try:
        base_run = simulate_thorax(base, physics=physics, max_cycles=max_cycles)
    except SimulationError as e:
        raise SimulationError(f"the baseline ({baseline_label(config)} parameters, physics {physics}) "
                              f"failed, so there is nothing to design against: {e}") from None
    if min_fv == "baseline":
        if base_run.metrics is None or not base_run.metrics.Fv > 0:
            raise InputError("the baseline has no vertical force to require of the design; give --min-fv N or none")
        min_fv = float(base_run.metrics.Fv)
    # The carry-over penalty per unit excess, in the objective's own unit: verify_weight times the
    # baseline's objective (so the same weight means the same thing for every objective).
    bm = base_run.metrics
    verify_scale = None
    if carry_over is not None and verify_weight and bm is not None and bm.Fv > 0 and bm.D > 0:
        verify_scale = float(verify_weight * abs(objective_value(bm.Fv, bm.D, objective, base_run.energy.drive)))
    z0 = [min(max(encode(k, getattr(base, k)), 0.0), 1.0) for k in names]
    if n == 1:
        z0.append(0.5)   # cma samples in two or more dimensions: one free parameter gets an inert partner
    config["min_fv"] = min_fv
    own_tmp = directory is None
    directory = tempfile.mkdtemp(prefix="mjflap-design-") if own_tmp else directory
    evdir = os.path.join(directory, EVALUATIONS)
    search_path = os.path.join(directory, SEARCH_FILE)
    if stored is not None:
        check_same_search(stored, config, directory)
        if config["budget"] > stored.get("budget", 0):      # a longer search from here on
            write_text(search_path, search_text(config))
    else:
        if not own_tmp:
            claim_dir(directory, MARKER)   # marks the folder as mjflap's design folder
        write_text(search_path, search_text(config))

    rng = np.random.default_rng(seed)
    opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed, "CMA_elitist": elitist, "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0, "verb_filenameprefix": os.path.join(directory, ".cma-"),
            "randn": lambda *shape: rng.standard_normal(shape), "maxfevals": generations * popsize}
    es = cma.CMAEvolutionStrategy(z0, sigma0, opts)
    evaluations, best, best_any = [], None, None

    def best_text():   # reads the search's current best at each call
        if best is None:
            return "no feasible design yet" if best_any is None else \
                f"best {objective} {best_any['objective']:.6g}, none verifiable"
        return f"best {objective} {best['objective']:.6g}" + (" (verifiable)" if carry_over else "")

    try:
        # One pool or cluster for every generation (a Dask cluster starts once, not per generation).
        with open_engine(engine, workers, notice=notice) as eng:
            for g in range(generations):
                Z = es.ask()
                tasks = []
                for k, z in enumerate(Z):
                    p = base.with_(**{name: decode(name, zi) for name, zi in zip(names, z)})
                    tasks.append({"id": evaluation_id(g, k), "params": records.to_json(p), "physics": physics,
                                  "model": physics, "cycles": max_cycles, "beta_deg": float(beta_deg),
                                  "objective": objective, "min_fv": min_fv, "carry_over": carry_over,
                                  "verify_scale": verify_scale,
                                  "z": [float(v) for v in z]})

                res = run_points(tasks, evdir, evaluate_candidate, resume=True, valid=is_evaluation,
                                 progress=generation_progress(progress, g, generations, popsize, best_text),
                                 label=f"generation {g}", engine=eng)
                gen = [res[t["id"]] for t in tasks]
                for t, e in zip(tasks, gen):
                    if e.get("z") != t["z"] or e.get("params") != t["params"]:
                        raise InputError(f"{os.path.join(evdir, t['id'] + '.json')!r} does not belong to this "
                                         "search (its candidate differs from the one re-derived from the seed); "
                                         "use another --out")
                es.tell(Z, [e["fitness"] for e in gen])
                evaluations += gen
                for e in gen:
                    if e["feasible"] and (best_any is None or e["objective"] < best_any["objective"]):
                        best_any = e
                    if eligible_as_best(e, carry_over) and (best is None or e["objective"] < best["objective"]):
                        best = e
                if progress is not None:
                    progress(g, generations, popsize, popsize, best_text(), finished=True)
                stop = {k: v for k, v in es.stop().items() if k not in ("maxfevals", "maxiter")}
                if stop:
                    break
    finally:
        for f in os.listdir(directory):
            if f.startswith(".cma-"):
                os.unlink(os.path.join(directory, f))
    stop_all = {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in es.stop().items()}
    converged = any(k not in ("maxfevals", "maxiter") for k in es.stop())

    baseline = {**candidate_summary(base_run, base), "note": "the base parameters (default: Fig. 4's) at the same beta"}
    best_out, best_steady, fc, e4 = None, None, None, None
    if best is not None:
        bp = ThoraxParams(**best["params"])
        br = simulate_thorax(bp, physics=physics, max_cycles=max_cycles)
        g, k = id_parts(best["id"])
        best_out = {"id": best["id"], "generation": g, "objective": best["objective"], **candidate_summary(br, bp),
                    "carry_over_error": best.get("carry_over_error")}
        best_steady = steady_curves(br)
        if check_flapper and physics != NO_AERO:
            fc = flapper_check(br, beta_deg=beta_deg, physics=physics, lab_config=lab_config, key=best["id"])
    if exp4 and physics != NO_AERO:
        # at the best design's Reynolds number (the baseline's when there is no best)
        from mjflap.paper.optimise import ModelEvaluator, optimise_beta
        re = base_run.Re if best_out is None else best_out["Re"]
        e4 = records.to_json(optimise_beta(ModelEvaluator(model=physics, re=re), beta_deg).record(re=re))
    unverified = None
    if best_any is not None and best_any is not best:
        up = ThoraxParams(**best_any["params"])
        ur = simulate_thorax(up, physics=physics, max_cycles=max_cycles)
        g, k = id_parts(best_any["id"])
        unverified = {"id": best_any["id"], "generation": g, "objective": best_any["objective"],
                      **candidate_summary(ur, up), "carry_over_error": best_any.get("carry_over_error")}
        if check_flapper and physics != NO_AERO:
            unverified["flapper_check"] = flapper_check(ur, beta_deg=beta_deg, physics=physics,
                                                        lab_config=lab_config, key=best_any["id"])
    if own_tmp:
        shutil.rmtree(directory, ignore_errors=True)
    config = {**config, "flapper_lab": flapper_lab["lab"]}
    return DesignResult(config=config, best=best_out, best_unverified=unverified, baseline=baseline,
                        exp4_optimum=e4, flapper_check=fc,
                        evaluations=tuple(evaluations), generations=len(evaluations) // popsize,
                        converged=converged, stop=stop_all, infeasible=sum(not e["feasible"] for e in evaluations),
                        wall_s=time.perf_counter() - t0, best_steady=best_steady,
                        baseline_steady=steady_curves(base_run))
