"""stability.png, the figure of a hover orbit's stability (``result.TrimResult.save`` writes it beside
stability.json; ``save_stability_figure`` writes it anywhere): the Floquet multipliers against the unit
circle, and the damping derivatives (finite differences per unit beat-averaged and per unit initial
motion) as ratios to Cheng & Deng's analytic values, with the stated tolerance, above the table of
the values. Input: a ``stability.Stability``; output: PNG bytes. Nothing here flies or decides anything.
"""
from __future__ import annotations

import math

import numpy as np

from .stability import Stability


def stability_figure(stability: Stability) -> bytes:
    """stability.png's bytes (module docstring)."""
    from mjflap.output.figures import png, subplots
    r = stability.record
    comparisons = r.damping
    fig, axes = subplots(1, 2, figsize=(13, 5.6), gridspec_kw={"width_ratios": [1, 1.35]})
    ax = axes[0]
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(np.cos(t), np.sin(t), "-", color="0.6", lw=1, label="unit circle")
    mu = stability.multipliers
    out = np.abs(mu) > 1.0 + 1e-6
    ax.plot(mu.real[~out], mu.imag[~out], "o", ms=5, mfc="none", color="C0", label=r"$|\mu| \leq 1$")
    ax.plot(mu.real[out], mu.imag[out], "x", ms=8, mew=2, color="C3", label=r"$|\mu| > 1$ (grows)")
    for z in mu[out]:
        if z.imag >= 0.0:
            ax.annotate(f"|μ| {abs(z):.3f}" + (f", {math.degrees(math.atan2(z.imag, z.real)):.1f}° per beat"
                                               if z.imag > 1e-9 else ""), (z.real, z.imag), textcoords="offset points",
                        xytext=(-10, 10 if z.imag > 1e-9 else -16), ha="right", fontsize=8, color="C3")
    lim = max(1.15, 1.05 * float(np.abs(mu).max()))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.8)
    ax.axvline(0.0, color="0.85", lw=0.8)
    ax.set_xlabel(r"Re $\mu$")
    ax.set_ylabel(r"Im $\mu$")
    ax.set_title(f"Floquet multipliers ({r.unstable} outside the unit circle)", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[1]
    if comparisons:
        names = [c.derivative for c in comparisons]
        x = np.arange(len(names))
        lo, hi = -0.5, 2.0              # a ratio outside is drawn at the edge with its value
        for dx, values, colour, alpha, label in (
                (-0.2, [c.ratio for c in comparisons], "C0", 1.0, "finite difference per unit beat-averaged motion"),
                (0.2, [c.per_initial_motion / c.analytic for c in comparisons], "C1", 0.6,
                 "per unit initial motion (the body free during the beat)")):
            ax.bar(x + dx, np.clip(values, lo, hi), 0.4, color=colour, alpha=alpha, label=label)
            for k, v in enumerate(values):
                if not lo <= v <= hi:
                    ax.text(k + dx, hi - 0.05 if v > hi else lo + 0.05, f"{v:.2f}", ha="center",
                            va="top" if v > hi else "bottom", fontsize=7, rotation=90)
        ax.set_ylim(lo, hi)
        for k, c in enumerate(comparisons):
            if c.agrees is not None:
                ax.fill_between([k - 0.45, k + 0.45], 1.0 - c.tolerance, 1.0 + c.tolerance, color="C2",
                                alpha=0.2, lw=0, label="stated tolerance" if k == 0 else "_nolegend_")
        ax.axhline(1.0, color="0.3", lw=0.8)
        ax.set_xticks(x, [f"${n.split('_')[0]}_{n.split('_')[1]}$" for n in names])
        ax.set_ylabel("mjflap / Cheng & Deng (analytic)")
        ax.set_title("damping derivatives against Cheng & Deng's counter-force and counter-torque", fontsize=10)
        ax.legend(fontsize=7, loc="lower left", framealpha=0.9)
        cells = [[f"{c.finite_difference:.3e}", f"{c.per_initial_motion:.3e}", f"{c.analytic:.3e}",
                  f"{c.ratio:.3f}"] for c in comparisons]
        table = ax.table(cellText=cells, rowLabels=names, colLabels=["per mean motion", "per initial motion",
                                                                     "Cheng & Deng", "ratio"],
                         loc="bottom", bbox=[0.0, -0.62, 1.0, 0.48])
        table.set_fontsize(7)
    else:
        ax.text(0.5, 0.5, f"no analytic counter-force for the {r.air} air", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
    drive = ", thorax actuation" if r.actuation == "thorax" else ""
    fig.suptitle(f"{r.vehicle}{drive} in {r.air} air, {r.f:.4g} Hz: stability of the hover orbit", fontsize=11)
    return png(fig)


def save_stability_figure(stability: Stability, path: str) -> str:
    """Write ``stability_figure`` to ``path`` (checked first, written atomically); returns its absolute path."""
    from mjflap.output.atomic import check_out_file, write_text
    full = check_out_file(path, "save_stability_figure")
    write_text(full, stability_figure(stability))
    return full
