"""The insect-thorax model flown to its steady state (Sec. II.C, Fig. 4): periodic, or in a
stateful air (a wake that never repeats) statistical.

rig (ThoraxRig step loop) -> one beat at a time until the beat (in a stateful air: its 10-beat
phase average) stops changing -> the steady beat's
kinematic parameters (kinematic_fit), aerodynamic metrics (analysis) and energy balance.

The fitted flap harmonics are what the flapper's reference uses by default
(``models/flapper/flap_harmonics.json``, written by ``make harmonics``).
"""
from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.aero import AeroModel, WingWrench, check_model, get_model, model_label
from mjflap.errors import InputError, SimulationError, require_int, require_range, shown
from mjflap.geometry.kinematic_fit import (
    FlapFitRecord,
    FlapHarmonics,
    RotationFeatures,
    fit_flap_harmonics,
    reversal_phase_deg,
    rotation_features,
)
from mjflap.geometry.kinematics import HARMONICS_FILE, FlapTerm, WingMotion, flap_terms
from mjflap.geometry.wing import (
    AIR_DENSITY,
    AIR_VISCOSITY,
    DEFAULT_STRIPS,
    RHO_MAX,
    RHO_MIN,
    reduced_frequency,
    reynolds,
)
from mjflap.lab import analysis
from mjflap.output.atomic import SavedAsFolder, check_out_file, csv_text, write_text
from mjflap.output.versions import versions
from mjflap.resources import checkout_root
from mjflap.thorax.params import PARAMETER_UNITS, ThoraxParams
from mjflap.thorax.rig import ThoraxRecording, ThoraxRig

STEADY_TOLERANCE_DEG = 1e-3
"""deg: the state is steady once theta_f and theta_r change by less than this, at every step of
the beat, from one beat to the next."""
DEFAULT_PHYSICS = "paper"
"""The air the thorax flies in unless told otherwise: the paper's quasi-steady model."""
MAX_CYCLES = 300
"""Beats simulated before giving up on a steady state."""
STATEFUL_WINDOW_BEATS = 10
"""Beats phase-averaged per window in a stateful air (a vortex-lattice wake): its wake never
repeats exactly, so the beat carries a jitter that does not decay while the window means hold
still (docs/background/vortex-lattice.md, "Known limits"). There the steady state is a
statistical one, as a lab would measure it: the phase-averaged beat of the last window against
the window before."""
STATEFUL_TOLERANCE_DEG = 0.25
"""deg, the default tolerance in a stateful air, on the drift of the phase-averaged theta_f and
theta_r (RMS over the beat) from one window of ``STATEFUL_WINDOW_BEATS`` beats to the next. The
drift is held to this tolerance plus ``DRIFT_SIGMAS`` times what the beats' own jitter gives
(``window_drift``), an RMS over the beat rather than its maximum: the maximum change is an extreme
of every noisy step of the beat, which a tolerance passes only by chance."""
DRIFT_SIGMAS = 2.0
"""How many times the drift expected from jitter alone a steady stateful air may show."""
THORAX_MARKER = "thorax.json"
"""The file that marks a complete thorax folder (written last)."""
NO_AERO = "none"
"""``physics`` name for a wing in vacuum."""


@dataclass(frozen=True)
class EnergyBalance:
    """Cycle-mean power flows of the steady beat; every term is power leaving the drive or
    being dissipated, so drive = aero + damping + clamp when the balance closes.

    Attributes:
        drive: W, mean drive power, actuator torque x dtheta_e.
        aero: W, mean aerodynamic power required, -M . omega (Eq. 10, all three components).
        damping: W, mean viscous rotational loss, mu_r dtheta_r^2.
        clamp: W, mean loss in the clamp wall (its constraint torque against dtheta_r).
        mismatch: (drive - aero - damping - clamp) / drive.
    """
    drive: float
    aero: float
    damping: float
    clamp: float
    mismatch: float


