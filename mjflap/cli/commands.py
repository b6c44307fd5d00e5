"""What each ``mjflap`` command does: it calls the library with the parsed arguments and prints.

``COMMANDS`` lists them in the order and groups ``mjflap --help`` shows, each with its arguments'
builder (mjflap/cli/arguments.py), one line of help, a description and an example. The text each
prints comes from mjflap/present/text.py.
"""
from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from mjflap.cli import arguments as args
from mjflap.errors import InputError
from mjflap.present.progress import sweep_progress


def notice(text):
    print(f"mjflap: {text}", file=sys.stderr, flush=True)


def held(out, marker):
    """The hold on ``--out`` (``output.atomic.hold_out_dir``) for a command writing ``marker``, from
    before its first flight to its last write; nothing where the command has no ``--out``."""
    import contextlib

    from mjflap.output.atomic import hold_out_dir
    return contextlib.nullcontext() if out is None else hold_out_dir(out, marker)


def run(a):
    from mjflap import records
    from mjflap.lab.rig import WAKE_FRAMES_PER_BEAT
    from mjflap.lab.runner import RUN_MARKER, RunConfig, run_flapper
    from mjflap.lab.sensor import MEASURABLE_DELTA_T_MAX
    from mjflap.output.atomic import check_out_dir
    from mjflap.present import text
    table = args.kinematics_from(a)
    params = None if table is not None else args.params_from(a)
    if params is not None and params.delta_t > MEASURABLE_DELTA_T_MAX:
        notice(f"delta_T = {params.delta_t:g} is beyond the sharpest flip the lab's measurement is validated for "
                f"({MEASURABLE_DELTA_T_MAX:g}, the paper's fastest): the measured forces may be off by several % "
                "(docs: the measurement chain)")
    config = RunConfig(re=RunConfig.re if a.re is None else a.re, cycles=a.cycles, settle_cycles=a.settle_cycles,
                       strips=a.strips, seed=a.seed,
                       rho=a.rho, physics=a.physics, model=a.model, planform=a.planform, max_memory_gb=a.max_memory,
                       **args.lab_config(a))
    if a.out is not None:
        check_out_dir(a.out, RUN_MARKER)
    args.check_rerun(a.rerun, a.out)
    with held(a.out, RUN_MARKER):        # from before the flight to the last write
        result = run_flapper(params, config=config, kinematics=table,
                             wake_frames=WAKE_FRAMES_PER_BEAT if a.rerun is not None else 0)
        doc = records.dumps(result.record())
        drift = text.drift_notice(result)
        if drift is not None:
            notice(drift)
        if a.out is not None:
            result.save(a.out)
        if a.rerun is not None:       # after --out: a recording failure never costs the run's files
            from mjflap.present.recording import record
            record(result, a.rerun, out=a.out)
    if a.json:
        print(doc, end="")
    else:
        print(text.run_table(result))


def evaluate(a):
    from mjflap import records
    from mjflap.lab.encoder_log import EVALUATE_MARKER, evaluate
    from mjflap.present import text
    with held(a.out, EVALUATE_MARKER):
        ev = evaluate(a.file, beta_deg=a.beta, rho=a.rho, model=a.model, strips=a.strips, planform=a.planform)
        if a.out is not None:
            ev.save(a.out)
    if a.json:
        print(records.dumps(ev.record()), end="")
    else:
        print(text.evaluate_table(ev, a.file))


