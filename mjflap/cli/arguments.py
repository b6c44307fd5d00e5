"""The arguments of each ``mjflap`` command, and their translation into the library's inputs.

Defaults come from the library (its dataclasses' fields, its functions' signatures, its constants),
never copied; every number's help says its unit and allowed range.
"""
from __future__ import annotations

import argparse
import math

from mjflap.errors import InputError


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError(message)


def finite(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def integer(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def defaults(fn) -> argparse.Namespace:
    """The keyword defaults of the library function ``fn``: the CLI's defaults are the library's."""
    import inspect
    return argparse.Namespace(**{n: p.default for n, p in inspect.signature(fn).parameters.items()
                                 if p.default is not inspect.Parameter.empty})


def add_run_args(p):
    import dataclasses

    from mjflap.geometry.kinematic_table import DEFAULT_HARMONICS
    from mjflap.geometry.kinematics import KinematicParams
    from mjflap.lab.runner import RunConfig
    # The field defaults, not KinematicParams(): that would read the flap-harmonics file, which
    # `mjflap thorax --write-harmonics` must be able to (re)create without it.
    k = argparse.Namespace(**{f.name: f.default for f in dataclasses.fields(KinematicParams)})
    c = RunConfig()
    p.add_argument("--theta-f", type=finite, default=k.theta_f_deg, metavar="DEG",
                   help="stroke amplitude Theta_f, deg, (0, 90] (default %(default)s)")
    p.add_argument("--alpha", type=finite, default=None, metavar="DEG",
                   help=f"alpha* = alpha_u = alpha_d, deg, (0, 90) (default {k.alpha_d_deg:g})")
    p.add_argument("--alpha-d", type=finite, default=None, metavar="DEG",
                   help="downstroke angle of attack, deg (overrides --alpha)")
    p.add_argument("--alpha-u", type=finite, default=None, metavar="DEG",
                   help="upstroke angle of attack, deg (overrides --alpha)")
    p.add_argument("--phi-r", type=finite, default=k.phi_r_deg, metavar="DEG",
                   help="rotation phase phi_r, deg, [-30, 30] (default %(default)s)")
    p.add_argument("--delta-t", type=finite, default=k.delta_t, metavar="X",
                   help="flip-duration parameter delta_T of Eq. 18, > 0 (default %(default)s)")
    p.add_argument("--beta", type=finite, default=k.beta_deg, metavar="DEG",
                   help="stroke-plane inclination, deg, [0, 90] (default %(default)s)")
    p.add_argument("--re", type=finite, default=None, metavar="RE",
                   help=f"Reynolds number (Eq. 20), sets f (default {c.re:g}; with --kinematics, from the table's "
                        "Theta_f, instead of --frequency)")
    p.add_argument("--kinematics", default=None, metavar="FILE.csv",
                   help="fly one measured beat instead of Eqs. 17-18: columns t (s), theta_f, theta_r (rad), optional "
                        "dtheta_f, dtheta_r (rad/s); last row the same instant as the first")
    p.add_argument("--frequency", type=finite, default=None, metavar="HZ",
                   help="with --kinematics: fly the beat at this frequency (default: 1 / its period)")
    p.add_argument("--harmonics", type=integer, default=None, metavar="N",
                   help=f"with --kinematics: Fourier harmonics fitted to the table (default {DEFAULT_HARMONICS})")
    p.add_argument("--cycles", type=integer, default=c.cycles, metavar="N", help="measured beats (default %(default)s)")
    p.add_argument("--settle-cycles", type=integer, default=c.settle_cycles, metavar="N",
                   help="discarded beats first (default %(default)s)")
    p.add_argument("--strips", type=integer, default=c.strips, metavar="N", help="blade elements (default %(default)s)")
    p.add_argument("--seed", type=integer, default=c.seed, metavar="N",
                   help="seed of the F/T noise, offset and drift, >= 0 (default %(default)s)")
    p.add_argument("--rho", type=finite, default=c.rho, metavar="KG_M3",
                   help="air density, kg/m^3 (default %(default)s)")
    p.add_argument("--max-memory", type=finite, default=None, metavar="GB",
                   help="refuse a run estimated to need more memory (default: half the least of the machine's "
                        "memory, its cgroup limit and ulimit -v)")
    p.add_argument("--physics", default=c.physics, metavar="SPEC",
                   help="aero model acting in the rig (`mjflap models`; default %(default)s)")
    p.add_argument("--model", default=c.model, metavar="SPEC",
                   help="aero model the measurements are compared with (default %(default)s)")
    p.add_argument("--planform", default=c.planform, metavar="FILE.csv",
                   help="planform table r,c (m) (default models/flapper/wing.csv)")
    add_lab_args(p)
    p.add_argument("--out", default=None, metavar="DIR", help="folder for run.json, encoder.csv, cycle.csv")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the run")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def add_lab_args(p):
    """The lab's belief and sensor realism (mjflap/lab/belief.py, tare.py, imperfections.py)."""
    p.add_argument("--lab", default=None, metavar="FILE",
                   help="lab file: the lab's CAD estimate of the wing (default models/flapper/lab.json)")
    p.add_argument("--tare", action=argparse.BooleanOptionalAction, default=True,
                   help="identify mass and COM from the sensor at rest before flying (default on)")
    p.add_argument("--inertia-id", action=argparse.BooleanOptionalAction, default=True,
                   help="with the tare, identify the wing's inertia about B from a small multi-sine flight "
                        "(default on; --no-inertia-id keeps the CAD inertia)")
    p.add_argument("--lab-truth", action="store_true",
                   help="the ideal lab: the simulator's own mass properties, no F/T offset or drift (noise stays)")
    p.add_argument("--no-ft-bias", action="store_true", help="no F/T offset and drift")
    p.add_argument("--no-ft-noise", action="store_true", help="no F/T white noise and quantisation")


def lab_config(a) -> dict:
    """RunConfig keywords of the lab flags; InputError for a missing lab file."""
    from mjflap.lab.belief import DEFAULT_LAB, load_lab
    lab = DEFAULT_LAB if a.lab is None else a.lab
    if a.lab_truth and a.lab is not None:
        raise InputError(f"--lab {a.lab!r} and --lab-truth exclude each other: --lab-truth uses the simulator's own "
                         "mass properties, not a lab file")
    if not a.lab_truth:
        load_lab(lab)
    return {"lab": lab, "tare": bool(a.tare), "inertia_id": bool(a.inertia_id), "lab_truth": bool(a.lab_truth),
            "ft_bias": not (a.no_ft_bias or a.lab_truth), "ft_noise": not a.no_ft_noise}


def check_rerun(path, out=None):
    """Validate --rerun before any work: a .rrd target that can be written, in no mjflap output folder
    but the command's own ``out``."""
    if path is not None:
        from mjflap.output.atomic import check_not_in_other_output
        from mjflap.output.recorder import check_rrd_path
        check_not_in_other_output(check_rrd_path(path), "--rerun", out)


def params_from(a):
    from mjflap.geometry.kinematics import KinematicParams, require_angle_of_attack
    if a.alpha is not None:
        if a.alpha_d is not None and a.alpha_u is not None:
            raise InputError("--alpha sets both angles of attack: it does not go with both --alpha-d and --alpha-u")
        require_angle_of_attack("alpha", a.alpha)       # refused as --alpha, the flag the user gave
    alpha = KinematicParams.alpha_d_deg if a.alpha is None else a.alpha
    return KinematicParams(theta_f_deg=a.theta_f, alpha_d_deg=alpha if a.alpha_d is None else a.alpha_d,
                           alpha_u_deg=alpha if a.alpha_u is None else a.alpha_u, phi_r_deg=a.phi_r,
                           delta_t=a.delta_t, beta_deg=a.beta)


PARAMETER_FLAGS = ("theta_f", "alpha", "alpha_d", "alpha_u", "phi_r", "delta_t")

RUN_FLAGS = {
    "theta_f": "--theta-f", "alpha": "--alpha", "alpha_d": "--alpha-d", "alpha_u": "--alpha-u", "phi_r": "--phi-r",
    "delta_t": "--delta-t", "beta": "--beta", "re": "--re", "frequency": "--frequency", "harmonics": "--harmonics",
    "cycles": "--cycles", "settle_cycles": "--settle-cycles", "strips": "--strips", "seed": "--seed", "rho": "--rho",
    "max_memory_gb": "--max-memory"}
"""{the library's argument: the flag of ``mjflap run`` that gives it, in the same unit}: its refusals name the flag
(``InputError.spelled``). Only arguments no file of the command (lab, planform, kinematics table) is checked under."""

REVOLVE_FLAGS = {"alpha_deg": "--alpha", "chords": "--chords", "re": "--re"}
"""``mjflap revolve``'s, as ``RUN_FLAGS``."""

WORKERS_FLAGS = {"workers": "--workers"}
"""``mjflap replay``'s and ``mjflap experiment``'s, as ``RUN_FLAGS``."""

COMPARE_FLAGS = {"cycles": "--cycles", **WORKERS_FLAGS}
"""``mjflap compare``'s, as ``RUN_FLAGS``."""


def kinematics_from(a):
    """The --kinematics table, or None; InputError for flags that cannot go with it (or without it)."""
    if a.kinematics is None:
        for flag in ("frequency", "harmonics"):
            if getattr(a, flag) is not None:
                raise InputError(f"--{flag} applies to --kinematics only")
        return None
    unset = {f: None for f in ("alpha", "alpha_d", "alpha_u")}
    import dataclasses

    from mjflap.geometry.kinematics import KinematicParams
    k = {f.name: f.default for f in dataclasses.fields(KinematicParams)}
    unset.update(theta_f=k["theta_f_deg"], phi_r=k["phi_r_deg"], delta_t=k["delta_t"])
    given = [f for f in PARAMETER_FLAGS if getattr(a, f) != unset[f]]
    if given:
        raise InputError(f"--{given[0].replace('_', '-')} does not go with --kinematics: the table is the kinematics "
                         "(its frequency: --frequency or --re)")
    if a.re is not None and a.frequency is not None:
        raise InputError("--re and --frequency both set the table's frequency: give one")
    from mjflap.geometry.kinematic_table import DEFAULT_HARMONICS, read_kinematics_table
    table = read_kinematics_table(a.kinematics, beta_deg=a.beta,
                                  harmonics=DEFAULT_HARMONICS if a.harmonics is None else a.harmonics,
                                  frequency=a.frequency)
    if a.re is not None:
        from mjflap.geometry.wing import load_planform
        table = table.at_reynolds(a.re, load_planform(a.planform).strips(a.strips))
    return table


def vehicle_from(a):
    """The ``Vehicle`` of trim's and hover's flags (``add_trim_args``; trim's --actuation and --thorax)."""
    from mjflap.vehicle.model import Vehicle
    if a.kinematics is None and a.harmonics is not None:
        raise InputError("--harmonics applies to --kinematics only")
    table = None
    if a.kinematics is not None:
        from mjflap.geometry.kinematic_table import DEFAULT_HARMONICS, read_kinematics_table
        table = read_kinematics_table(a.kinematics, harmonics=DEFAULT_HARMONICS if a.harmonics is None
                                      else a.harmonics)
    return Vehicle(a.vehicle, strips=a.strips, actuation=getattr(a, "actuation", "servo"),
                   thorax=getattr(a, "thorax", None), kinematics=table)


THORAX_FLAGS = (("jx", "--jx"), ("jy", "--jy"), ("jz", "--jz"), ("jyz", "--jyz"), ("kf1", "--kf1"),
                ("kf2", "--kf2"), ("kr1", "--kr1"), ("kr2", "--kr2"), ("kr3", "--kr3"), ("mu_r", "--mu-r"),
                ("theta_e_deg", "--theta-e"), ("omega_e", "--omega-e"), ("theta_r_star_deg", "--theta-r-star"),
                ("beta_deg", "--beta"), ("span", "--span"), ("clamp_timeconst", "--clamp-timeconst"),
                ("steps_per_cycle", "--steps-per-cycle"))


def add_thorax_args(p):
    import dataclasses

    from mjflap.geometry.wing import AIR_DENSITY, DEFAULT_STRIPS
    from mjflap.thorax.params import PARAMETER_UNITS, ThoraxParams
    from mjflap.thorax.steady_state import (
        DEFAULT_PHYSICS,
        MAX_CYCLES,
        STATEFUL_TOLERANCE_DEG,
        STATEFUL_WINDOW_BEATS,
        STEADY_TOLERANCE_DEG,
    )
    d = ThoraxParams()
    meaning = {f.name: f.metadata.get("meaning", f.name) for f in dataclasses.fields(ThoraxParams)}
    for name, flag in THORAX_FLAGS:
        unit = PARAMETER_UNITS[name]
        p.add_argument(flag, dest=name, type=integer if name == "steps_per_cycle" else finite, default=None,
                       metavar="N" if name == "steps_per_cycle" else "DEG" if unit == "deg" else "VALUE",
                       help=f"{meaning[name]}{', ' + unit if unit else ''} (default {getattr(d, name):g})")
    p.add_argument("--params", default=None, metavar="FILE.json",
                   help="thorax parameter file (`mjflap schema` thorax's params; flags override it)")
    p.add_argument("--physics", default=DEFAULT_PHYSICS, metavar="SPEC",
                   help="aero model acting on the wing, or 'none' (default %(default)s)")
    p.add_argument("--strips", type=integer, default=DEFAULT_STRIPS, metavar="N",
                   help="blade elements (default %(default)s)")
    p.add_argument("--rho", type=finite, default=AIR_DENSITY, metavar="KG_M3",
                   help="air density, kg/m^3 (default %(default)s)")
    p.add_argument("--tolerance", type=finite, default=None, metavar="DEG",
                   help=f"steady once beats differ by less than this, deg (default {STEADY_TOLERANCE_DEG:g}; "
                        f"in a stateful air such as vortex-lattice, {STATEFUL_TOLERANCE_DEG:g} on the RMS drift "
                        f"between {STATEFUL_WINDOW_BEATS}-beat phase averages, plus twice what their jitter gives)")
    p.add_argument("--max-cycles", type=integer, default=MAX_CYCLES, metavar="N",
                   help="beats before giving up (default %(default)s)")
    p.add_argument("--write-harmonics", default=None, metavar="FILE.json",
                   help="also write the fitted flap shape as a flap-harmonics file (the flapper's default flap "
                        "shape, models/flapper/flap_harmonics.json, is one)")
    p.add_argument("--write-kinematics", default=None, metavar="FILE.csv",
                   help="also write the steady beat as a kinematics table, for `mjflap run --kinematics FILE.csv`")
    p.add_argument("--out", default=None, metavar="DIR", help="folder for thorax.json and steady.csv")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the steady beat")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def add_design_args(p):
    from mjflap.paper.design import ALIASES, BASELINE, OBJECTIVES, SEARCH_SPACE, DesignConfig
    shown_names = {full: short for short, full in ALIASES.items()}     # the names --fix takes, in deg
    d = DesignConfig    # its class attributes are the search's defaults
    p.add_argument("--budget", type=integer, default=d.budget, metavar="N",
                   help="evaluations (whole generations; default %(default)s)")
    p.add_argument("--popsize", type=integer, default=d.popsize, metavar="N",
                   help="candidates per generation (default cma's 4 + 3 ln n)")
    p.add_argument("--search-seed", type=integer, default=d.seed, metavar="N",
                   help="seed of CMA-ES's sampling, >= 1 (default %(default)s)")
    add_engine_args(p)    # --workers, --engine, --scheduler, --jobqueue, --jobs: where the evaluations run
    p.add_argument("--physics", default=d.physics, metavar="SPEC",
                   help="aero model acting on the wing (default %(default)s)")
    p.add_argument("--beta", type=finite, default=d.beta_deg, metavar="DEG",
                   help="stroke-plane inclination, deg (default %(default)g)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter fixed (repeatable; one of "
                        f"{', '.join(shown_names.get(n, n) for n in SEARCH_SPACE)}; angles in deg)")
    p.add_argument("--objective", choices=OBJECTIVES, default=d.objective,
                   help="cost (Eq. 22, w2/w1 = 3000), fv-over-d, power-per-lift (default %(default)s)")
    p.add_argument("--min-fv", type=min_fv, default=d.min_fv, metavar="NEWTONS",
                   help=f"lower bound on mean F_v: N, '{BASELINE}' (the Fig. 4 baseline's F_v; default) or 'none'")
    p.add_argument("--carry-over", type=tolerance, default=d.carry_over, metavar="TOL",
                   help="best = the best design whose fitted Eq. 17-18 kinematics keep F_v/D within TOL "
                        "(default %(default)s; 'none': the best of all)")
    p.add_argument("--verify-weight", type=tolerance, default=d.verify_weight, metavar="W",
                   help="steer the search towards verifiable designs: CMA-ES is told the objective plus W x the "
                        "baseline's |objective| x the carry-over error beyond TOL (default %(default)s; 'none' or 0: "
                        "a selection rule only)")
    p.add_argument("--elitist", action=argparse.BooleanOptionalAction, default=d.elitist,
                   help="cma's CMA_elitist: the best candidate so far joins every generation (default: on)")
    p.add_argument("--max-cycles", type=integer, default=d.max_cycles, metavar="N",
                   help="beats a candidate may take to settle (default %(default)s)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="folder for design.json, history.csv, design.png and the evaluations")
    p.add_argument("--resume", action="store_true", help="continue the search stored in --out")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save the search on a 'generation' timeline")
    add_lab_args(p)   # the lab of the flapper check
    p.add_argument("--json", action="store_true", help="print design.json")


def tolerance(text):
    return None if text == "none" else finite(text)


def min_fv(text):
    from mjflap.paper.design import BASELINE
    if text in (BASELINE, "none"):
        return None if text == "none" else text
    return finite(text)


def add_engine_args(p):
    p.add_argument("--workers", type=integer, default=None, metavar="N",
                   help="parallel flights: local processes, or the Dask LocalCluster's (default: all local cores)")
    p.add_argument("--engine", default="local", metavar="NAME",
                   help="where flights run: local (a process pool) or dask (default %(default)s)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --engine dask: a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--jobqueue", default=None, metavar="SYSTEM",
                   help="with --engine dask: a dask-jobqueue cluster: slurm, pbs, sge or lsf")
    p.add_argument("--jobs", type=integer, default=None, metavar="N",
                   help="with --jobqueue: batch jobs to request (default 1)")


def engine_from(a):
    from mjflap.engine.sweep import EngineConfig, check_engine
    return check_engine(EngineConfig(kind=a.engine, workers=a.workers, scheduler=a.scheduler, jobqueue=a.jobqueue,
                                     jobs=a.jobs))


def add_replay_args(p, default_out):
    from mjflap.paper.replay import replay
    lib = defaults(replay)
    p.add_argument("--out", default=default_out, metavar="DIR", help="output folder (default %(default)s)")
    add_engine_args(p)
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run in --out; finished points are kept")
    p.add_argument("--quick", action="store_true",
                   help="each experiment's quick variant: coarse grids and few beats, a check in about a minute")
    p.add_argument("--physics", default=lib.physics, metavar="SPEC",
                   help="aero model acting in the rig (default %(default)s)")
    p.add_argument("--model", default=lib.model, metavar="SPEC", help="analysis model (default %(default)s)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the sweeps")
    p.add_argument("--against", default=None, metavar="DIR",
                   help="the --out folder of another finished replay: mark, claim by claim, where the verdicts differ")
    add_lab_args(p)
    p.add_argument("--json", action="store_true", help="print summary.json")


def add_compare_args(p):
    from mjflap.paper.compare import compare_models
    lib = defaults(compare_models)
    p.add_argument("--physics", default=None, metavar="SPEC,SPEC",
                   help="comma-separated physics models (default: all registered)")
    p.add_argument("--model", default=lib.model, metavar="SPEC", help="analysis model (default %(default)s)")
    p.add_argument("--cycles", type=integer, default=lib.cycles, metavar="N",
                   help="measured beats per flight (default %(default)s)")
    p.add_argument("--no-calibration", action="store_true", help="skip the Sec. III.C calibration per model")
    p.add_argument("--out", default="results/compare", metavar="DIR", help="output folder (default %(default)s)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted compare in --out; finished flights are kept")
    add_lab_args(p)
    p.add_argument("--json", action="store_true", help="print compare.json")
    add_engine_args(p)


def add_experiment_args(p):
    import os

    from mjflap.resources import EXPERIMENTS_DIR
    paper = sorted(f[:-len(".json")] for f in os.listdir(EXPERIMENTS_DIR) if f.endswith(".json"))
    p.add_argument("name", metavar="NAME",
                   help=f"one of the paper's experiments ({', '.join(paper)}), or the path of a sweep file of your "
                        "own (FILE.json; its points may name kinematics tables)")
    add_replay_args(p, "results")


def add_revolve_args(p):
    from mjflap.lab.revolve import revolve
    lib = defaults(revolve)
    p.add_argument("--alpha", type=finite, default=lib.alpha_deg, metavar="DEG",
                   help="angle of attack, deg, (0, 90) (default %(default)g)")
    p.add_argument("--chords", type=finite, default=lib.chords, metavar="N",
                   help="travel (mean chords at r2) at which C_L, C_D are read, (0, 100] (default %(default)g)")
    p.add_argument("--physics", default=lib.physics, metavar="SPEC",
                   help="aero model (default %(default)s; a vortex-lattice spec without wake_step= flies "
                        "wake_step=0.25 mean chords, the finer clock the impulsive start needs, and "
                        "the output's physics names the spec flown)")
    p.add_argument("--re", type=finite, default=lib.re, metavar="RE",
                   help="Reynolds number (Eq. 20 of the flap with the same mean-square rate), (0, 1e+07]; "
                        "sets the rate; only the models with viscous terms feel it: the vortex-lattice skin "
                        "friction (Blasius' laminar law: a thin-layer asymptote, marginal at Re ~100) and "
                        "mujoco-fluid's Stokes term (default %(default)g, the paper's; Dickinson's fits were "
                        "measured at 100-200)")
    p.add_argument("--out", default=None, metavar="DIR", help="writes revolve.json and revolve.csv there")
    p.add_argument("--json", action="store_true", help="print revolve.json")


FREE_FLIGHT_FLAGS = {
    "vehicle": "--vehicle", "air": "--air", "strips": "--strips", "kinematics": "--kinematics",
    "harmonics": "--harmonics", "split_added_inertia": "--split-added-inertia", "coupling": "--coupling",
    "actuation": "--actuation", "thorax": "--thorax", "seconds": "--seconds", "offset_mm": "--offset",
    "tilt_deg": "--tilt", "controller": "--controller", "sensors": "--sensors", "latency_ms": "--latency",
    "latency": "--latency", "seed": "--seed", "set_point": "--set-point", "kind": "KIND", "count": "--trials",
    "workers": "--workers"}
"""{the library's argument: the flag of trim, hover and trials that gives it}: their refusals name the flag
(``InputError.spelled``) where the library's name the argument."""


def add_trim_args(p):
    from mjflap.geometry.wing import DEFAULT_STRIPS
    from mjflap.vehicle.model import PRESETS, Vehicle
    lib = defaults(Vehicle)
    p.add_argument("--vehicle", default=lib.name, metavar="NAME",
                   help=f"the vehicle preset: {', '.join(PRESETS)} (default %(default)s)")
    p.add_argument("--air", default=None, metavar="SPEC",
                   help="aero model of both wings, a quasi-steady one or the vortex lattice (default: the preset's, "
                        + ", ".join(f"{k}: {v.air}" for k, v in PRESETS.items()) + ")")
    p.add_argument("--strips", type=integer, default=DEFAULT_STRIPS, metavar="N",
                   help="blade elements per wing, [1, 10000] (default %(default)s)")
    from mjflap.geometry.kinematic_table import DEFAULT_HARMONICS
    p.add_argument("--kinematics", default=None, metavar="FILE.csv",
                   help="the servos track one measured beat instead of Eqs. 17-18 (columns t (s), theta_f, theta_r "
                        "(rad), optional dtheta_f, dtheta_r (rad/s); last row the same instant as the first): its "
                        "shape only, flown at the vehicle's frequency, the flap scaled by the trim")
    p.add_argument("--harmonics", type=integer, default=None, metavar="N",
                   help=f"with --kinematics: Fourier harmonics fitted to the table (default {DEFAULT_HARMONICS})")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="writes trim.json, stability.json, stability.png and orbit.csv there")
    p.add_argument("--json", action="store_true", help="print trim.json")
    p.add_argument("--split-added-inertia", action="store_true",
                   help="move a flat-plate estimate of each rotation hinge's added inertia to its side of the "
                        "explicit coupling (damps the vortex lattice's step-rate ringing; default: the plain "
                        "coupling)")
    from mjflap.vehicle.rig import COUPLINGS
    p.add_argument("--coupling", default=COUPLINGS[0], metavar="KIND",
                   help=f"how each physics step couples the air to the vehicle: {' or '.join(COUPLINGS)} (explicit: "
                        f"the air of the step before's accelerations, compiled; iterated: sub-iterated to the "
                        f"step's own, several air evaluations a step, through the bindings) (default %(default)s)")


def add_trim_command_args(p):
    """``mjflap trim``'s: the vehicle's (``add_trim_args``) and how its wings are driven."""
    add_trim_args(p)
    add_actuation_args(p)


def add_actuation_args(p):
    """--actuation and --thorax: how the vehicle's wings are driven (trim, hover, trials)."""
    from mjflap.vehicle.model import ACTUATIONS, THORAX_PRESETS
    p.add_argument("--actuation", default="servo", metavar="KIND",
                   help=f"how the wings are driven: {' or '.join(ACTUATIONS)} (servo: both hinges on position "
                        f"servos; thorax: the paper's thorax, the rotation passive; {', '.join(THORAX_PRESETS)} "
                        f"only) (default %(default)s)")
    p.add_argument("--thorax", default=None, metavar="FILE.json",
                   help="with --actuation thorax: the thorax design file (`mjflap schema thorax`'s params; "
                        "default models/thorax/designed.json)")


def add_hover_args(p):
    from mjflap.vehicle.hover import hover
    lib = defaults(hover)
    add_trim_args(p)
    add_actuation_args(p)
    for action in p._actions:           # trim's --out and --json say what hover writes
        if action.dest == "out":
            action.help = "writes hover.json and path.csv there"
        elif action.dest == "json":
            action.help = "print hover.json"
    p.add_argument("--seconds", type=finite, default=lib.seconds, metavar="S",
                   help="flight duration, s, (0, 600] (whole beats; default %(default)g)")
    p.add_argument("--offset", type=finite, default=lib.offset_mm, metavar="MM",
                   help="the start's displacement along x from the orbit, mm, [0, 50] (default %(default)g)")
    p.add_argument("--tilt", type=finite, default=lib.tilt_deg, metavar="DEG",
                   help="the start's roll and pitch from the orbit, deg, [0, 30] (default %(default)g)")
    add_controller_args(p, lib, "lqr (the per-beat LQR), lqr-limited (the LQR with a limited position and "
                                "velocity demand, for large kicks), pid (the cascaded PID) or none (the orbit's "
                                "drive every beat)")
    p.add_argument("--seed", type=integer, default=lib.seed, metavar="N",
                   help="the sensors' seed with --sensors noisy, >= 0 (default %(default)s)")
    from mjflap.vehicle.hover import SET_POINTS
    p.add_argument("--set-point", default=None, metavar="WHERE",
                   help=f"what the LQR holds: {' or '.join(SET_POINTS)} (orbit: the orbit's start; wake: the orbit's "
                        f"set point in its own grown wake, the vortex lattice and --controller lqr only) (default: "
                        f"wake for --controller lqr in the vortex lattice, else orbit)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd",
                   help="also save a rerun recording of the flight (the body and wings in 3D, the path, the air's "
                        "force, the controller's inputs)")


def add_controller_args(p, lib, controllers: str):
    """--controller (``controllers`` says which), --sensors and --latency of hover and trials, with the
    library's defaults ``lib``."""
    p.add_argument("--controller", default=lib.controller, metavar="NAME", help=f"{controllers} (default %(default)s)")
    p.add_argument("--sensors", default=lib.sensors, metavar="MODE",
                   help="ideal (the controller reads the exact state) or noisy (it flies from the estimate of a "
                        "1 kHz IMU and 200 Hz motion capture) (default %(default)s)")
    p.add_argument("--latency", type=finite, default=lib.latency_ms, metavar="MS",
                   help="both sensors' latency with --sensors noisy, ms, [0, 50] (default %(default)g)")


def add_trials_args(p):
    from mjflap.vehicle.model import PRESETS
    from mjflap.vehicle.trials import TRIAL_KINDS, trials
    lib = defaults(trials)
    p.add_argument("kind", metavar="KIND", help=f"the trials: {' or '.join(TRIAL_KINDS)}")
    p.add_argument("--vehicle", default=lib.vehicle, metavar="NAME",
                   help=f"the vehicle preset: {', '.join(PRESETS)} (default %(default)s)")
    p.add_argument("--air", default=None, metavar="SPEC",
                   help="aero model of both wings, a quasi-steady one or the vortex lattice (default: the preset's)")
    add_actuation_args(p)
    add_controller_args(p, lib, "lqr (the per-beat LQR), lqr-limited (the LQR with a limited position and "
                                "velocity demand, for large kicks), pid (the cascaded PID) or none (the orbit's "
                                "drive every beat); with --actuation thorax lqr or none")
    p.add_argument("--trials", type=integer, default=lib.count, metavar="N",
                   help="trials to fly, [1, 10000] (default %(default)s)")
    p.add_argument("--seed", type=integer, default=lib.seed, metavar="N",
                   help="trial i's seed is this + i, >= 0 (default %(default)s)")
    p.add_argument("--seconds", type=finite, default=None, metavar="S",
                   help="each flight's duration, s (default 10 for robustness, 3 for recovery)")
    p.add_argument("--workers", type=integer, default=lib.workers, metavar="N",
                   help="processes, [1, 64] (default %(default)s)")
    p.add_argument("--out", default=None, metavar="DIR", help="writes trials.json and trials.csv there")
    p.add_argument("--json", action="store_true", help="print trials.json")


def add_evaluate_args(p):
    from mjflap.lab.encoder_log import evaluate
    lib = defaults(evaluate)
    p.add_argument("file", metavar="FILE.csv",
                   help="CSV with t, theta_f, theta_r [, dtheta_f, dtheta_r] (s, rad, rad/s)")
    p.add_argument("--beta", type=finite, default=lib.beta_deg, metavar="DEG",
                   help="stroke-plane inclination, deg (default %(default)g)")
    p.add_argument("--rho", type=finite, default=lib.rho, metavar="KG_M3",
                   help="air density, kg/m^3 (default %(default)g)")
    p.add_argument("--model", default=lib.model, metavar="SPEC", help="analysis model (default %(default)s)")
    p.add_argument("--strips", type=integer, default=lib.strips, metavar="N",
                   help="blade elements (default %(default)s)")
    p.add_argument("--planform", default=lib.planform, metavar="FILE.csv",
                   help="planform table r,c (m) (default models/flapper/wing.csv)")
    p.add_argument("--out", default=None, metavar="DIR", help="writes evaluate.json there")
    p.add_argument("--json", action="store_true", help="print evaluate.json")


def add_export_model_args(p):
    from mjflap.lab.export import export_model
    lib = defaults(export_model)
    p.add_argument("out", metavar="OUT.xml", help="the MJCF file to write")
    p.add_argument("--planform", default=lib.planform, metavar="FILE.csv",
                   help="planform table r,c (m) (default models/flapper/wing.csv)")
    p.add_argument("--beta", type=finite, default=lib.beta_deg, metavar="DEG",
                   help="stroke-plane inclination, deg, [0, 90] (default %(default)g)")


def add_models_args(p):
    p.add_argument("--json", action="store_true", help="print a JSON list")


def add_view_args(p):
    p.add_argument("file", metavar="FILE.rrd", help="a recording made with --rerun")


def add_cluster_script_args(p):
    p.add_argument("--jobqueue", required=True, metavar="SYSTEM", help="slurm, pbs, sge or lsf")


def add_schema_args(p):
    p.add_argument("name", nargs="?", default=None, metavar="NAME", help="the output's schema; leave out to list them")


def model_specs(text: str) -> list[str]:
    """The model specs of a comma-separated list; a piece NAME=VALUE without a model name before it is
    an option of the spec before it ("vortex-lattice:M=4,N=5,paper" is two specs)."""
    specs = []
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        if specs and ":" in specs[-1] and "=" in piece and ":" not in piece:
            specs[-1] += "," + piece
        else:
            specs.append(piece)
    return specs