@dataclass(frozen=True)
class PassiveRotation:
    """The passive rotation of the steady beat."""
    theta_r_down_deg: float = records.quantity("deg", "rotation angle held on the downstroke")
    theta_r_up_deg: float = records.quantity("deg", "rotation angle held on the upstroke")
    alpha_d_deg: float = records.quantity("deg", "angle of attack on the downstroke")
    alpha_u_deg: float = records.quantity("deg", "angle of attack on the upstroke")
    flatness_deg: float = records.quantity("deg", "how flat the plateaus are")
    flip_duration_T: float = records.quantity("T", "flip duration, fraction of the beat")
    phi_r_deg: float = records.quantity("deg", "Eq. 18's phase against theta_f's fundamental")
    measured_phase_deg: float | None = records.quantity("deg", "lead of the flip on the actual stroke reversals "
                                                               "(> 0 early; null without a flip)")


@dataclass(frozen=True)
class EnergyRecord:
    """The beat's energy balance, means over the averaged beats."""
    drive_W: float = records.quantity("W", "power the excitation joint puts in")
    aero_W: float = records.quantity("W", "power the air takes")
    damping_W: float = records.quantity("W", "power the rotation damper takes")
    clamp_W: float = records.quantity("W", "power the stiffness clamp takes")
    mismatch: float = records.quantity("-", "imbalance relative to the drive")


@dataclass(frozen=True)
class ThoraxWing:
    """The thorax wing as the blade elements saw it."""
    R: float = records.quantity("m", "wing length")
    mean_chord: float = records.quantity("m", "mean chord")
    S2: float = records.quantity("m^4", "second moment of area")
    strips: int = records.quantity("", "blade elements")


@dataclass(frozen=True)
class ThoraxRecord(records.Record):
    """The periodic steady beat of the insect-thorax model (``mjflap thorax``)."""
    SCHEMA: ClassVar[str] = "thorax"
    TITLE: ClassVar[str] = "thorax.json: the thorax model's steady beat (mjflap thorax --out/--json)"
    params: ThoraxParams = records.quantity("", "the thorax parameters (units in param_units)")
    param_units: dict[str, str] = records.quantity("", "the unit of each parameter")
    physics: str = records.quantity("", "the air")
    cycles: int = records.quantity("", "beats simulated")
    change_deg: float = records.quantity("deg", "change of the beat over the last window")
    tolerance_deg: float = records.quantity("deg", "the steady-state tolerance asked")
    averaged_beats: int = records.quantity("", "beats averaged into the steady beat")
    jitter_deg: float = records.quantity("deg", "beat-to-beat jitter of a stateful air")
    bound_deg: float = records.quantity("deg", "what change_deg was held to")
    f: float = records.quantity("Hz", "flapping frequency")
    T: float = records.quantity("s", "beat period")
    Re: float = records.quantity("-", "Reynolds number (Eq. 20)")
    K: float = records.quantity("-", "reduced frequency (Eq. 20)")
    Theta_f_deg: float = records.quantity("deg", "first-harmonic flap amplitude c_1")
    stroke_peak_deg: float = records.quantity("deg", "half the peak-to-peak flap angle")
    harmonics: FlapFitRecord = records.quantity("", "the flap angle's three-harmonic fit")
    flapper_harmonics: list[FlapTerm] = records.quantity("", "the same normalised for the flapper's Eq. 17")
    rotation: PassiveRotation | None = records.quantity("", "the passive rotation, or null without one")
    metrics: analysis.CycleMetrics | None = records.quantity("", "cycle metrics of the steady beat")
    energy: EnergyRecord = records.quantity("", "energy balance")
    wing: ThoraxWing = records.quantity("", "the wing")
    wall_s: float = records.quantity("s", "wall time")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")


