"""Hover trim: the periodic orbit of a free-flight vehicle, by shooting on the one-beat map.

The beat map P takes the vehicle's state at the start of a beat to its state one beat later, under the
servo commands of a ``WingDrive`` (``FreeFlightRig.fly``). The state is everything a step depends on
(``FreeFlightRig.flight_state``): positions, velocities and the wing joints' accelerations of the step
before, which the air's added mass reads. A hover orbit is a state s and a drive u with

    P(s, u) = s,  the body's position included (zero mean drift over the beat),

found by ``scipy.optimize.root`` (``hybr``, a central-difference Jacobian). A mirror-symmetric beat keeps
the body in its plane of symmetry, so the unknowns are the longitudinal ones: the body's pitch, its
forward and vertical velocity and pitch rate, the left wing's joint angles, rates and lagged accelerations
(the right wing's are their mirror, ``model.MIRROR``), and the drive's stroke amplitude and stroke offset; the body's
start is x = y = 0 at the preset's rest height, level in roll and yaw. The residual of the orbit is the
largest periodicity error over the *whole* state (lateral components included), each component divided
by its scale (``scales``): lengths by the wing length R, velocities by 2 pi f R, rates by 2 pi f,
accelerations by (2 pi f)^2, angles in rad.

A ``thorax`` vehicle (``model.Vehicle(actuation="thorax")``) is trimmed the same way with its own unknowns
(``THORAX_UNKNOWNS``): its state holds the excitation hinges too, its rotation is passive (its angle,
rate and lagged acceleration are unknowns like the flap's), and the drive's unknowns are the excitation
amplitude Theta_e and bias (``model.ThoraxDrive``). Its first guess is the wings' steady beat at the
design's drive with the body put back level and still at each beat's start (``_ThoraxShooting.start``).
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.optimize import root

from mjflap import records
from mjflap.errors import InputError, SimulationError, named, require_range, shown
from mjflap.geometry.kinematics import KinematicsRecord
from mjflap.output.versions import versions
from mjflap.thorax.params import THETA_E_MIN_DEG, ThoraxParams

from .coupling import check_added_mass_coupling
from .model import MIRROR, ThoraxDrive, Vehicle, WingDrive
from .rig import FlightRecord, FreeFlightRig, coupling_field, split_field
from .state import periodicity_error, scales

UNKNOWNS = ("pitch", "u", "w", "q", "flap", "rotation", "flap_rate", "rotation_rate", "flap_acc", "rotation_acc",
            "amplitude", "offset")
"""The shooting unknowns, in order: body pitch (rad), forward and vertical velocity (world x, z), pitch
rate (body y), the left wing's flap and rotation angles, rates and lagged accelerations, stroke amplitude
and offset (rad)."""
N_UNKNOWNS = len(UNKNOWNS)
RESIDUAL_TOLERANCE = 1e-8
"""The largest scaled periodicity error a trim accepts (module docstring)."""
MAX_BEAT_MAPS = 2000
"""Most beat-map evaluations one trim may spend before it reports failure."""
THORAX_UNKNOWNS = ("pitch", "u", "w", "q", "flap", "rotation", "excitation", "flap_rate", "rotation_rate",
                   "excitation_rate", "flap_acc", "rotation_acc", "excitation_amplitude", "excitation_bias")
"""A thorax vehicle's shooting unknowns, in order: as ``UNKNOWNS`` with the left excitation hinge's angle
and rate, and the drive's Theta_e and bias (rad) for the stroke amplitude and offset."""
SETTLE_BEATS = 20
"""Beats a thorax trim's first guess flies for the wings' start-up transient to die out
(``_ThoraxShooting.start``); the body is put back at every beat's start, so the wings settle onto a
nearly periodic beat, not onto the orbit, which the shooting then finds."""
MAX_NEWTON = 12
"""Most Newton steps of a thorax trim (``_ThoraxShooting.solve``)."""