def thorax(a):
    from mjflap import records
    from mjflap.lab.rig import WAKE_FRAMES_PER_BEAT
    from mjflap.output.atomic import check_out_dir
    from mjflap.present import text
    from mjflap.thorax.params import ThoraxParams, load_thorax_params
    from mjflap.thorax.steady_state import (
        THORAX_MARKER,
        check_harmonics_path,
        check_kinematics_path,
        simulate_thorax,
        write_harmonics,
    )
    params = load_thorax_params(a.params) if a.params else ThoraxParams()
    changes = {name: getattr(a, name) for name, _ in args.THORAX_FLAGS if getattr(a, name) is not None}
    if changes:
        params = params.with_(**changes)
    if a.out is not None:
        check_out_dir(a.out, THORAX_MARKER)
    if a.write_harmonics is not None:
        check_harmonics_path(a.write_harmonics)
    if a.write_kinematics is not None:
        check_kinematics_path(a.write_kinematics)
    args.check_rerun(a.rerun, a.out)
    tty = sys.stderr.isatty()
    import math

    def progress(cycle, change):
        if tty:
            what = f"change {change:.3g} deg" if math.isfinite(change) else "filling the first two windows"
            print(f"\r  beat {cycle}: {what}   ", end="", file=sys.stderr, flush=True)

    with held(a.out, THORAX_MARKER):         # from before the flight to the last write
        try:
            result = simulate_thorax(params, physics=a.physics, strips=a.strips, rho=a.rho,
                                     tolerance_deg=a.tolerance, max_cycles=a.max_cycles, progress=progress,
                                     wake_frames=WAKE_FRAMES_PER_BEAT if a.rerun is not None else 0)
        finally:
            if tty:
                print(file=sys.stderr)
        doc = records.dumps(result.record())
        if a.out is not None:
            result.save(a.out)
        wrote = write_harmonics(result, a.write_harmonics) if a.write_harmonics is not None else None
        if a.write_kinematics is not None:
            from mjflap.thorax.steady_state import write_kinematics
            table_path = write_kinematics(result, a.write_kinematics)
            if not a.json:
                print(f"mjflap thorax: wrote the steady beat's kinematics to {table_path}", file=sys.stderr)
        if a.rerun is not None:
            from mjflap.present.recording import record
            record(result, a.rerun, out=a.out)
    if a.json:
        print(doc, end="")
    else:
        print(text.thorax_table(result, wrote))


def design(a):
    from mjflap import records
    from mjflap.paper.design import DesignConfig, design, parse_fix
    from mjflap.present import text
    from mjflap.present.progress import design_progress
    fix = parse_fix(a.fix)
    args.check_rerun(a.rerun, a.out)
    if a.resume and a.out is None:
        raise InputError("--resume needs the --out folder of the search to continue")
    engine = args.engine_from(a)
    config = DesignConfig(budget=a.budget, popsize=a.popsize, seed=a.search_seed, physics=a.physics, beta_deg=a.beta,
                          fix=fix, objective=a.objective, min_fv=a.min_fv, carry_over=a.carry_over,
                          verify_weight=a.verify_weight, elitist=a.elitist, max_cycles=a.max_cycles)
    from mjflap.paper.design.result import MARKER
    with held(a.out, MARKER):     # design holds it too; here to the recording's end
        result = design(config, out=a.out, resume=a.resume, workers=a.workers, engine=engine, notice=notice,
                        lab_config=args.lab_config(a), progress=design_progress())
        if a.rerun is not None:       # after --out: a recording failure never costs the search's files
            from mjflap.present.recording import record
            record(result, a.rerun, out=a.out)
    if a.json:
        print(records.dumps(result.record()), end="")
    else:
        print(text.design_table(result, a.out))


def compare(a):
    from mjflap import records
    from mjflap.paper.compare import COMPARE_MARKER, compare_models
    from mjflap.present import text
    physics = None
    if a.physics is not None:
        physics = args.model_specs(a.physics)
        if not physics:
            raise InputError(f"--physics {a.physics!r} names no model; give a comma-separated list, "
                             "or leave it out for all")
    engine = args.engine_from(a)
    with held(a.out, COMPARE_MARKER):
        result = compare_models(physics, model=a.model, cycles=a.cycles, with_calibration=not a.no_calibration,
                                progress=sweep_progress(), lab_config=args.lab_config(a), engine=engine,
                                notice=notice, out=a.out, resume=a.resume)
        doc = records.dumps(result.record())
        result.save(a.out)
    print(doc if a.json else text.compare_table(result, a.out), end="" if a.json else "\n")


