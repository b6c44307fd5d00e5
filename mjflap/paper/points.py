"""One point of a sweep: a flight of the virtual flapper from a plain-dict task, reduced to
the plain-dict result that point files, tables and figures read.

This is what the sweep engine runs in its workers; the engine itself knows nothing of it.
"""
from __future__ import annotations

import os

import numpy as np

from mjflap.errors import InputError
from mjflap.lab import sensor
from mjflap.lab.analysis import TABLE_METRICS
from mjflap.lab.belief import DEFAULT_LAB, content_label, lab_content, load_lab
from mjflap.lab.inertial import rotation_inertial_power
from mjflap.lab.runner import RunConfig, run_flapper
from mjflap.output.versions import input_hash, versions
from mjflap.paper.experiments import kinematics

BEAT_SIGNALS = ("F_x", "F_z", "M_y", "M_z", "L", "D")
COARSE_BEAT_SAMPLES = 100
"""Samples of the coarse averaged beat every point file keeps (L, D, F_x; for recordings)."""


def fly_point(task: dict) -> dict:
    """One flight (runs in a worker): task = {id, params, re, cycles, physics, model, beats} and
    optionally seed (the point's noise seed) and lab (``lab_task``: the lab's RunConfig keywords,
    the lab file as content; no file of the driver's is read here)."""
    params = kinematics(task["params"])
    lab_entries = task_lab(task)
    config = RunConfig(re=task["re"], cycles=task["cycles"], physics=task["physics"], model=task["model"],
                       seed=int(task.get("seed", 0)), **run_lab(lab_entries))
    r = run_flapper(params, config=config)
    lab = r.lab.to_dict()
    out = {"id": task["id"], "params": task["params"], "kinematics": params.to_dict(),
           "physics": config.physics, "model_name": config.model, "cycles": config.cycles,
           "seed": config.seed, "rho": config.rho, "planform": config.planform, "strips": config.strips,
           "lab": {k: lab[k] for k in ("source", "mass_properties", "truth", "tare", "inertia_error")},
           "lab_config": lab_record(lab_entries),
           "rotation_phase": r.rotation_phase,
           "f": r.f, "Re": r.Re, "K": r.K, "tracking_rms_deg": r.tracking_rms_deg,
           "measured": r.measured.to_dict(), "model": r.model.to_dict(), "wall_s": r.wall_s,
           "versions": versions(), "input_hash": input_hash(task)}
    # Sec. V's inertial effect on passive rotation: the wing's rotational inertial power on the
    # encoder kinematics, beside the measured aerodynamic P_rot (W, cycle means). Like a real lab it
    # uses the lab's belief of the wing (CAD, mass and COM from the tare), never the simulator's.
    p_in = float(np.mean(rotation_inertial_power(r.encoder, r.lab.mass_properties)))
    out["inertial"] = {"P_rot_inertial": p_in, "P_rot_with_inertia": r.measured.P_rot + p_in}
    N = r.beat.t_over_T.size
    idx = np.linspace(0, N, min(N, COARSE_BEAT_SAMPLES), endpoint=False).astype(int)
    out["beat_coarse"] = {"t_over_T": r.beat.t_over_T[idx].tolist(),
                          **{side: {k: getattr(r.beat, side)[k][idx].tolist() for k in ("F_x", "L", "D")}
                             for side in ("measured", "model")}}
    if task.get("beats"):
        e = r.encoder
        out["beat"] = {"t_over_T": r.beat.t_over_T.tolist(),
                       "measured": {k: r.beat.measured[k].tolist() for k in BEAT_SIGNALS},
                       "model": {k: r.beat.model[k].tolist() for k in BEAT_SIGNALS},
                       "theta_f": sensor.beat_average(e.theta_f, N).tolist(),
                       "theta_r": sensor.beat_average(e.theta_r, N).tolist(),
                       "dtheta_f": sensor.beat_average(e.dtheta_f, N).tolist(),
                       "dtheta_r": sensor.beat_average(e.dtheta_r, N).tolist()}
    return out


POINT_METRICS = tuple(m.name for m in TABLE_METRICS)
RATIO_METRICS = ("L_over_D", "Fv_over_D")
"""The metrics that may be null (an undefined ratio: no drag); the others are always numbers."""
"""The cycle metrics every point's measured and model entries hold (the tables' columns)."""


