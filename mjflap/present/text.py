"""Text for a terminal: the tables and summaries ``mjflap`` prints for each result.

Each function takes a result the library returned (``RunResult``, ``Evaluation``, ``ThoraxResult``,
``DesignResult``, ``CompareResult``, a replay's summary, the model catalogue) and returns the text;
nothing here computes a number the result does not hold, and nothing below this layer imports it.
"""
from __future__ import annotations

import math
import os

from mjflap import records


def num(v) -> float:
    """A metric for the tables: JSON's null (an undefined ratio) prints as nan."""
    return float("nan") if v is None else v


def drift_notice(r) -> str | None:
    """One line where the sensor's expected drift is a large share of the run's air loads
    (``runner.DRIFT_SHARE_NOTICE``), else None."""
    from mjflap.lab.runner import DRIFT_SHARE_NOTICE
    d = r.sensor_drift()
    if not (d.share > DRIFT_SHARE_NOTICE):
        return None
    return (f"at f = {r.f:.4g} Hz the F/T sensor's expected drift, {1e3 * d.expected_N:.3g} mN, is "
            f"{100 * d.share:.3g} % of the air loads ({1e3 * d.air_force_N:.3g} mN): the measured forces are as much "
            "the sensor's as the air's; fly a faster beat (raise --re), fewer --cycles, or --no-ft-bias to see the "
            "air alone")


def lab_lines(r) -> list:
    """The lab's lines of the run table (its belief, the tare, the measured phase)."""
    if r.lab is None:
        return []
    d = r.lab.record()
    t = d.tare
    src = "the simulator's own values (--lab-truth)" if d.source == "truth" else d.source
    out = [f"  lab: mass properties from {src}"]
    if t is not None and t.identified:
        how = "CAD" if d.inertia_id is None else "identified"
        out.append(f"  tare: mass {1e3 * t.mass_kg:.4f} g ({100 * t.mass_error:+.3f} % vs truth), COM off by "
                   f"{1e3 * t.com_error_norm_m:.3f} mm; inertia about B ({how}) diagonal error "
                   + ", ".join(f"{100 * e:+.2f} %" for e in d.inertia_error))
        if d.inertia_id is not None:
            i = d.inertia_id
            out.append(f"  identification flight: {i.amplitude_deg:g} deg multi-sine, {i.duration_s:.2f} s; residual "
                       f"{100 * i.residual_ratio:.2f} % of the inertial moment, condition {i.condition:.3f}")
    elif t is not None:
        out.append("  tare: F/T offset only (mass and COM kept)")
    ph, forcing = r.rotation_phase["measured_deg"], r.rotation_phase["forcing_deg"]
    out.append("  phi_r: " + ("" if forcing is None else f"forcing {forcing:g} deg, ") + "measured at the reversals "
               + ("n/a" if ph is None else f"{ph:.2f} deg"))
    return out


def run_table(r) -> str:
    """``mjflap run``'s table of a ``RunResult``."""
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
             *lab_lines(r),
             f"  f = {r.f:.4f} Hz   Re = {r.Re:.0f}   K = {r.K:.4f}   DAQ {r.sample_rate:.0f} Hz, "
             f"physics x{r.substeps}",
             f"  tracking RMS: flap {r.tracking_rms_deg['flap']:.4f} deg, rotation {r.tracking_rms_deg['rot']:.4f} deg",
             "",
             f"  {'metric':<12}{'unit':<6}{'measured':>14}{'model':>14}{'diff %':>9}"]
    m, q = records.to_json(r.measured), records.to_json(r.model)
    # A relative difference means nothing where the model value is ~0 on its own scale (e.g.
    # F_h of a symmetric stroke): those rows print n/a.
    scale = {"N": abs(num(q["D"])), "W": abs(num(q["P_total"])), "-": 1.0}
    from mjflap.lab.analysis import TABLE_METRICS
    for k, u in ((m.name, m.unit) for m in TABLE_METRICS):
        mk, qk = num(m[k]), num(q[k])
        if abs(qk) > 1e-3 * scale[u] and abs(qk) > 0:
            diff = f"{100 * (mk / qk - 1):>9.2f}"
        else:
            diff = f"{'n/a':>9}"
        lines.append(f"  {k:<12}{u:<6}{mk:>14.6g}{qk:>14.6g}{diff}")
    lines.append(f"  wall time {r.wall_s:.2f} s")
    return "\n".join(lines)