def _replay(a, names):
    from mjflap.paper.experiments import experiment_names
    from mjflap.paper.replay import replay
    from mjflap.present import text
    args.check_rerun(a.rerun, a.out)
    engine = args.engine_from(a)
    from mjflap.paper.replay import MARKER
    with held(a.out, MARKER):     # replay holds it too; here to the recording's end
        summary = replay(names, out=a.out, physics=a.physics, model=a.model, workers=a.workers, resume=a.resume,
                         quick=a.quick, progress=sweep_progress(), lab_config=args.lab_config(a),
                         engine=engine, notice=notice, against=a.against)
        if a.rerun is not None:
            from mjflap.present.recording import record
            record(a.out, a.rerun, out=a.out)
    if a.json:                    # exactly summary.json (replay() adds its wall time to what it returns)
        print(json.dumps({k: v for k, v in summary.items() if k != "wall_s"}, indent=2, allow_nan=False))
    else:
        print(text.replay_text(summary, a.out, experiment_names()))


def replay(a):
    _replay(a, None)


def experiment(a):
    from mjflap.paper.experiments import check_experiment_name
    check_experiment_name(a.name)
    _replay(a, [a.name])


def view(a):
    from mjflap.output.recorder import view
    view(a.file)
    print(f"mjflap view: started the rerun viewer on {a.file}")


def cluster_script(a):
    from mjflap.engine.sweep import EngineConfig
    EngineConfig(kind="dask", jobqueue=a.jobqueue)      # validates the name
    from mjflap.engine.dask import cluster_script
    print(cluster_script(a.jobqueue))


def revolve(a):
    from mjflap import records
    from mjflap.lab.revolve import REVOLVE_MARKER, revolve
    with held(a.out, REVOLVE_MARKER):
        r = revolve(alpha_deg=a.alpha, chords=a.chords, physics=a.physics, re=a.re)
        if a.out is not None:
            r.save(a.out)
    if a.json:
        print(records.dumps(r.record()), end="")
        return
    print(f"mjflap revolve: {r.physics}, alpha = {r.alpha_deg:g} deg, impulsive start, constant revolution "
          f"({r.omega:.4g} rad/s, Re {r.re:g})")
    print(f"  after {r.travel_chords:g} chords of travel at r2:  C_L = {r.CL:.4f}   C_D = {r.CD:.4f}")


def trim(a):
    from mjflap import records
    from mjflap.present import text
    from mjflap.vehicle.coupling import check_added_mass_coupling
    from mjflap.vehicle.result import TRIM_MARKER, TrimResult
    from mjflap.vehicle.rig import FreeFlightRig
    from mjflap.vehicle.stability import stability
    from mjflap.vehicle.trim import trim
    vehicle = args.vehicle_from(a)             # a bad table is refused before the folder is made
    # so are a bad air and a split the vehicle cannot take (building the rig flies nothing)
    rig = FreeFlightRig(vehicle, a.air if a.air is not None else "", split_added_inertia=a.split_added_inertia,
                        coupling=a.coupling)
    check_added_mass_coupling(rig)             # and an air the loop cannot carry (single steps flown)
    with held(a.out, TRIM_MARKER):
        orbit = trim(rig=rig)
        result = TrimResult(orbit=orbit, stability=stability(orbit, rig))
        if a.out is not None:
            result.save(a.out)
    if a.json:
        print(records.dumps(orbit.record), end="")
    else:
        print(text.trim_table(result, a.out))


