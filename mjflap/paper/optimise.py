"""Experiment 4's optimisation (Sec. IV.E): SQP on the analysis model.

For each stroke-plane inclination beta, minimise Eq. 22

    J = w1 (1 / Fv)^2 + w2 (D / Fv)^2,   w2 / w1 = 3000,

over x = (Theta_f, alpha_d, alpha_u, phi_r) within the bounds of Eqs. 23-25, subject to the hovering
constraint mean F_h = 0 (Eq. 26); delta_T nominal and f Theta_f held by the Reynolds number. The
model evaluation is the Eq. 17-18 references as an exact periodic steady state (frequency domain,
from the forcing's closed-form spectrum) and the aero kernel over one beat, with mean |D| the
exact mean of the interpolated |D(t)| (``analysis.periodic_mean_abs``), so J and the constraint are
smooth in x, as SLSQP needs. Their gradients are central differences of step ``FD_STEP`` taken here
rather than by SciPy, so every SciPy release is given the same derivatives. w1 = 1 N^2.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from mjflap import records
from mjflap.aero import get_model
from mjflap.geometry.kinematics import KinematicParams, reference_motion
from mjflap.geometry.wing import AIR_DENSITY, AIR_VISCOSITY, DEFAULT_STRIPS, frequency_for_reynolds, load_planform
from mjflap.lab import analysis

EVAL_SAMPLES = 256
"""Samples per beat of the model evaluation (the Eq. 18 forcing itself is solved on 8192)."""
W2_OVER_W1 = 3000.0
# Bounds of Eqs. 23-25 in deg; the open ends are kept a hair inside so every iterate is valid.
BOUNDS_DEG = ((1.0, 90.0), (1e-3, 90.0 - 1e-3), (1e-3, 90.0 - 1e-3), (-30.0, 30.0))
SCALE = np.array([90.0, 90.0, 90.0, 30.0])
STARTS_DEG = ((80.0, 30.0, 30.0, 5.0), (60.0, 45.0, 30.0, 0.0), (45.0, 60.0, 20.0, -10.0))
FD_STEP = 1e-5
"""Step of the differences, in the scaled variables x / SCALE (~1e-3 deg). The evaluation is smooth
to ~1e-15 relative, so central differences are good to ~1e-9 relative; at a bound the difference is
one-sided, good to O(FD_STEP) (~1e-5) in the coordinate that sits there."""
FTOL = 1e-12
"""SLSQP's goal for the cost's change between iterations (the cost is ~1e3-1e4 N^-2)."""
MAXITER = 300
TIE = 1e-10
"""Relative cost difference under which two starts' optima count as the same: above the precision
SLSQP reaches on this smooth cost (tests/golden/README.md, ``COST_REL``)."""


@dataclass(frozen=True)
class ModelMetrics:
    """Cycle means of the analysis model on one kinematic set.

    Attributes:
        Fv: N, mean vertical force.  Fh: N, mean horizontal force.  D: N, mean |drag|.
        L: N, mean lift.  P_total: W, mean power required.
    """
    Fv: float
    Fh: float
    D: float
    L: float
    P_total: float


class ModelEvaluator:
    """The analysis model on the flapper's reference kinematics (no rig, no sensor)."""

    def __init__(self, model: str = "paper", re: float = 18326.0, delta_t: float = 150.0, strips: int = DEFAULT_STRIPS,
                 rho: float = AIR_DENSITY, nu: float = AIR_VISCOSITY, samples: int = EVAL_SAMPLES):
        self.model = get_model(model)
        self.strips = load_planform().strips(strips)
        self.re, self.delta_t, self.rho, self.nu, self.samples = float(re), float(delta_t), rho, nu, int(samples)

    def params(self, x_deg, beta_deg) -> KinematicParams:
        tf, ad, au, phi = (float(v) for v in x_deg)
        return KinematicParams(theta_f_deg=tf, alpha_d_deg=ad, alpha_u_deg=au, phi_r_deg=phi,
                               delta_t=self.delta_t, beta_deg=beta_deg)

    def __call__(self, x_deg, beta_deg: float) -> ModelMetrics:
        p = self.params(x_deg, beta_deg)
        f = frequency_for_reynolds(self.re, p.theta_f, self.strips, self.nu)
        motion = reference_motion(p, f, self.samples, 1)
        w = analysis.model_wrench(self.model, self.strips, self.rho, motion)
        s = analysis.force_series(w, motion)
        return ModelMetrics(Fv=float(np.mean(s.Fv)), Fh=float(np.mean(s.Fh)), D=analysis.periodic_mean_abs(s.D),
                            L=float(np.mean(s.L)), P_total=float(np.mean(s.P_rot + s.P_flap)))


