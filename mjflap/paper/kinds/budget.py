"""The ``budget`` kind: the lab error budget (the replay's "lab_budget" experiment), how much each
imperfection of the virtual lab moves the measured C_L, L/D, P_total and P_rot at the nominal point.

The experiment's one point is flown with the replay's lab, then with one imperfection switched off
at a time, then with none, every flight with the same noise seed, so they differ only in what was
switched. An imperfection's effect is measured(lab) / measured(lab without it) - 1 (P_rot, near 0
at the nominal point: measured(lab) - measured(lab without it), W).

Imperfections: the mass-property error left after the tare and its identification flight (off: the
simulator's own mass properties, the tare still zeroing the offset), the F/T white noise with its
quantisation, the F/T offset drift after the tare (off: no offset at all). Beside them, the same
mass-property line for a lab that keeps the CAD inertia (``--no-inertia-id``): measured(that lab) /
measured(lab without mass-property error) - 1, what the identification flight removes. A compliant
sensor mount is not among them: the rig does not model one.
"""
from __future__ import annotations

from mjflap.lab.imperfections import point_seed
from mjflap.paper.kinds.base import ExperimentKind, RunContext
from mjflap.paper.kinds.flights import fly
from mjflap.paper.points import lab_task

METRICS = ("CL", "L_over_D", "P_total", "P_rot")
"""C_L, L/D and P_total (relative effects), and P_rot (absolute, W)."""
ABSOLUTE = ("P_rot",)
CASES = (("lab", "the lab (every imperfection)", {}),
         ("no_mass_error", "without the mass-property error after the tare", {"lab_truth": True}),
         ("no_noise", "without F/T noise and quantisation", {"ft_noise": False}),
         ("no_bias_drift", "without F/T offset and drift", {"ft_bias": False}),
         ("cad_inertia", "with the CAD inertia (--no-inertia-id)", {"inertia_id": False}),
         ("ideal", "with none of them (--lab-truth --no-ft-noise)", {"lab_truth": True, "ft_bias": False,
                                                                 "ft_noise": False}))
"""(id, label, RunConfig changes against the replay's lab)."""
IMPERFECTIONS = (("no_mass_error", "mass-property error after the tare"), ("no_noise", "F/T noise and quantisation"),
                 ("no_bias_drift", "F/T offset and its drift"))
CAD_INERTIA = ("cad_inertia", "the same with the CAD inertia (--no-inertia-id)")
"""The mass-property line of a lab that keeps the CAD inertia: against the lab without mass-property error."""


class BudgetKind(ExperimentKind):
    name = "budget"
    summary_field = "lab_budget"

    def plan(self, exp, ctx: RunContext) -> list[dict]:
        """The CASES at the experiment's one point, one seed for all."""
        (pid, params), = exp.points()
        seed = point_seed(f"{exp.name}/{pid}")
        base = dict(ctx.lab_config or {})
        return [{"id": cid, "params": params, "re": exp.re, "cycles": exp.cycles, "physics": ctx.physics,
                 "model": ctx.model, "beats": False, "seed": seed, **lab_task({**base, **change})}
                for cid, _, change in CASES]

    def run(self, exp, ctx: RunContext) -> dict:
        tasks = self.plan(exp, ctx)
        res = fly(exp, tasks, ctx)
        return {"points": [res[t["id"]] for t in tasks], "budget": budget(res)}

    def summary(self, result: dict) -> dict:
        return result["budget"]

    def report(self, exp, result: dict | None, entry) -> str:
        return markdown(entry) if entry else ""


