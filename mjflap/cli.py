"""The ``mjflap`` command line.

Bad input prints one line on stderr naming the value and its allowed range, and exits with
code 2; a diverging simulation prints one line and exits with code 1.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys

from mjflap import records
from mjflap.errors import InputError, SimulationError, UnavailableError, one_line


def _num(v) -> float:
    """A metric for the tables: JSON's null (an undefined ratio) prints as nan."""
    return float("nan") if v is None else v


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every cleanup (worker pools, clusters) runs."""


def _on_sigterm(signum, frame):
    raise _Terminated()


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError(message)


def _finite(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def _integer(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def _add_run_args(p):
    from mjflap.geometry.kinematics import KinematicParams
    from mjflap.lab.runner import RunConfig
    # The field defaults, not KinematicParams(): that would read the flap-harmonics file, which
    # `mjflap thorax --write-harmonics` must be able to (re)create without it.
    k = argparse.Namespace(**{f.name: f.default for f in dataclasses.fields(KinematicParams)})
    c = RunConfig()
    p.add_argument("--theta-f", type=_finite, default=k.theta_f_deg,
                   help="stroke amplitude Theta_f, deg, (0, 90] (default %(default)s)")
    p.add_argument("--alpha", type=_finite, default=None, help="alpha* = alpha_u = alpha_d, deg, (0, 90) (default 35)")
    p.add_argument("--alpha-d", type=_finite, default=None, help="downstroke angle of attack, deg (overrides --alpha)")
    p.add_argument("--alpha-u", type=_finite, default=None, help="upstroke angle of attack, deg (overrides --alpha)")
    p.add_argument("--phi-r", type=_finite, default=k.phi_r_deg,
                   help="rotation phase phi_r, deg, [-30, 30] (default %(default)s)")
    p.add_argument("--delta-t", type=_finite, default=k.delta_t,
                   help="flip-duration parameter delta_T of Eq. 18, > 0 (default %(default)s)")
    p.add_argument("--beta", type=_finite, default=k.beta_deg,
                   help="stroke-plane inclination, deg, [0, 90] (default %(default)s)")
    p.add_argument("--re", type=_finite, default=None,
                   help=f"Reynolds number (Eq. 20), sets f (default {c.re:g}; with --kinematics, from the table's "
                        "Theta_f, instead of --frequency)")
    p.add_argument("--kinematics", default=None, metavar="FILE.csv",
                   help="fly one measured beat instead of Eqs. 17-18: columns t (s), theta_f, theta_r (rad), optional "
                        "dtheta_f, dtheta_r (rad/s); last row the same instant as the first")
    p.add_argument("--frequency", type=_finite, default=None, metavar="HZ",
                   help="with --kinematics: fly the beat at this frequency (default: 1 / its period)")
    p.add_argument("--harmonics", type=_integer, default=None,
                   help="with --kinematics: Fourier harmonics fitted to the table (default 24)")
    p.add_argument("--cycles", type=_integer, default=c.cycles, help="measured beats (default %(default)s)")
    p.add_argument("--settle-cycles", type=_integer, default=c.settle_cycles,
                   help="discarded beats first (default %(default)s)")
    p.add_argument("--strips", type=_integer, default=c.strips, help="blade elements (default %(default)s)")
    p.add_argument("--seed", type=_integer, default=c.seed, help="sensor-noise seed (default %(default)s)")
    p.add_argument("--rho", type=_finite, default=c.rho, help="air density, kg/m^3 (default %(default)s)")
    p.add_argument("--max-memory", type=_finite, default=None, metavar="GB",
                   help="refuse a run estimated to need more memory (default: half the least of the machine's "
                        "memory, its cgroup limit and ulimit -v)")
    p.add_argument("--physics", default=c.physics,
                   help="aero model acting in the rig (`mjflap models`; default %(default)s)")
    p.add_argument("--model", default=c.model,
                   help="aero model the measurements are compared with (default %(default)s)")
    p.add_argument("--planform", default=c.planform, help="planform table r,c (m) (default models/flapper/wing.csv)")
    _add_lab_args(p)
    p.add_argument("--out", default=None, help="folder for run.json, encoder.csv, cycle.csv")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the run")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def _add_lab_args(p):
    """The lab's belief and sensor realism (mjflap/lab/belief.py, tare.py, imperfections.py)."""
    p.add_argument("--lab", default=None, metavar="FILE",
                   help="lab file: the lab's CAD estimate of the wing (default models/flapper/lab.json)")
    p.add_argument("--tare", action=argparse.BooleanOptionalAction, default=True,
                   help="identify mass and COM from the sensor at rest before flying (default on)")
    p.add_argument("--lab-truth", action="store_true",
                   help="the ideal lab: the simulator's own mass properties, no F/T offset or drift (noise stays)")
    p.add_argument("--no-ft-bias", action="store_true", help="no F/T offset and drift")
    p.add_argument("--no-ft-noise", action="store_true", help="no F/T white noise and quantisation")


def _lab_config(a) -> dict:
    """RunConfig keywords of the lab flags; InputError for a missing lab file."""
    from mjflap.lab.belief import DEFAULT_LAB, load_lab
    lab = DEFAULT_LAB if a.lab is None else a.lab
    if a.lab_truth and a.lab is not None:
        raise InputError(f"--lab {a.lab!r} and --lab-truth exclude each other: --lab-truth uses the simulator's own "
                         "mass properties, not a lab file")
    if not a.lab_truth:
        load_lab(lab)
    return {"lab": lab, "tare": bool(a.tare), "lab_truth": bool(a.lab_truth),
            "ft_bias": not (a.no_ft_bias or a.lab_truth), "ft_noise": not a.no_ft_noise}


def _check_rerun(path):
    """Validate --rerun before any work."""
    if path is not None:
        from mjflap.output.recorder import check_rrd_path
        check_rrd_path(path)