def hover(a):
    from mjflap import records
    from mjflap.vehicle.hover import HOVER_MARKER, check_hover, hover
    args.check_rerun(a.rerun, a.out)
    vehicle = args.vehicle_from(a)             # a bad table is refused before the folder is made
    chosen = dict(seconds=a.seconds, offset_mm=a.offset, tilt_deg=a.tilt, controller=a.controller, sensors=a.sensors,
                  latency_ms=a.latency, seed=a.seed, split_added_inertia=a.split_added_inertia,
                  coupling=a.coupling, set_point=a.set_point)
    air = a.air if a.air is not None else ""
    check_hover(vehicle, air, **chosen)        # and every other check (flies nothing)
    with held(a.out, HOVER_MARKER):
        r = hover(vehicle, air, **chosen)
        if a.out is not None:
            r.save(a.out)
        if a.rerun is not None:       # after --out: a recording failure never costs the flight's files
            from mjflap.present.recording import record
            record(r, a.rerun, out=a.out)
    if a.json:
        print(records.dumps(r.record), end="")
        return
    h = r.record
    sensed = (f"noisy sensors ({h.latency_ms:g} ms latency, seed {h.seed})" if h.sensors == "noisy"
              else "ideal sensors")
    tracked = f", the servos tracking {h.kinematics['source']}" if h.kinematics is not None else ""
    if h.actuation == "thorax":                 # as mjflap trim's first line says it
        tracked += f", thorax actuation ({h.thorax_design})"
    print(f"mjflap hover: {h.vehicle} in {h.air} air{tracked}, {h.controller}, {sensed}, {h.beats} beats "
          f"({h.seconds:.3f} s) from {h.offset_mm:g} mm and {h.tilt_deg:g} deg off the orbit")
    print(f"  position error: RMS {1e3 * h.position_rms:.3f} mm, largest {1e3 * h.position_max:.3f} mm, at the end "
          f"{1e3 * h.final_position_error:.4f} mm; tilt RMS {h.tilt_rms_deg:.3f} deg")
    if h.coupling == "iterated":
        print(f"  coupling: iterated, {h.sub_iterations_mean:.2f} air evaluations a physics step in the flight "
              f"(at most {h.sub_iterations_max}), {h.unconverged_steps} steps above the tolerance")
    if h.set_point == "wake":
        print("  set point: the orbit's in its own grown wake")
    if h.added_inertia_split:
        print(f"  coupling: {h.added_inertia_split:.4g} kg m^2 of each rotation hinge's added inertia split "
              f"to its side")
    if h.sensors == "noisy" and h.controller != "none":
        print(f"  estimate error: position RMS {1e3 * h.estimate_position_rms:.3f} mm, attitude RMS "
              f"{h.estimate_attitude_rms_deg:.3f} deg")


def trials(a):
    from mjflap import records
    from mjflap.vehicle.trials import TRIALS_MARKER, check_trials, trials
    chosen = dict(count=a.trials, seed=a.seed, seconds=a.seconds, controller=a.controller, sensors=a.sensors,
                  latency_ms=a.latency, workers=a.workers, actuation=a.actuation, thorax=a.thorax)
    air = a.air if a.air is not None else ""
    check_trials(a.kind, a.vehicle, air, **chosen)     # every check before --out is taken
    with held(a.out, TRIALS_MARKER):        # from before the first trial to the last write
        r = trials(a.kind, a.vehicle, air, **chosen)
        if a.out is not None:
            r.save(a.out)
    if a.json:
        print(records.dumps(r.record), end="")
        return
    t = r.record
    sensed = f"noisy sensors ({t.latency_ms:g} ms latency)" if t.sensors == "noisy" else "ideal sensors"
    driven = f", thorax actuation ({t.thorax_design})" if t.actuation == "thorax" else ""
    print(f"mjflap trials: {t.kind} of {t.vehicle} in {t.air} air{driven}, {t.controller}, {sensed}, {t.count} "
          f"trials of {t.seconds:.3f} s (seeds {t.first_seed}..{t.first_seed + t.count - 1})")
    if t.varied:
        print(f"  varied: {t.varied}")
    print(f"  passed {t.passed} of {t.count} ({100 * t.pass_fraction:.0f} %; {t.diverged} diverged): {t.criteria}")
    done = [x for x in t.trials if not x.diverged]
    if done:
        worst = max(done, key=lambda x: x.position_max_judged)
        print(f"  largest judged position error {1e3 * worst.position_max_judged:.2f} mm (seed {worst.seed}); "
              f"largest judged tilt {max(x.tilt_max_judged_deg for x in done):.2f} deg; wall {t.wall_s:.1f} s")