def budget(points: dict) -> dict:
    """{imperfection: {metric: relative effect}} plus the lab's and the ideal lab's measured vs
    model, from the flown CASES ({case id: point dict})."""
    lab = points["lab"]["measured"]

    def rel(a, b, k):
        if a is None or b is None:
            return None
        if k in ABSOLUTE:
            return a - b
        return None if b == 0 else a / b - 1.0
    effects = {cid: {k: rel(lab[k], points[cid]["measured"][k], k) for k in METRICS} for cid, _ in IMPERFECTIONS}
    if CAD_INERTIA[0] in points:
        cad = points[CAD_INERTIA[0]]["measured"]
        effects[CAD_INERTIA[0]] = {k: rel(cad[k], points["no_mass_error"]["measured"][k], k) for k in METRICS}
    vs_model = {cid: {k: rel(points[cid]["measured"][k], points[cid]["model"][k], k) for k in METRICS}
                for cid in ("lab", "ideal")}
    tare = points["lab"]["lab"]["tare"]
    return {"effects": effects, "measured_vs_model": vs_model,
            "measured": {cid: {k: p["measured"][k] for k in METRICS} for cid, p in points.items()},
            "model": {k: points["lab"]["model"][k] for k in METRICS},
            "tare": None if tare is None else {k: tare.get(k) for k in ("mass_error", "com_error_norm_m")},
            "inertia_error": points["lab"]["lab"]["inertia_error"],
            "inertia_identified": points["lab"]["lab"].get("inertia_id") is not None,
            "cad_inertia_error": (points[CAD_INERTIA[0]]["lab"]["inertia_error"] if CAD_INERTIA[0] in points
                                  else None),
            "seed": points["lab"]["seed"], "params": points["lab"]["params"]}


def markdown(b: dict) -> str:
    """The report's "Lab error budget" section."""
    def pct(v, k="CL"):
        if v is None:
            return "n/a"
        return f"{1e3 * v:+.3f} mW" if k in ABSOLUTE else f"{100 * v:+.3f} %"
    lines = ["## Lab error budget", "",
             "The nominal point (Theta_f = 70 deg, alpha* = 35 deg, phi_r = 0, nominal delta_T, beta = 0) flown with "
             "the lab, then with each imperfection switched off in turn, one noise seed for all "
             f"({b['seed']}). Effect = measured(lab) / measured(lab without it) - 1 (P_rot: the difference; "
             f"the model's P_rot here is {1e3 * b['model']['P_rot']:.3f} mW).", ""]
    t = b.get("tare")
    if t is not None and t.get("mass_error") is not None:
        how = "identified" if b.get("inertia_identified") else "CAD"
        lines += [f"After the tare the lab's wing mass is off by {100 * t['mass_error']:+.3f} % and its COM by "
                  f"{1e3 * t['com_error_norm_m']:.3f} mm; its inertia about B ({how}) by "
                  + ", ".join(f"{100 * e:+.2f} %" for e in b["inertia_error"]) + " (diagonal)"
                  + ("" if not b.get("cad_inertia_error") or how == "CAD" else
                     "; the CAD inertia is off by " + ", ".join(f"{100 * e:+.2f} %" for e in b["cad_inertia_error"]))
                  + ".", ""]
    lines += ["| imperfection | C_L | L/D | P_total | P_rot |", "| --- | --- | --- | --- | --- |"]
    for cid, label in IMPERFECTIONS:
        e = b["effects"][cid]
        lines.append(f"| {label} | " + " | ".join(pct(e[k], k) for k in METRICS) + " |")
    if CAD_INERTIA[0] in b["effects"] and b.get("inertia_identified"):
        e = b["effects"][CAD_INERTIA[0]]
        lines.append(f"| {CAD_INERTIA[1]} | " + " | ".join(pct(e[k], k) for k in METRICS) + " |")
    lines.append("| compliant sensor mount | not modelled: the physics step cannot hold the Nano17's stiffness "
                 "(docs: measurement chain) | | | |")
    lines += ["", "| measured / model - 1 (P_rot: measured - model) | C_L | L/D | P_total | P_rot |",
              "| --- | --- | --- | --- | --- |"]
    for cid, label in (("lab", "the lab"), ("ideal", "no imperfection (--lab-truth --no-ft-noise)")):
        e = b["measured_vs_model"][cid]
        lines.append(f"| {label} | " + " | ".join(pct(e[k], k) for k in METRICS) + " |")
    lines.append("")
    return "\n".join(lines)