def _params_from(a):
    from mjflap.geometry.kinematics import KinematicParams
    alpha = 35.0 if a.alpha is None else a.alpha
    return KinematicParams(theta_f_deg=a.theta_f, alpha_d_deg=alpha if a.alpha_d is None else a.alpha_d,
                           alpha_u_deg=alpha if a.alpha_u is None else a.alpha_u, phi_r_deg=a.phi_r,
                           delta_t=a.delta_t, beta_deg=a.beta)


_PARAMETER_FLAGS = ("theta_f", "alpha", "alpha_d", "alpha_u", "phi_r", "delta_t")


def _kinematics_from(a):
    """The --kinematics table, or None; InputError for flags that cannot go with it (or without it)."""
    if a.kinematics is None:
        for flag in ("frequency", "harmonics"):
            if getattr(a, flag) is not None:
                raise InputError(f"--{flag} applies to --kinematics only")
        return None
    defaults = {f: None for f in ("alpha", "alpha_d", "alpha_u")}
    import dataclasses

    from mjflap.geometry.kinematics import KinematicParams
    k = {f.name: f.default for f in dataclasses.fields(KinematicParams)}
    defaults.update(theta_f=k["theta_f_deg"], phi_r=k["phi_r_deg"], delta_t=k["delta_t"])
    given = [f for f in _PARAMETER_FLAGS if getattr(a, f) != defaults[f]]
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


def _cmd_run(a):
    from mjflap.lab.rig import WAKE_FRAMES_PER_BEAT
    from mjflap.lab.runner import RUN_MARKER, RunConfig, run_flapper
    from mjflap.lab.sensor import MEASURABLE_DELTA_T_MAX
    from mjflap.output.atomic import check_out_dir
    table = _kinematics_from(a)
    params = None if table is not None else _params_from(a)
    if params is not None and params.delta_t > MEASURABLE_DELTA_T_MAX:
        _notice(f"delta_T = {params.delta_t:g} is beyond the sharpest flip the lab's measurement is validated for "
                f"({MEASURABLE_DELTA_T_MAX:g}, the paper's fastest): the measured forces may be off by several % "
                "(README: Measurement chain)")
    config = RunConfig(re=RunConfig.re if a.re is None else a.re, cycles=a.cycles, settle_cycles=a.settle_cycles,
                       strips=a.strips, seed=a.seed,
                       rho=a.rho, physics=a.physics, model=a.model, planform=a.planform, max_memory_gb=a.max_memory,
                       **_lab_config(a))
    if a.out is not None:
        check_out_dir(a.out, RUN_MARKER)
    _check_rerun(a.rerun)
    result = run_flapper(params, config=config, kinematics=table,
                         wake_frames=WAKE_FRAMES_PER_BEAT if a.rerun is not None else 0)
    text = records.dumps(result.record())
    if a.out is not None:
        result.save(a.out)
    if a.rerun is not None:       # after --out: a recording failure never costs the run's files
        result.save_recording(a.rerun)
    if a.json:
        print(text, end="")
    else:
        print(_run_table(result))


def _run_table(r) -> str:
    from mjflap.aero import model_label
    p = r.params
    if r.kinematics is not None:
        k = r.kinematics.describe()
        head = (f"mjflap run: kinematics {k['source']} ({k['rows']} rows, {k['harmonics']} harmonics, fit RMS "
                f"{k['fit_rms_deg']['theta_f']:.2g} / {k['fit_rms_deg']['theta_r']:.2g} deg), Theta_f "
                f"{p.theta_f_deg:.4g} deg, beta {p.beta_deg:g} deg")
    else:
        head = (f"mjflap run: Theta_f {p.theta_f_deg:g} deg, alpha_d {p.alpha_d_deg:g} deg, alpha_u {p.alpha_u_deg:g} "
                f"deg, phi_r {p.phi_r_deg:g} deg, delta_T {p.delta_t:g}, beta {p.beta_deg:g} deg")
    lines = [head,
             f"  physics {model_label(r.config.physics)}, model {model_label(r.config.model)}, "
             f"{r.config.cycles} measured beats, seed {r.config.seed}",
             *_lab_lines(r),
             f"  f = {r.f:.4f} Hz   Re = {r.Re:.0f}   K = {r.K:.4f}   DAQ {r.sample_rate:.0f} Hz, "
             f"physics x{r.substeps}",
             f"  tracking RMS: flap {r.tracking_rms_deg['flap']:.4f} deg, rotation {r.tracking_rms_deg['rot']:.4f} deg",
             "",
             f"  {'metric':<12}{'unit':<6}{'measured':>14}{'model':>14}{'diff %':>9}"]
    m, q = records.to_json(r.measured), records.to_json(r.model)
    # A relative difference means nothing where the model value is ~0 on its own scale (e.g.
    # F_h of a symmetric stroke): those rows print n/a.
    scale = {"N": abs(_num(q["D"])), "W": abs(_num(q["P_total"])), "-": 1.0}
    from mjflap.lab.analysis import TABLE_METRICS
    for k, u in ((m.name, m.unit) for m in TABLE_METRICS):
        mk, qk = _num(m[k]), _num(q[k])
        if abs(qk) > 1e-3 * scale[u] and abs(qk) > 0:
            diff = f"{100 * (mk / qk - 1):>9.2f}"
        else:
            diff = f"{'n/a':>9}"
        lines.append(f"  {k:<12}{u:<6}{mk:>14.6g}{qk:>14.6g}{diff}")
    lines.append(f"  wall time {r.wall_s:.2f} s")
    return "\n".join(lines)