@dataclass(frozen=True)
class ThoraxResult(SavedAsFolder):
    """The thorax model's steady state (periodic; statistical in a stateful air).

    Attributes:
        params: the model's parameters.
        physics: aero model name acting on the wing (``none``: vacuum).
        cycles: beats simulated, the steady one included.
        change_deg: deg, the last beat-to-beat change (max over the beat of theta_f, theta_r); in a
            stateful air the drift (RMS over the beat) of the phase-averaged beat from one window to
            the next.
        tolerance_deg: deg, the change below which the state counts as steady.
        averaged_beats: beats phase-averaged into ``steady`` (1; ``STATEFUL_WINDOW_BEATS`` in a
            stateful air, whose beats jitter).
        jitter_deg: deg, RMS over a window's beats and steps of theta_f and theta_r about the
            window's phase average, the smaller of the last two windows' (0 for a single beat;
            ``window_drift``).
        f: Hz, flapping frequency.
        Re: Reynolds number (Eq. 20) of the steady beat, with the thorax planform.
        K: reduced frequency (Eq. 20).
        harmonics: Eq. 17 fitted to the steady theta_f.
        rotation: plateaus, flip duration and phi_r of the steady theta_r.
        metrics: cycle-averaged aerodynamics of the steady beat (Eq. 21 with Theta_f = c_1); in a
            stateful air, averaged over the window's beats.
        energy: the steady beat's energy balance (over the window's beats in a stateful air).
        steady: the steady beat, every physics step; in a stateful air the phase average of the
            window's beats, with the last beat's wake snapshots.
        strips: the blade elements of the thorax planform.
        wall_s: s, wall-clock time of the simulation.
    """

    MARKER: ClassVar[str] = THORAX_MARKER
    params: ThoraxParams
    physics: str | AeroModel
    cycles: int
    change_deg: float
    tolerance_deg: float
    f: float
    Re: float
    K: float
    harmonics: FlapHarmonics
    rotation: RotationFeatures | None
    metrics: analysis.CycleMetrics | None
    energy: EnergyBalance
    steady: ThoraxRecording
    strips: object
    wall_s: float
    averaged_beats: int = 1
    jitter_deg: float = 0.0

    @property
    def bound_deg(self) -> float:
        """deg, what ``change_deg`` was held to (``drift_bound``)."""
        return drift_bound(self.tolerance_deg, self.jitter_deg, self.averaged_beats)

    @property
    def theta_f_deg(self) -> float:
        """Theta_f = c_1, deg."""
        return math.degrees(float(self.harmonics.c[0]))

    @property
    def flip_phase_deg(self) -> float | None:
        """deg, by how much the passive flip (theta_r's zero crossing) precedes the actual stroke
        reversals of the steady beat (> 0: early; ``reversal_phase_deg``); None without a flip.
        ``rotation.phi_r_deg`` is instead Eq. 18's phase against theta_f's fundamental."""
        if self.rotation is None:
            return None
        try:
            return reversal_phase_deg(self.steady.theta[:, 0], self.steady.theta[:, 1])
        except InputError:
            return None

    @property
    def stroke_peak_deg(self) -> float:
        """deg, half the peak-to-peak flap angle of the steady beat."""
        return math.degrees(0.5 * float(np.ptp(self.steady.theta[:, 0])))

    def record(self) -> ThoraxRecord:
        """thorax.json, the record of ``mjflap thorax --json`` (``mjflap schema thorax``)."""
        rot, e = self.rotation, self.energy
        return ThoraxRecord(
            params=self.params, param_units=dict(PARAMETER_UNITS), physics=model_label(self.physics),
            cycles=self.cycles, change_deg=self.change_deg, tolerance_deg=self.tolerance_deg,
            averaged_beats=self.averaged_beats, jitter_deg=self.jitter_deg, bound_deg=self.bound_deg,
            f=self.f, T=1.0 / self.f, Re=self.Re, K=self.K, Theta_f_deg=self.theta_f_deg,
            stroke_peak_deg=self.stroke_peak_deg, harmonics=self.harmonics.record(),
            flapper_harmonics=flap_terms(self.harmonics.normalised()),
            rotation=None if rot is None else PassiveRotation(
                theta_r_down_deg=rot.theta_r_down_deg, theta_r_up_deg=rot.theta_r_up_deg,
                alpha_d_deg=rot.alpha_d_deg, alpha_u_deg=rot.alpha_u_deg, flatness_deg=rot.flatness_deg,
                flip_duration_T=rot.flip_duration, phi_r_deg=rot.phi_r_deg, measured_phase_deg=self.flip_phase_deg),
            metrics=self.metrics,
            energy=EnergyRecord(drive_W=e.drive, aero_W=e.aero, damping_W=e.damping, clamp_W=e.clamp,
                                mismatch=e.mismatch),
            wing=ThoraxWing(R=self.strips.length, mean_chord=self.strips.mean_chord, S2=self.strips.S2,
                            strips=self.strips.n),
            wall_s=self.wall_s, versions=versions())

    def files(self) -> dict:
        """{name: text} of the output folder: thorax.json (``record``) and steady.csv (``steady_columns``)."""
        header, columns = steady_columns(self)
        return {"thorax.json": records.dumps(self.record()),
                "steady.csv": csv_text(header, columns)}