@dataclass(frozen=True)
class TrimRecord(records.Record):
    """trim.json: the periodic hover orbit of a vehicle."""
    SCHEMA: ClassVar[str] = "trim"
    TITLE: ClassVar[str] = "trim.json: the periodic hover orbit of a free-flight vehicle (mjflap.vehicle.trim)"
    vehicle: str = records.quantity("", "the vehicle preset")
    air: str = records.quantity("", "the aero model both wings fly in")
    f: float = records.quantity("Hz", "flapping frequency")
    steps_per_beat: int = records.quantity("", "physics steps in one beat")
    mass: float = records.quantity("kg", "the whole vehicle's mass")
    weight: float = records.quantity("N", "its weight")
    amplitude_deg: float = records.quantity("deg", "trimmed stroke amplitude Theta_f (thorax actuation: half the "
                                                   "left flap's peak-to-peak over the beat)")
    offset_deg: float = records.quantity("deg", "trimmed stroke offset (> 0 towards the tail; thorax actuation: "
                                                "the midpoint of the left flap's range)")
    pitch_deg: float = records.quantity("deg", "body pitch at the start of the beat (> 0 nose down)")
    qpos: list[float] = records.quantity("", "the orbit's MuJoCo positions at the start of the beat (m, "
                                              "quaternion, rad)")
    qvel: list[float] = records.quantity("", "the orbit's MuJoCo velocities at the start of the beat (m/s world, "
                                              "rad/s body, rad/s)")
    joint_acc: list[float] = records.quantity("rad/s^2", "the wing joints' accelerations of the step before the beat "
                                                         "(the first step's air reads them)")
    residual: float = records.quantity("-", "largest scaled periodicity error of the whole state after one beat")
    drift: float = records.quantity("m", "the body's displacement over the beat")
    iterations: int = records.quantity("", "solver passes (scipy root calls, each from a fresh Jacobian; thorax "
                                            "actuation adds its Newton steps)")
    beat_maps: int = records.quantity("", "beat maps flown, Jacobians included")
    converged: bool = records.quantity("", "residual <= RESIDUAL_TOLERANCE")
    mean_force: list[float] = records.quantity("N", "both wings' aerodynamic force averaged over the beat, world frame")
    vertical_force_over_weight: float = records.quantity("-", "mean vertical aerodynamic force / weight")
    pitch_range_deg: list[float] = records.quantity("deg", "least and greatest body pitch over the beat")
    cpu_s: float = records.quantity("s", "process CPU time of the trim")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")
    actuation: str = records.quantity("", "how the wings are driven: servo or thorax", default="servo")
    thorax_design: str | None = records.quantity("", "the thorax design file, or ThoraxParams and its values' "
                                                         "digest for a design given in memory (model.thorax_design; "
                                                         "thorax actuation; null for servo)",
                                                 default=None)
    excitation_amplitude_deg: float | None = records.quantity("deg", "trimmed excitation amplitude Theta_e of "
                                                                     "both wings (thorax; null for servo)",
                                                              default=None)
    excitation_bias_deg: float | None = records.quantity("deg", "trimmed excitation bias (> 0 towards the tail; "
                                                                "thorax; null for servo)", default=None)
    rotation_range_deg: list[float] | None = records.quantity("deg", "least and greatest passive rotation of the "
                                                                     "left wing over the beat (thorax; null for "
                                                                     "servo)", default=None)
    params: KinematicsRecord | None = records.quantity("", "the Eqs. 17-18 beat the servos track (its theta_f_deg the "
                                                          "trim's start; amplitude_deg the trimmed one); null for a "
                                                          "kinematics table or thorax actuation", default=None)
    kinematics: dict | None = records.quantity("", "the measured beat the servos track (KinematicTable.describe(); "
                                                   "flown at f, its flap scaled to amplitude_deg), or null",
                                               default=None)
    added_inertia_split: float = split_field()
    coupling: str = coupling_field()


