"""Identify the paper model's coefficients from simulated sensor data (Sec. III.C).

The paper's three steps, on "measurements" only (the beat-averaged wing-frame wrench from the
sensor pipeline and the encoder kinematics of each run):
1. dC1/dalpha: near mid-stroke theta_r is on its plateau (dtheta_r ~ 0), so F_x ~ C1(alpha*) F1
   with F1 = rho/2 dtheta_f |dtheta_f| sum r^2 c dr (Eq. 6). C1 = F_x / F1 (least squares over
   +-MID_STROKE_WINDOW of each mid-stroke) over the alpha* sweep; dC1/dalpha is the slope of a line
   through the origin (alpha in rad, from the encoder's theta_r there).
2. C2: with that slope fixed, the C2 whose model F_x best matches the measured F_x near the ends
   of the stroke (+-END_STROKE_WINDOW around each reversal), least squares over every run.
3. C_my: M_y = -C_my sum c dF is linear in C_my; least squares over whole beats.
The model predictions in steps 2-3 are passed through the same online and offline filters as the
measurements, so the fit compares like with like.

The sweep flies the nominal kinematics (Theta_f = 70 deg, phi_r = 0, delta_T = 150, Re 18,326)
with alpha* = 10..80 deg by 10 and 89; the paper swept 10..90, but alpha* = 90 is outside the
open bounds of Eqs. 23-25 the flapper accepts.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from mjflap import records
from mjflap.aero import PaperModel
from mjflap.geometry.kinematics import KinematicParams
from mjflap.geometry.wing import load_planform
from mjflap.lab import sensor
from mjflap.lab.imperfections import point_seed
from mjflap.lab.runner import RunConfig, RunResult, run_flapper

CALIBRATION_ALPHAS_DEG = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 89.0)
MID_STROKE_WINDOW = 0.05
"""Fraction of the beat on each side of mid-stroke used for C1."""
END_STROKE_WINDOW = 0.1
"""Fraction of the beat on each side of each reversal used for C2."""
C2_BOUNDS = (0.0, 3.0)


@dataclass(frozen=True)
class Calibration:
    """The paper model's coefficients identified from one physics model's "measurements".

    Attributes:
        physics: aero model that acted in the rig.
        dC1_dalpha: per rad, slope of C1(alpha*).
        C2: -, chord fraction of the velocity point p1.
        C_my: -, chord fraction of the force point p2.
        alphas_deg: (m,) deg, measured mid-stroke angle of attack of each run.
        C1: (m,) -, measured F_x / F1 at mid-stroke of each run.
        fx_residual_rms: N, RMS of measured minus calibrated-model F_x over whole beats.
        cycles: measured beats per run.
    """
    physics: str
    dC1_dalpha: float
    C2: float
    C_my: float
    alphas_deg: tuple
    C1: tuple
    fx_residual_rms: float
    cycles: int

    def record(self) -> CalibrationRecord:
        """The identification as summaries and compare.json record it."""
        return CalibrationRecord(physics=self.physics, dC1_dalpha=self.dC1_dalpha, C2=self.C2, C_my=self.C_my,
                                 alphas_deg=list(self.alphas_deg), C1=list(self.C1),
                                 fx_residual_rms_N=self.fx_residual_rms, cycles=self.cycles)


@dataclass(frozen=True)
class CalibrationRecord:
    """The paper model's coefficients identified from one air's measurements (Sec. IV.B)."""
    physics: str = records.quantity("", "the air that acted in the rig")
    dC1_dalpha: float = records.quantity("1/rad", "slope of C1(alpha*)")
    C2: float = records.quantity("-", "chord fraction of the velocity point p1")
    C_my: float = records.quantity("-", "chord fraction of the force point p2")
    alphas_deg: list[float] = records.quantity("deg", "measured mid-stroke angle of attack of each run")
    C1: list[float] = records.quantity("-", "measured F_x / F1 at mid-stroke of each run")
    fx_residual_rms_N: float = records.quantity("N", "RMS of measured minus calibrated-model F_x")
    cycles: int = records.quantity("", "measured beats per run")


@dataclass(frozen=True)
class Beat:
    """One flight's averaged beat, as the calibration needs it.

    Attributes:
        t_over_T: (N,) phase.
        F_x: (N,) N, measured normal force, wing frame.
        M_y: (N,) N m, measured moment about y_w at B.
        theta_r: (N,) rad; dtheta_f, dtheta_r: (N,) rad/s, encoder kinematics averaged the same way.
        f: Hz.
    """
    t_over_T: np.ndarray
    F_x: np.ndarray
    M_y: np.ndarray
    theta_r: np.ndarray
    dtheta_f: np.ndarray
    dtheta_r: np.ndarray
    f: float

    @classmethod
    def from_run(cls, run: RunResult) -> Beat:
        N = run.beat.t_over_T.size
        e = run.encoder
        return cls(t_over_T=run.beat.t_over_T, F_x=run.beat.measured["F_x"], M_y=run.beat.measured["M_y"],
                   theta_r=sensor.beat_average(e.theta_r, N), dtheta_f=sensor.beat_average(e.dtheta_f, N),
                   dtheta_r=sensor.beat_average(e.dtheta_r, N), f=run.f)

    @classmethod
    def from_point(cls, point: dict) -> Beat:
        """From a sweep point file with a stored beat (sweep.fly_point with beats=True)."""
        b = point["beat"]
        return cls(t_over_T=np.array(b["t_over_T"]), F_x=np.array(b["measured"]["F_x"]),
                   M_y=np.array(b["measured"]["M_y"]), theta_r=np.array(b["theta_r"]),
                   dtheta_f=np.array(b["dtheta_f"]), dtheta_r=np.array(b["dtheta_r"]), f=point["f"])


def _window(t_over_T, centres, half):
    d = np.abs(((t_over_T[:, None] - np.asarray(centres)[None, :]) + 0.5) % 1.0 - 0.5)
    return np.any(d <= half, axis=1)


def _filtered(x, beat: Beat):
    """The lab's online and offline filters applied to a model signal over one beat."""
    N = beat.t_over_T.size
    dt = 1.0 / (beat.f * N)
    x = sensor.first_order_lowpass(x, dt, sensor.ONLINE_CUTOFF_HZ, N)
    return sensor.zero_phase_lowpass(x, dt, sensor.OFFLINE_CUTOFF_BEATS * beat.f, N)