def export_model(a):
    from mjflap.lab.export import export_model
    path = export_model(a.out, planform=a.planform, beta_deg=a.beta)
    print(f"mjflap export-model: wrote {path} (beta {a.beta:g} deg); view it with "
          f"`python -m mujoco.viewer --mjcf {path}`")


def models(a):
    from mjflap.aero import get_model, model_names, model_options, model_origin
    from mjflap.present import text
    described = [{**get_model(n).describe(), "name": n, "origin": model_origin(n),
                  "options": [o.describe() for o in model_options(n)]} for n in model_names()]
    if a.json:
        print(json.dumps(described, indent=2))
        return
    print(text.models_text(described))


def schema(a):
    from mjflap.schemas import json_schema, record_type, schema_names
    if a.name is None:
        for name in schema_names():
            print(f"{name:<15}{record_type(name).TITLE}")
        return
    print(json.dumps(json_schema(a.name), indent=2))


@dataclass(frozen=True)
class Command:
    """One ``mjflap`` command: its name, its group in ``mjflap --help``, one line of help, a
    description, an example, its arguments' builder, what it runs and the flags its refusals name
    (``flags``: {the library's argument: its flag}, ``InputError.spelled``)."""
    name: str
    group: str
    help: str
    description: str
    example: str
    add_arguments: Callable
    run: Callable
    flags: Mapping[str, str] = field(default_factory=dict)