def _motion(rec: ThoraxRecording, beta: float = 0.0) -> WingMotion:
    """The recorded beat as a WingMotion; ``beta`` (rad) is the stroke plane's tilt, which F_v and
    F_h depend on."""
    z = np.zeros_like(rec.t)
    return WingMotion(t=rec.t, theta_f=rec.theta[:, 0], dtheta_f=rec.dtheta[:, 0], ddtheta_f=z,
                      theta_r=rec.theta[:, 1], dtheta_r=rec.dtheta[:, 1], ddtheta_r=z, f=rec.f, beta=beta)


def energy_balance(rec: ThoraxRecording, mu_r: float) -> EnergyBalance:
    """Cycle means over a recording of whole beats; see EnergyBalance."""
    thr, w = rec.theta[:, 1], rec.dtheta
    omega = np.stack([-np.sin(thr) * w[:, 0], w[:, 1], np.cos(thr) * w[:, 0]], axis=1)  # wing frame
    drive = float(np.mean(rec.drive_torque * rec.dtheta_e))
    aero = float(np.mean(-np.sum(rec.aero_moment * omega, axis=1)))
    damping = float(np.mean(mu_r * w[:, 1] ** 2))
    clamp = float(np.mean(-rec.clamp_torque * w[:, 1]))
    scale = abs(drive) if drive != 0 else 1.0
    return EnergyBalance(drive=drive, aero=aero, damping=damping, clamp=clamp,
                         mismatch=(drive - aero - damping - clamp) / scale)