@dataclass(frozen=True)
class Trim:
    """A trimmed hover orbit.

    Attributes:
        record: its ``TrimRecord``.
        drive: the trimmed ``WingDrive`` (a ``ThoraxDrive`` for a thorax vehicle).
        qpos, qvel, joint_acc: (nq,), (nv,), (4,) the orbit's state at the start of a beat
            (``FreeFlightRig.set_state``).
        beat: the orbit's beat, every physics step (``FlightRecord``).
        scales: (nq - 1 + nv + 4,) the periodicity error's scales (module docstring).
        joint_qpos, excitation_qpos: a thorax vehicle's qpos addresses of its wing joints (4,)
            (``Vehicle.joint_names()`` order) and excitation hinges (2,); None for a servo vehicle, whose
            wing joints are qpos[7:11].
        thorax: a thorax vehicle's design (``Vehicle.thorax``), the values the orbit was trimmed with,
            whatever file or object they came from; None for a servo vehicle.
    """
    record: TrimRecord
    drive: WingDrive | ThoraxDrive
    qpos: np.ndarray = field(repr=False)
    qvel: np.ndarray = field(repr=False)
    joint_acc: np.ndarray = field(repr=False)
    beat: FlightRecord = field(repr=False)
    scales: np.ndarray = field(repr=False)
    joint_qpos: np.ndarray | None = field(default=None, repr=False)
    excitation_qpos: np.ndarray | None = field(default=None, repr=False)
    thorax: ThoraxParams | None = field(default=None, repr=False)


def _pitch(quat: np.ndarray) -> float:
    """rad, the pitch of a body quaternion (w, x, y, z) turned about y only."""
    return 2.0 * math.atan2(quat[2], quat[0])


class _Shooting:
    """The beat map in the shooting unknowns (scaled to O(1)) and the residual."""

    def __init__(self, rig: FreeFlightRig):
        self.rig, self.v = rig, rig.vehicle
        m = rig.model
        self.rest = m.key("rest").qpos.copy()
        self.jq, self.jv = rig.joint_indices()
        L, W = self.v.strips.length, 2.0 * math.pi * self.v.f
        self.x_scale = np.array([1.0, W * L, W * L, W, 1.0, 1.0, W, W, W * W, W * W, 1.0, 1.0])
        self.scales = scales(rig)
        self.evaluations = 0
        self.out_of_range = 0
        self._cmd = {}

    def state(self, x) -> tuple[tuple, WingDrive]:
        p = np.asarray(x) * self.x_scale
        q, v, a = self.rest.copy(), np.zeros(self.rig.model.nv), np.zeros(4)
        q[3:7] = (math.cos(0.5 * p[0]), 0.0, math.sin(0.5 * p[0]), 0.0)
        v[0], v[2], v[4] = p[1], p[2], p[3]
        for w, sign in enumerate(MIRROR):
            q[self.jq[2 * w]], q[self.jq[2 * w + 1]] = sign * p[4], sign * p[5]
            v[self.jv[2 * w]], v[self.jv[2 * w + 1]] = sign * p[6], sign * p[7]
            a[2 * w], a[2 * w + 1] = sign * p[8], sign * p[9]
        drive = WingDrive(amplitude_deg=math.degrees(p[10]), offset_deg=math.degrees(p[11]))
        return (q, v, a), drive

    def commands(self, drive: WingDrive) -> np.ndarray:
        key = (drive.amplitude_deg, drive.offset_deg)
        if key not in self._cmd:
            self._cmd = {key: self.v.beat_commands(self.rig.model, drive)}
        return self._cmd[key]

    def fly(self, x) -> tuple:
        s0, drive = self.state(x)
        self.rig.set_state(*s0)
        rec = self.rig.fly(self.commands(drive))
        self.evaluations += 1
        return s0, self.rig.flight_state(), rec, drive

    def residual(self, x) -> np.ndarray:
        """(12,) the longitudinal periodicity errors, scaled: x, z, pitch, u, w, q, the left wing's six."""
        try:
            s0, s1, _, _ = self.fly(x)
        except InputError:                  # outside the drive's range: far from an orbit
            self.out_of_range += 1
            return np.full(N_UNKNOWNS, 1e3)
        except SimulationError:             # diverged: far from an orbit
            return np.full(N_UNKNOWNS, 1e3)
        e = periodicity_error(s0, s1) / self.scales
        j = self.jq - 7 + 6                  # the joints' place in e's angle block
        jv = 13 + 3 + (self.jv - 6)
        return np.array([e[0], e[2], e[4], e[10], e[12], e[14], e[j[0]], e[j[1]], e[jv[0]], e[jv[1]], e[20], e[21]])

    def jacobian(self, x, h=1e-6) -> np.ndarray:
        J = np.empty((N_UNKNOWNS, N_UNKNOWNS))
        for i in range(N_UNKNOWNS):
            dx = np.zeros(N_UNKNOWNS)
            dx[i] = h
            J[:, i] = (self.residual(x + dx) - self.residual(x - dx)) / (2 * h)
        return J