def _model_wrench(model: PaperModel, beat: Beat, strips, rho):
    return model.wrench(strips, rho, beat.theta_r, beat.dtheta_f, beat.dtheta_r)


def identify(beats: list, physics: str, strips, rho: float, cycles: int) -> Calibration:
    """The three steps on the averaged beats of the alpha* sweep (module docstring)."""
    s2 = float(np.sum(strips.r ** 2 * strips.c * strips.dr))
    alphas, c1 = [], []
    for beat in beats:
        mid = _window(beat.t_over_T, (0.0, 0.5), MID_STROKE_WINDOW)
        F1 = 0.5 * rho * beat.dtheta_f * np.abs(beat.dtheta_f) * s2
        fx = beat.F_x
        c1.append(float(np.sum(fx[mid] * F1[mid]) / np.sum(F1[mid] ** 2)))
        alphas.append(float(np.mean(math.pi / 2 - np.abs(beat.theta_r[mid]))))
    a, c = np.array(alphas), np.array(c1)
    slope = float(np.sum(a * c) / np.sum(a * a))

    def end_residual(c2):
        model = PaperModel(dc1_dalpha=slope, c2=c2, c_my=1.0)
        err = 0.0
        for beat in beats:
            end = _window(beat.t_over_T, (0.25, 0.75), END_STROKE_WINDOW)
            fx = _filtered(_model_wrench(model, beat, strips, rho).force[:, 0], beat)
            err += float(np.sum((beat.F_x[end] - fx[end]) ** 2))
        return err

    c2 = float(minimize_scalar(end_residual, bounds=C2_BOUNDS, method="bounded",
                               options={"xatol": 1e-5}).x)
    unit = PaperModel(dc1_dalpha=slope, c2=c2, c_my=1.0)
    num = den = 0.0
    fx_res = []
    for beat in beats:
        w = _model_wrench(unit, beat, strips, rho)
        my1 = _filtered(w.moment[:, 1], beat)
        num += float(np.sum(beat.M_y * my1))
        den += float(np.sum(my1 * my1))
        fx_res.append(beat.F_x - _filtered(w.force[:, 0], beat))
    return Calibration(physics=physics, dC1_dalpha=slope, C2=c2, C_my=num / den,
                       alphas_deg=tuple(np.degrees(a).tolist()), C1=tuple(c.tolist()),
                       fx_residual_rms=float(np.sqrt(np.mean(np.concatenate(fx_res) ** 2))),
                       cycles=int(cycles))


def calibrate(physics: str = "paper", *, cycles: int = 3, alphas_deg: Sequence[float] = CALIBRATION_ALPHAS_DEG,
              base: RunConfig | None = None, progress: Callable[[int, int], None] | None = None) -> Calibration:
    """Fly the alpha* sweep with ``physics`` as the rig's air and identify the coefficients.
    ``progress(i, n)`` is called after each run when given. Each flight has its own noise seed,
    derived from the physics and alpha* (``base.seed`` is not used).

    Returns:
        dC1/dalpha (1/rad), C2 and C_my identified from the simulated sensor's beats.

    Raises:
        InputError: an unknown physics name or a bad run configuration.
        SimulationError: a flight diverged.
    """
    base = base if base is not None else RunConfig()
    config = RunConfig(**{**base.__dict__, "cycles": int(cycles), "physics": physics, "model": "paper"})
    runs = []
    for i, alpha in enumerate(alphas_deg):
        seed = point_seed(f"calibration/{physics}/a{alpha:g}")
        runs.append(run_flapper(KinematicParams(alpha_d_deg=alpha, alpha_u_deg=alpha),
                                config=RunConfig(**{**config.__dict__, "seed": seed})))
        if progress is not None:
            progress(i + 1, len(alphas_deg))
    strips = load_planform(config.planform).strips(config.strips)
    return identify([Beat.from_run(r) for r in runs], physics, strips, config.rho, config.cycles)