def simulate_thorax(params: ThoraxParams | None = None, *, physics: str | AeroModel = DEFAULT_PHYSICS,
                    strips: int = DEFAULT_STRIPS, rho: float = AIR_DENSITY, nu: float = AIR_VISCOSITY,
                    tolerance_deg: float | None = None, max_cycles: int = MAX_CYCLES,
                    loop: str = "compiled", progress: Callable[[int, float], None] | None = None,
                    wake_frames: int = 0) -> ThoraxResult:
    """Fly the thorax model from rest, one beat at a time, until two successive beats differ by
    less than ``tolerance_deg`` everywhere (default ``STEADY_TOLERANCE_DEG``). In a stateful air
    (a wake) the beats jitter without end, so two successive windows of ``STATEFUL_WINDOW_BEATS``
    beats are compared instead, phase-averaged (default tolerance ``STATEFUL_TOLERANCE_DEG``), and
    the steady beat is the last window's average. ``progress(cycle, change_deg)`` is called after
    every beat when given (in a stateful air from the second window on). ``wake_frames``:
    snapshots per beat of a stateful air's wake, the steady beat's kept in ``steady.wake`` for the
    recording (the flight is the same bit for bit).

    Returns:
        the steady beat, its fitted kinematics, metrics and energy balance
        (``ThoraxResult.save(dir)`` writes the files of ``mjflap thorax --out``).

    Raises:
        InputError: a value outside its range (rho kg/m^3, nu m^2/s, tolerance deg, max_cycles), or an
            unknown physics name.
        SimulationError: no steady state (periodic; statistical in a stateful air) within
            ``max_cycles`` beats (naming the last change), or a diverging simulation.
    """
    start = time.perf_counter()
    params = params if params is not None else ThoraxParams()
    require_range("rho", rho, RHO_MIN, RHO_MAX, "kg/m^3")
    require_range("nu", nu, 0.0, 1.0, "m^2/s", lo_open=True)
    if tolerance_deg is not None:
        require_range("tolerance", tolerance_deg, 0.0, 90.0, "deg", lo_open=True)
    require_int("max_cycles", max_cycles, 2, 10000)
    require_int("wake_frames", wake_frames, 0, 1000, "per beat")
    if physics != NO_AERO:
        check_model(physics, "physics")
    aero = None if physics == NO_AERO else get_model(physics)
    window = STATEFUL_WINDOW_BEATS if aero is not None and aero.stateful else 1
    if tolerance_deg is None:
        tolerance_deg = STATEFUL_TOLERANCE_DEG if window > 1 else STEADY_TOLERANCE_DEG
    if window > 1 and max_cycles < 2 * window:
        raise InputError(f"max_cycles = {max_cycles} is outside the allowed range [{2 * window}, 10000] in a "
                         f"stateful air (two windows of {window} beats are compared)")
    rig = ThoraxRig(params)
    st = rig.strips(strips)
    beats: list[ThoraxRecording] = []
    change, jitter, cycle = math.inf, 0.0, 0
    while cycle < max_cycles:
        beats = beats[-(2 * window - 1):] + [rig.advance(1, aero, st, rho, loop=loop, wake_frames=wake_frames)]
        cycle += 1
        if len(beats) < 2 * window:
            if progress is not None and window > 1:
                progress(cycle, math.nan)        # still filling the first two windows
            continue
        if window == 1:
            change = float(np.degrees(np.max(np.abs(beats[1].theta - beats[0].theta))))
        else:
            change, jitter = window_drift(np.array([b.theta for b in beats[:window]]),
                                          np.array([b.theta for b in beats[window:]]))
        if progress is not None:
            progress(cycle, change)
        if change < drift_bound(tolerance_deg, jitter, window):
            break
    else:
        if window == 1:
            raise SimulationError(f"the thorax model did not reach a periodic steady state in {max_cycles} beats: "
                                  f"the last beat-to-beat change was {change:.3g} deg "
                                  f"(tolerance {tolerance_deg:g} deg)")
        raise SimulationError(f"the thorax model did not reach a statistical steady state in {max_cycles} beats: "
                              f"the last drift between {window}-beat phase averages was {change:.3g} deg RMS "
                              f"(bound {drift_bound(tolerance_deg, jitter, window):.3g} deg: tolerance "
                              f"{tolerance_deg:g} deg + {DRIFT_SIGMAS:g} x what its jitter alone gives)")
    last = beats[-window:]
    rec = _phase_average(last)
    whole = _concatenate(last)
    harmonics = fit_flap_harmonics(rec.theta[:, 0])
    try:
        rotation = rotation_features(rec.theta[:, 0], rec.theta[:, 1])
    except InputError:
        rotation = None     # no flip (e.g. in vacuum): nothing to parameterise
    theta_f = float(harmonics.c[0])
    metrics = None
    if aero is not None and theta_f > 0:
        series = analysis.force_series(WingWrench(whole.aero_force, whole.aero_moment),
                                       _motion(whole, math.radians(params.beta_deg)))
        metrics = analysis.cycle_metrics(series, st, rho, rec.f, theta_f)
    return ThoraxResult(params=params, physics=physics, cycles=cycle, change_deg=change, tolerance_deg=tolerance_deg,
                        f=rec.f, Re=reynolds(rec.f, theta_f, st, nu),
                        K=reduced_frequency(theta_f, st) if theta_f > 0 else math.inf,
                        harmonics=harmonics, rotation=rotation, metrics=metrics,
                        energy=energy_balance(whole, params.mu_r), steady=rec, strips=st,
                        wall_s=time.perf_counter() - start, averaged_beats=window, jitter_deg=jitter)


