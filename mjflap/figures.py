"""Figures as PNG bytes (matplotlib, Agg backend: no display needed). Experiment as markers,
models as lines, axes in the paper's units."""
from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def compare_figure(result) -> bytes:
    """C_L, C_D, L/D and P_a over the Exp. 3 alpha* sweep: each physics model measured (markers)
    and the analysis model on the same encoder kinematics (lines)."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    quantities = (("CL", "$C_L$"), ("CD", "$C_D$"), ("L_over_D", "$L/D$"), ("P_total", "$\\bar P_a$ (W)"))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, physics in enumerate(result.physics):
        pts = [p for p in result.points if p.physics == physics and p.case == "exp3"]
        a = [p.alpha_deg for p in pts]
        for ax, (key, label) in zip(axes.flat, quantities):
            ax.plot(a, [p.measured[key] for p in pts], "o", color=colours[k % len(colours)], ms=4,
                    label=f"{physics} (measured)")
            # The analysis model sees each flight's own encoder kinematics; they differ only by
            # servo tracking, so the lines nearly coincide and one legend entry serves them all.
            ax.plot(a, [p.model[key] for p in pts], "-", color="0.3" if k == 0 else colours[k % len(colours)],
                    lw=1, label=f"'{result.model}' model on each flight's kinematics" if k == 0 else "_nolegend_")
            ax.set_ylabel(label)
    for ax in axes[1]:
        ax.set_xlabel(r"$\alpha^*$ (deg)")
    axes[0, 0].legend(fontsize=7, ncol=1)
    fig.suptitle(f"Exp. 3 sweep ($\\Theta_f$ = 90 deg, $\\phi_r$ = 0, Re = {result.re:.0f}) flown with each physics "
                 f"model, analysed with '{result.model}'", fontsize=10)
    return _png(fig)