GROUPS = ("fly", "analyse", "paper", "tools")
COMMANDS = (
    Command("run", "fly", "one virtual experiment on the flapper",
            "Fly the wing on its two servos (Eqs. 17-18, or a measured beat with --kinematics), measure it through "
            "the simulated F/T sensor and the lab's processing, and compare it with the analysis model.",
            "mjflap run --theta-f 90 --phi-r 10 --out runs/a", args.add_run_args, run, args.RUN_FLAGS),
    Command("thorax", "fly", "the insect-thorax model to its periodic steady state (Fig. 4)",
            "Drive the wing through the thorax's springs and clamp from its excitation joint; the wing rotates "
            "passively. Reports the steady beat, its Eq. 17-18 fit, the forces and the energy balance.",
            "mjflap thorax --theta-e 40 --out runs/thorax", args.add_thorax_args, thorax),
    Command("revolve", "fly", "the revolving-wing experiment: impulsive start, constant revolution, fixed alpha",
            "The wing started impulsively into a constant revolution at a fixed angle of attack, as in Dickinson's "
            "revolving-wing experiments; C_L and C_D after a travel of some mean chords.",
            "mjflap revolve --alpha 45 --json", args.add_revolve_args, revolve, args.REVOLVE_FLAGS),
    Command("trim", "fly", "the periodic hover orbit of a free-flight vehicle and its stability",
            "Shoot on the one-beat map for the stroke amplitude, stroke offset and start state whose beat returns "
            "the vehicle to where it began; report the orbit, its Floquet multipliers and its cycle-averaged "
            "stability derivatives. With --actuation thorax the unknowns are the thorax drive's excitation "
            "amplitude and bias and the start state, passive rotation included, and its stability is taken in its "
            "own state (the excitation hinges too) with the drive matrix on each wing's amplitude and bias.",
            "mjflap trim --vehicle hummingbird --out runs/trim", args.add_trim_command_args, trim,
            args.FREE_FLIGHT_FLAGS),
    Command("hover", "fly", "a free-flight vehicle kicked off its hover orbit and held by a per-beat controller",
            "Trim the vehicle, move its start off the orbit (--offset along x, --tilt in roll and pitch) and fly "
            "it for --seconds with the stroke amplitude, offset, differential amplitude and differential rotation "
            "phase (the left wing's flips earlier than the right's, or later) set once per beat by a "
            "discrete LQR on the orbit's linear beat map (or the same LQR with a limited position and velocity "
            "demand), a cascaded PID, or open loop, reading the exact state "
            "or the estimate from noisy, late sensors (--sensors noisy); report the position and tilt errors. "
            "With --actuation thorax the LQR sets the thorax drive's excitation amplitude and bias per wing.",
            "mjflap hover --vehicle hummingbird --seconds 2 --out runs/hover", args.add_hover_args, hover,
            args.FREE_FLIGHT_FLAGS),
    Command("trials", "fly", "robustness or recovery trials of a hover controller over many seeds",
            "Fly many seeded hovers of a vehicle whose mass, centre of mass and wings differ from its model "
            "(robustness) or that starts tilted, turning and moving (recovery), the controller reading noisy, "
            "late sensors; count the flights that stay within the bounds. With --actuation thorax the vehicle is "
            "driven through the paper's thorax and flown by the LQR on its drive (or open loop).",
            "mjflap trials robustness --vehicle paper-scale --trials 100 --workers 2 --out runs/robust",
            args.add_trials_args, trials, args.FREE_FLIGHT_FLAGS),
    Command("evaluate", "analyse", "the analysis model on an encoder log",
            "Read a recorded motion (an encoder log or a kinematics table) and evaluate the analysis model on it: "
            "its cycle-averaged forces and power.",
            "mjflap evaluate encoder.csv --model paper --out runs/eval", args.add_evaluate_args, evaluate),
    Command("compare", "analyse", "every physics model flown, analysed with one model (and calibrated)",
            "Fly the nominal point and Exp. 3's sweep in each physics model and measure each against one "
            "analysis model; optionally identify each one's quasi-steady coefficients (Sec. III.C).",
            "mjflap compare --physics paper,vortex-lattice --out results/compare", args.add_compare_args, compare,
            args.COMPARE_FLAGS),
    Command("replay", "paper", "every experiment of the paper on the virtual flapper, with the report",
            "Fly every experiment of the paper (experiments/*.json), tabulate them, draw the figures and judge "
            "each of the paper's claims; --resume continues an interrupted replay.",
            "mjflap replay --quick --out results/quick", lambda p: args.add_replay_args(p, "results"), replay,
            args.WORKERS_FLAGS),
    Command("experiment", "paper", "one experiment alone: the paper's or a sweep file of your own",
            "Run one experiment of the paper into --out (the others there keep their verdicts), or a sweep file "
            "of your own whose points may name measured kinematics tables.",
            "mjflap experiment exp2 --quick --out results", args.add_experiment_args, experiment,
            args.WORKERS_FLAGS),
    Command("design", "paper", "CMA-ES search of the thorax's parameters for the best passive hover",
            "Search the thorax's springs, clamp and excitation (CMA-ES on the sweep engine) for the passive beat "
            "that hovers best, then check the design's kinematics on the flapper.",
            "mjflap design --budget 40 --out runs/design", args.add_design_args, design),
    Command("models", "tools", "list the aerodynamic models, their sources, options and coefficients",
            "Every aero model mjflap finds (built in, registered, or from installed packages), with its source, "
            "options and coefficients.", "mjflap models --json", args.add_models_args, models),
    Command("export-model", "tools", "write the complete compiled flapper (membrane geoms included) as MJCF",
            "The flapper as MuJoCo compiles it for a run, one MJCF file to open in MuJoCo's viewer.",
            "mjflap export-model flapper.xml --beta 30", args.add_export_model_args, export_model),
    Command("view", "tools", "open a .rrd recording in the rerun viewer (needs a display)",
            "Start the rerun viewer on a recording made with --rerun.", "mjflap view runs/a.rrd",
            args.add_view_args, view),
    Command("cluster-script", "tools", "print the batch script a --jobqueue sweep would submit (submits nothing)",
            "The batch script dask-jobqueue would submit for --engine dask --jobqueue SYSTEM, from Dask's "
            "configuration files.", "mjflap cluster-script --jobqueue slurm", args.add_cluster_script_args,
            cluster_script),
    Command("schema", "tools", "the JSON Schema of an output file (run, thorax, summary, point, ...)",
            "The published JSON Schema of an output file, generated from its record; without a name, the list.",
            "mjflap schema run", args.add_schema_args, schema),
)