def drift_bound(tolerance_deg: float, jitter_deg: float, window: int) -> float:
    """deg, the largest change that counts as steady: ``tolerance_deg``, plus for windows of
    ``window`` > 1 beats ``DRIFT_SIGMAS`` times the drift their jitter alone gives,
    jitter_deg x sqrt(2 / window) (``window_drift``)."""
    return tolerance_deg + (DRIFT_SIGMAS * math.sqrt(2.0 / window) * jitter_deg if window > 1 else 0.0)


def window_drift(earlier, later) -> tuple[float, float]:
    """(drift, jitter), deg: the RMS over the beat of the change of the phase-averaged angles from
    one window of beats to the next, and the beats' RMS scatter about their own window's average,
    the smaller of the two windows' (a window still in the start-up transient scatters widely, and
    must not widen the bound that judges it). ``earlier``, ``later``: (W, n, k) rad, W beats of n
    steps of k angles. For independent beats jitter alone gives a drift of about
    jitter x sqrt(2 / W)."""
    a, b = np.asarray(earlier, float), np.asarray(later, float)
    ma, mb = a.mean(axis=0), b.mean(axis=0)
    drift = math.sqrt(float(np.mean((mb - ma) ** 2)))
    jitter = math.sqrt(min(float(np.mean((a - ma) ** 2)), float(np.mean((b - mb) ** 2))))
    return math.degrees(drift), math.degrees(jitter)


def _per_step_fields(rec: ThoraxRecording) -> list[str]:
    n = rec.t.shape[0]
    return [f.name for f in fields(rec) if isinstance(getattr(rec, f.name), np.ndarray)
            and getattr(rec, f.name).shape[:1] == (n,)]


def _phase_average(beats: list[ThoraxRecording]) -> ThoraxRecording:
    """The beats' per-step signals averaged step by step (one beat; the last beat's clock and wake)."""
    if len(beats) == 1:
        return beats[0]
    return replace(beats[-1], **{k: np.mean([getattr(b, k) for b in beats], axis=0)
                                 for k in _per_step_fields(beats[-1]) if k != "t"})


def _concatenate(beats: list[ThoraxRecording]) -> ThoraxRecording:
    """The beats as one recording of whole beats (for cycle means over all of them)."""
    if len(beats) == 1:
        return beats[0]
    return replace(beats[-1], **{k: np.concatenate([getattr(b, k) for b in beats])
                                 for k in _per_step_fields(beats[-1])})


def steady_columns(result: ThoraxResult) -> tuple[list, list]:
    """(header, columns) of steady.csv: one steady beat, angles in deg, aero in N and N m."""
    r = result.steady
    n = r.t.size
    return (["t_over_T", "theta_e_deg", "theta_f_deg", "theta_r_deg", "aero_Fx_N", "aero_My_Nm", "aero_Mz_Nm"],
            [np.arange(n) / n, np.degrees(r.theta_e), np.degrees(r.theta[:, 0]), np.degrees(r.theta[:, 1]),
             r.aero_force[:, 0], r.aero_moment[:, 1], r.aero_moment[:, 2]])


def harmonics_document(result: ThoraxResult) -> dict:
    """The flapper's default flap shape, as written to models/flapper/flap_harmonics.json."""
    return {
        "description": ("Default flap shape of the robotic flapper's reference (Eq. 17): the thorax model's steady "
                        "theta_f, fitted with three harmonics and put on the flapper's time origin (fundamental "
                        "phase pi/2). Written by `make harmonics` (mjflap thorax --write-harmonics FILE); do not edit "
                        "by hand."),
        "command": "mjflap thorax --write-harmonics models/flapper/flap_harmonics.json",
        "physics": model_label(result.physics),
        "thorax_params": records.to_json(result.params),
        "thorax_Theta_f_deg": result.theta_f_deg,
        "fit_residual_rms_deg": math.degrees(result.harmonics.residual_rms),
        "harmonics": [{"n": n + 1, "c_over_c1": a, "theta_n_rad": p}
                      for n, (a, p) in enumerate(result.harmonics.normalised())],
    }