class _ThoraxShooting(_Shooting):
    """The beat map of a thorax vehicle in its shooting unknowns (``THORAX_UNKNOWNS``, scaled to O(1))."""

    def __init__(self, rig: FreeFlightRig):
        super().__init__(rig)
        m = rig.model
        L, W = self.v.strips.length, 2.0 * math.pi * self.v.f
        self.n = len(THORAX_UNKNOWNS)
        self.x_scale = np.array([1.0, W * L, W * L, W, 1.0, 1.0, 1.0, W, W, W, W * W, W * W, 1.0, 1.0])
        self.eq = np.array([m.joint(n).qposadr[0] for n in rig.vehicle.excitation_names()])
        self.ev = np.array([m.joint(n).dofadr[0] for n in rig.vehicle.excitation_names()])
        nj = m.nq - 7
        # places in periodicity_error's vector: angles 6 + (qposadr - 7), rates 6 + nj + dofadr
        self._rows = np.array([0, 2, 4, 6 + nj, 6 + nj + 2, 6 + nj + 4,
                               6 + self.jq[0] - 7, 6 + self.jq[1] - 7, 6 + self.eq[0] - 7,
                               6 + nj + self.jv[0], 6 + nj + self.jv[1], 6 + nj + self.ev[0],
                               6 + 2 * nj + 6, 6 + 2 * nj + 6 + 1])

    def state(self, x) -> tuple[tuple, ThoraxDrive]:
        p = np.asarray(x) * self.x_scale
        q, v, a = self.rest.copy(), np.zeros(self.rig.model.nv), np.zeros(4)
        q[3:7] = (math.cos(0.5 * p[0]), 0.0, math.sin(0.5 * p[0]), 0.0)
        v[0], v[2], v[4] = p[1], p[2], p[3]
        for w, sign in enumerate(MIRROR):
            q[self.jq[2 * w]], q[self.jq[2 * w + 1]], q[self.eq[w]] = sign * p[4], sign * p[5], sign * p[6]
            v[self.jv[2 * w]], v[self.jv[2 * w + 1]], v[self.ev[w]] = sign * p[7], sign * p[8], sign * p[9]
            a[2 * w], a[2 * w + 1] = sign * p[10], sign * p[11]
        drive = ThoraxDrive(amplitude_deg=math.degrees(p[12]), bias_deg=math.degrees(p[13]))
        return (q, v, a), drive

    def commands(self, drive: ThoraxDrive) -> np.ndarray:
        key = (drive.amplitude_deg, drive.bias_deg)
        if key not in self._cmd:
            self._cmd = {key: self.v.thorax_commands(self.rig.model, drive)}
        return self._cmd[key]

    def residual(self, x) -> np.ndarray:
        """(14,) the longitudinal periodicity errors, scaled: x, z, pitch, u, w, q, the left wing's flap,
        rotation and excitation angles and rates, its flap and rotation lagged accelerations."""
        try:
            s0, s1, _, _ = self.fly(x)
        except InputError:                  # outside the drive's range: far from an orbit
            self.out_of_range += 1
            return np.full(self.n, 1e3)
        except SimulationError:             # diverged: far from an orbit
            return np.full(self.n, 1e3)
        return (periodicity_error(s0, s1) / self.scales)[self._rows]

    def jacobian(self, x, h=1e-6) -> np.ndarray:
        J = np.empty((self.n, self.n))
        for i in range(self.n):
            dx = np.zeros(self.n)
            dx[i] = h
            J[:, i] = (self.residual(x + dx) - self.residual(x - dx)) / (2 * h)
        return J

    def _settle(self, drive: ThoraxDrive, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple:
        """Fly ``SETTLE_BEATS`` beats of ``drive`` from the wings' state (q, v, a), the body put back level
        and still at the rest pose at every beat's start; returns the state after the last beat (the body
        put back) and that beat's ``FlightRecord``."""
        rig, cmd = self.rig, self.commands(drive)
        joints = slice(7, None)
        for _ in range(SETTLE_BEATS):
            rig.set_state(q, v, a)
            rec = rig.fly(cmd)
            q1, v1, a1 = rig.flight_state()
            q, v, a = self.rest.copy(), np.zeros_like(v1), a1
            q[joints], v[6:] = q1[joints], v1[6:]
        return (q, v, a), rec

    def solve(self, x: np.ndarray, tolerance: float) -> tuple[np.ndarray, int]:
        """(x, Newton steps): full Newton steps from ``x``, each from a fresh central-difference Jacobian, until
        the residual is below a tenth of ``tolerance``, ``MAX_NEWTON`` steps or ``MAX_BEAT_MAPS``; returns the
        best point met. The passive rotation strikes and rebounds on its clamp wall within the beat, so the
        beat map is smooth only piecewise: a quasi-Newton update carried across a kink (``hybr``'s) stalls, and
        a line search refuses the step that crosses it. A full step that raises the residual is taken all the
        same, since the next Jacobian, from beyond the kink, is the one that converges."""
        r = self.residual(x)
        best = (float(np.max(np.abs(r))), x)
        steps = 0
        while steps < MAX_NEWTON and best[0] > 0.1 * tolerance and self.evaluations < MAX_BEAT_MAPS:
            steps += 1
            x = x + np.linalg.lstsq(self.jacobian(x), -r, rcond=None)[0]
            r = self.residual(x)
            e = float(np.max(np.abs(r)))
            if e < best[0]:
                best = (e, x)
            elif e > 1e3 * best[0]:
                break               # leaving: the best point stands
        return best[1], steps

    def start(self) -> np.ndarray:
        """The first guess: level and still, the wings at the start of their settled beat; Theta_e scaled
        once from the design's by sqrt(weight / mean lift), as if the lift grew as Theta_e^2, and settled
        again there."""
        rig, t = self.rig, self.v.thorax
        q, v, a = self.rest.copy(), np.zeros(rig.model.nv), np.zeros(4)
        for w, sign in enumerate(MIRROR):      # the fixed rig's start: the flap spring relaxed at Theta_e
            q[self.eq[w]] = q[self.jq[2 * w]] = sign * math.radians(t.theta_e_deg)
        drive = ThoraxDrive(amplitude_deg=t.theta_e_deg)
        s, rec = self._settle(drive, q, v, a)
        lift = float(rec.mean_force[2])
        if lift > 0:
            amp = min(90.0, max(THETA_E_MIN_DEG, drive.amplitude_deg * math.sqrt(rig.weight / lift)))
            drive = ThoraxDrive(amplitude_deg=amp)
            s, rec = self._settle(drive, *s)
        (q, v, a), x = s, np.zeros(self.n)
        x[4], x[5], x[6] = q[self.jq[0]], q[self.jq[1]], q[self.eq[0]]
        x[7], x[8], x[9] = v[self.jv[0]], v[self.jv[1]], v[self.ev[0]]
        x[10], x[11] = a[0], a[1]
        x[12], x[13] = math.radians(drive.amplitude_deg), math.radians(drive.bias_deg)
        return x / self.x_scale


def _start(shoot: _Shooting) -> np.ndarray:
    """The first guess: level and still, the wings on their references' first sample, the amplitude that
    lifts the weight if the mean lift of a body held still grows as Theta_f^2."""
    v, rig = shoot.v, shoot.rig
    drive = v.nominal_drive()
    th, dth, ddth = v.beat_references(drive)
    x = np.zeros(N_UNKNOWNS)
    x[4], x[5] = th[0, 0], th[0, 1]
    x[6], x[7] = dth[0, 0] / shoot.x_scale[6], dth[0, 1] / shoot.x_scale[7]
    x[8], x[9] = ddth[-1, 0] / shoot.x_scale[8], ddth[-1, 1] / shoot.x_scale[9]
    x[10] = math.radians(drive.amplitude_deg)
    if rig.air is not None:
        w = rig.air.wrench(v.strips, rig.rho, th[:, 1], dth[:, 0], dth[:, 1], theta_f=th[:, 0],
                           t=np.arange(th.shape[0]) * rig.timestep)
        up = -np.sin(th[:, 1]) * w.force[:, 0] + np.cos(th[:, 1]) * w.force[:, 2]
        lift = 2.0 * float(np.mean(up))
        if lift > 0:
            x[10] = min(math.radians(89.0), x[10] * math.sqrt(rig.weight / lift))
    return x


def _unknowns(shoot: _Shooting, orbit: Trim) -> np.ndarray:
    """The shooting unknowns (scaled, ``UNKNOWNS``) of a servo vehicle's ``orbit``."""
    jq, jv = shoot.jq, shoot.jv
    p = [_pitch(orbit.qpos[3:7]), orbit.qvel[0], orbit.qvel[2], orbit.qvel[4], orbit.qpos[jq[0]], orbit.qpos[jq[1]],
         orbit.qvel[jv[0]], orbit.qvel[jv[1]], orbit.joint_acc[0], orbit.joint_acc[1],
         math.radians(orbit.drive.amplitude_deg), math.radians(orbit.drive.offset_deg)]
    return np.array(p) / shoot.x_scale


def _plain_start(shoot: _Shooting) -> np.ndarray:
    """The first guess of a rig that splits its rotation hinges' added inertia (``FreeFlightRig.split``) or
    iterates its coupling (``FreeFlightRig.coupling``; each of its beat maps costs several of the plain one's):
    the orbit of the same vehicle and air on the plain coupling (a continuation: the split changes each step by a
    step's change of the hinges' accelerations times the split, so the two orbits lie close). From
    ``_start``, the split rig's shooting can stall on a kink of the lattice's beat map (its wake steps are
    events: docs/background/vortex-lattice.md, "On a free body"). An air the plain coupling cannot carry
    (``check_added_mass_coupling`` refuses it) has no plain orbit: the split rig starts from ``_start``."""
    rig = shoot.rig
    plain = FreeFlightRig(rig.vehicle, copy.deepcopy(rig.air), rho=rig.rho)
    try:
        check_added_mass_coupling(plain)
    except InputError:                  # the split rig itself passed this check (``trim``)
        return _start(shoot)
    return _unknowns(shoot, trim(rig=plain))


def trim(vehicle: str | Vehicle = "paper-scale", air: str | None = "", *, tolerance: float = RESIDUAL_TOLERANCE,
         rig: FreeFlightRig | None = None, actuation: str = "servo", thorax=None) -> Trim:
    """The hover orbit of ``vehicle`` (a preset name or a ``Vehicle``) in ``air`` (an aero model spec;
    default the preset's). ``actuation`` and ``thorax`` (a design file or ``ThoraxParams``) build the
    vehicle from a preset name (``Vehicle``); a ``Vehicle`` or ``rig`` given keeps its own. ``tolerance`` in
    (0, 1]. Raises InputError (one line) for a bad argument, for an air whose added mass the free-flight
    loop cannot carry on this vehicle (``coupling.check_added_mass_coupling``), and SimulationError (one
    line, with the residual reached) when no orbit within ``tolerance`` is found:
    within ``MAX_BEAT_MAPS`` beat maps, or once a solver pass from a fresh Jacobian gains less than a
    factor 10 on the best residual. A rig that splits its added inertia (``FreeFlightRig.split``) or iterates
    its coupling (``FreeFlightRig.coupling``) starts from the plain coupling's orbit (``_plain_start``; its
    beat maps are not counted in this trim's)."""
    cpu = time.process_time()
    tolerance = require_range("tolerance", tolerance, 0.0, 1.0, lo_open=True)
    if rig is not None and not isinstance(rig, FreeFlightRig):
        raise InputError(f"rig = {shown(rig)} must be a FreeFlightRig or None")
    if rig is None:
        rig = FreeFlightRig(vehicle if isinstance(vehicle, Vehicle) else
                            Vehicle(vehicle, actuation=actuation, thorax=thorax), air)
    if rig.air is None:
        raise InputError(f"{named('air')} = none: a vehicle in vacuum has no hover orbit; give an aero model")
    check_added_mass_coupling(rig)          # an air the loop's lagged added mass cannot carry: refused
    thorax = rig.vehicle.actuation == "thorax"
    shoot = _ThoraxShooting(rig) if thorax else _Shooting(rig)
    x = shoot.start() if thorax else _plain_start(shoot) if rig.split or rig.coupling == "iterated" \
        else _start(shoot)
    iterations = 0
    best = (np.inf, x)
    while shoot.evaluations < MAX_BEAT_MAPS:
        iterations += 1
        sol = root(shoot.residual, x, jac=shoot.jacobian, method="hybr",
                   options={"xtol": 1e-14, "maxfev": 200})
        x = sol.x
        r = float(np.max(np.abs(shoot.residual(x))))
        improved = r < 0.1 * best[0]
        if r < best[0]:
            best = (r, x)
        if r <= 0.1 * tolerance or sol.success or not improved:
            break               # converged, or a fresh Jacobian no longer helps
    x = best[1]
    if thorax and best[0] > 0.1 * tolerance:
        x, steps = shoot.solve(x, tolerance)        # Newton from where hybr stalled (``solve``)
        iterations += steps
    s0, s1, beat, drive = shoot.fly(x)
    (q0, v0, a0), q1 = s0, s1[0]
    err = periodicity_error(s0, s1) / shoot.scales
    residual = float(np.max(np.abs(err)))
    if not residual <= tolerance:
        bound = "the excitation's drive reached its range's bound" if thorax else \
            "the stroke amplitude reached its 90 deg bound"
        hint = f" ({bound}: this air may not lift the vehicle's weight)" if shoot.out_of_range else ""
        raise SimulationError(f"trim found no hover orbit of {rig.vehicle.preset.name} in {rig.air_label}: the "
                              f"residual reached {residual:.3g} (tolerance {tolerance:g}) in {shoot.evaluations} "
                              f"beat maps{hint}")
    # ``beat``: the whole beat, every step (shoot.fly records each), for the orbit's figures
    pitch = [math.degrees(_pitch(q)) for q in beat.qpos[:, 3:7]]
    if thorax:
        flap, rot = np.degrees(beat.qpos[:, shoot.jq[0]]), np.degrees(beat.qpos[:, shoot.jq[1]])
        amplitude, offset = 0.5 * float(np.ptp(flap)), 0.5 * float(flap.max() + flap.min())
        extra = dict(actuation="thorax", thorax_design=rig.vehicle.thorax_source,
                     excitation_amplitude_deg=drive.amplitude_deg, excitation_bias_deg=drive.bias_deg,
                     rotation_range_deg=[float(rot.min()), float(rot.max())])
    else:
        amplitude, offset, extra = drive.amplitude_deg, drive.offset_deg, rig.vehicle.kinematics_record()
    rec = TrimRecord(
        vehicle=rig.vehicle.preset.name, air=rig.air_label, f=rig.vehicle.f, steps_per_beat=rig.vehicle.steps_per_beat,
        mass=rig.mass, weight=rig.weight, amplitude_deg=amplitude, offset_deg=offset,
        pitch_deg=math.degrees(_pitch(q0[3:7])), qpos=q0.tolist(), qvel=v0.tolist(), joint_acc=a0.tolist(),
        residual=residual,
        drift=float(np.linalg.norm(q1[:3] - q0[:3])), iterations=iterations, beat_maps=shoot.evaluations,
        converged=True, mean_force=beat.mean_force.tolist(),
        vertical_force_over_weight=float(beat.mean_force[2] / rig.weight),
        pitch_range_deg=[min(pitch), max(pitch)], cpu_s=time.process_time() - cpu, versions=versions(),
        added_inertia_split=rig.split, coupling=rig.coupling, **extra)
    return Trim(record=rec, drive=drive, qpos=q0, qvel=v0, joint_acc=a0, beat=beat, scales=shoot.scales,
                thorax=rig.vehicle.thorax,
                **({"joint_qpos": shoot.jq, "excitation_qpos": shoot.eq} if thorax else {}))
