"""The identification flight: the wing's inertia about B from a small-amplitude multi-sine.

Before the tare's rest poses the lab flies, on the rig's own step loop and in the rig's own air,
one segment per mean rotation angle of ID_ROTATION_POSES_DEG (theta_f about 0): both hinges
driven at once by multi-sines of ID_AMPLITUDE_DEG peak on disjoint lines of the period
ID_PERIOD_S (flap: ID_FLAP_LINES, rotation: ID_ROTATION_LINES; Schroeder phases). Each segment
flies ID_SETTLE_PERIODS periods that are discarded, then ID_PERIODS that are read. From the
sensor (minus the tare's offset estimate, moved to B in the wing frame) and the encoders
(smoothed and differentiated as the flight's are) it fits by linear least squares the six
independent terms of the inertia tensor about B, J_B (wing frame),

    M_B + m c x g_w = J_B domega + omega x (J_B omega) - M_air,

with m, c the tare's mass and COM and g_w gravity in the wing frame from the encoder angles;
each segment's mean is removed from both sides (a constant offset per segment is not fitted).
The air's moment M_air is what the fit cannot know: it stays in the residual, except for the
part of it that the regressor explains, which leaks into J_B. The air's moment grows with the
square of the hinge rates and the inertial one with their rates of change, so the leak falls in
proportion to the amplitude at any frequency; the choice of ID_AMPLITUDE_DEG and ID_PERIOD_S,
with the leak and the residual measured, is in docs/background/measurement-chain.md.

Outputs: ``InertiaId`` (J_B (3, 3) kg m^2, the fit's standard errors, residual RMS N m, its
ratio to the RMS of the fitted moment, the condition number of the column-scaled regressor).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjflap import records
from mjflap.geometry.frames import wing_angular_acceleration, wing_angular_velocity, wing_to_world
from mjflap.geometry.kinematics import WingMotion
from mjflap.lab import imperfections, sensor

ID_ROTATION_POSES_DEG = (-60.0, 0.0, 60.0)
"""deg, the mean rotation angle of each segment (theta_f about 0): the flap axis lies along z_w
at 0 and turns towards x_w at +-60, so the segments together separate I_xx, I_zz and I_xz."""
ID_AMPLITUDE_DEG = 0.5
"""deg, the peak excursion of each hinge from its mean in a segment."""
ID_PERIOD_S = 0.1
"""s, the multi-sine period (a whole number of DAQ samples near it is flown)."""
ID_FLAP_LINES = (2, 3, 5)
"""harmonics of 1 / ID_PERIOD_S on which the flap hinge is driven."""
ID_ROTATION_LINES = (4, 6, 7)
"""harmonics on which the rotation hinge is driven (none shared with the flap's)."""
ID_SETTLE_PERIODS = 1
"""periods flown first in each segment and discarded (servo transients)."""
ID_PERIODS = 2
"""periods read in each segment."""
ID_CUTOFF_LINES = 20.0
"""the kinematics' and the moments' zero-phase low-pass, in multiples of 1 / ID_PERIOD_S: above
every product of two driven lines, below the encoder steps' noise."""
UNKNOWNS = ("I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz")
"""The fitted terms of J_B, in this order."""


@dataclass(frozen=True)
class Excitation:
    """One identification flight's excitation.

    Attributes:
        amplitude_deg: deg, peak excursion of each hinge from its mean.
        period_s: s, the multi-sine's nominal period.
        flap_lines, rotation_lines: harmonics of the period driven on each hinge.
        rotation_poses_deg: deg, mean rotation angle of each segment.
        settle_periods, periods: periods discarded and read per segment.
    """
    amplitude_deg: float = ID_AMPLITUDE_DEG
    period_s: float = ID_PERIOD_S
    flap_lines: tuple = ID_FLAP_LINES
    rotation_lines: tuple = ID_ROTATION_LINES
    rotation_poses_deg: tuple = ID_ROTATION_POSES_DEG
    settle_periods: int = ID_SETTLE_PERIODS
    periods: int = ID_PERIODS


def multisine(lines, amplitude: float, t, period: float):
    """(value, rate, acceleration), each (n,), of an equal-amplitude multi-sine on ``lines``
    (harmonics of 1 / ``period`` s) with Schroeder phases, scaled so its peak over a period is
    ``amplitude`` (units of it; per s, per s^2). t: (n,) s."""
    lines = np.asarray(lines, dtype=float)
    k = np.arange(1, lines.size + 1)
    phase = -math.pi * k * (k - 1) / lines.size
    w = 2.0 * math.pi * lines / period
    grid = np.linspace(0.0, period, 4096, endpoint=False)
    peak = float(np.max(np.abs(np.sin(np.outer(grid, w) + phase).sum(axis=1))))
    a = amplitude / peak
    arg = np.outer(np.asarray(t, dtype=float), w) + phase
    return a * np.sin(arg).sum(axis=1), a * (np.cos(arg) * w).sum(axis=1), -a * (np.sin(arg) * w**2).sum(axis=1)


def segment_samples(sample_interval: float, excitation: Excitation = Excitation()) -> int:
    """DAQ samples of one segment at ``sample_interval`` s (the flight holds one segment at a time)."""
    per = max(1, int(round(excitation.period_s / sample_interval)))
    return per * (excitation.settle_periods + excitation.periods)


def segment_reference(excitation: Excitation, pose_deg: float, dt: float, substeps: int, beta: float) -> WingMotion:
    """The servo reference of one segment at the physics step ``dt`` s: settle + read periods of
    the multi-sines about (0, ``pose_deg``), a whole number of DAQ samples per period."""
    n_period = substeps * max(1, int(round(excitation.period_s / (dt * substeps))))
    period = n_period * dt
    t = np.arange((excitation.settle_periods + excitation.periods) * n_period) * dt
    amp = math.radians(excitation.amplitude_deg)
    f = multisine(excitation.flap_lines, amp, t, period)
    r = multisine(excitation.rotation_lines, amp, t, period)
    return WingMotion(t=t, theta_f=f[0], dtheta_f=f[1], ddtheta_f=f[2], theta_r=r[0] + math.radians(pose_deg),
                      dtheta_r=r[1], ddtheta_r=r[2], f=1.0 / period, beta=beta)


def regressor(motion: WingMotion) -> np.ndarray:
    """(n, 3, 6) d(J_B domega + omega x J_B omega) / d(UNKNOWNS) along ``motion``, wing frame."""
    w = wing_angular_velocity(motion.theta_r, motion.dtheta_f, motion.dtheta_r)
    dw = wing_angular_acceleration(motion.theta_r, motion.dtheta_f, motion.dtheta_r, motion.ddtheta_f,
                                   motion.ddtheta_r)
    out = np.zeros((w.shape[0], 3, 6))
    for j in range(6):
        E = np.zeros((3, 3))
        a, b = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))[j]
        E[a, b] = E[b, a] = 1.0
        out[:, :, j] = dw @ E.T + np.cross(w, w @ E.T)
    return out