def kinematics_table(result: ThoraxResult, *, harmonics: int | None = None):
    """The steady beat as a ``KinematicTable`` (every physics step, the closing row repeating the
    first; ``harmonics`` as the table's, default every one the steps hold) at the thorax's own
    frequency and stroke plane: the hand-off of the thorax's passive kinematics to the flapper
    (``run_flapper(kinematics=...)``, at the flapper's own frequency through its ``frequency``)."""
    from mjflap.geometry.kinematic_table import KinematicTable
    s = result.steady
    t = np.append(s.t - s.t[0], 1.0 / s.f)
    theta = np.vstack([s.theta, s.theta[:1]])
    dtheta = np.vstack([s.dtheta, s.dtheta[:1]])
    return KinematicTable(t=t, theta_f=theta[:, 0], theta_r=theta[:, 1], dtheta_f=dtheta[:, 0], dtheta_r=dtheta[:, 1],
                          beta_deg=float(result.params.beta_deg), harmonics=harmonics,
                          source=f"thorax steady beat ({model_label(result.physics)})")


def write_kinematics(result: ThoraxResult, path: str) -> str:
    """Write the steady beat as a kinematics table (CSV: t s, theta_f, theta_r rad, dtheta_f,
    dtheta_r rad/s; one beat, the last row the first's instant) at ``path``, atomically, after
    checking that it is one (``kinematics_table``). Returns the file's absolute path.

    Raises:
        InputError: the path cannot be written, or the beat is not a table the rig can fly.
        OutputError: the write failed (a full disk)."""
    full = check_kinematics_path(path)
    table = kinematics_table(result)
    rows = np.column_stack([table.t, table.theta_f, table.theta_r, table.dtheta_f, table.dtheta_r])
    write_text(full, csv_text(["t", "theta_f", "theta_r", "dtheta_f", "dtheta_r"], rows.T))
    return full


def check_kinematics_path(path: str) -> str:
    """Validate a ``write_kinematics`` target before the thorax flies; return its absolute path.

    Raises:
        InputError: as ``check_out_file``, or a name that does not end in .csv (what it holds)."""
    if not str(path).lower().endswith(".csv"):
        raise InputError(f"--write-kinematics {shown(path)} must name a .csv file (it writes a CSV table)")
    return check_out_file(os.path.abspath(path), "--write-kinematics")


def check_harmonics_path(path: str) -> str:
    """Validate a ``write_harmonics`` target before the thorax flies; return its absolute path.

    Raises:
        InputError: ``path`` lies inside the installed package's data (read-only by contract), is a
            folder, or cannot be written (probed with the temporary name ``write_text`` uses).
    """
    # A checkout's default harmonics file may be regenerated (make harmonics), nothing else of its
    # data; an installed wheel's never.
    if not str(path).lower().endswith(".json"):
        raise InputError(f"--write-harmonics {shown(path)} must name a .json file (it writes a JSON document)")
    full = os.path.abspath(path)
    own = checkout_root() is not None and os.path.realpath(full) == os.path.realpath(HARMONICS_FILE)
    return check_out_file(full, "--write-harmonics", data_ok=own)


def write_harmonics(result: ThoraxResult, path: str) -> str:
    """Write the fitted flap shape as a flap-harmonics file (atomically) at ``path``: the flapper's
    default is ``models/flapper/flap_harmonics.json`` of a checkout (``make harmonics``); the
    installed package's copy is read-only.

    Returns:
        the file's absolute path.

    Raises:
        InputError: as ``check_harmonics_path``.
        SimulationError: the beat has no flip (its flap shape is not insect-like).
        OutputError: the write failed (a full disk); the old file, if any, is as it was.
    """
    full = check_harmonics_path(path)
    if result.rotation is None:
        raise SimulationError("the thorax beat has no flip; its flap shape is not insect-like and is not written")
    write_text(full, json.dumps(harmonics_document(result), indent=2) + "\n")
    return full
