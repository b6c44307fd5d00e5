"""Stability of a trimmed hover orbit: its Floquet multipliers and cycle-averaged stability derivatives.

Both come from central finite differences of the one-beat map about the orbit's start state s*
(``trim.Trim``), in the perturbation coordinates of ``trim.periodicity_error`` (``coordinates``): position
(3) m, attitude (3) rad (a rotation in the body frame), the hinges' angles (nj = nq - 7) rad, the body's
velocity (3) m/s, world frame, and angular velocity (3) rad/s, body frame, the hinges' rates (nj) rad/s
and the four wing joints' accelerations of the step before (4) rad/s^2, which the air's added mass reads.
The servo vehicle's hinges are its four wing joints (n = 24 coordinates, ``COORDINATES``); a thorax
vehicle's are its six (each wing's excitation, flap and rotation, in MuJoCo's qpos order; n = 28).

- The monodromy matrix Phi (n, n): column j is the change of P(s* + h e_j) - P(s* - h e_j) over 2 h.
  Its eigenvalues are the orbit's Floquet multipliers (|mu| > 1: a mode that grows beat by beat). Four
  are 1 by symmetry: the three positions and the turn about the vertical (the still air is the same
  everywhere and in every direction).
- The stability derivatives (6, 6): the change of the wings' aerodynamic force (N) and moment about the
  body's origin (N m), averaged over the beat and resolved in the body frame at the start of the beat,
  per unit change of the body's initial velocity (u, v, w, m/s, body frame) and angular velocity (p, q, r,
  rad/s): rows X, Y, Z, L, M, N, columns u, v, w, p, q, r. The body flies freely during that beat (a
  derivative of the beat map, not of a body held at a constant speed).
- The aerodynamic derivatives (6, 6): the same beats, with each step's force and moment resolved in the
  body frame of that step and divided by the change of the body's beat-averaged motion (its velocity and
  angular velocity in the body frame of each step) instead of its initial one: A_F A_V^-1, A_F the
  change of the mean body-frame wrench and A_V (``mean_motion``) that of the mean motion, per unit
  initial u, v, w, p, q, r. During a free beat a perturbed rate decays and the lift turns with the body;
  these derivatives leave both out, as a quasi-steady model of the air (force as a function of the
  body's present motion) defines them, and they are what ``damping`` compares with Cheng & Deng's
  analytic flapping counter-force and counter-torque (``DampingComparison``).
- The drive derivatives: the state's change over one beat per unit change of each drive input
  (``drive_inputs``, rad): the servo vehicle's stroke amplitude, stroke offset, differential amplitude and
  differential rotation phase (``DRIVE_INPUTS``), a thorax vehicle's excitation amplitude, bias and their
  left-minus-right differentials (``THORAX_DRIVE_INPUTS``: each wing's amplitude and bias), B (n, m), for a
  beat-averaged linear model s_{k+1} - s* = Phi (s_k - s*) + B (u_k - u*) (``control``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import ClassVar

import mujoco
import numpy as np

from mjflap import records
from mjflap.errors import InputError
from mjflap.output.versions import versions

from . import damping
from .rig import FlightRecord, FreeFlightRig, coupling_field, split_field
from .state import perturbed_state
from .trim import Trim, periodicity_error

COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw", "left_flap", "left_rotation", "right_flap",
               "right_rotation", "vx", "vy", "vz", "p", "q", "r", "left_flap_rate", "left_rotation_rate",
               "right_flap_rate", "right_rotation_rate", "left_flap_acc", "left_rotation_acc", "right_flap_acc",
               "right_rotation_acc")
"""The servo vehicle's perturbation coordinates, in order (module docstring; ``coordinates`` for any vehicle)."""
BODY_COORDINATES = 6
"""Position and attitude: the coordinates before the hinges' angles."""
DERIVATIVE_ROWS = ("X", "Y", "Z", "L", "M", "N")
DERIVATIVE_COLUMNS = ("u", "v", "w", "p", "q", "r")
DRIVE_INPUTS = ("amplitude_deg", "offset_deg", "differential_deg", "rotation_phase_differential_deg")
"""The ``WingDrive`` fields the drive matrix B differentiates, in its columns' order (per rad)."""
THORAX_DRIVE_INPUTS = ("amplitude_deg", "bias_deg", "differential_deg", "bias_differential_deg")
"""The ``ThoraxDrive`` fields B differentiates for a thorax vehicle: with the differentials, each wing's
excitation amplitude and bias."""
STEP = 1e-6
"""The finite-difference step of the servo vehicle, in units of each coordinate's scale (``state.scales``;
rad for a drive input)."""
THORAX_STEP = 1e-2
"""A thorax vehicle's finite-difference step, in the same units. Its passive rotation strikes the clamp's
damped wall, which MuJoCo's soft limit engages at the first physics step past it: a change of the state or
the drive moves that step, and the beat map jumps a little each time it does. Below about 1e-3 a central
difference sees the slope between two such jumps, not the map's; from about 1e-2 it spans enough of them to
converge (docs/background/free-flight.md#thorax-stability measures both)."""