def _tensor(x) -> np.ndarray:
    xx, yy, zz, xy, xz, yz = x
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True)
class InertiaId:
    """What the identification flight found.

    Attributes:
        inertia_B: (3, 3) kg m^2, J_B identified, wing frame.
        std_error: (6,) kg m^2, the least-squares standard error of each of UNKNOWNS.
        residual_rms: N m, RMS of the fit's moment residual (all three components, all segments).
        residual_ratio: that RMS over the RMS of the fitted moment J_B domega + omega x J_B omega.
        condition: condition number of the regressor with unit-norm columns.
        excitation: what was flown.
        frequencies_hz: (flap, rotation) the lines' frequencies flown, Hz.
        duration_s: s, the flight's length, settling included.
    """
    inertia_B: np.ndarray
    std_error: np.ndarray
    residual_rms: float
    residual_ratio: float
    condition: float
    excitation: Excitation
    frequencies_hz: tuple
    duration_s: float


def fit(Phi, y):
    """Least squares ``y`` (k, 3) N m = ``Phi`` (k, 3, 6) x over all samples.
    Returns (x (6,) kg m^2, std error (6,), residual RMS N m, residual / fitted RMS, condition)."""
    A = np.asarray(Phi, dtype=float).reshape(-1, 6)
    b = np.asarray(y, dtype=float).reshape(-1)
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    As = A / scale
    xs, *_ = np.linalg.lstsq(As, b, rcond=None)
    x = xs / scale
    r = b - A @ x
    dof = max(1, b.size - 6)
    s = np.linalg.svd(As, compute_uv=False)
    cov = (r @ r / dof) * np.linalg.inv(As.T @ As)
    fitted = A @ x
    return (x, np.sqrt(np.diag(cov)) / scale, float(np.sqrt(np.mean(r**2))),
            float(np.sqrt(np.mean(r**2)) / max(np.sqrt(np.mean(fitted**2)), 1e-300)), float(s[0] / s[-1]))