def _lab_lines(r) -> list:
    if r.lab is None:
        return []
    d = r.lab.record()
    t = d.tare
    src = "the simulator's own values (--lab-truth)" if d.source == "truth" else d.source
    out = [f"  lab: mass properties from {src}"]
    if t is not None and t.identified:
        out.append(f"  tare: mass {1e3 * t.mass_kg:.4f} g ({100 * t.mass_error:+.3f} % vs truth), COM off by "
                   f"{1e3 * t.com_error_norm_m:.3f} mm; inertia about B (CAD) diagonal error "
                   + ", ".join(f"{100 * e:+.1f} %" for e in d.inertia_error))
    elif t is not None:
        out.append("  tare: F/T offset only (mass and COM kept)")
    ph, forcing = r.rotation_phase["measured_deg"], r.rotation_phase["forcing_deg"]
    out.append("  phi_r: " + ("" if forcing is None else f"forcing {forcing:g} deg, ") + "measured at the reversals "
               + ("n/a" if ph is None else f"{ph:.2f} deg"))
    return out


def _cmd_evaluate(a):
    from mjflap.lab.encoder_log import evaluate
    ev = evaluate(a.file, beta_deg=a.beta, rho=a.rho, model=a.model,
                      strips=a.strips, planform=a.planform)
    if a.json:
        print(records.dumps(ev.record()), end="")
        return
    obj = records.to_json(ev.metrics)
    print(f"mjflap evaluate {a.file}: model {ev.model}, {ev.cycles} beats")
    print(f"  f = {ev.f:.4f} Hz   Theta_f = {math.degrees(ev.theta_f):.3f} deg   Re = {ev.Re:.0f}   K = {ev.K:.4f}")
    from mjflap.lab.analysis import TABLE_METRICS
    for k, u in ((m.name, m.unit) for m in TABLE_METRICS):
        print(f"  {k:<12}{u:<4}{_num(obj[k]):>14.6g}")


THORAX_FLAGS = (("jx", "--jx"), ("jy", "--jy"), ("jz", "--jz"), ("jyz", "--jyz"), ("kf1", "--kf1"),
                ("kf2", "--kf2"), ("kr1", "--kr1"), ("kr2", "--kr2"), ("kr3", "--kr3"), ("mu_r", "--mu-r"),
                ("theta_e_deg", "--theta-e"), ("omega_e", "--omega-e"), ("theta_r_star_deg", "--theta-r-star"),
                ("beta_deg", "--beta"), ("span", "--span"), ("clamp_timeconst", "--clamp-timeconst"),
                ("steps_per_cycle", "--steps-per-cycle"))
"""ThoraxParams field -> flag of ``mjflap thorax``."""


def _add_thorax_args(p):
    from mjflap.thorax.params import PARAMETER_UNITS, ThoraxParams
    from mjflap.thorax.steady_state import (
        MAX_CYCLES,
        STATEFUL_TOLERANCE_DEG,
        STATEFUL_WINDOW_BEATS,
        STEADY_TOLERANCE_DEG,
    )
    d = ThoraxParams()
    for name, flag in THORAX_FLAGS:
        unit = PARAMETER_UNITS[name]
        p.add_argument(flag, dest=name, type=_integer if name == "steps_per_cycle" else _finite, default=None,
                       help=f"{name}{', ' + unit if unit else ''} (default {getattr(d, name):g})")
    p.add_argument("--params", default=None, help="JSON file of parameters (flags override it)")
    p.add_argument("--physics", default="paper", help="aero model acting on the wing, or 'none' (default %(default)s)")
    p.add_argument("--strips", type=_integer, default=40, help="blade elements (default %(default)s)")
    p.add_argument("--rho", type=_finite, default=1.2, help="air density, kg/m^3 (default %(default)s)")
    p.add_argument("--tolerance", type=_finite, default=None,
                   help=f"steady once beats differ by less than this, deg (default {STEADY_TOLERANCE_DEG:g}; "
                        f"in a stateful air such as vortex-lattice, {STATEFUL_TOLERANCE_DEG:g} on the RMS drift "
                        f"between {STATEFUL_WINDOW_BEATS}-beat phase averages, plus twice what their jitter gives)")
    p.add_argument("--max-cycles", type=_integer, default=MAX_CYCLES,
                   help="beats before giving up (default %(default)s)")
    p.add_argument("--write-harmonics", default=None, metavar="FILE",
                   help="also write the fitted flap shape as a flap-harmonics file (`make harmonics` writes the "
                        "checkout's models/flapper/flap_harmonics.json)")
    p.add_argument("--write-kinematics", default=None, metavar="FILE.csv",
                   help="also write the steady beat as a kinematics table, for `mjflap run --kinematics FILE.csv`")
    p.add_argument("--out", default=None, help="folder for thorax.json and steady.csv")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the steady beat")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def _cmd_thorax(a):
    from mjflap.lab.rig import WAKE_FRAMES_PER_BEAT
    from mjflap.output.atomic import check_out_dir
    from mjflap.thorax.params import ThoraxParams, load_thorax_params
    from mjflap.thorax.steady_state import (
        THORAX_MARKER,
        check_harmonics_path,
        check_kinematics_path,
        simulate_thorax,
        write_harmonics,
    )
    params = load_thorax_params(a.params) if a.params else ThoraxParams()
    changes = {name: getattr(a, name) for name, _ in THORAX_FLAGS if getattr(a, name) is not None}
    if changes:
        params = params.with_(**changes)
    if a.out is not None:
        check_out_dir(a.out, THORAX_MARKER)
    if a.write_harmonics is not None:
        check_harmonics_path(a.write_harmonics)
    if a.write_kinematics is not None:
        check_kinematics_path(a.write_kinematics)
    _check_rerun(a.rerun)
    tty = sys.stderr.isatty()

    def progress(cycle, change):
        if tty:
            what = f"change {change:.3g} deg" if math.isfinite(change) else "filling the first two windows"
            print(f"\r  beat {cycle}: {what}   ", end="", file=sys.stderr, flush=True)

    try:
        result = simulate_thorax(params, physics=a.physics, strips=a.strips, rho=a.rho, tolerance_deg=a.tolerance,
                                 max_cycles=a.max_cycles, progress=progress,
                                 wake_frames=WAKE_FRAMES_PER_BEAT if a.rerun is not None else 0)
    finally:
        if tty:
            print(file=sys.stderr)
    text = records.dumps(result.record())
    if a.out is not None:
        result.save(a.out)
    wrote = write_harmonics(result, a.write_harmonics) if a.write_harmonics is not None else None
    if a.write_kinematics is not None:
        from mjflap.thorax.steady_state import write_kinematics
        table_path = write_kinematics(result, a.write_kinematics)
        if not a.json:
            print(f"mjflap thorax: wrote the steady beat's kinematics to {table_path}", file=sys.stderr)
    if a.rerun is not None:
        result.save_recording(a.rerun)
    if a.json:
        print(text, end="")
    else:
        print(_thorax_table(result, wrote))