@dataclass(frozen=True)
class Optimum:
    """The optimisation at one beta.

    Attributes:
        beta_deg: deg.
        x_deg: (Theta_f, alpha_d, alpha_u, phi_r), deg.
        cost: Eq. 22 at the optimum (w1 = 1 N^2).
        metrics: the model at the optimum.
        iterations: SLSQP iterations of the accepted run.
        evaluations: model evaluations over all starts.
        converged: SLSQP's success flag.
        fh_residual: |Fh| / Fv at the optimum.
        message: SLSQP's message.
        wall_s: s.
    """
    beta_deg: float
    x_deg: tuple
    cost: float
    metrics: ModelMetrics
    iterations: int
    evaluations: int
    converged: bool
    fh_residual: float
    message: str
    wall_s: float

    def record(self, re: float | None = None) -> OptimumRecord:
        """The optimum as summaries and design.json record it; ``re``: the Reynolds number it was
        computed at, where the caller chose it (design.json)."""
        tf, ad, au, phi = self.x_deg
        return OptimumRecord(beta_deg=self.beta_deg, Theta_f_deg=tf, alpha_d_deg=ad, alpha_u_deg=au, phi_r_deg=phi,
                             cost=self.cost, Fv=self.metrics.Fv, Fh=self.metrics.Fh, D=self.metrics.D,
                             Fv_over_D=self.metrics.Fv / self.metrics.D, P_total=self.metrics.P_total,
                             iterations=self.iterations, evaluations=self.evaluations, converged=self.converged,
                             fh_residual=self.fh_residual, message=self.message, wall_s=self.wall_s, Re=re)


@dataclass(frozen=True)
class OptimumRecord:
    """Exp. 4's optimum at one beta (the model's, Eq. 22 under Eqs. 23-25)."""
    beta_deg: float = records.quantity("deg", "stroke-plane inclination")
    Theta_f_deg: float = records.quantity("deg", "optimal stroke amplitude")
    alpha_d_deg: float = records.quantity("deg", "optimal downstroke angle of attack")
    alpha_u_deg: float = records.quantity("deg", "optimal upstroke angle of attack")
    phi_r_deg: float = records.quantity("deg", "optimal rotation phase")
    cost: float = records.quantity("N^-2", "Eq. 22 at the optimum (w1 = 1 N^2)")
    Fv: float = records.quantity("N", "mean vertical force")
    Fh: float = records.quantity("N", "mean horizontal force")
    D: float = records.quantity("N", "mean |drag|")
    Fv_over_D: float = records.quantity("-", "Fv / D")
    P_total: float = records.quantity("W", "mean power required")
    iterations: int = records.quantity("", "SLSQP iterations of the accepted start")
    evaluations: int = records.quantity("", "model evaluations over all starts")
    converged: bool = records.quantity("", "SLSQP's success flag")
    fh_residual: float = records.quantity("-", "|Fh| / Fv at the optimum")
    message: str = records.quantity("", "SLSQP's message")
    wall_s: float = records.quantity("s", "wall time")
    Re: float | None = records.quantity("-", "the Reynolds number it was computed at, where chosen by the caller "
                                             "(design.json); null in a replay's summary", default=None)


