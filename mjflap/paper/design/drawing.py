"""design.png, the figure a design search's folder holds (``DesignResult.save`` writes it): the
search's convergence, the design's steady beat beside Fig. 4's, and its fitted kinematics beside
the Exp. 4 optimum. Input: a ``DesignResult``; output: PNG bytes. Nothing here flies or decides
anything. (Its progress on stderr and its rerun recording are drawn by mjflap/present/.)
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mjflap.paper.design.candidate import eligible_as_best
from mjflap.paper.design.config import baseline_label

if TYPE_CHECKING:            # the result is drawn, never built, here: result.py's save() calls in
    from mjflap.paper.design.result import DesignResult


# ----------------------------------------------------------------------------- figure
def design_figure(result: DesignResult) -> bytes:
    """design.png: convergence; the best steady beat against the baseline's (Fig. 4); the best's
    fitted kinematics against the Exp. 4 optimum's."""
    from mjflap.paper.figures import png, subplots
    fig, axes = subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    ev = result.evaluations
    obj = result.config["objective"]
    feas = [(i, e["objective"]) for i, e in enumerate(ev) if e["feasible"]]
    if feas:
        i, v = zip(*feas)
        ax.plot(i, v, ".", ms=4, color="0.6", label="feasible candidates")
        ax.plot(i, np.minimum.accumulate(v), "-", color="C0", label="best so far, any feasible")
    carry = result.config.get("carry_over")
    ver = [(i, e["objective"]) for i, e in enumerate(ev) if eligible_as_best(e, carry)]
    if ver and carry is not None:
        i2, v2 = zip(*ver)
        ax.plot(i2, np.minimum.accumulate(v2), "-", color="C2", label="best so far, verifiable (design.json best)")
    bad = [i for i, e in enumerate(ev) if not e["feasible"]]
    if bad and feas:
        ax.plot(bad, [max(v)] * len(bad), "x", ms=4, color="C3", label=f"infeasible ({len(bad)})")
    if obj == "cost":
        ax.set_yscale("log")
    ax.set_xlabel("evaluation")
    ax.set_ylabel({"cost": "Eq. 22 cost J", "fv-over-d": r"$-\bar F_v/\bar D$", "power-per-lift": "P / F_v (W/N)"}[obj])
    ax.set_title("convergence")
    if ax.get_legend_handles_labels()[0]:   # nothing to label when no candidate was feasible
        ax.legend(fontsize=7)
    ax = axes[1]
    b = result.baseline_steady
    base = baseline_label(result.config)
    ax.plot(b["t_over_T"], b["theta_f_deg"], "--", color="C0", label=base + r" $\theta_f$")
    ax.plot(b["t_over_T"], b["theta_r_deg"], "--", color="C1", label=base + r" $\theta_r$")
    if result.best_steady is not None:
        s = result.best_steady
        ax.plot(s["t_over_T"], s["theta_f_deg"], "-", color="C0", label=r"design $\theta_f$")
        ax.plot(s["t_over_T"], s["theta_r_deg"], "-", color="C1", label=r"design $\theta_r$")
    ax.set_xlabel("t / T")
    ax.set_ylabel("deg")
    title = "steady beat"
    if result.best is not None:
        title += (f": design F_v/D {result.best['metrics']['Fv_over_D']:.3f}, "
                  f"{base} {result.baseline['metrics']['Fv_over_D']:.3f}")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax = axes[2]
    from mjflap.geometry.kinematics import KinematicParams, flap_reference, rotation_reference_grid
    s_ = np.arange(256) / 256
    if result.flapper_check is not None:
        k = result.flapper_check["kinematics"]
        kp = KinematicParams(theta_f_deg=k["theta_f_deg"], alpha_d_deg=k["alpha_d_deg"], alpha_u_deg=k["alpha_u_deg"],
                             phi_r_deg=k["phi_r_deg"], delta_t=k["delta_t"], beta_deg=k["beta_deg"],
                             harmonics=[(h["c_over_c1"], h["theta_n_rad"]) for h in k["harmonics"]])
        ax.plot(s_, np.degrees(flap_reference(s_, 1.0, kp)[0]), "-", color="C0", label=r"design (fitted) $\theta_f$")
        ax.plot(s_, np.degrees(rotation_reference_grid(1.0, kp, 256)[0]), "-", color="C1",
                label=r"design (fitted) $\theta_r$")
    if result.exp4_optimum is not None:
        o = result.exp4_optimum
        kp = KinematicParams(theta_f_deg=o["Theta_f_deg"], alpha_d_deg=o["alpha_d_deg"], alpha_u_deg=o["alpha_u_deg"],
                             phi_r_deg=o["phi_r_deg"], beta_deg=o["beta_deg"])
        ax.plot(s_, np.degrees(flap_reference(s_, 1.0, kp)[0]), ":", color="C0", label=r"Exp. 4 optimum $\theta_f$")
        ax.plot(s_, np.degrees(rotation_reference_grid(1.0, kp, 256)[0]), ":", color="C1",
                label=r"Exp. 4 optimum $\theta_r$")
        ax.set_title(f"kinematics (flapper time origin): Exp. 4 optimum F_v/D {o['Fv_over_D']:.3f}", fontsize=9)
    ax.set_xlabel("t / T")
    ax.set_ylabel("deg")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"mjflap design: {len(ev)} evaluations, {result.generations} generations, "
                 f"physics {result.config['physics']}, beta {result.config['beta_deg']:g} deg", fontsize=10)
    fig.tight_layout()    # keeps each panel's axis labels clear of its neighbour
    return png(fig)


# ----------------------------------------------------------------------------- rerun recording
