"""The lab's tare: the wing held still at several poses, gravity alone loading the sensor.

Before a flight the lab holds the wing at each of TARE_POSES_DEG (theta_f, theta_r) through the
rig's own step loop (the servos on a constant reference; the rig's air at rest), reads the F/T
sensor (noise, quantisation, offset and all) and the encoders, and fits by linear least squares,
in the wing frame about the sensor site,

    F_i = -m g_i + b_F,        M_i = g_i x (m (c - p)) + b_M,

with g_i the gravity vector in the wing frame at pose i (from the encoder angles), p the sensor
site: the unknowns are the mass m, the COM c and the sensor offset b = (b_F, b_M). The identified
mass and COM replace the CAD values. The rest poses cannot see the inertia about B (at rest there
is no angular motion): before them the lab flies the identification flight (lab/inertia_id.py),
whose fit, with this mass and COM and this offset, replaces the CAD inertia about B
(``--no-inertia-id`` keeps the CAD one). The offset estimate is subtracted from every reading of
the flight that follows. Without the tare (``--no-tare``) the lab keeps the CAD mass and COM and
the rest poses only zero the offset (fitted with the CAD values); it flies no identification flight
either (the fit needs the tare's mass and COM), so the lab keeps every CAD value.

The poses span theta_r on both sides (the COM's chordwise and normal components and the offset
separate only if gravity turns in the wing frame) and, for an inclined stroke plane, theta_f.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjflap import records
from mjflap.geometry.frames import wing_to_world
from mjflap.geometry.kinematics import WingMotion
from mjflap.geometry.mass import MassProperties
from mjflap.lab import imperfections, sensor
from mjflap.lab.belief import about_origin, from_origin
from mjflap.lab.inertia_id import InertiaId, InertiaIdRecord, identify
from mjflap.lab.inertia_id import record as inertia_id_record

TARE_POSES_DEG = ((0.0, -90.0), (0.0, -45.0), (0.0, 0.0), (0.0, 45.0), (0.0, 90.0),
                  (40.0, -60.0), (-40.0, 60.0), (40.0, 30.0), (-40.0, -30.0))
"""(theta_f, theta_r) deg at which the wing is held still."""
HOLD_S = 0.04
"""s held at each pose; the first SETTLE_S are discarded (servo settling)."""
SETTLE_S = 0.01


@dataclass(frozen=True)
class TareResult:
    """What the tare identified.

    Attributes:
        mass: kg.  com: (3,) m, wing frame.
        bias: (6,) the F/T offset estimate [F N, M N m], site frame, subtracted from the flight's readings.
        identified: True if mass and COM were fitted, False if only the offset was (CAD mass and COM).
        residual_rms: (2,) RMS of the fit's force (N) and moment (N m) residuals over the poses.
        poses_deg: the (theta_f, theta_r) poses held, deg.
        duration_s: s of holding in all (the offset drifts from the middle of it onwards).
    """
    mass: float
    com: np.ndarray
    bias: np.ndarray
    identified: bool
    residual_rms: tuple
    poses_deg: tuple
    duration_s: float


def hold_samples(sample_interval: float) -> int:
    """DAQ samples of one held pose at ``sample_interval`` s (the tare holds one pose at a time)."""
    return int(round(HOLD_S / sample_interval))


def tare_runs(config) -> bool:
    """Whether the lab of ``config`` (a RunConfig) tares before its flight: always but for the
    ideal lab (the truth and no offset), which has no mass properties to identify and no offset to zero."""
    return bool(config.ft_bias or (config.tare and not config.lab_truth))


def _skew(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def fit(F_w, M_w, g_w, site_pos, fixed: MassProperties | None = None):
    """Least squares of the module docstring. F_w, M_w (k, 3) N, N m: mean readings in the wing
    frame (moment about the site) at k poses; g_w (k, 3) m/s^2 gravity in the wing frame; site_pos
    (3,) m. ``fixed``: keep its mass and COM and fit only the offset.
    Returns (mass kg, com (3,) m, b_F (3,) N, b_M (3,) N m, residual_rms (N, N m))."""
    F_w, M_w, g_w = (np.asarray(a, dtype=float) for a in (F_w, M_w, g_w))
    p = np.asarray(site_pos, dtype=float)
    k = F_w.shape[0]
    if fixed is None:
        A = np.zeros((3 * k, 4))
        B = np.zeros((3 * k, 6))
        for i in range(k):
            A[3 * i:3 * i + 3, 0] = -g_w[i]
            A[3 * i:3 * i + 3, 1:] = np.eye(3)
            B[3 * i:3 * i + 3, :3] = _skew(g_w[i])
            B[3 * i:3 * i + 3, 3:] = np.eye(3)
        xf = np.linalg.lstsq(A, F_w.reshape(-1), rcond=None)[0]
        xm = np.linalg.lstsq(B, M_w.reshape(-1), rcond=None)[0]
        mass, bF, mc, bM = float(xf[0]), xf[1:], xm[:3], xm[3:]
        com = mc / mass + p
    else:
        mass, com = fixed.mass, np.asarray(fixed.com, dtype=float)
        bF = np.mean(F_w + mass * g_w, axis=0)
        bM = np.mean(M_w - np.cross(g_w, mass * (com - p)), axis=0)
    rF = F_w - (-mass * g_w + bF)
    rM = M_w - (np.cross(g_w, mass * (com - p)) + bM)
    return mass, com, bF, bM, (float(np.sqrt(np.mean(rF ** 2))), float(np.sqrt(np.mean(rM ** 2))))


def run_tare(rig, physics, strips, rho, substeps, bias: imperfections.FTBias, seed: int, noise: bool = True,
             identify: bool = True, cad: MassProperties | None = None,
             poses_deg=TARE_POSES_DEG) -> TareResult:
    """Hold the wing at ``poses_deg`` on ``rig`` (its step loop, the rig's air ``physics``), read
    the sensor as the flight will (offset ``bias``, noise from the run's tare stream) and fit.
    The holding takes place before the flight: the offset is read at t = -duration .. 0 s.

    The wing is held in the flight's own air: each pose is its own ``rig.run``, which resets a
    stateful model (a vortex-lattice wake) to rest first, so no wake of the flight or of another
    pose reaches a reading; the flight's own ``rig.run`` resets it as well. A still wing releases
    only the lattice's first wake row, which stays at the edge, so a stateful air costs the tare
    little time and identifies the same mass (docs/background/vortex-lattice.md)."""
    dt = rig.timestep
    n_hold = substeps * hold_samples(dt * substeps)
    n_settle = int(round(SETTLE_S / (dt * substeps)))
    duration = len(poses_deg) * n_hold * dt
    rng = imperfections.stream(seed, imperfections.TARE_STREAM)
    pos, rot = rig.sensor_mount()
    F, M, G = [], [], []
    for i, (tf, tr) in enumerate(poses_deg):
        zeros = np.zeros(n_hold)
        ref = WingMotion(t=np.arange(n_hold) * dt, theta_f=zeros + math.radians(tf), dtheta_f=zeros, ddtheta_f=zeros,
                         theta_r=zeros + math.radians(tr), dtheta_r=zeros, ddtheta_r=zeros,
                         f=1.0 / (n_hold * dt), beta=rig.beta)
        rec = rig.run(ref, physics, strips, rho, substeps=substeps)
        t = -duration + i * n_hold * dt + rec.t
        raw = imperfections.ft_reading(rec.sensor_force, rec.sensor_torque, t, bias, rng, noise=noise)[n_settle:]
        enc = sensor.encoder_reading(rec.theta)[n_settle:]
        reading = raw.mean(axis=0)
        F.append(rot @ reading[:3])
        M.append(rot @ reading[3:])
        R_ow = wing_to_world(rig.beta, float(np.mean(enc[:, 0])), float(np.mean(enc[:, 1])))
        G.append(R_ow.T @ np.array([0.0, 0.0, -sensor.GRAVITY]))
    mass, com, bF, bM, res = fit(np.array(F), np.array(M), np.array(G), pos, fixed=None if identify else cad)
    return TareResult(mass=mass, com=com, bias=np.concatenate([rot.T @ bF, rot.T @ bM]), identified=identify,
                      residual_rms=res, poses_deg=tuple(tuple(p) for p in poses_deg), duration_s=duration)


@dataclass(frozen=True)
class LabState:
    """The lab as it measures one flight.

    Attributes:
        mass_properties: what the Newton-Euler subtraction uses (wing frame).
        truth: the simulator's wing (reported, never used by the pipeline unless ``lab_truth``).
        cad: the lab file's estimate for this wing (None with ``lab_truth``).
        tare: the tare's result (None if no tare was run).
        inertia_id: the identification flight's result (None if none was flown).
        bias: the sensor's true offset and drift for this run.
        bias_estimate: (6,) the offset subtracted from each reading [F N, M N m], site frame.
        source: the lab file, or "truth".
    """
    mass_properties: MassProperties
    truth: MassProperties
    cad: MassProperties | None
    tare: TareResult | None
    bias: imperfections.FTBias
    bias_estimate: np.ndarray
    source: str
    inertia_id: InertiaId | None = None

    def inertia_error(self) -> list:
        """Relative error of each diagonal term of the inertia about B (lab / truth - 1)."""
        return (np.diag(about_origin(self.mass_properties)) / np.diag(about_origin(self.truth)) - 1).tolist()

    def record(self) -> LabRecord:
        """The lab as outputs record it."""
        t = None
        if self.tare is not None:
            r, true_com = self.tare, np.asarray(self.truth.com)
            t = TareRecord(identified=r.identified, mass_kg=r.mass, com_m=r.com.tolist(),
                           mass_error=r.mass / self.truth.mass - 1, com_error_m=(r.com - true_com).tolist(),
                           com_error_norm_m=float(np.linalg.norm(r.com - true_com)), bias_estimate=r.bias.tolist(),
                           residual_rms=ResidualRms(force_N=r.residual_rms[0], moment_N_m=r.residual_rms[1]),
                           poses_deg=[list(p) for p in r.poses_deg], duration_s=r.duration_s)
        return LabRecord(source=self.source, mass_properties=mass_record(self.mass_properties),
                         truth=mass_record(self.truth), cad=None if self.cad is None else mass_record(self.cad),
                         tare=t, inertia_error=self.inertia_error(),
                         inertia_id=None if self.inertia_id is None else inertia_id_record(
                             self.inertia_id, about_origin(self.truth)),
                         ft_bias=FTBiasRecord(b0=self.bias.b0.tolist(), rate_per_s=self.bias.rate.tolist()),
                         bias_estimate=self.bias_estimate.tolist())


@dataclass(frozen=True)
class MassRecord:
    """A wing's mass properties, wing frame."""
    mass_kg: float = records.quantity("kg", "mass")
    com_m: list[float] = records.quantity("m", "centre of mass, wing frame")
    inertia_about_B_kg_m2: list[list[float]] = records.quantity("kg m^2", "inertia about B (3 x 3), wing frame")


def mass_record(m: MassProperties) -> MassRecord:
    """``m`` as outputs record it (the inertia about the hinge point B)."""
    return MassRecord(mass_kg=float(m.mass), com_m=np.asarray(m.com, dtype=float).tolist(),
                      inertia_about_B_kg_m2=about_origin(m).tolist())


@dataclass(frozen=True)
class ResidualRms:
    """RMS residual of the tare's fit."""
    force_N: float = records.quantity("N", "force")
    moment_N_m: float = records.quantity("N m", "moment")


@dataclass(frozen=True)
class TareRecord:
    """The tare's identification at rest."""
    identified: bool = records.quantity("", "mass and COM identified (false: the F/T offset only)")
    mass_kg: float = records.quantity("kg", "identified mass")
    com_m: list[float] = records.quantity("m", "identified centre of mass, wing frame")
    mass_error: float = records.quantity("-", "identified / true - 1")
    com_error_m: list[float] = records.quantity("m", "identified - true centre of mass")
    com_error_norm_m: float = records.quantity("m", "its norm")
    bias_estimate: list[float] = records.quantity("N, N m", "the F/T offset found, site frame [F, M]")
    residual_rms: ResidualRms = records.quantity("", "fit residual")
    poses_deg: list[list[float]] = records.quantity("deg", "the poses held (flap, rotation)")
    duration_s: float = records.quantity("s", "how long the tare took")


@dataclass(frozen=True)
class FTBiasRecord:
    """The sensor's true offset and drift for the run, site frame [F, M]."""
    b0: list[float] = records.quantity("N, N m", "offset at the end of the tare")
    rate_per_s: list[float] = records.quantity("N/s, N m/s", "drift rate")


@dataclass(frozen=True)
class LabRecord:
    """The lab as it measured one flight."""
    source: str = records.quantity("", "the lab file, or truth")
    mass_properties: MassRecord = records.quantity("", "what the Newton-Euler subtraction used")
    truth: MassRecord = records.quantity("", "the simulator's wing (reported, not used)")
    cad: MassRecord | None = records.quantity("", "the lab file's estimate, or null with the truth")
    tare: TareRecord | None = records.quantity("", "the tare's result, or null without one")
    inertia_error: list[float] = records.quantity("-", "lab / truth - 1 of the inertia about B's diagonal")
    ft_bias: FTBiasRecord = records.quantity("", "the sensor's offset and drift")
    bias_estimate: list[float] = records.quantity("N, N m", "the offset subtracted from each reading, site frame")
    inertia_id: InertiaIdRecord | None = records.quantity(
        "", "the identification flight's inertia about B, or null without one (CAD inertia)", default=None)


def inertia_id_runs(config) -> bool:
    """Whether the lab of ``config`` (a RunConfig) flies the identification flight: where it
    identifies mass and COM at rest (``tare`` on, a lab file: the ideal lab has the truth, and the
    fit needs the tare's mass and COM), unless ``inertia_id`` is off."""
    return bool(config.inertia_id and config.tare and not config.lab_truth)


def prepare_lab(rig, *, config, planform_path, physics, strips, substeps, belief=None) -> LabState:
    """The lab before the flight: its belief (``config.lab`` or the truth), its identification
    flight and tare, the sensor's offset.
    ``belief``: ``config.lab`` already read (a caller that checks the lab file before flying)."""
    from mjflap.lab.belief import load_lab
    truth = rig.wing_mass_properties()
    bias = imperfections.FTBias(config.seed, enabled=config.ft_bias)
    if config.lab_truth:
        cad, source = None, "truth"
    else:
        belief = belief if belief is not None else load_lab(config.lab)
        cad, source = belief.estimate_for(planform_path, truth.mass), belief.path
    start = truth if cad is None else cad
    if not tare_runs(config):
        return LabState(mass_properties=start, truth=truth, cad=cad, tare=None, bias=bias, bias_estimate=np.zeros(6),
                        source=source)
    tare = run_tare(rig, physics, strips, config.rho, substeps, bias, config.seed, noise=config.ft_noise,
                    identify=config.tare and cad is not None, cad=start)
    final, found = start, None
    if tare.identified:
        inertia_B = about_origin(start)
        if inertia_id_runs(config):
            found = identify(rig, physics, strips, config.rho, substeps, bias, tare.bias, tare.mass, tare.com,
                             config.seed, -tare.duration_s, noise=config.ft_noise)
            inertia_B = found.inertia_B
        final = from_origin(tare.mass, tare.com, inertia_B)
    return LabState(mass_properties=final, truth=truth, cad=cad, tare=tare, bias=bias, bias_estimate=tare.bias,
                    source=source, inertia_id=found)