def _thorax_table(r, wrote) -> str:
    p, h, rot, e = r.params, r.harmonics, r.rotation, r.energy
    lines = [f"mjflap thorax: Theta_e {p.theta_e_deg:g} deg, omega_e {p.omega_e:g} rad/s, "
             f"theta_r* {p.theta_r_star_deg:g} deg, "
             f"physics {r.physics}",
             (f"  steady after {r.cycles} beats (change {r.change_deg:.2g} deg < {r.tolerance_deg:g} deg)"
              if r.averaged_beats == 1 else
              f"  statistically steady after {r.cycles} beats: the phase average of the last {r.averaged_beats} "
              f"beats drifted {r.change_deg:.2g} deg RMS from the {r.averaged_beats} before, within "
              f"{r.bound_deg:.2g} deg (tolerance {r.tolerance_deg:g} deg + twice what the jitter gives); "
              f"the beats jitter {r.jitter_deg:.2g} deg RMS (the wake never repeats)"),
             f"  f = {r.f:.4f} Hz   Re = {r.Re:.0f}   K = {r.K:.4f}   wing span {r.strips.length:g} m",
             f"  Theta_f (c_1)   {r.theta_f_deg:9.3f} deg    peak {r.stroke_peak_deg:.3f} deg",
             f"  c_2/c_1, c_3/c_1 {h.c[1] / h.c[0]:9.4f} {h.c[2] / h.c[0]:9.4f}    "
             f"fit residual {math.degrees(h.residual_rms):.3f} deg RMS"]
    if rot is None:
        lines.append("  rotation: no flip")
    else:
        lines += [f"  plateaus        theta_r^d {rot.theta_r_down_deg:8.3f} deg   "
                  f"theta_r^u {rot.theta_r_up_deg:8.3f} deg"
                  f"   (flat to {rot.flatness_deg:.2f} deg)",
                  f"  alpha_d, alpha_u {rot.alpha_d_deg:8.3f} {rot.alpha_u_deg:8.3f} deg",
                  f"  flip Delta_T    {rot.flip_duration:9.4f} T      phi_r {rot.phi_r_deg:8.3f} deg (Eq. 18 fit)",
                  f"  flip at reversal {_num(r.flip_phase_deg):+8.3f} deg before the actual stroke reversals"]
    if r.metrics is not None:
        m = r.metrics
        lines.append(f"  C_L {m.CL:.4f}   C_D {m.CD:.4f}   L/D {_num(records.to_json(m)['L_over_D']):.4f}   "
                     f"P_aero {m.P_total:.5g} W (rot {m.P_rot:.4g}, flap {m.P_flap:.4g})")
    lines.append(f"  energy: drive {e.drive:.5g} W = aero {e.aero:.5g} + damping {e.damping:.4g} "
                 f"+ clamp {e.clamp:.4g} W"
                 f"   mismatch {100 * e.mismatch:+.3f} %")
    if wrote:
        lines.append(f"  wrote the fitted flap shape to {wrote}")
    lines.append(f"  wall time {r.wall_s:.2f} s")
    return "\n".join(lines)