def cost(m: ModelMetrics, w2_over_w1: float = W2_OVER_W1) -> float:
    """Eq. 22 with w1 = 1 N^2."""
    if m.Fv <= 0:
        return 1e12 * (1.0 - m.Fv)      # no vertical force: far worse than any feasible point
    return (1.0 / m.Fv) ** 2 + w2_over_w1 * (m.D / m.Fv) ** 2


def optimise_beta(evaluator: ModelEvaluator, beta_deg: float, starts=STARTS_DEG, w2_over_w1: float = W2_OVER_W1,
                  tol: float = FTOL) -> Optimum:
    """SLSQP from each start; the converged result with the lowest cost wins."""
    t0 = time.perf_counter()
    cache = {}
    lo = np.array([b[0] for b in BOUNDS_DEG]) / SCALE
    hi = np.array([b[1] for b in BOUNDS_DEG]) / SCALE

    def metrics(z):
        key = tuple(np.round(z, 13))
        if key not in cache:
            cache[key] = evaluator(np.clip(z, lo, hi) * SCALE, beta_deg)
        return cache[key]

    def cost_and_constraint(z) -> np.ndarray:
        m = metrics(z)
        return np.array([cost(m, w2_over_w1), m.Fh / max(abs(m.Fv), 1e-9)])

    def gradients(z) -> np.ndarray:
        """(2, 4): d(cost)/dz and d(constraint)/dz by central differences (one-sided at a bound)."""
        g = np.empty((2, 4))
        for i in range(4):
            up, down = z.copy(), z.copy()
            up[i] = min(z[i] + FD_STEP, hi[i])
            down[i] = max(z[i] - FD_STEP, lo[i])
            g[:, i] = (cost_and_constraint(up) - cost_and_constraint(down)) / (up[i] - down[i])
        return g

    best = None
    for start in starts:
        z0 = np.clip(np.array(start, dtype=float) / SCALE, lo, hi)
        res = minimize(lambda z: cost_and_constraint(z)[0], z0, jac=lambda z: gradients(z)[0], method="SLSQP",
                       bounds=list(zip(lo, hi)),
                       constraints=[{"type": "eq", "fun": lambda z: cost_and_constraint(z)[1],
                                     "jac": lambda z: gradients(z)[1]}],
                       options={"maxiter": MAXITER, "ftol": tol})
        z = np.clip(res.x, lo, hi)
        c = cost(metrics(z), w2_over_w1)
        # A later start wins only by more than the precision SLSQP reaches (TIE): starts that found the
        # same optimum are a tie, and the earlier one is kept, whatever the last digits of each say.
        if best is None or (bool(res.success), -c) > (best[0], -best[1] * (1 - TIE)):
            best = (bool(res.success), c, res, z)
    ok, _, res, z = best
    m = metrics(z)
    return Optimum(beta_deg=float(beta_deg), x_deg=tuple(float(v) for v in z * SCALE), cost=cost(m, w2_over_w1),
                   metrics=m, iterations=int(res.nit), evaluations=len(cache), converged=ok,
                   fh_residual=abs(m.Fh) / m.Fv if m.Fv > 0 else math.inf, message=str(res.message),
                   wall_s=time.perf_counter() - t0)


def optimise_all(betas_deg: Iterable[float], *, model: str = "paper", re: float = 18326.0, delta_t: float = 150.0,
                 w2_over_w1: float = W2_OVER_W1, progress: Callable[[int, int, str], None] | None = None) -> list:
    """Exp. 4 for every beta (deg); each beta also starts from the previous beta's optimum.

    Returns:
        one optimum per beta, in order.

    Raises:
        InputError: an unknown model name or a value out of range.
    """
    ev = ModelEvaluator(model=model, re=re, delta_t=delta_t)
    out, prev = [], None
    for i, b in enumerate(betas_deg):
        starts = STARTS_DEG if prev is None else (tuple(prev.x_deg),) + STARTS_DEG
        prev = optimise_beta(ev, b, starts=starts, w2_over_w1=w2_over_w1)
        out.append(prev)
        if progress is not None:
            progress(i + 1, len(betas_deg), f"exp4 optimised beta {b:g} deg")
    return out