def _number(v, maybe_none=False) -> bool:
    import math
    if v is None:
        return maybe_none
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def is_point(task: dict, d) -> bool:
    """Whether ``d``, read back from a point file, is ``fly_point(task)``'s result: the fields the
    tables, figures and claims read, of the right types (only a ratio may be null, when undefined),
    and the task's own params.
    One that is not (a field dropped or of another type, edited or damaged) is flown again."""
    if not (isinstance(d, dict) and d.get("id") == task["id"] and d.get("params") == task["params"]):
        return False
    if not (isinstance(d.get("kinematics"), dict)
            and all(_number(v) for v in d["kinematics"].values() if not isinstance(v, list))):
        return False
    for side in ("measured", "model"):
        m = d.get(side)
        if not (isinstance(m, dict) and all(k in m and _number(m[k], maybe_none=k in RATIO_METRICS)
                                            for k in POINT_METRICS)):
            return False
    if not all(_number(d.get(k)) for k in ("f", "Re", "K")):
        return False
    if not all(isinstance(d.get(k), dict) for k in ("lab", "lab_config", "versions", "inertial", "beat_coarse",
                                                    "rotation_phase", "tracking_rms_deg")):
        return False
    return not task.get("beats") or isinstance(d.get("beat"), dict)


LAB_KEYS = ("lab", "tare", "lab_truth", "ft_bias", "ft_noise")
"""The RunConfig keywords of the lab a task's ``lab`` entry holds."""


def lab_task(lab_config: dict | None) -> dict:
    """The lab entry of a sweep task from RunConfig keywords of the lab (``lab_config``; missing
    ones take RunConfig's defaults, so equal labs give equal tasks and equal input hashes):
    ``{"lab": {every LAB_KEYS keyword}}``, where the lab file is replaced by its content
    (``belief.lab_content``: the file and the planform table it names, read here on the driver),
    or by None for the shipped lab file (and with ``lab_truth``, which reads none): a worker
    resolves None from its own installed package, and needs no file of the driver's. The content,
    not the path, is what ``input_hash`` covers, so ``--resume`` refuses points of another lab,
    or of a lab file edited in place, and accepts a folder moved or an install path changed."""
    config = RunConfig(**(lab_config or {}))
    lab = {k: getattr(config, k) for k in LAB_KEYS}
    if config.lab_truth or _is_shipped(config.lab):
        if not config.lab_truth:
            load_lab(config.lab)     # checked as any lab file
        lab["lab"] = None
    elif isinstance(config.lab, dict):
        load_lab(config.lab)         # content already: checked, carried as it is
    else:
        lab["lab"] = lab_content(config.lab)   # a missing or malformed lab file is refused before any work
    return {"lab": lab}


def _is_shipped(lab) -> bool:
    return isinstance(lab, str) and os.path.realpath(lab) == os.path.realpath(DEFAULT_LAB)


def task_lab(task: dict) -> dict:
    """A task's lab entry, every LAB_KEYS keyword present (a task without one: RunConfig's lab)."""
    # RunConfig's class attributes are its defaults: no lab file is read for them.
    return {**{k: (None if k == "lab" else getattr(RunConfig, k)) for k in LAB_KEYS}, **task.get("lab", {})}


def run_lab(entries: dict) -> dict:
    """RunConfig keywords of a task's lab entry: None stands for this install's shipped lab file."""
    return {k: (DEFAULT_LAB if k == "lab" and v is None else v) for k, v in entries.items()}


def lab_record(entries: dict) -> dict:
    """A task's lab entry as results record it: a lab file's content (its planform table may hold a
    million rows) by its digest (``belief.content_label``), every other keyword as it is."""
    if isinstance(entries, dict) and isinstance(entries.get("lab"), dict):
        return {**entries, "lab": content_label(entries["lab"])}
    return entries


def check_point_lab(task: dict, stored: dict, path: str) -> None:
    """InputError if the point read back from ``path`` by --resume was flown with another lab or
    seed than ``task`` asks for (the sweep engine's ``check`` hook: its input hash would refuse it
    too, but without saying why)."""
    asked, seed = lab_record(task_lab(task)), int(task.get("seed", 0))
    if stored.get("lab_config") != asked or stored.get("seed") != seed:
        raise InputError(f"{path!r} was flown with lab {_lab_text(stored.get('lab_config'))} and seed "
                         f"{stored.get('seed')}; this run asks for {_lab_text(asked)} and seed {seed}: resume with "
                         "the same lab flags or use another --out")


def _lab_text(entries) -> str:
    """A lab entry for a one-line message: its lab file's content by its digest, not in full."""
    return str(lab_record(entries))