def _add_design_args(p):
    from mjflap.paper.design import BASELINE, OBJECTIVES, SEARCH_SPACE, DesignConfig
    d = DesignConfig    # its class attributes are the search's defaults
    p.add_argument("--budget", type=_integer, default=d.budget,
                   help="evaluations (whole generations; default %(default)s)")
    p.add_argument("--popsize", type=_integer, default=d.popsize,
                   help="candidates per generation (default cma's 4 + 3 ln n)")
    p.add_argument("--seed", type=_integer, default=d.seed, help="CMA-ES seed, >= 1 (default %(default)s)")
    _add_engine_args(p)    # --workers, --engine, --scheduler, --jobqueue, --jobs: where the evaluations run
    p.add_argument("--physics", default=d.physics, help="aero model acting on the wing (default %(default)s)")
    p.add_argument("--beta", type=_finite, default=d.beta_deg,
                   help="stroke-plane inclination, deg (default %(default)g)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help=f"hold a parameter fixed (repeatable; one of {', '.join(SEARCH_SPACE)})")
    p.add_argument("--objective", choices=OBJECTIVES, default=d.objective,
                   help="cost (Eq. 22, w2/w1 = 3000), fv-over-d, power-per-lift (default %(default)s)")
    p.add_argument("--min-fv", type=_min_fv, default=d.min_fv,
                   help=f"lower bound on mean F_v: N, '{BASELINE}' (the Fig. 4 baseline's F_v; default) or 'none'")
    p.add_argument("--carry-over", type=_tolerance, default=d.carry_over, metavar="TOL",
                   help="best = the best design whose fitted Eq. 17-18 kinematics keep F_v/D within TOL "
                        "(default %(default)s; 'none': the best of all)")
    p.add_argument("--verify-weight", type=_tolerance, default=d.verify_weight, metavar="W",
                   help="steer the search towards verifiable designs: CMA-ES is told the objective plus W x the "
                        "baseline's |objective| x the carry-over error beyond TOL (default %(default)s; 'none' or 0: "
                        "a selection rule only)")
    p.add_argument("--elitist", action=argparse.BooleanOptionalAction, default=d.elitist,
                   help="cma's CMA_elitist: the best candidate so far joins every generation (default: on)")
    p.add_argument("--max-cycles", type=_integer, default=d.max_cycles,
                   help="beats a candidate may take to settle (default %(default)s)")
    p.add_argument("--out", default=None, help="folder for design.json, history.csv, design.png and the evaluations")
    p.add_argument("--resume", action="store_true", help="continue the search stored in --out")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save the search on a 'generation' timeline")
    _add_lab_args(p)   # the lab of the flapper check
    p.add_argument("--json", action="store_true", help="print design.json")


def _tolerance(text):
    return None if text == "none" else _finite(text)


def _min_fv(text):
    from mjflap.paper.design import BASELINE
    if text in (BASELINE, "none"):
        return None if text == "none" else text
    return _finite(text)


def _cmd_design(a):
    from mjflap.paper.design import DesignConfig, design, parse_fix, stderr_progress
    fix = parse_fix(a.fix)
    _check_rerun(a.rerun)
    if a.resume and a.out is None:
        raise InputError("--resume needs the --out folder of the search to continue")
    engine = _engine_from(a)
    config = DesignConfig(budget=a.budget, popsize=a.popsize, seed=a.seed, physics=a.physics, beta_deg=a.beta,
                          fix=fix, objective=a.objective, min_fv=a.min_fv, carry_over=a.carry_over,
                          verify_weight=a.verify_weight, elitist=a.elitist, max_cycles=a.max_cycles)
    result = design(config, out=a.out, resume=a.resume, workers=a.workers, engine=engine, notice=_notice,
                    lab_config=_lab_config(a), progress=stderr_progress())
    if a.rerun is not None:       # after --out: a recording failure never costs the search's files
        result.save_recording(a.rerun)
    if a.json:
        print(records.dumps(result.record()), end="")
    else:
        print(_design_table(result, a.out))


def _design_table(r, out) -> str:
    c = r.config
    lines = [f"mjflap design: {len(r.evaluations)} evaluations ({r.infeasible} infeasible), "
             f"{r.generations} generations, "
             f"objective {c['objective']}, physics {c['physics']}, beta {c['beta_deg']:g} deg"
             + (f", converged ({', '.join(r.stop)})" if r.converged else "")]
    if r.best is None:
        lines.append("  no feasible design found" if r.best_unverified is None else
                     f"  no verifiable design found (carry-over tolerance {c['carry_over']:g})")
    else:
        b, o = r.best, r.baseline
        base = "Fig. 4" if not c["fixed"] else "baseline"
        lines.append(f"  {'parameter':<18}{'design':>12}{base:>12}"
                     + ("   (baseline: Fig. 4 with the --fix values)" if c["fixed"] else ""))
        for k in c["searched"] + sorted(c["fixed"]):
            lines.append(f"  {k:<18}{b['params'][k]:>12.4g}{o['params'][k]:>12.4g}"
                         + ("  (fixed)" if k in c["fixed"] else ""))
        lines.append(f"  {'metric':<18}{'design':>12}{base:>12}")
        for k in ("Fv", "D", "Fv_over_D", "P_total", "Theta_f_deg", "alpha_d_deg", "alpha_u_deg", "phi_r_deg",
                  "flip_duration_T"):
            bv, ov = b["metrics"][k], o["metrics"][k]
            lines.append(f"  {k:<18}{_num(bv):>12.4f}{_num(ov):>12.4f}")
        imp = r.improvement()
        if imp is not None:
            lines.append(f"  F_v/D {100 * imp['Fv_over_D']:+.1f} % and F_v {100 * imp['Fv']:+.1f} % against {base}")
        if r.exp4_optimum is not None:
            e = r.exp4_optimum
            lines.append(f"  Exp. 4 optimum (analysis model, same beta): F_v/D {e['Fv_over_D']:.4f}; the design "
                         f"reaches {100 * b['metrics']['Fv_over_D'] / e['Fv_over_D']:.1f} % of it")
            lines.append(f"  what limits it: {r.gap_to_exp4()['limit']}")
        if r.flapper_check is not None:
            f = r.flapper_check
            lines.append(f"  flapper check (fitted Eq. 17-18 kinematics on the flapper): F_v/D measured "
                         f"{f['measured']['Fv_over_D']:.4f}, model {f['model']['Fv_over_D']:.4f}, thorax "
                         f"{f['thorax_Fv_over_D']:.4f} ({100 * f['error']:+.2f} %)")
    u = r.best_unverified
    if u is not None:
        line = (f"  best of all (fitted kinematics change F_v/D by {100 * _num(u['carry_over_error']):+.1f} %, not "
                f"verifiable): F_v/D {u['metrics']['Fv_over_D']:.4f}, F_v {u['metrics']['Fv']:.4f} N")
        if u.get("flapper_check"):
            line += f", flapper check {100 * u['flapper_check']['error']:+.2f} %"
        lines.append(line)
    lines.append(f"  wall time {r.wall_s:.1f} s" + (f"; wrote {out}" if out else ""))
    return "\n".join(lines)


def _cmd_compare(a):
    from mjflap.output.atomic import check_out_dir
    from mjflap.paper.compare import COMPARE_MARKER, compare_models
    physics = None
    if a.physics is not None:
        physics = [n.strip() for n in a.physics.split(",") if n.strip()]
        if not physics:
            raise InputError(f"--physics {a.physics!r} names no model; give a comma-separated list, "
                             "or leave it out for all")
    engine = _engine_from(a)
    check_out_dir(a.out, COMPARE_MARKER)
    result = compare_models(physics, model=a.model, cycles=a.cycles, with_calibration=not a.no_calibration,
                            progress=_sweep_progress(), lab_config=_lab_config(a), engine=engine, notice=_notice,
                            out=a.out, resume=a.resume)
    text = records.dumps(result.record())
    result.save(a.out)
    if a.json:
        print(text, end="")
        return
    print(f"mjflap compare: analysis model {result.model}, {result.cycles} beats per flight, Re {result.re:.0f}; "
          f"wrote {a.out}")
    print(f"  {'physics':<16}{'nominal C_L':>12}{'model':>9}{'err %':>8}{'L/D':>8}{'model':>8}{'err %':>8}"
          f"{'Exp.3 max|err| C_L %':>22}{'L/D %':>8}")
    for name in result.physics:
        nom = next(p for p in result.points if p.physics == name and p.case == "nominal")
        sweep = [p for p in result.points if p.physics == name and p.case == "exp3"]
        e_cl = 100 * max(abs(p.error("CL")) for p in sweep)
        e_ld = 100 * max(abs(p.error("L_over_D")) for p in sweep)
        print(f"  {name:<16}{nom.measured['CL']:>12.4f}{nom.model['CL']:>9.4f}{100 * nom.error('CL'):>8.2f}"
              f"{nom.measured['L_over_D']:>8.3f}{nom.model['L_over_D']:>8.3f}{100 * nom.error('L_over_D'):>8.2f}"
              f"{e_cl:>22.2f}{e_ld:>8.2f}")
    if result.calibrations:
        print(f"  calibration (Sec. III.C) per physics model: {'dC1/dalpha':>11}{'C2':>8}{'C_my':>8}")
        for c in result.calibrations:
            print(f"    {c.physics:<41}{c.dC1_dalpha:>11.4f}{c.C2:>8.4f}{c.C_my:>8.4f}")
    print(f"  wall time {result.wall_s:.1f} s")


def _add_engine_args(p):
    p.add_argument("--workers", type=_integer, default=None,
                   help="parallel flights: local processes, or the Dask LocalCluster's (default: all local cores)")
    p.add_argument("--engine", default="local",
                   help="where flights run: local (a process pool) or dask (default %(default)s)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --engine dask: a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--jobqueue", default=None,
                   help="with --engine dask: a dask-jobqueue cluster: slurm, pbs, sge or lsf")
    p.add_argument("--jobs", type=_integer, default=None, help="with --jobqueue: batch jobs to request (default 1)")


def _engine_from(a):
    from mjflap.engine.sweep import EngineConfig, check_engine
    return check_engine(EngineConfig(kind=a.engine, workers=a.workers, scheduler=a.scheduler, jobqueue=a.jobqueue,
                                     jobs=a.jobs))


def _notice(text):
    print(f"mjflap: {text}", file=sys.stderr, flush=True)


def _add_replay_args(p, default_out):
    p.add_argument("--out", default=default_out, help="output folder (default %(default)s)")
    _add_engine_args(p)
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run in --out; finished points are kept")
    p.add_argument("--quick", action="store_true", help="coarse grids and few beats (the regression-test mode)")
    p.add_argument("--physics", default="paper", help="aero model acting in the rig (default %(default)s)")
    p.add_argument("--model", default="paper", help="analysis model (default %(default)s)")
    p.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also save a rerun recording of the sweeps")
    p.add_argument("--against", default=None, metavar="DIR",
                   help="the --out folder of another finished replay: mark, claim by claim, where the verdicts differ")
    _add_lab_args(p)
    p.add_argument("--json", action="store_true", help="print summary.json")


def _run_replay(a, names):
    from mjflap.paper.replay import replay
    _check_rerun(a.rerun)
    engine = _engine_from(a)
    summary = replay(names, out=a.out, physics=a.physics, model=a.model, workers=a.workers, resume=a.resume,
                     quick=a.quick, progress=_sweep_progress(), rerun=a.rerun, lab_config=_lab_config(a),
                     engine=engine, notice=_notice, against=a.against)
    if a.json:                    # exactly summary.json (replay() adds its wall time to what it returns)
        print(json.dumps({k: v for k, v in summary.items() if k != "wall_s"}, indent=2, allow_nan=False))
        return
    counts = {}
    for c in summary["claims"]:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    print(f"mjflap replay: {', '.join(summary['experiments'])} -> {a.out} (physics {a.physics}, model {a.model}"
          f"{', quick' if a.quick else ''})")
    for c in summary["claims"]:
        print(f"  {c['verdict']:<15} {c['id']}")
    if counts:
        print("  " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    from mjflap.paper.experiments import experiment_names
    own = [n for n in summary["experiments"] if n not in experiment_names()]
    if own:
        print("  sweeps of your own (no claims): " + ", ".join(f"{os.path.join(a.out, n)}.csv" for n in own)
              + f"; measured vs model in {os.path.join(a.out, 'report.md')}")
    if summary.get("against") is not None:
        d = summary["against"]["differs"]
        print(f"  against {summary['against']['folder']} (physics {summary['against']['physics']}): "
              + (f"{len(d)} verdicts differ: {', '.join(d)}" if d else "no verdict differs"))
    print("  time per experiment: " + ", ".join(f"{k} {v:.1f} s" for k, v in summary["timings_s"].items()) +
          f"; total {summary['wall_s']:.1f} s")


def _sweep_progress():
    from mjflap.engine.sweep import stderr_progress
    return stderr_progress()


def _cmd_replay(a):
    _run_replay(a, None)


def _cmd_experiment(a):
    from mjflap.paper.experiments import check_experiment_name
    check_experiment_name(a.name)
    _run_replay(a, [a.name])


def _cmd_view(a):
    from mjflap.output.recorder import view
    view(a.file)
    print(f"mjflap view: started the rerun viewer on {a.file}")


def _cmd_cluster_script(a):
    from mjflap.engine.sweep import EngineConfig
    EngineConfig(kind="dask", jobqueue=a.jobqueue)      # validates the name
    from mjflap.engine.dask import cluster_script
    print(cluster_script(a.jobqueue))


def _cmd_revolve(a):
    from mjflap.lab.revolve import REVOLVE_MARKER, revolve
    from mjflap.output.atomic import check_out_dir
    if a.out is not None:
        check_out_dir(a.out, REVOLVE_MARKER)
    r = revolve(alpha_deg=a.alpha, chords=a.chords, physics=a.physics, re=a.re)
    if a.out is not None:
        r.save(a.out)
    if a.json:
        print(records.dumps(r.record()), end="")
        return
    print(f"mjflap revolve: {r.physics}, alpha = {r.alpha_deg:g} deg, impulsive start, constant revolution "
          f"({r.omega:.4g} rad/s, Re {r.re:g})")
    print(f"  after {r.travel_chords:g} chords of travel at r2:  C_L = {r.CL:.4f}   C_D = {r.CD:.4f}")


def _cmd_export_model(a):
    from mjflap.lab.export import export_model
    path = export_model(a.out, planform=a.planform, beta_deg=a.beta)
    print(f"mjflap export-model: wrote {path} (beta {a.beta:g} deg); view it with "
          f"`python -m mujoco.viewer --mjcf {path}`")


def _cmd_models(a):
    from mjflap.aero import get_model, model_names, model_options, model_origin
    described = [{**get_model(n).describe(), "name": n, "origin": model_origin(n),
                  "options": [o.describe() for o in model_options(n)]} for n in model_names()]
    if a.json:
        print(json.dumps(described, indent=2))
        return
    for d in described:
        coeffs = ", ".join(f"{k} = {v:.6g}" for k, v in d["coefficients"].items())
        print(f"{d['name']} ({d['origin']})\n  source: {d['source']}\n  coefficients: {coeffs}")
        for o in d["options"]:
            allowed = (", ".join(o["choices"]) if o["type"] == "str" else
                       f"[{o['low']:g}, {o['high']:g}]" + (f" {o['unit']}" if o["unit"] else ""))
            print(f"  option {o['name']} ({o['type']}, {allowed}, default {o['default']}): {o['doc']}")
        if d["notes"]:
            print(f"  notes: {d['notes']}")


def _cmd_schema(a):
    from mjflap.schemas import json_schema, record_type, schema_names
    if a.name is None:
        for name in schema_names():
            print(f"{name:<15}{record_type(name).TITLE}")
        return
    print(json.dumps(json_schema(a.name), indent=2))


def _check_environment() -> None:
    """InputError for settings of the environment that would stop a library mid-import with a
    traceback (numba's thread count)."""
    import os
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and int(threads) >= 1):
        raise InputError(f"NUMBA_NUM_THREADS = {one_line(threads, 40)!r} must be a whole number of threads, at least 1 "
                         "(or unset: numba then uses every core)")


def main(argv=None) -> int:
    """The command line; returns the exit status (0, 1 for a failed run or write, 2 for bad input,
    130 and 143 for Ctrl-C and SIGTERM)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:        # before the command's own handlers (while the libraries load)
        print("mjflap: interrupted", file=sys.stderr)
        return 130


def _main(argv=None) -> int:
    import os
    # rerun's core logs its own errors (a failed write: three coloured lines); the command says what
    # failed in its one line. A user who sets RUST_LOG keeps rerun's lines.
    os.environ.setdefault("RUST_LOG", "off")
    try:
        _check_environment()
    except InputError as e:
        print(f"mjflap: error: {one_line(e)}", file=sys.stderr)
        return 2
    from mjflap.geometry.wing import DEFAULT_PLANFORM
    parser = _Parser(prog="mjflap",
                     description="MuJoCo virtual robotic flapper (Optimal Hovering Kinematics of Flapping Wings).")
    import mjflap
    parser.add_argument("--version", action="version", version=f"mjflap {mjflap.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p_run = sub.add_parser("run", help="one virtual experiment on the flapper")
    _add_run_args(p_run)
    p_vw = sub.add_parser("view", help="open a .rrd recording in the rerun viewer (needs a display)")
    p_vw.add_argument("file", help="a recording made with --rerun")
    p_mo = sub.add_parser("models", help="list the aerodynamic models, their sources and coefficients")
    p_mo.add_argument("--json", action="store_true", help="print a JSON list")
    p_cmp = sub.add_parser("compare", help="every physics model flown, analysed with one model (and calibrated)")
    p_cmp.add_argument("--physics", default=None, help="comma-separated physics models (default: all registered)")
    p_cmp.add_argument("--model", default="paper", help="analysis model (default %(default)s)")
    p_cmp.add_argument("--cycles", type=_integer, default=3, help="measured beats per flight (default %(default)s)")
    p_cmp.add_argument("--no-calibration", action="store_true", help="skip the Sec. III.C calibration per model")
    p_cmp.add_argument("--out", default="results/compare", help="output folder (default %(default)s)")
    p_cmp.add_argument("--resume", action="store_true",
                       help="continue an interrupted compare in --out; finished flights are kept")
    _add_lab_args(p_cmp)
    p_cmp.add_argument("--json", action="store_true", help="print compare.json")
    _add_engine_args(p_cmp)
    p_cs = sub.add_parser("cluster-script",
                          help="print the batch script a --jobqueue sweep would submit (submits nothing)")
    p_cs.add_argument("--jobqueue", required=True, help="slurm, pbs, sge or lsf")
    p_rp = sub.add_parser("replay", help="every experiment of the paper on the virtual flapper, with the report")
    _add_replay_args(p_rp, "results")
    p_ex = sub.add_parser("experiment", help="one experiment alone: the paper's (experiments/NAME.json) or a sweep "
                                             "file of your own")
    from mjflap.resources import EXPERIMENTS_DIR
    paper = sorted(f[:-len(".json")] for f in os.listdir(EXPERIMENTS_DIR) if f.endswith(".json"))
    p_ex.add_argument("name", help=f"one of the paper's experiments ({', '.join(paper)}), or the path of a sweep file "
                                   "of your own (FILE.json; its points may name kinematics tables)")
    _add_replay_args(p_ex, "results")
    p_th = sub.add_parser("thorax", help="the insect-thorax model to its periodic steady state (Fig. 4)")
    _add_thorax_args(p_th)
    from mjflap.lab.revolve import RE as REVOLVE_RE
    p_rv = sub.add_parser("revolve", help="the revolving-wing experiment: impulsive start, constant revolution, "
                                          "fixed angle of attack")
    p_rv.add_argument("--alpha", type=_finite, default=45.0, help="angle of attack, deg, (0, 90) (default 45)")
    p_rv.add_argument("--chords", type=_finite, default=3.0,
                      help="travel (mean chords at r2) at which C_L, C_D are read, (0, 100] (default 3)")
    p_rv.add_argument("--physics", default="vortex-lattice",
                      help="aero model (default vortex-lattice; a vortex-lattice spec without wake_step= flies "
                           "wake_step=0.25 mean chords, the finer clock the impulsive start needs, and "
                           "the output's physics names the spec flown)")
    p_rv.add_argument("--re", type=_finite, default=REVOLVE_RE,
                      help="Reynolds number (Eq. 20 of the flap with the same mean-square rate), (0, 1e+07]; "
                           "sets the rate; only the models with viscous terms feel it: the vortex-lattice skin "
                           "friction (Blasius' laminar law: a thin-layer asymptote, marginal at Re ~100) and "
                           "mujoco-fluid's Stokes term (default %(default)g, the paper's; Dickinson's fits were "
                           "measured at 100-200)")
    p_rv.add_argument("--out", default=None, help="writes revolve.json and revolve.csv there")
    p_rv.add_argument("--json", action="store_true", help="print revolve.json")
    p_ds = sub.add_parser("design", help="CMA-ES search of the thorax's parameters for the best passive hover")
    _add_design_args(p_ds)
    p_ev = sub.add_parser("evaluate", help="the analysis model on an encoder log")
    p_ev.add_argument("file", help="CSV with t, theta_f, theta_r [, dtheta_f, dtheta_r] (s, rad, rad/s)")
    p_ev.add_argument("--beta", type=_finite, default=0.0, help="stroke-plane inclination, deg (default 0)")
    p_ev.add_argument("--rho", type=_finite, default=1.2, help="air density, kg/m^3 (default 1.2)")
    p_ev.add_argument("--model", default="paper", help="analysis model (default paper)")
    p_ev.add_argument("--strips", type=_integer, default=40, help="blade elements (default 40)")
    p_ev.add_argument("--planform", default=DEFAULT_PLANFORM,
                      help="planform table r,c (m) (default models/flapper/wing.csv)")
    p_ev.add_argument("--json", action="store_true", help="print one JSON object")
    p_xm = sub.add_parser("export-model", help="write the complete compiled flapper (membrane geoms included) as MJCF")
    p_xm.add_argument("out", metavar="OUT.xml", help="the MJCF file to write")
    p_xm.add_argument("--planform", default=DEFAULT_PLANFORM,
                      help="planform table r,c (m) (default models/flapper/wing.csv)")
    p_xm.add_argument("--beta", type=_finite, default=0.0, help="stroke-plane inclination, deg, [0, 90] (default 0)")
    p_sc = sub.add_parser("schema", help="the JSON Schema of an output file (run, thorax, summary, point, ...)")
    p_sc.add_argument("name", nargs="?", default=None, metavar="NAME",
                      help="the output's schema; leave out to list them")
    import mujoco
    # MuJoCo prints its warnings itself; keep them for the one-line error instead. The rig
    # counts them through MjData.warning and raises SimulationError either way.
    mujoco_warnings = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(mujoco_warnings.append)
    import signal
    import threading
    main_thread = threading.current_thread() is threading.main_thread()
    previous_term = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        a = parser.parse_args(argv)
        {"run": _cmd_run, "thorax": _cmd_thorax, "evaluate": _cmd_evaluate, "models": _cmd_models,
         "compare": _cmd_compare, "replay": _cmd_replay, "experiment": _cmd_experiment,
         "view": _cmd_view, "cluster-script": _cmd_cluster_script, "revolve": _cmd_revolve,
         "export-model": _cmd_export_model, "design": _cmd_design, "schema": _cmd_schema}[a.command](a)
    except InputError as e:
        print(f"mjflap: error: {one_line(e)}", file=sys.stderr)
        return 2
    except SimulationError as e:
        said = f" (MuJoCo: {mujoco_warnings[0].strip()})" if mujoco_warnings else ""
        print(f"mjflap: simulation error: {one_line(str(e) + said)}", file=sys.stderr)
        return 1
    except UnavailableError as e:
        print(f"mjflap: {one_line(e)}", file=sys.stderr)
        return 1
    except MemoryError:
        print("mjflap: out of memory: the machine (or its memory limit) cannot hold this computation; "
              "ask for less (fewer beats, rows or points)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("mjflap: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("mjflap: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # the reader went away (`mjflap schema run | head`): what was asked for is done; Python must
        # not then fail flushing stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        mujoco.set_mju_user_warning(previous)
        if main_thread:
            signal.signal(signal.SIGTERM, previous_term)
    return 0


if __name__ == "__main__":
    sys.exit(main())
