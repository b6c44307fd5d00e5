"""Cycle metrics of a wrench history (Eqs. 8, 10, 20, 21) and the analysis model's evaluation.

Power follows docs/conventions.md: Section V's "power required" is the negative of Eq. 10's
M . omega, so P_rot = -M_y dtheta_r and P_flap = -(M_z cos theta_r - M_x sin theta_r) dtheta_f (W),
omega = (-dtheta_f sin theta_r, dtheta_r, dtheta_f cos theta_r) in the wing frame (Eq. 2). The
paper's Eq. 10 drops the M_x term because its model has M_x = 0; models with chordwise forces
(Sane & Dickinson, MuJoCo's fluid) do not, and the measured M_x is not exactly zero either.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from mjflap.aero import AeroModel, WingWrench
from mjflap.geometry.frames import rot_y, rot_z
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.wing import Strips


@dataclass(frozen=True)
class ForceSeries:
    """Force and power histories derived from a wing-frame wrench (Eqs. 8, 10).

    Attributes:
        L: (n,) N, lift: z_1 component of R_1^w F (normal to the stroke plane).
        D: (n,) N, drag: x_1 component of R_1^w F (in the stroke plane).
        Fv: (n,) N, vertical force: z_o component of R_o^s R_s^1 R_1^w F (z_o up).
        Fh: (n,) N, horizontal force: x_o component.
        P_rot: (n,) W, power required to rotate, -M_y dtheta_r.
        P_flap: (n,) W, power required to flap, -(M_z cos theta_r - M_x sin theta_r) dtheta_f.
    """
    L: np.ndarray
    D: np.ndarray
    Fv: np.ndarray
    Fh: np.ndarray
    P_rot: np.ndarray
    P_flap: np.ndarray


def _metric(unit: str, meaning: str, nullable: bool = False):
    return field(metadata={"unit": unit, "meaning": meaning, "nullable": nullable})


@dataclass(frozen=True)
class CycleMetrics:
    """Cycle-averaged performance (Eq. 21, Sec. IV.E, Sec. V); means over whole beats. Each field's
    unit and meaning are in its metadata (``METRICS`` lists them)."""
    CL: float = _metric("-", "lift coefficient: mean(L) / (0.5 rho S2 pi^2 (f Theta_f)^2), Eq. 21")
    CD: float = _metric("-", "drag coefficient: mean(|D|) / the same")
    L_over_D: float = _metric("-", "mean(L) / mean(|D|); undefined (NaN, JSON null) without drag", nullable=True)
    Fv: float = _metric("N", "mean vertical force")
    Fh: float = _metric("N", "mean horizontal force")
    Fv_over_D: float = _metric("-", "mean(Fv) / mean(|D|); undefined (NaN, JSON null) without drag",
                               nullable=True)
    P_rot: float = _metric("W", "mean rotational power required")
    P_flap: float = _metric("W", "mean flapping power required")
    P_total: float = _metric("W", "P_rot + P_flap (P_a of Sec. V)")
    L: float = _metric("N", "mean lift")
    D: float = _metric("N", "mean |drag|")


@dataclass(frozen=True)
class Metric:
    """One cycle metric: its ``CycleMetrics`` field name, unit and meaning."""
    name: str
    unit: str
    meaning: str


METRICS = tuple(Metric(f.name, f.metadata["unit"], f.metadata["meaning"]) for f in fields(CycleMetrics))
"""Every cycle metric, in ``CycleMetrics`` order."""
TABLE_METRICS = tuple(m for m in METRICS if m.name not in ("L", "D"))
"""The metrics every table reports (the CLI's, the replay's columns, every point file's entries)."""


def force_series(wrench: WingWrench, motion: WingMotion) -> ForceSeries:
    """Eq. 8 and Eq. 10 on a wrench history (n samples) and the motion it belongs to."""
    F, M = wrench.force, wrench.moment
    frame1 = np.einsum("nij,nj->ni", rot_y(motion.theta_r), F)
    inertial = np.einsum("ij,nj->ni", rot_y(motion.beta), np.einsum("nij,nj->ni", rot_z(motion.theta_f), frame1))
    return ForceSeries(L=frame1[:, 2], D=frame1[:, 0], Fv=inertial[:, 2], Fh=inertial[:, 0],
                       P_rot=-M[:, 1] * motion.dtheta_r,
                       P_flap=-(M[:, 2] * np.cos(motion.theta_r) - M[:, 0] * np.sin(motion.theta_r)) * motion.dtheta_f)


def periodic_mean_abs(y) -> float:
    """Mean of |y(t)| over one period sampled uniformly by ``y`` (n,): the exact mean of the
    periodic piecewise-linear interpolant's absolute value, which splits every interval where y
    changes sign at its zero. Unlike ``mean(abs(y))`` it is smooth in the samples, so a cost built
    on it has no kink wherever one sample changes sign (Exp. 4's optimiser needs that)."""
    a = np.asarray(y, dtype=float)
    b = np.roll(a, -1)
    aa, bb = np.abs(a), np.abs(b)
    crossing = a * b < 0
    seg = np.where(crossing, (a * a + b * b) / (2.0 * np.where(crossing, aa + bb, 1.0)), 0.5 * (aa + bb))
    return float(np.mean(seg))


def force_scale(strips: Strips, rho: float, f: float, theta_f: float) -> float:
    """N, the denominator of Eq. 21: 0.5 rho S2 pi^2 (f Theta_f)^2 (theta_f in rad)."""
    return 0.5 * rho * strips.S2 * math.pi**2 * (f * theta_f) ** 2


def cycle_metrics(series: ForceSeries, strips: Strips, rho: float, f: float, theta_f: float) -> CycleMetrics:
    """Cycle averages of a ForceSeries holding whole beats; theta_f is Theta_f in rad."""
    q = force_scale(strips, rho, f, theta_f)
    L, D = float(np.mean(series.L)), float(np.mean(np.abs(series.D)))
    # Ratios over a drag this small (an edge-on or still wing) are noise, not a result.
    tiny = 1e-9 * max(float(np.max(np.abs(series.L))), float(np.max(np.abs(series.D))), 1e-300)
    D_ratio = D if D > tiny else math.nan
    Fv, Fh = float(np.mean(series.Fv)), float(np.mean(series.Fh))
    Pr, Pf = float(np.mean(series.P_rot)), float(np.mean(series.P_flap))
    return CycleMetrics(CL=L / q, CD=D / q, L_over_D=L / D_ratio, Fv=Fv, Fh=Fh,
                        Fv_over_D=Fv / D_ratio, P_rot=Pr, P_flap=Pf, P_total=Pr + Pf,
                        L=L, D=D)


STATEFUL_WARMUP_BEATS = 1
"""Beats a stateful analysis model (a wake) flies before a periodic motion: a copy of its first beat."""


def model_wrench(model: AeroModel, strips: Strips, rho: float, motion: WingMotion,
                 warmup_beats: int | None = None) -> WingWrench:
    """The analysis model evaluated on a motion. A stateful model is flown from rest; on a motion
    of whole periodic beats it first flies ``warmup_beats`` (default STATEFUL_WARMUP_BEATS)
    copies of the first beat, so the returned wrench (the motion's own samples) carries a wake.
    ``warmup_beats=0`` flies the motion itself from rest."""
    if not model.stateful:
        return model.wrench(strips, rho, motion.theta_r, motion.dtheta_f, motion.dtheta_r,
                            motion.ddtheta_f, motion.ddtheta_r)
    nw = STATEFUL_WARMUP_BEATS if warmup_beats is None else int(warmup_beats)
    N = motion.samples_per_cycle
    dt = float(motion.t[1] - motion.t[0])
    cols = [motion.theta_r, motion.dtheta_f, motion.dtheta_r, motion.ddtheta_f, motion.ddtheta_r, motion.theta_f]
    ext = [np.concatenate([c[:N]] * nw + [c]) for c in cols]
    t = motion.t[0] + (np.arange(ext[0].size) - nw * N) * dt
    w = model.wrench(strips, rho, *ext[:5], theta_f=ext[5], t=t)
    return WingWrench(force=w.force[nw * N:], moment=w.moment[nw * N:])