def evaluate_table(ev, source: str) -> str:
    """``mjflap evaluate``'s table of an ``Evaluation`` of the log ``source``."""
    from mjflap.lab.analysis import TABLE_METRICS
    obj = records.to_json(ev.metrics)
    lines = [f"mjflap evaluate {source}: model {ev.model}, {ev.cycles} beats",
             f"  f = {ev.f:.4f} Hz   Theta_f = {math.degrees(ev.theta_f):.3f} deg   Re = {ev.Re:.0f}   K = {ev.K:.4f}"]
    for k, u in ((m.name, m.unit) for m in TABLE_METRICS):
        lines.append(f"  {k:<12}{u:<4}{num(obj[k]):>14.6g}")
    return "\n".join(lines)


def thorax_table(r, wrote) -> str:
    """``mjflap thorax``'s table of a ``ThoraxResult`` (``wrote``: the flap-harmonics file written, or None)."""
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
                  f"  flip at reversal {num(r.flip_phase_deg):+8.3f} deg before the actual stroke reversals"]
    if r.metrics is not None:
        m = r.metrics
        lines.append(f"  C_L {m.CL:.4f}   C_D {m.CD:.4f}   L/D {num(records.to_json(m)['L_over_D']):.4f}   "
                     f"P_aero {m.P_total:.5g} W (rot {m.P_rot:.4g}, flap {m.P_flap:.4g})")
    lines.append(f"  energy: drive {e.drive:.5g} W = aero {e.aero:.5g} + damping {e.damping:.4g} "
                 f"+ clamp {e.clamp:.4g} W"
                 f"   mismatch {100 * e.mismatch:+.3f} %")
    if wrote:
        lines.append(f"  wrote the fitted flap shape to {wrote}")
    lines.append(f"  wall time {r.wall_s:.2f} s")
    return "\n".join(lines)


def design_table(r, out) -> str:
    """``mjflap design``'s table of a ``DesignResult`` written to ``out`` (or None)."""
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
            lines.append(f"  {k:<18}{num(bv):>12.4f}{num(ov):>12.4f}")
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
        line = (f"  best of all (fitted kinematics change F_v/D by {100 * num(u['carry_over_error']):+.1f} %, not "
                f"verifiable): F_v/D {u['metrics']['Fv_over_D']:.4f}, F_v {u['metrics']['Fv']:.4f} N")
        if u.get("flapper_check"):
            line += f", flapper check {100 * u['flapper_check']['error']:+.2f} %"
        lines.append(line)
    lines.append(f"  wall time {r.wall_s:.1f} s" + (f"; wrote {out}" if out else ""))
    return "\n".join(lines)


def compare_table(result, out: str) -> str:
    """``mjflap compare``'s table of a ``CompareResult`` written to ``out``."""
    lines = []
    lines.append(f"mjflap compare: analysis model {result.model}, {result.cycles} beats per flight, "
                 f"Re {result.re:.0f}; wrote {out}")
    lines.append(f"  {'physics':<16}{'nominal C_L':>12}{'model':>9}{'err %':>8}{'L/D':>8}{'model':>8}{'err %':>8}"
          f"{'Exp.3 max|err| C_L %':>22}{'L/D %':>8}")
    for name in result.physics:
        nom = next(p for p in result.points if p.physics == name and p.case == "nominal")
        sweep = [p for p in result.points if p.physics == name and p.case == "exp3"]
        e_cl = 100 * max(abs(p.error("CL")) for p in sweep)
        e_ld = 100 * max(abs(p.error("L_over_D")) for p in sweep)
        lines.append(f"  {name:<16}{nom.measured['CL']:>12.4f}{nom.model['CL']:>9.4f}{100 * nom.error('CL'):>8.2f}"
              f"{nom.measured['L_over_D']:>8.3f}{nom.model['L_over_D']:>8.3f}{100 * nom.error('L_over_D'):>8.2f}"
              f"{e_cl:>22.2f}{e_ld:>8.2f}")
    if result.calibrations:
        lines.append(f"  calibration (Sec. III.C) per physics model: {'dC1/dalpha':>11}{'C2':>8}{'C_my':>8}")
        for c in result.calibrations:
            lines.append(f"    {c.physics:<41}{c.dC1_dalpha:>11.4f}{c.C2:>8.4f}{c.C_my:>8.4f}")
    lines.append(f"  wall time {result.wall_s:.1f} s")
    return "\n".join(lines)