def identify(rig, physics, strips, rho, substeps, bias: imperfections.FTBias, bias_estimate, mass: float, com,
             seed: int, t_end: float, noise: bool = True, excitation: Excitation = Excitation()) -> InertiaId:
    """Fly the identification flight on ``rig`` in ``physics`` (module docstring), read by the
    sensor with the run's offset ``bias`` (its own noise stream of ``seed``), over the times
    that end at ``t_end`` s (before the tare's rest poses), and fit J_B given the tare's ``mass``
    kg and ``com`` (3,) m and ``bias_estimate`` (6,) [N, N m], site frame."""
    dt = rig.timestep
    rng = imperfections.stream(seed, imperfections.INERTIA_ID_STREAM)
    pos, rot = rig.sensor_mount()
    c = np.asarray(com, dtype=float)
    refs = [segment_reference(excitation, p, dt, substeps, rig.beta) for p in excitation.rotation_poses_deg]
    duration = sum(r.t.size for r in refs) * dt
    t0 = t_end - duration
    Phi, Y = [], []
    for ref in refs:
        rec = rig.run(ref, physics, strips, rho, substeps=substeps)
        raw = imperfections.ft_reading(rec.sensor_force, rec.sensor_torque, t0 + rec.t, bias, rng, noise=noise)
        t0 += ref.t.size * dt
        n_period = ref.t.size // (excitation.settle_periods + excitation.periods) // substeps
        keep = slice(excitation.settle_periods * n_period, None)
        enc = sensor.encoder_reading(rec.theta)[keep]
        f0 = ref.f
        cut = ID_CUTOFF_LINES * f0
        motion = sensor.encoder_motion(enc[:, 0], enc[:, 1], rec.timestep, f0, rig.beta,
                                       cutoff_beats=ID_CUTOFF_LINES)
        wrench = sensor.site_to_wing(raw[keep] - np.asarray(bias_estimate), pos, rot)
        R_ow = wing_to_world(rig.beta, motion.theta_f, motion.theta_r)
        g_w = np.einsum("nji,j->ni", R_ow, np.array([0.0, 0.0, -sensor.GRAVITY]))
        y = wrench.moment + np.cross(mass * c, g_w)
        y = sensor.periodic_derivatives(y, rec.timestep, cut)[0]
        phi = sensor.periodic_derivatives(regressor(motion), rec.timestep, cut)[0]
        Phi.append(phi - phi.mean(axis=0))
        Y.append(y - y.mean(axis=0))
    x, se, rms, ratio, cond = fit(np.concatenate(Phi), np.concatenate(Y))
    fl = tuple(float(k * refs[0].f) for k in excitation.flap_lines)
    rl = tuple(float(k * refs[0].f) for k in excitation.rotation_lines)
    return InertiaId(inertia_B=_tensor(x), std_error=se, residual_rms=rms, residual_ratio=ratio, condition=cond,
                     excitation=excitation, frequencies_hz=(fl, rl), duration_s=duration)


@dataclass(frozen=True)
class InertiaIdRecord:
    """The identification flight's result (lab/inertia_id.py)."""
    inertia_about_B_kg_m2: list[list[float]] = records.quantity("kg m^2", "identified inertia about B, wing frame")
    std_error_kg_m2: list[float] = records.quantity("kg m^2", "least-squares standard error of I_xx, I_yy, I_zz, "
                                                              "I_xy, I_xz, I_yz")
    diagonal_error: list[float] = records.quantity("-", "identified / true - 1 of the diagonal about B")
    product_error_kg_m2: list[float] = records.quantity("kg m^2", "identified - true I_xy, I_xz, I_yz about B")
    residual_rms_N_m: float = records.quantity("N m", "RMS moment residual of the fit")
    residual_ratio: float = records.quantity("-", "that RMS over the RMS of the fitted inertial moment")
    condition: float = records.quantity("-", "condition number of the column-scaled regressor")
    amplitude_deg: float = records.quantity("deg", "peak excursion of each hinge")
    flap_lines_Hz: list[float] = records.quantity("Hz", "frequencies driven on the flap hinge")
    rotation_lines_Hz: list[float] = records.quantity("Hz", "frequencies driven on the rotation hinge")
    rotation_poses_deg: list[float] = records.quantity("deg", "mean rotation angle of each segment")
    duration_s: float = records.quantity("s", "length of the identification flight")


def record(result: InertiaId, true_inertia_B) -> InertiaIdRecord:
    """``result`` as outputs record it, with its errors against the simulator's ``true_inertia_B`` (3, 3)."""
    J, T = np.asarray(result.inertia_B), np.asarray(true_inertia_B, dtype=float)
    idx = ((0, 1), (0, 2), (1, 2))
    return InertiaIdRecord(
        inertia_about_B_kg_m2=J.tolist(), std_error_kg_m2=np.asarray(result.std_error).tolist(),
        diagonal_error=(np.diag(J) / np.diag(T) - 1).tolist(),
        product_error_kg_m2=[float(J[a, b] - T[a, b]) for a, b in idx],
        residual_rms_N_m=result.residual_rms, residual_ratio=result.residual_ratio, condition=result.condition,
        amplitude_deg=result.excitation.amplitude_deg, flap_lines_Hz=list(result.frequencies_hz[0]),
        rotation_lines_Hz=list(result.frequencies_hz[1]),
        rotation_poses_deg=list(result.excitation.rotation_poses_deg), duration_s=result.duration_s)