def coordinates(model: mujoco.MjModel) -> tuple:
    """The perturbation coordinates of a vehicle's ``model``, in order (module docstring): its hinges named
    by their joints in qpos order (their rates in dof order, the same for hinges), the lagged accelerations
    by ``Vehicle.joint_names()``. The servo vehicle's are ``COORDINATES``."""
    from .model import Vehicle
    hinges = [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    hinges.sort(key=lambda name: model.joint(name).qposadr[0])
    return ("x", "y", "z", "roll", "pitch", "yaw", *hinges, "vx", "vy", "vz", "p", "q", "r",
            *(f"{h}_rate" for h in hinges), *(f"{j}_acc" for j in Vehicle.joint_names()))


def drive_inputs(vehicle) -> tuple:
    """The drive fields B differentiates for ``vehicle`` (a ``Vehicle``): ``DRIVE_INPUTS`` or, for a thorax
    vehicle, ``THORAX_DRIVE_INPUTS``."""
    return THORAX_DRIVE_INPUTS if vehicle.actuation == "thorax" else DRIVE_INPUTS


def finite_difference_step(vehicle) -> float:
    """The central differences' step for ``vehicle`` (a ``Vehicle``): ``STEP`` or, for a thorax vehicle,
    ``THORAX_STEP``."""
    return THORAX_STEP if vehicle.actuation == "thorax" else STEP


def velocity_start(n: int) -> int:
    """The index of vx in a deviation of ``n`` coordinates: 6 + nj, nj = (n - 16) / 2 hinges."""
    return BODY_COORDINATES + (n - 16) // 2


@dataclass(frozen=True)
class Multiplier:
    """One Floquet multiplier mu."""
    real: float = records.quantity("-", "Re mu")
    imag: float = records.quantity("-", "Im mu")
    modulus: float = records.quantity("-", "|mu|: > 1 grows beat by beat")
    rate: float = records.quantity("1/s", "ln |mu| / T: the mode's growth rate (< 0 decays)", nullable=True)


@dataclass(frozen=True)
class DampingComparison:
    """One stability derivative: mjflap's finite difference against Cheng & Deng's analytic value."""
    derivative: str = records.quantity("", "the derivative, force or moment _ motion (X_u: X per unit u)")
    finite_difference: float = records.quantity("N/(m/s), N/(rad/s), N m/(m/s) or N m/(rad/s)",
                                                "mjflap's, per unit beat-averaged body motion (aero_derivatives)")
    per_initial_motion: float = records.quantity("as finite_difference", "mjflap's per unit initial body motion "
                                                                         "(derivatives)")
    analytic: float = records.quantity("as finite_difference", "Cheng & Deng's flapping counter-force or "
                                                               "counter-torque on the orbit's kinematics")
    ratio: float = records.quantity("-", "finite_difference / analytic", nullable=True)
    tolerance: float = records.quantity("-", "the |ratio - 1| the docs state for this derivative (null: a coupling, "
                                             "compared without one)", nullable=True)
    agrees: bool | None = records.quantity("", "|ratio - 1| <= tolerance (null without a tolerance)")


@dataclass(frozen=True)
class StabilityRecord(records.Record):
    """stability.json: Floquet multipliers and stability derivatives of a hover orbit."""
    SCHEMA: ClassVar[str] = "stability"
    TITLE: ClassVar[str] = "stability.json: Floquet multipliers and stability derivatives of a hover orbit"
    vehicle: str = records.quantity("", "the vehicle preset")
    air: str = records.quantity("", "the aero model")
    f: float = records.quantity("Hz", "flapping frequency")
    coordinates: list[str] = records.quantity("", "the perturbation coordinates of the monodromy matrix (n: 24 "
                                                  "for the servo vehicle, 28 for a thorax vehicle)")
    multipliers: list[Multiplier] = records.quantity("", "the Floquet multipliers, largest modulus first")
    unstable: int = records.quantity("", "multipliers with |mu| > 1 + 1e-6")
    monodromy: list[list[float]] = records.quantity("", "Phi (n, n), the beat map's Jacobian in the coordinates")
    drive: list[list[float]] = records.quantity("", "B (n, m): d(state after a beat) / d(drive_inputs), per rad")
    derivative_rows: list[str] = records.quantity("", "X, Y, Z (N), L, M, N (N m): beat-averaged aero, body frame")
    derivative_columns: list[str] = records.quantity("", "u, v, w (m/s), p, q, r (rad/s): initial body motion")
    derivatives: list[list[float]] = records.quantity("", "(6, 6) stability derivatives, N/(m/s), N/(rad/s), "
                                                          "N m/(m/s), N m/(rad/s)")
    beat_maps: int = records.quantity("", "beat maps flown")
    cpu_s: float = records.quantity("s", "process CPU time")
    versions: dict[str, str] = records.quantity("", "the code the result was made with")
    mean_motion: list[list[float]] = records.quantity(
        "-", "A_V (6, 6): d(beat-averaged u, v, w, p, q, r, body frame of each step) / d(initial ones)",
        default_factory=list)
    aero_derivatives: list[list[float]] = records.quantity(
        "", "(6, 6) the aerodynamic derivatives, rows and units as derivatives, per unit beat-averaged body "
            "motion, each step's wrench in its own body frame", default_factory=list)
    analytic_derivatives: list[list[float]] | None = records.quantity(
        "", "(6, 6) Cheng & Deng's flapping counter-force and counter-torque on the orbit's kinematics "
            "(mjflap.vehicle.damping), rows and units as derivatives; null for an air without its coefficients",
        default=None)
    damping: list[DampingComparison] = records.quantity(
        "", "the damping derivatives and the longitudinal couplings compared with Cheng & Deng's",
        default_factory=list)
    actuation: str = records.quantity("", "how the wings are driven: servo or thorax", default="servo")
    step: float = records.quantity("-", "the central differences' step, in units of each coordinate's scale (rad "
                                        "for a drive input)", default=STEP)
    drive_inputs: list[str] = records.quantity(
        "", "the columns of drive, in order: the drive's fields (amplitude_deg, offset_deg, differential_deg, "
            "rotation_phase_differential_deg for servo; amplitude_deg, bias_deg, differential_deg, "
            "bias_differential_deg for thorax), per rad",
        default_factory=lambda: list(DRIVE_INPUTS[:3]))    # a file without it holds the first three's columns
    added_inertia_split: float = split_field()
    coupling: str = coupling_field()


@dataclass(frozen=True)
class Stability:
    """Stability of a hover orbit.

    Attributes:
        record: its ``StabilityRecord``.
        monodromy: (n, n) Phi (``coordinates``). drive: (n, m) B (``drive_inputs``). derivatives: (6, 6),
        per unit initial motion. multipliers: (n,) complex. aero_derivatives: (6, 6), per unit beat-averaged motion.
        analytic: (6, 6) Cheng & Deng's, or None (the air has no coefficients in ``damping``).
    """
    record: StabilityRecord
    monodromy: np.ndarray = field(repr=False)
    drive: np.ndarray = field(repr=False)
    derivatives: np.ndarray = field(repr=False)
    multipliers: np.ndarray = field(repr=False)
    aero_derivatives: np.ndarray = field(repr=False, default=None)
    analytic: np.ndarray | None = field(repr=False, default=None)


def _body_axes(quat: np.ndarray) -> np.ndarray:
    """(n, 3, 3) the body-to-world rotation of each quaternion (n, 4) (w, x, y, z)."""
    w, x, y, z = quat.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def _in_body_frames(rec: FlightRecord) -> tuple[np.ndarray, np.ndarray]:
    """(mean wrench (6,) N, N m, mean motion (6,) m/s, rad/s) over a beat recorded at every step, each step's
    aerodynamic force and moment and the body's velocity in that step's body frame."""
    R = _body_axes(rec.qpos[:, 3:7])
    into = lambda v: np.einsum("nji,nj->ni", R, v).mean(axis=0)       # noqa: E731 - R^T v, step by step
    return (np.concatenate([into(rec.force), into(rec.moment)]),
            np.concatenate([into(rec.qvel[:, :3]), rec.qvel[:, 3:6].mean(axis=0)]))


def _beat(rig: FreeFlightRig, cmd: np.ndarray, s0: tuple, d) -> tuple:
    """(the state's change in the coordinates, mean force (3,) N and moment (3,) N m, world frame, and
    ``_in_body_frames`` of the beat)."""
    rig.set_state(*perturbed_state(s0, d))
    rec = rig.fly(cmd)
    return periodicity_error(s0, rig.flight_state()), rec.mean_force, rec.mean_moment, _in_body_frames(rec)


def compare_damping(aero: np.ndarray, initial: np.ndarray, analytic: np.ndarray) -> list[DampingComparison]:
    """``DampingComparison`` of each of ``damping.DERIVATIVES``: ``aero`` (6, 6) the finite differences per
    unit beat-averaged motion, ``initial`` (6, 6) per unit initial motion, ``analytic`` (6, 6) Cheng &
    Deng's; each with its tolerance in ``damping.TOLERANCES``."""
    out = []
    for name in damping.DERIVATIVES:
        i, j = damping.derivative_index(name)
        a = float(analytic[i, j])
        ratio = float(aero[i, j]) / a if a != 0.0 else float("nan")
        tol = damping.TOLERANCES.get(name)
        agrees = None if tol is None else bool(math.isfinite(ratio) and abs(ratio - 1.0) <= tol)
        out.append(DampingComparison(derivative=name, finite_difference=float(aero[i, j]),
                                     per_initial_motion=float(initial[i, j]), analytic=a, ratio=ratio,
                                     tolerance=float("nan") if tol is None else tol, agrees=agrees))
    return out


def check_trimmed_on(orbit: Trim, rig: FreeFlightRig) -> None:
    """InputError (one line) unless ``rig`` flies the vehicle ``orbit`` was trimmed on, as far as its record
    says: the preset, the actuation, the thorax design (by value, ``Trim.thorax``) and the beat the servos
    track, which give the orbit's state and drive their meaning. The air and the coupling's split may differ:
    the same beats flown in another air is a diagnostic (the orbit is then no orbit there). The strip count
    is not recorded, so not checked."""
    r, v = orbit.record, rig.vehicle
    told = {"vehicle": (r.vehicle, v.preset.name), "actuation": (r.actuation, v.actuation),
            "kinematics": ({"params": r.params, "kinematics": r.kinematics}, v.kinematics_record())}
    differ = [k for k, (a, b) in told.items() if a != b] + (["thorax design"] if orbit.thorax != v.thorax else [])
    if differ:
        raise InputError(f"the orbit was trimmed on another vehicle than this rig's ({', '.join(differ)} not the "
                         f"same; the orbit's: {r.vehicle}, {r.actuation}; the rig's: {v.preset.name}, "
                         f"{v.actuation}): give the rig it was trimmed with")


def stability(orbit: Trim, rig: FreeFlightRig) -> Stability:
    """The Floquet multipliers, drive matrix and stability derivatives (per unit initial and per unit
    beat-averaged motion) of ``orbit`` (flown by ``rig``, the rig it was trimmed with: the same vehicle and
    air; another vehicle is refused, ``check_trimmed_on``), and, for an air ``damping.coefficients_of`` knows, Cheng &
    Deng's analytic damping derivatives on the orbit's kinematics compared with them (``compare_damping``)."""
    check_trimmed_on(orbit, rig)
    cpu = time.process_time()
    s0, s = (orbit.qpos, orbit.qvel, orbit.joint_acc), orbit.scales
    step = finite_difference_step(rig.vehicle)
    q0 = orbit.qpos
    cmd = rig.vehicle.beat_commands(rig.model, orbit.drive)
    n = s.size
    iv = velocity_start(n)              # vx: the velocity block starts after the nj hinges' angles
    Phi = np.empty((n, n))
    R0 = np.zeros(9)
    mujoco.mju_quat2Mat(R0, q0[3:7])
    R0 = R0.reshape(3, 3)
    D = np.empty((6, 6))
    AF, AV = np.empty((6, 6)), np.empty((6, 6))
    maps = 0
    for j in range(n):
        d = np.zeros(n)
        d[j] = step * s[j]
        if iv <= j < iv + 3:            # a body-frame velocity column: the world-frame change R0 e_j
            d[iv:iv + 3] = R0[:, j - iv] * step * s[j]
        ep, fp, mp, bp = _beat(rig, cmd, s0, d)
        em, fm, mm, bm = _beat(rig, cmd, s0, -d)
        maps += 2
        h = 2.0 * step * s[j]
        Phi[:, j] = (ep - em) / h
        if iv <= j < iv + 6:
            D[:3, j - iv] = R0.T @ (fp - fm) / h
            D[3:, j - iv] = R0.T @ (mp - mm) / h
            AF[:, j - iv] = (bp[0] - bm[0]) / h
            AV[:, j - iv] = (bp[1] - bm[1]) / h
    aero = AF @ np.linalg.inv(AV)
    # Phi's velocity columns were taken along the body axes: back to the world axes of the coordinates
    Phi[:, iv:iv + 3] = Phi[:, iv:iv + 3] @ R0.T
    inputs = drive_inputs(rig.vehicle)
    B = np.empty((n, len(inputs)))
    for k, name in enumerate(inputs):
        h_deg = math.degrees(step)
        cols = []
        for sign in (1.0, -1.0):
            drive = replace(orbit.drive, **{name: getattr(orbit.drive, name) + sign * h_deg})
            c = rig.vehicle.beat_commands(rig.model, drive)
            cols.append(_beat(rig, c, s0, np.zeros(n))[0])
            maps += 1
        B[:, k] = (cols[0] - cols[1]) / (2.0 * step)
    try:
        analytic = damping.orbit_damping(orbit, rig)
    except InputError:                      # an air without translational coefficients: nothing to compare
        analytic = None
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    f = rig.vehicle.f
    mult = [Multiplier(real=float(z.real), imag=float(z.imag), modulus=float(abs(z)),
                       rate=float(math.log(abs(z)) * f) if abs(z) > 0 else float("nan")) for z in mu]
    rec = StabilityRecord(
        vehicle=rig.vehicle.preset.name, air=rig.air_label, f=f, coordinates=list(coordinates(rig.model)),
        multipliers=mult,
        unstable=int(np.sum(np.abs(mu) > 1.0 + 1e-6)), monodromy=Phi.tolist(), drive=B.tolist(),
        derivative_rows=list(DERIVATIVE_ROWS), derivative_columns=list(DERIVATIVE_COLUMNS), derivatives=D.tolist(),
        beat_maps=maps, cpu_s=time.process_time() - cpu, versions=versions(), mean_motion=AV.tolist(),
        aero_derivatives=aero.tolist(), analytic_derivatives=None if analytic is None else analytic.tolist(),
        damping=[] if analytic is None else compare_damping(aero, D, analytic), actuation=rig.vehicle.actuation,
        step=step, drive_inputs=list(inputs), added_inertia_split=rig.split, coupling=rig.coupling)
    return Stability(record=rec, monodromy=Phi, drive=B, derivatives=D, multipliers=mu, aero_derivatives=aero,
                     analytic=analytic)