def replay_text(summary: dict, out: str, paper_experiments: list) -> str:
    """``mjflap replay`` / ``experiment``'s lines of a summary (``replay()``'s return) of the folder
    ``out``; ``paper_experiments``: the paper's experiment names (the others are sweeps of one's own)."""
    lines = []
    counts = {}
    for c in summary["claims"]:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    lines.append(f"mjflap replay: {', '.join(summary['experiments'])} -> {out} (physics {summary['physics']}, model "
                 f"{summary['model_name']}{', quick' if summary['quick'] else ''})")
    for c in summary["claims"]:
        lines.append(f"  {c['verdict']:<15} {c['id']}")
    if counts:
        lines.append("  " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    own = [n for n in summary["experiments"] if n not in paper_experiments]
    if own:
        lines.append("  sweeps of your own (no claims): " + ", ".join(f"{os.path.join(out, n)}.csv" for n in own)
              + f"; measured vs model in {os.path.join(out, 'report.md')}")
    if summary.get("against") is not None:
        d = summary["against"]["differs"]
        lines.append(f"  against {summary['against']['folder']} (physics {summary['against']['physics']}): "
              + (f"{len(d)} verdicts differ: {', '.join(d)}" if d else "no verdict differs"))
    lines.append("  time per experiment: " + ", ".join(f"{k} {v:.1f} s" for k, v in summary["timings_s"].items()) +
          f"; total {summary['wall_s']:.1f} s")
    return "\n".join(lines)


def models_text(described: list) -> str:
    """``mjflap models``' catalogue from each model's description (``AeroModel.describe()`` with its
    name, origin and options)."""
    lines = []
    for d in described:
        coeffs = ", ".join(f"{k} = {v:.6g}" for k, v in d["coefficients"].items())
        lines.append(f"{d['name']} ({d['origin']})\n  source: {d['source']}\n  coefficients: {coeffs}")
        for o in d["options"]:
            allowed = (", ".join(o["choices"]) if o["type"] == "str" else
                       f"[{o['low']:g}, {o['high']:g}]" + (f" {o['unit']}" if o["unit"] else ""))
            lines.append(f"  option {o['name']} ({o['type']}, {allowed}, default {o['default']}): {o['doc']}")
        if d["notes"]:
            lines.append(f"  notes: {d['notes']}")
    return "\n".join(lines)


def trim_table(result, out) -> str:
    """``mjflap trim``'s report: the orbit, its force balance and its stability."""
    r = result.orbit.record
    head = [f"mjflap trim: {r.vehicle} ({r.mass * 1e3:.2f} g) in {r.air} air, {r.f:.4g} Hz, "
            f"{r.steps_per_beat} steps per beat",
            f"  orbit: Theta_f {r.amplitude_deg:.4f} deg, offset {r.offset_deg:.4f} deg, pitch {r.pitch_deg:.3f} deg "
            f"(beat range {r.pitch_range_deg[0]:.2f} to {r.pitch_range_deg[1]:.2f})",
            f"  residual {r.residual:.2e} after {r.beat_maps} beat maps ({r.cpu_s:.2f} s CPU); "
            f"mean vertical force / weight = {r.vertical_force_over_weight:.6f}"]
    if r.kinematics is not None:
        head[0] += f", the servos tracking {r.kinematics['source']}"
    if r.actuation == "thorax":         # its drive, as the thorax sets it
        head[0] += f", thorax actuation ({r.thorax_design})"
        head.insert(2, f"  thorax drive: Theta_e {r.excitation_amplitude_deg:.4f} deg, bias "
                       f"{r.excitation_bias_deg:.4f} deg; passive rotation {r.rotation_range_deg[0]:.2f} to "
                       f"{r.rotation_range_deg[1]:.2f} deg")
    if result.stability is None:
        if out is not None:
            head.append(f"  wrote {out}/trim.json, orbit.csv")
        return "\n".join(head)
    s = result.stability.record
    unstable = [m for m in s.multipliers if m.modulus > 1.0 + 1e-6]
    lines = [*head,
             f"  Floquet multipliers outside the unit circle: {len(unstable)}"
             + ("".join(f"  {m.real:+.4f}{m.imag:+.4f}i" for m in unstable) if unstable else ""),
             "  damping derivatives: " + ", ".join(f"{row}_{col} {s.derivatives[i][i]:.3g}" for i, (row, col) in
                                                    enumerate(zip(s.derivative_rows, s.derivative_columns)))]
    if s.damping:
        lines.append("  per unit beat-averaged motion / Cheng & Deng's analytic: "
                     + ", ".join(f"{c.derivative} {c.ratio:.3f}" for c in s.damping))
    if out is not None:
        lines.append(f"  wrote {out}/trim.json, stability.json, stability.png, orbit.csv")
    return "\n".join(lines)
