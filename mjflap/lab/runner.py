"""One virtual experiment on the robotic flapper, end to end.

kinematics -> rig step loop -> recording -> instrument -> sensor pipeline -> analysis.
"measured" metrics come only from the simulated sensor and encoders; "model" metrics are the
analysis model evaluated on the encoder kinematics, as in Figs. 6-11.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from mjflap import records
from mjflap.aero import AeroModel, WingWrench, get_model, model_label
from mjflap.errors import InputError, SimulationError, named, require_int, require_range
from mjflap.geometry.kinematic_fit import reversal_phase_deg
from mjflap.geometry.kinematic_table import KinematicTable
from mjflap.geometry.kinematics import KinematicParams, KinematicsRecord, WingMotion, beat_reference, reference_motion
from mjflap.geometry.wing import (
    AIR_DENSITY,
    AIR_VISCOSITY,
    DEFAULT_PLANFORM,
    DEFAULT_STRIPS,
    RHO_MAX,
    RHO_MIN,
    frequency_for_reynolds,
    load_planform,
    reduced_frequency,
    reynolds,
)
from mjflap.lab import analysis, imperfections, sensor
from mjflap.lab.belief import DEFAULT_LAB, load_lab
from mjflap.lab.imperfections import ft_reading
from mjflap.lab.inertia_id import segment_samples
from mjflap.lab.rig import FlapperRig, timing_for
from mjflap.lab.tare import LabRecord, hold_samples, inertia_id_runs, prepare_lab, tare_runs
from mjflap.output.atomic import SavedAsFolder, csv_text
from mjflap.output.versions import versions

F_MIN_HZ, F_MAX_HZ = 0.05, 20.0
"""Hz, flapping frequencies the rig flies: up to F_MAX_HZ the servos (natural frequencies ~420-490
rad/s) track the Eq. 18 flip (20 f rad/s) within TRACKING_LIMIT_DEG (docs/validation.md); below
F_MIN_HZ a run needs millions of steps."""
RUN_MARKER = "run.json"
"""The file that marks a complete run folder (written last)."""
TRACKING_LIMIT_DEG = {"flap": 0.5, "rot": 1.0}
"""RMS servo tracking error beyond which a run is refused as not flying the commanded kinematics."""


BYTES_PER_STEP = 160
"""B of memory per physics step of the one beat of commands a run keeps (reference motion,
servo feed-forward, commands), from the tracemalloc peak (docs/reliability.md); with
BYTES_PER_MEASURED_SAMPLE's margin ``estimate_memory`` bounds the peak, within twice it
(tests/test_runner.py)."""
BYTES_PER_MEASURED_SAMPLE = 800
"""B of memory per DAQ sample of the measured beats: the rig's record, the instrument's reading,
the whole-record spectral pipeline and the model: the tracemalloc peak with a margin (docs/reliability.md)."""


def estimate_memory(samples_per_cycle: int, substeps: int, cycles: int, tare_samples: int = 0) -> float:
    """B, the peak memory a run needs: one beat of physics steps plus the measured beats'
    samples (settling beats are flown but not recorded), plus, when the lab tares, one held pose
    or identification segment of ``tare_samples`` DAQ samples (``tare.hold_samples``,
    ``inertia_id.segment_samples``; flown while the flight's record is held; a few MB at most, so
    it matters only to the smallest runs)."""
    per_sample = BYTES_PER_STEP * substeps + BYTES_PER_MEASURED_SAMPLE
    return float(BYTES_PER_STEP * samples_per_cycle * substeps + BYTES_PER_MEASURED_SAMPLE * samples_per_cycle * cycles
                 + per_sample * tare_samples)


def _cgroup_memory_files(proc_cgroup: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup") -> list:
    """The memory-limit files of this process's cgroup and of each of its ancestors (cgroup v2
    ``memory.max``, v1 ``memory.limit_in_bytes``): a limit set on any of them (a container, a Slurm
    job's ``--mem``) bounds the process."""
    paths = []
    try:
        with open(proc_cgroup) as fh:
            lines = fh.read().splitlines()
    except OSError:
        lines = []
    for line in lines + ["0::/"]:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        controllers, where = parts[1], parts[2].strip() or "/"
        if controllers == "":
            base, name = root, "memory.max"
        elif "memory" in controllers.split(","):
            base, name = os.path.join(root, "memory"), "memory.limit_in_bytes"
        else:
            continue
        node = where.strip("/")
        while True:
            path = os.path.join(base, node, name) if node else os.path.join(base, name)
            if path not in paths:
                paths.append(path)
            if not node:
                break
            node = os.path.dirname(node)
    if os.path.join(root, "memory", "memory.limit_in_bytes") not in paths:
        paths.append(os.path.join(root, "memory", "memory.limit_in_bytes"))
    return paths


def memory_bound(max_memory_gb: float | None = None) -> float:
    """B, the most memory a run may need: ``max_memory_gb`` GB, or half of the memory this process
    may use: the least of the machine's physical memory, its cgroup's limit (a container's
    ``memory.max``) and the address-space limit (``ulimit -v``); 4 GB where none can be read."""
    if max_memory_gb is not None:
        return float(max_memory_gb) * 1e9
    limits = []
    try:
        limits.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    for path in _cgroup_memory_files():
        try:
            with open(path) as fh:
                text = fh.read().strip()
            if text.isdigit():
                limits.append(int(text))
        except OSError:
            pass
    try:
        import resource
        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            limits.append(soft)
    except (ImportError, OSError, ValueError):
        pass
    return 0.5 * min(limits) if limits else 4e9


@dataclass(frozen=True)
class RunConfig:
    """How a run is performed (everything but the kinematics).

    Attributes:
        re: Reynolds number of Eq. 20; fixes f through f Theta_f.
        cycles: measured beats (averaged).
        settle_cycles: beats flown and discarded first (servo and filter settling).
        strips: blade elements.
        seed: seeds the sensor noise.
        rho: kg/m^3, air density.
        nu: m^2/s, kinematic viscosity.
        physics: the aero model acting in the rig: a spec (``mjflap.aero.get_model``) or an instance.
        model: the aero model the measurements are compared with: a spec or an instance.
        planform: path of the planform table.
        max_memory_gb: GB, refuse runs whose estimated memory (``estimate_memory``) exceeds
            this; None: half of what the process may use (``memory_bound``: the least of physical
            memory, its cgroup's limit and ``ulimit -v``).
        lab: path of the lab file: the lab's CAD estimate of the wing's mass properties (lab/belief.py);
            or that file's content (``belief.lab_content``), as a sweep task carries it to a worker.
        tare: run the tare (lab/tare.py): identify mass and COM from the sensor at rest; otherwise the
            lab keeps the CAD mass and COM (the rest poses still zero the sensor's offset).
        inertia_id: fly the identification flight before the tare's rest poses (lab/inertia_id.py) and
            use the inertia about B it finds; otherwise the lab keeps the CAD inertia. Only where the
            lab tares and has a lab file (not with ``lab_truth``).
        lab_truth: the lab uses the simulator's own mass properties instead of the lab file.
        ft_bias: the F/T sensor has an offset that drifts after the tare (lab/imperfections.py).
        ft_noise: the F/T sensor's white noise and quantisation (off: exact readings plus the offset).
    """
    re: float = 18326.0
    cycles: int = 10
    settle_cycles: int = 2
    strips: int = DEFAULT_STRIPS
    seed: int = 0
    rho: float = AIR_DENSITY
    nu: float = AIR_VISCOSITY
    physics: str | AeroModel = "paper"
    model: str | AeroModel = "paper"
    planform: str = DEFAULT_PLANFORM
    max_memory_gb: float | None = None
    lab: str | dict = DEFAULT_LAB
    tare: bool = True
    inertia_id: bool = True
    lab_truth: bool = False
    ft_bias: bool = True
    ft_noise: bool = True

    def __post_init__(self):
        if self.max_memory_gb is not None:
            require_range("max_memory_gb", self.max_memory_gb, 0.01, 1e6, "GB")
        require_range("re", self.re, 0.0, 1e7, lo_open=True)
        require_range("rho", self.rho, RHO_MIN, RHO_MAX, "kg/m^3")
        require_range("nu", self.nu, 0.0, 1.0, "m^2/s", lo_open=True)
        for name, lo, hi in (("cycles", 1, 1000), ("settle_cycles", 1, 100), ("strips", 1, 10000),
                             ("seed", 0, 2**63 - 1)):
            require_int(name, getattr(self, name), lo, hi)
        get_model(self.physics)
        get_model(self.model)
        for name in ("tare", "inertia_id", "lab_truth", "ft_bias", "ft_noise"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} = {getattr(self, name)!r} must be true or false")

    @classmethod
    def ideal_lab(cls, **kw: Any) -> RunConfig:
        """The ideal lab of ``--lab-truth``: the simulator's mass properties, no F/T offset or drift."""
        return cls(**{"lab_truth": True, "ft_bias": False, **kw})


@dataclass(frozen=True)
class BeatAverage:
    """The ensemble-averaged beat, measured and model.

    Attributes:
        t_over_T: (N,) phase in the beat, 0..1.
        measured: {name: (N,)} F_x, F_z (N), M_y, M_z (N m, about B), L, D (N).
        model: the same names, from the analysis model.
    """
    t_over_T: np.ndarray
    measured: dict
    model: dict


@dataclass(frozen=True)
class RunTrace:
    """A run's measured beats, sample by sample.

    Attributes:
        t: (n,) s, simulation time.
        theta: (n, 2) rad, true joint angles (flap, rotation).
        dtheta: (n, 2) rad/s, true joint rates.
        reference: (n, 2) rad, servo references.
        raw_sensor: (n, 6) N, N m, the F/T reading (noise, quantisation), sensor-site frame.
        measured: the processed aerodynamic wrench, wing frame, about B.
        model: the analysis model's wrench on the encoder kinematics.
        truth: the aerodynamic wrench the rig applied, wing frame, about B.
        series_measured, series_model: L, D, F_v, F_h, powers of the two.
        sensor_pos: (3,) m, sensor site in the wing frame; sensor_rot: (3, 3) site to wing.
        strips: the blade elements.
        wake: ``lab.step_loop.WakeFrame``s of a stateful air over the measured beats (``run_flapper``'s
            ``wake_frames``; empty otherwise).
    """
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    reference: np.ndarray
    raw_sensor: np.ndarray
    measured: object
    model: object
    truth: object
    series_measured: object
    series_model: object
    sensor_pos: np.ndarray
    sensor_rot: np.ndarray
    strips: object
    wake: tuple = ()

    @property
    def raw_in_wing_frame(self):
        """The raw F/T reading as a wrench on the wing, wing frame about B (``sensor.site_to_wing``)."""
        return sensor.site_to_wing(self.raw_sensor, self.sensor_pos, self.sensor_rot)


@dataclass(frozen=True)
class TrackingRms:
    """RMS of encoder - reference over the measured beats."""
    flap: float = records.quantity("deg", "flap hinge")
    rot: float = records.quantity("deg", "rotation hinge")


@dataclass(frozen=True)
class RotationPhase:
    """When the wing rotates, relative to the stroke reversal."""
    forcing_deg: float | None = records.quantity("deg", "phi_r of Eq. 18 (null for a table's flight)")
    measured_deg: float | None = records.quantity("deg", "lead of the rotation's zero crossing on the actual "
                                                         "stroke reversal (encoder beat; > 0 early; null if none)")


@dataclass(frozen=True)
class SensorSpec:
    """The simulated instruments and filters (Sec. III.A)."""
    force_resolution_N: float = records.quantity("N", "F/T force resolution", default=sensor.FORCE_RESOLUTION)
    torque_resolution_Nm: float = records.quantity("N m", "F/T torque resolution", default=sensor.TORQUE_RESOLUTION)
    force_noise_N: float = records.quantity("N", "1-sigma force noise", default=sensor.FORCE_NOISE)
    torque_noise_Nm: float = records.quantity("N m", "1-sigma torque noise", default=sensor.TORQUE_NOISE)
    encoder_resolution_rad: float = records.quantity("rad", "encoder step", default=sensor.ENCODER_RESOLUTION)
    online_cutoff_Hz: float = records.quantity("Hz", "online first-order low-pass", default=sensor.ONLINE_CUTOFF_HZ)
    offline_cutoff_Hz: float = records.quantity("Hz", "offline zero-phase Butterworth (15 f)", default=0.0)


DRIFT_SHARE_NOTICE = 0.05
"""The expected drift share (``SensorDrift.share``) above which ``mjflap run`` says the measured
forces are as much the sensor's drift as the air's."""


@dataclass(frozen=True)
class SensorDrift:
    """How much of the measured force the F/T sensor's drift after the tare may be, expected from
    its specification: a slow beat's small air loads meet a long flight's large drift."""
    expected_N: float = records.quantity("N", "1-sigma offset drift of a force axis at the measured beats' middle")
    air_force_N: float = records.quantity("N", "the analysis model's larger of mean lift and mean |drag|")
    share: float = records.quantity("-", "expected_N / air_force_N", nullable=True)


def sensor_drift(f: float, config: RunConfig, model: analysis.CycleMetrics) -> SensorDrift:
    """The expected drift of a flight at ``f`` Hz of ``config`` against its air loads (``model``'s
    metrics); none without an F/T offset (``config.ft_bias`` off)."""
    middle = (config.settle_cycles + 0.5 * config.cycles) / f
    expected = imperfections.expected_force_drift(middle) if config.ft_bias else 0.0
    air = max(abs(model.L), abs(model.D))
    return SensorDrift(expected_N=expected, air_force_N=air, share=expected / air if air > 0 else float("nan"))


@dataclass(frozen=True)
class RunRecord(records.Record):
    """One flight of the virtual flapper, measured as the lab did (``mjflap run``)."""
    SCHEMA: ClassVar[str] = "run"
    TITLE: ClassVar[str] = "run.json: a flight of the virtual flapper (mjflap run --out/--json)"
    params: KinematicsRecord | None = records.quantity("", "the Eqs. 17-18 kinematics flown; null for a "
                                                           "table's flight")
    kinematics: dict | None = records.quantity("", "the measured beat flown (KinematicTable.describe()), or null")
    config: dict = records.quantity("", "RunConfig's fields, the models by name")
    physics: str = records.quantity("", "the air the rig flew in")
    model_name: str = records.quantity("", "the analysis model")
    f: float = records.quantity("Hz", "flapping frequency")
    T: float = records.quantity("s", "beat period")
    Re: float = records.quantity("-", "Reynolds number (Eq. 20)")
    K: float = records.quantity("-", "reduced frequency (Eq. 20)")
    sample_rate: float = records.quantity("Hz", "DAQ rate")
    physics_rate: float = records.quantity("Hz", "physics steps per second")
    tracking_rms_deg: TrackingRms = records.quantity("deg", "servo tracking")
    measured: analysis.CycleMetrics = records.quantity("", "metrics from the simulated sensor")
    model: analysis.CycleMetrics = records.quantity("", "metrics of the analysis model on the encoder kinematics")
    sensor: SensorSpec = records.quantity("", "the instruments")
    wall_s: float = records.quantity("s", "wall time of the run")
    lab: LabRecord | None = records.quantity("", "the lab's state: mass properties, truth, tare")
    rotation_phase: RotationPhase = records.quantity("", "rotation timing")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")
    sensor_drift: SensorDrift | None = records.quantity("", "the F/T drift expected against the air loads "
                                                        "(null in a run.json of mjflap before 0.3)", default=None)


@dataclass(frozen=True)
class RunResult(SavedAsFolder):
    """A finished run.

    Attributes:
        params: the kinematics flown.
        config: how it was flown.
        f: Hz, flapping frequency.
        Re: Reynolds number (Eq. 20) of the run.
        K: reduced frequency (Eq. 20).
        sample_rate: Hz, DAQ rate; the physics ran ``substeps`` steps per sample.
        substeps: physics steps per sample.
        tracking_rms_deg: {"flap", "rot"} deg, RMS of encoder - reference over the measured beats.
        measured: metrics from the simulated sensor.
        model: metrics of the analysis model on the encoder kinematics.
        beat: the averaged beat.
        encoder: the encoder kinematics over the measured beats, smoothed at 40 f and
            differentiated (rad, rad/s, rad/s^2).
        encoder_angles: (n, 2) rad, the raw quantised encoder readings (flap, rotation) over the
            measured beats.
        wall_s: s, wall time of the run.
        trace: the measured beats sample by sample (for recordings and plots): the rig's own
            record, the raw sensor reading and the processed and model wrenches.
        lab: the lab's state (``lab.tare.LabState``): its mass properties, the truth, the tare.
        rotation_phase: {"forcing_deg": phi_r of Eq. 18, "measured_deg": the phase by which the
            rotation's zero crossing leads the actual stroke reversal (encoder beat; > 0 early)};
            forcing_deg is None for a table's flight.
        kinematics: the measured beat flown (``KinematicTable``), or None for Eqs. 17-18; then
            ``params`` holds only its Theta_f and beta.
    """

    MARKER: ClassVar[str] = RUN_MARKER
    params: KinematicParams
    config: RunConfig
    f: float
    Re: float
    K: float
    sample_rate: float
    substeps: int
    tracking_rms_deg: dict
    measured: analysis.CycleMetrics
    model: analysis.CycleMetrics
    beat: BeatAverage = field(repr=False)
    encoder: WingMotion = field(repr=False)
    encoder_angles: np.ndarray = field(repr=False, default=None)
    wall_s: float = 0.0
    trace: RunTrace = field(repr=False, default=None)
    lab: object = field(repr=False, default=None)
    rotation_phase: dict = field(default=None)
    kinematics: KinematicTable | None = None

    def sensor_drift(self) -> SensorDrift:
        """The F/T drift expected over this flight against its air loads (``sensor_drift``)."""
        return sensor_drift(self.f, self.config, self.model)

    def record(self) -> RunRecord:
        """run.json, the record of ``mjflap run --json`` (``mjflap schema run``)."""
        return RunRecord(
            params=None if self.kinematics is not None else self.params.record(),
            kinematics=None if self.kinematics is None else self.kinematics.describe(),
            config={**{f.name: getattr(self.config, f.name) for f in fields(self.config)},
                    "physics": model_label(self.config.physics), "model": model_label(self.config.model)},
            physics=model_label(self.config.physics), model_name=model_label(self.config.model),
            f=self.f, T=1.0 / self.f, Re=self.Re, K=self.K,
            sample_rate=self.sample_rate, physics_rate=self.sample_rate * self.substeps,
            tracking_rms_deg=TrackingRms(**self.tracking_rms_deg),
            measured=self.measured, model=self.model,
            sensor=SensorSpec(offline_cutoff_Hz=sensor.OFFLINE_CUTOFF_BEATS * self.f),
            wall_s=self.wall_s,
            lab=None if self.lab is None else self.lab.record(),
            rotation_phase=RotationPhase(**self.rotation_phase),
            sensor_drift=self.sensor_drift(),
            versions=versions())

    def files(self) -> dict:
        """{name: text} of the output folder: run.json (``record``), encoder.csv (the raw encoder
        angles, rad, and smoothed rates, rad/s, per DAQ sample), cycle.csv (the averaged beat,
        measured and model: N, N m)."""
        e, b = self.encoder, self.beat
        names = ("F_x", "F_z", "M_y", "M_z", "L", "D")
        return {
            "run.json": records.dumps(self.record()),
            "encoder.csv": csv_text(["t", "theta_f", "theta_r", "dtheta_f", "dtheta_r"],
                                    [e.t, self.encoder_angles[:, 0], self.encoder_angles[:, 1], e.dtheta_f,
                                     e.dtheta_r]),
            "cycle.csv": csv_text(["t_over_T"] + [f"measured_{n}" for n in names] + [f"model_{n}" for n in names],
                                  [b.t_over_T] + [b.measured[n] for n in names] + [b.model[n] for n in names]),
        }


def _beat_signals(wrench, series):
    return {"F_x": wrench.force[:, 0], "F_z": wrench.force[:, 2], "M_y": wrench.moment[:, 1],
            "M_z": wrench.moment[:, 2], "L": series.L, "D": series.D}


def _flip_phase(motion: WingMotion, N: int):
    """deg, the measured flip phase at the actual reversals of the encoder beat (None if the beat
    has no reversal or no flip to measure it on)."""
    try:
        return reversal_phase_deg(sensor.beat_average(motion.theta_f, N), sensor.beat_average(motion.theta_r, N))
    except InputError:
        return None


def _table_params(table: KinematicTable) -> KinematicParams:
    """The parameters a table's flight is described by where the pipeline needs them: its Theta_f
    (the metrics' velocity scale) and beta; the rest of ``KinematicParams`` does not apply to it."""
    amp = math.degrees(table.amplitude)
    if not 0.0 < amp <= 90.0:
        raise InputError(f"kinematics table {table.source}: its flap amplitude Theta_f = {amp:.4g} deg is outside "
                         "the allowed range (0, 90] deg (the metrics are scaled by it)")
    return KinematicParams(theta_f_deg=amp, beta_deg=table.beta_deg)


def _flight_frequency(params, kinematics, config: RunConfig, strips) -> tuple:
    """(the kinematic parameters flown, f Hz) of a flight; InputError where f is outside the rig's range."""
    if kinematics is not None:
        if params is not None:
            raise InputError("give either kinematic parameters or a kinematics table, not both")
        f = kinematics.flight_frequency
        if not F_MIN_HZ <= f <= F_MAX_HZ:
            raise InputError(f"kinematics table {kinematics.source} flies at f = {f:.4g} Hz, outside the rig's range "
                             f"[{F_MIN_HZ:g}, {F_MAX_HZ:g}] Hz: give a frequency within it")
        return _table_params(kinematics), f
    params = params if params is not None else KinematicParams()
    f = frequency_for_reynolds(config.re, params.theta_f, strips, config.nu)
    if not F_MIN_HZ <= f <= F_MAX_HZ:
        raise InputError(f"{named('re')} = {config.re:g} with {named('theta_f')} = {params.theta_f_deg:g} deg needs "
                         f"f = {f:.4g} Hz, "
                         f"outside the rig's range [{F_MIN_HZ:g}, {F_MAX_HZ:g}] Hz (f = Re nu / (4 Theta_f R cbar))")
    return params, f


RUN_REMEDY = "lower --cycles, raise --re (a faster beat has fewer samples), a coarser air, or raise --max-memory (GB)"
"""What ``mjflap run`` can change when a flight is over the memory bound."""
SWEEP_REMEDY = ("lower the experiment's cycles, raise its re (a faster beat has fewer samples) or give a coarser "
                "air")
"""The same for a sweep's point (an experiment file's fields; sweeps take no --max-memory)."""


def _check_memory(config: RunConfig, f: float, strips, remedy: str = RUN_REMEDY) -> None:
    """InputError unless a flight at ``f`` Hz of ``config`` fits ``memory_bound`` (``estimate_memory``
    plus each air's own state); its message ends with ``remedy``."""
    timing = timing_for(f)
    N, sub = timing.samples_per_cycle, timing.substeps
    air = get_model(config.physics).state_bytes(strips) + get_model(config.model).state_bytes(strips)
    held = hold_samples(timing.sample_interval) if tare_runs(config) else 0
    if inertia_id_runs(config):
        held = max(held, segment_samples(timing.sample_interval))
    need = estimate_memory(N, sub, config.cycles, tare_samples=held) + air
    bound = memory_bound(config.max_memory_gb)
    if need > bound:
        said = f", {air / 1e9:.3g} GB of them the air's own state" if air else ""
        raise InputError(f"this run needs about {need / 1e9:.3g} GB of memory ({config.cycles} measured beats of {N} "
                         f"samples at f = {f:.4g} Hz{said}), over the bound of {bound / 1e9:.3g} GB: {remedy}")


def check_flight(params: KinematicParams | None = None, *, config: RunConfig | None = None,
                 kinematics: KinematicTable | None = None, remedy: str = RUN_REMEDY) -> float:
    """The refusals of ``run_flapper`` that need no flight (the frequency within the rig's range,
    the memory estimate within its bound, its message ending with ``remedy``), so that a sweep can
    refuse a bad point before it flies any. Returns f, Hz."""
    config = config if config is not None else RunConfig()
    strips = load_planform(config.planform).strips(config.strips)
    f = _flight_frequency(params, kinematics, config, strips)[1]
    _check_memory(config, f, strips, remedy)
    return f


def run_flapper(params: KinematicParams | None = None, *, config: RunConfig | None = None,
                kinematics: KinematicTable | None = None, wake_frames: int = 0) -> RunResult:
    """Fly ``params`` (default: the nominal kinematics) on the virtual flapper and measure it as
    the lab did, with ``config`` (default ``RunConfig()``). ``kinematics``: a measured beat flown
    instead of Eqs. 17-18, at its own frequency (``KinematicTable.flight_frequency``; ``config.re``
    is then not used, the Reynolds number follows from the frequency and the table's Theta_f).
    ``wake_frames``: snapshots per measured beat of a stateful air's wake, kept in ``trace.wake``
    for the recording (the flight is the same bit for bit; ``WAKE_FRAMES_PER_BEAT`` is what
    ``mjflap run --rerun`` asks).

    Returns:
        the measured and model metrics, the averaged beat and the encoder kinematics
        (``RunResult.save(dir)`` writes the files of ``mjflap run --out``).

    Raises:
        InputError: the Reynolds number asks for a flapping frequency outside the rig's range, the run's
            memory estimate (``estimate_memory``) exceeds ``config.max_memory_gb``, or the planform file
            or the lab file (``config.lab``, read before anything flies) is unreadable.
        SimulationError: the simulation diverged, or the servos did not follow the reference.
    """
    start = time.perf_counter()
    for name, value, kind in (("params", params, KinematicParams), ("config", config, RunConfig),
                              ("kinematics", kinematics, KinematicTable)):
        if value is not None and not isinstance(value, kind):
            raise TypeError(f"run(): {name} must be a {kind.__name__} or None, not a {type(value).__name__}"
                            + (" (give the run's settings as config=RunConfig(...))"
                               if isinstance(value, RunConfig) else ""))
    config = config if config is not None else RunConfig()
    planform = load_planform(config.planform)
    strips = planform.strips(config.strips)
    params, f = _flight_frequency(params, kinematics, config, strips)
    _check_memory(config, f, strips)
    timing = timing_for(f)
    N, sub = timing.samples_per_cycle, timing.substeps
    beats = config.settle_cycles + config.cycles
    physics = get_model(config.physics)
    # The lab file is read before anything flies: a bad one costs no flight.
    belief = None if config.lab_truth else load_lab(config.lab)
    # One beat of reference at a time, `beats` beats flown, each on its own times (beat_reference:
    # bit for bit the tiled reference's values); only the measured beats are recorded.
    if kinematics is not None:
        ref = kinematics.beat(N * sub)

        def beat_at(k):
            return kinematics.beat(N * sub, k)
    else:
        ref = reference_motion(params, f, N * sub, 1)
        rotation = (ref.theta_r, ref.dtheta_r, ref.ddtheta_r)

        def beat_at(k):
            return beat_reference(params, f, N * sub, k, rotation=rotation)
    rig = FlapperRig(params.beta, timestep=timing.timestep, planform=planform)
    require_int("wake_frames", wake_frames, 0, N, "per beat")
    rec = rig.run_beats(ref, beats, config.settle_cycles, physics, strips, config.rho, substeps=sub,
                        beat_at=beat_at, wake_frames=wake_frames)

    # The lab before the flight: its belief about the wing and its tare (the rig held still).
    lab = prepare_lab(rig, config=config, planform_path=config.planform, physics=physics, strips=strips,
                      substeps=sub, belief=belief)

    # Instrument: what the lab's DAQ would have recorded.
    rng = np.random.default_rng(config.seed)
    enc = sensor.encoder_reading(rec.theta)
    # The same noise as a reading of every beat, settling ones included, sliced to the measured;
    # the offset drifts with the flight's time (rec.t counts from its first, unrecorded beat).
    raw = ft_reading(rec.sensor_force, rec.sensor_torque, rec.t, lab.bias, rng, noise=config.ft_noise,
                     skip=config.settle_cycles * N)

    # Pipeline over the measured beats (all the rig recorded).
    keep = slice(0, config.cycles * N)
    dt = rec.timestep
    motion = sensor.encoder_motion(enc[keep, 0], enc[keep, 1], dt, f, params.beta)
    motion = WingMotion(**{**motion.__dict__, "t": rec.t[keep]})
    pos, rot = rig.sensor_mount()
    measured_w = sensor.measured_aero_wrench(raw[keep] - lab.bias_estimate, motion, lab.mass_properties, pos, rot,
                                             dt, N)
    model_w = analysis.model_wrench(get_model(config.model), strips, config.rho, motion)
    ms, mm = analysis.force_series(measured_w, motion), analysis.force_series(model_w, motion)
    track = np.rad2deg(enc[keep] - rec.reference[keep])
    rms = np.sqrt(np.mean(track**2, axis=0))
    if rms[0] > TRACKING_LIMIT_DEG["flap"] or rms[1] > TRACKING_LIMIT_DEG["rot"]:
        raise SimulationError(f"the servos did not follow the reference (RMS error flap {rms[0]:.3g} deg, rotation "
                              f"{rms[1]:.3g} deg; limits {TRACKING_LIMIT_DEG['flap']:g} and "
                              f"{TRACKING_LIMIT_DEG['rot']:g} deg): the measurements would not be of these kinematics")
    beat = BeatAverage(
        t_over_T=np.arange(N) / N,
        measured={k: sensor.beat_average(v, N) for k, v in _beat_signals(measured_w, ms).items()},
        model={k: sensor.beat_average(v, N) for k, v in _beat_signals(model_w, mm).items()})
    return RunResult(
        params=params, config=config, f=f, Re=reynolds(f, params.theta_f, strips, config.nu),
        K=reduced_frequency(params.theta_f, strips), sample_rate=1.0 / dt, substeps=sub,
        tracking_rms_deg={"flap": float(rms[0]), "rot": float(rms[1])},
        measured=analysis.cycle_metrics(ms, strips, config.rho, f, params.theta_f),
        model=analysis.cycle_metrics(mm, strips, config.rho, f, params.theta_f),
        beat=beat, encoder=motion, encoder_angles=enc[keep].copy(), wall_s=time.perf_counter() - start,
        lab=lab, rotation_phase={"forcing_deg": None if kinematics is not None else params.phi_r_deg,
                                 "measured_deg": _flip_phase(motion, N)},
        kinematics=kinematics,
        trace=RunTrace(t=rec.t[keep], theta=rec.theta[keep], dtheta=rec.dtheta[keep], reference=rec.reference[keep],
                       raw_sensor=raw[keep],
                       measured=measured_w, model=model_w,
                       truth=WingWrench(rec.aero_force[keep], rec.aero_moment[keep]),
                       series_measured=ms, series_model=mm, sensor_pos=pos, sensor_rot=rot, strips=strips,
                       wake=rec.wake))
