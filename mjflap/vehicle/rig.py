"""The free-flight rig: the vehicle's MJCF flown by a step loop that puts each wing's air on it.

Each physics step runs

    ctrl <- servo command;  mj_step1  (positions, velocities of the current state)
    for each wing: the body's motion at the wing base B (velocity relative to still air, angular
        velocity), in the wing frame -> the aero kernel (``mjflap.aero.base``, API 2) -> wrench ->
        world frame, about the wing's COM -> xfrc_applied of that wing
    mj_step2  (accelerations, integration)

as the fixed rigs' loop (``mjflap.lab.step_loop``) does for one bolted wing. The coupling is explicit: a step's
air reads the hinges' accelerations of the step before, so a hinge whose air's added inertia m_a is about its
own inertia I rings at the step rate (a_k ~ -(m_a / I) a_{k-1}), and grows once m_a > I. The estimate M of
a rotation hinge's added inertia is the 2-D flat plate's about its leading edge, (9 pi / 128) rho c^4 per unit
span, summed over the strips (``rotation_added_inertia``). A rig with ``split_added_inertia=True`` moves M to
the hinge's side: M joins the rotation hinge's armature
and M times the hinge's acceleration of the step before is applied to it (``qfrc_applied``), so

    (I + M) a_k - M a_{k-1} = torque + air(a_{k-1}),   i.e.   I a_k = torque + air(a_{k-1}) - M (a_k - a_{k-1}),

the same equation as the plain coupling but for M (a_k - a_{k-1}), a step's change of the acceleration, while
the ringing's ratio becomes (m_a - M) / (I + M) (the "added-mass partitioned" idea of Banks, Henshaw &
Schwendeman, J. Comput. Phys. 269, 2014). No sub-iterations. Two implementations of the
same loop: ``loop="compiled"`` (numba, MuJoCo's C ``mj_step1``/``mj_step2``; the default) and
``loop="python"`` (the plain reference through the bindings, where the body's motion at B comes from
``mj_objectVelocity``). tests/test_vehicle.py checks they agree.

A rig with ``coupling="iterated"`` couples strongly instead: the wrench W applied in step k is the air at the
step's own end state, the positions and velocities at t_{k+1} (and the joints' accelerations a_k) that MuJoCo's
integrator reaches with W applied, so W is the fixed point of W -> air(end state(W)). Sub-iterations find it
(``_iterated_loop``: each flies the step with a trial W through ``mj_step2`` on a scratch copy of the data,
re-runs a stateful air's step from a copy of its buffer, and updates W, a relaxed first step, then interface
quasi-Newton) to ``ITERATION_RTOL``. A lattice's added mass (-rho dGamma/dt, Gamma from the wing's motion at
t_{k+1}) is then in the step that it accelerates, a backward-Euler coupling with no step-to-step ringing from
a lag. It costs one air evaluation per sub-iteration (``coupling_counts``) and runs through the bindings.
Only this module touches the
vehicle's ``MjData``.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from mjflap import records
from mjflap.aero import AeroModel, get_model
from mjflap.aero.base import BODY_MOTION, FREE_FLIGHT_API, compiled_for, in_chunks, is_compiled, kernel_coeffs
from mjflap.aero.registry import model_label
from mjflap.errors import InputError, SimulationError, named, require_bool, require_int, require_range, shown
from mjflap.geometry.wing import AIR_DENSITY, RHO_MAX, RHO_MIN
from mjflap.lab import mujoco_native

from .model import BODY, FREE_JOINT, SIDES, Vehicle


@dataclass(frozen=True)
class FlightRecord:
    """What one stretch of free flight recorded, every ``every``-th physics step; row j is the state at
    step j * every, before it is integrated.

    Attributes:
        t: (n,) s, simulation time.
        qpos: (n, nq) MuJoCo's positions: the body's (x, y, z m; quaternion w, x, y, z), then the wing
            joints (rad) in ``Vehicle.joint_names()`` order.
        qvel: (n, nv) the body's linear velocity (m/s, world frame) and angular velocity (rad/s, body
            frame), then the wing joints' rates (rad/s).
        aero: (n, 2, 6) each wing's aerodynamic wrench (left, right), wing frame: F N, M N m about B.
        force: (n, 3) N, both wings' aerodynamic force, world frame.
        moment: (n, 3) N m, both wings' aerodynamic moment about the body's origin, world frame.
        sensordata: (n, nsensordata) the model's sensors (gyro, accelerometer), read by name.
        mean_force: (3,) N, the aerodynamic force averaged over every physics step of the stretch, world frame.
        mean_moment: (3,) N m, likewise the moment about the body's origin, world frame.
    """
    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    aero: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    sensordata: np.ndarray
    mean_force: np.ndarray
    mean_moment: np.ndarray


@dataclass(frozen=True)
class CouplingCounts:
    """How much a rig's coupling worked (``FreeFlightRig.coupling_counts``).

    Attributes:
        steps: physics steps flown.
        evaluations: evaluations of the air (both wings once each): one a step for the explicit coupling, one
            per sub-iteration for the iterated one.
        most: the most evaluations of one step.
        unconverged: steps whose sub-iterations stopped at ``MAX_ITERATIONS`` above ``ITERATION_RTOL``.
        worst_residual: the largest relative residual a step was flown at (``_iterated_loop``; 0: explicit).
    """
    steps: int
    evaluations: int
    most: int
    unconverged: int
    worst_residual: float

    def since(self, before: CouplingCounts) -> CouplingCounts:
        """The counts of the stretch flown after ``before`` (its ``most`` and ``worst_residual`` are the
        rig's own since it was made, if those grew before the stretch)."""
        return CouplingCounts(self.steps - before.steps, self.evaluations - before.evaluations, self.most,
                              self.unconverged - before.unconverged, self.worst_residual)

    @property
    def mean(self) -> float:
        """Air evaluations per step (0 for no steps)."""
        return self.evaluations / self.steps if self.steps else 0.0


@numba.njit(cache=True)
def _air_on_wing(kernel, use_aero, wing, gain, xb, vb, wb, qpos, qvel, qacc, xmat, xpos, xipos, xfrc, r, c, dr,
                 rho, coeffs, t, state, w, force, moment):
    """One wing's air: the kernel's wrench from this wing's joints and the body's motion at its base B,
    times ``gain``, applied through xfrc_applied; adds its world force and moment about the body's origin ``xb`` to
    ``force``, ``moment``. ``wing`` = (qadr_flap, qadr_rot, dof_flap, dof_rot, wing body, stroke-plane
    body). False when the wrench is not finite."""
    q_f, q_r, v_f, v_r, wid, sp = wing[0], wing[1], wing[2], wing[3], wing[4], wing[5]
    if not use_aero:
        for i in range(6):
            w[i] = 0.0
        return True
    # the velocity of B: the body's at its origin plus omega x (B - origin), world frame
    ax, ay, az = xpos[sp, 0] - xb[0], xpos[sp, 1] - xb[1], xpos[sp, 2] - xb[2]
    vx = vb[0] + wb[1] * az - wb[2] * ay
    vy = vb[1] + wb[2] * ax - wb[0] * az
    vz = vb[2] + wb[0] * ay - wb[1] * ax
    R = xmat[wid]
    state[0] = qpos[q_r]
    state[1] = qvel[v_f]
    state[2] = qvel[v_r]
    # the previous step's accelerations, as on the fixed rigs (the current ones need these forces)
    state[3] = qacc[v_f]
    state[4] = qacc[v_r]
    state[5] = qpos[q_f]
    state[6] = t
    for i in range(3):                      # world -> wing frame: R^T
        state[7 + i] = R[i] * vx + R[3 + i] * vy + R[6 + i] * vz
        state[10 + i] = R[i] * wb[0] + R[3 + i] * wb[1] + R[6 + i] * wb[2]
    kernel(state, r, c, dr, rho, coeffs, w)
    for i in range(6):
        w[i] *= gain
        if not math.isfinite(w[i]):
            return False
    fx = R[0] * w[0] + R[1] * w[1] + R[2] * w[2]
    fy = R[3] * w[0] + R[4] * w[1] + R[5] * w[2]
    fz = R[6] * w[0] + R[7] * w[1] + R[8] * w[2]
    mx = R[0] * w[3] + R[1] * w[4] + R[2] * w[5]
    my = R[3] * w[3] + R[4] * w[4] + R[5] * w[5]
    mz = R[6] * w[3] + R[7] * w[4] + R[8] * w[5]
    xfrc[wid, 0], xfrc[wid, 1], xfrc[wid, 2] = fx, fy, fz
    # xfrc_applied acts at the wing's COM: move the moment from B there
    ex, ey, ez = xpos[wid, 0] - xipos[wid, 0], xpos[wid, 1] - xipos[wid, 1], xpos[wid, 2] - xipos[wid, 2]
    xfrc[wid, 3] = mx + ey * fz - ez * fy
    xfrc[wid, 4] = my + ez * fx - ex * fz
    xfrc[wid, 5] = mz + ex * fy - ey * fx
    bx, by, bz = xpos[wid, 0] - xb[0], xpos[wid, 1] - xb[1], xpos[wid, 2] - xb[2]
    force[0] += fx
    force[1] += fy
    force[2] += fz
    moment[0] += mx + by * fz - bz * fy
    moment[1] += my + bz * fx - bx * fz
    moment[2] += mz + bx * fy - by * fx
    return True


@numba.njit(cache=True)
def _compiled_loop(mj_step1, mj_step2, maddr, daddr, kernel, use_aero, ctrl_cmd, wings, gains, split, free, r, c, dr,
                   rho, coeffs_l, coeffs_r, k0, dt, every, ctrl, qpos, qvel, qacc, xmat, xpos, xipos, xfrc, qfrc,
                   sensordata, out_qpos, out_qvel, out_aero, out_force, out_moment, out_sensor, sums):
    """The free-flight loop, compiled (module docstring). ``ctrl_cmd`` (n, nu) per step; ``wings`` (2, 6)
    as ``_air_on_wing`` takes them, ``gains`` (2,) each one's wrench factor, ``split`` (2,) kg m^2 each
    rotation hinge's added-inertia split (module docstring; 0: none, ``qfrc`` left alone); ``coeffs_l``,
    ``coeffs_r`` each wing's kernel data (one array twice for a stateless air; a stateful one keeps each
    wing's own state); ``free`` = (qposadr, dofadr, body id) of the free joint. Step k runs
    at t = (k0 + k) dt. Records every ``every``-th step; ``sums`` (6,) accumulates every step's world
    force and moment. Returns the steps completed (fewer when the state or a wrench became non-finite)."""
    nu = ctrl_cmd.shape[1]
    dof, bid = free[1], free[2]
    state = np.zeros(13)
    w = np.zeros(6)
    vb, wl, wb = np.zeros(3), np.zeros(3), np.zeros(3)
    force, moment = np.zeros(3), np.zeros(3)
    for k in range(ctrl_cmd.shape[0]):
        for a in range(nu):
            ctrl[a] = ctrl_cmd[k, a]
        mj_step1(maddr, daddr)
        for i in range(qvel.shape[0]):
            if not math.isfinite(qvel[i]):
                return k
        for i in range(qpos.shape[0]):
            if not math.isfinite(qpos[i]):
                return k
        Rb = xmat[bid]
        xb = xpos[bid]
        for i in range(3):
            vb[i] = qvel[dof + i]           # free joint: linear velocity, world frame
            wl[i] = qvel[dof + 3 + i]       # angular velocity, body frame
        for i in range(3):
            wb[i] = Rb[3 * i] * wl[0] + Rb[3 * i + 1] * wl[1] + Rb[3 * i + 2] * wl[2]
        for i in range(3):
            force[i] = 0.0
            moment[i] = 0.0
        j = k // every
        record = k % every == 0
        for s in range(wings.shape[0]):
            if not _air_on_wing(kernel, use_aero, wings[s], gains[s], xb, vb, wb, qpos, qvel, qacc, xmat, xpos,
                                xipos, xfrc, r, c, dr, rho, coeffs_l if s == 0 else coeffs_r, (k0 + k) * dt, state,
                                w, force, moment):
                return k
            if record:
                for i in range(6):
                    out_aero[j, s, i] = w[i]
            if split[s] != 0.0:
                qfrc[wings[s, 3]] = split[s] * qacc[wings[s, 3]]
        if record:
            for i in range(qpos.shape[0]):
                out_qpos[j, i] = qpos[i]
            for i in range(qvel.shape[0]):
                out_qvel[j, i] = qvel[i]
            for i in range(3):
                out_force[j, i] = force[i]
                out_moment[j, i] = moment[i]
            for i in range(sensordata.shape[0]):
                out_sensor[j, i] = sensordata[i]
        for i in range(3):
            sums[i] += force[i]
            sums[3 + i] += moment[i]
        mj_step2(maddr, daddr)
    return ctrl_cmd.shape[0]


def _python_loop(m, d, kernel, use_aero, ctrl_cmd, wings, gains, split, free, r, c, dr, rho, coeffs_l, coeffs_r, k0,
                 dt, every,
                 out_qpos, out_qvel, out_aero, out_force, out_moment, out_sensor, sums):
    """The plain reference for ``_compiled_loop``: the same steps through the bindings, the body's motion
    at each wing base from ``mj_objectVelocity`` (world orientation)."""
    state, w, vel = np.zeros(13), np.zeros(6), np.zeros(6)
    for k in range(ctrl_cmd.shape[0]):
        d.ctrl[:] = ctrl_cmd[k]
        mujoco.mj_step1(m, d)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return k
        xb = d.xpos[int(free[2])].copy()
        F, M = np.zeros(3), np.zeros(3)
        record = k % every == 0
        for s, wing in enumerate(wings):
            q_f, q_r, v_f, v_r, wid, sp = (int(i) for i in wing)
            if use_aero:
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, sp, vel, 0)
                R = d.xmat[wid].reshape(3, 3)
                state[:7] = (d.qpos[q_r], d.qvel[v_f], d.qvel[v_r], d.qacc[v_f], d.qacc[v_r], d.qpos[q_f],
                             (k0 + k) * dt)
                state[BODY_MOTION:BODY_MOTION + 3] = R.T @ vel[3:]
                state[BODY_MOTION + 3:] = R.T @ vel[:3]
                kernel(state, r, c, dr, rho, coeffs_l if s == 0 else coeffs_r, w)
                w *= gains[s]
                if not np.all(np.isfinite(w)):
                    return k
                f, mB = R @ w[:3], R @ w[3:]
                d.xfrc_applied[wid, :3] = f
                d.xfrc_applied[wid, 3:] = mB + np.cross(d.xpos[wid] - d.xipos[wid], f)
                F += f
                M += mB + np.cross(d.xpos[wid] - xb, f)
            else:
                w[:] = 0.0
            if split[s] != 0.0:
                d.qfrc_applied[v_r] = split[s] * d.qacc[v_r]
            if record:
                out_aero[k // every, s] = w
        if record:
            j = k // every
            out_qpos[j], out_qvel[j], out_force[j], out_moment[j] = d.qpos, d.qvel, F, M
            out_sensor[j] = d.sensordata
        sums[:3] += F
        sums[3:] += M
        mujoco.mj_step2(m, d)
    return ctrl_cmd.shape[0]


COUPLINGS = ("explicit", "iterated")
"""How the free-flight loop couples the air to the vehicle (module docstring)."""


def coupling_field():
    """A record's ``coupling`` field: the ``FreeFlightRig.coupling`` of the rig that made it."""
    return records.quantity("", "how the air was coupled to the vehicle: explicit (each step's air from the step "
                                "before's accelerations) or iterated (sub-iterated to the step's own; FreeFlightRig)",
                            default="explicit")


def split_field():
    """A record's ``added_inertia_split`` field, kg m^2: the ``FreeFlightRig.split`` of the rig that made it."""
    return records.quantity("kg m^2", "the added inertia each rotation hinge carries on its side of the coupling "
                                      "(FreeFlightRig.split; 0: the plain explicit coupling)", default=0.0)


ITERATION_RTOL = 1e-4
"""The iterated coupling's tolerance: a step's sub-iterations stop once no component of the wings' wrench
(world frame, each wing's force and its moment about its COM) changes by more than this times the largest
force's magnitude (for the forces) or the largest moment's (for the moments), plus ``ITERATION_ATOL``. Not much
tighter: a lattice's step is not smooth in the motion to round-off (its wake steps and refused Kutta solves
switch on it)."""
ITERATION_ATOL = 1e-9
"""N and N m, the absolute part of that tolerance (a step whose air is about still)."""
MAX_ITERATIONS = 20
"""The air evaluations a step may take. A step that has not converged by then (an air whose load jumps with
the motion, e.g. a strip's inflow changing sides, may have no fixed point: the iterates alternate between its
two branches) is flown from the iterate of least residual, evaluated once more, and counted
(``FreeFlightRig.coupling_counts``)."""
FIRST_RELAXATION = 0.5
"""The first sub-iteration's relaxation factor, before the quasi-Newton update has a change to go on: an added
inertia equal to the hinge's own converges in one step at 0.5."""


def _air_at_end(m, d, scratch, load, kernel, use_aero, wings, gains, free, r, c, dr, rho, coeffs_l, coeffs_r, kept,
                t_end, state, w, wb, force, moment, aero):
    """One evaluation of the iterated coupling: the step of ``d`` (after ``mj_step1``) flown on ``scratch``
    with the wings' applied wrench ``load`` (2, 6) (``xfrc_applied`` rows, world frame, at each wing's COM),
    by MuJoCo's own ``mj_step2``, so the end state is the one the integrator reaches; then both wings' air
    at that end state at ``t_end`` (a stateful air's buffers first put back to ``kept``). Returns the air's
    wrench (2, 6) as ``xfrc_applied`` rows, with ``force``, ``moment`` and ``aero`` (2, 6) as
    ``_compiled_loop`` records them, or None if one is not finite."""
    bid, dof = int(free[2]), int(free[1])
    mujoco.mj_copyData(scratch, m, d)
    for s in range(wings.shape[0]):
        scratch.xfrc_applied[wings[s, 4]] = load[s]
    mujoco.mj_step2(m, scratch)
    mujoco.mj_kinematics(m, scratch)
    if kept is not None:
        coeffs_l[:] = kept[0]
        coeffs_r[:] = kept[1]
    v1 = scratch.qvel
    wb[:] = scratch.xmat[bid].reshape(3, 3) @ v1[dof + 3:dof + 6]
    force[:] = 0.0
    moment[:] = 0.0
    for s in range(wings.shape[0]):
        if not _air_on_wing(kernel, use_aero, wings[s], gains[s], scratch.xpos[bid], v1[dof:dof + 3], wb,
                            scratch.qpos, v1, scratch.qacc, scratch.xmat, scratch.xpos, scratch.xipos,
                            scratch.xfrc_applied, r, c, dr, rho, coeffs_l if s == 0 else coeffs_r, t_end, state, w,
                            force, moment):
            return None
        aero[s] = w
    return scratch.xfrc_applied[wings[:, 4]].copy()


def _iterated_loop(m, d, scratch, kernel, use_aero, ctrl_cmd, wings, gains, free, r, c, dr, rho, coeffs_l,
                   coeffs_r, stateful, k0, dt, every, out_qpos, out_qvel, out_aero, out_force, out_moment,
                   out_sensor, sums, counts, residuals):
    """The iterated coupling (module docstring): each step's air is evaluated at the step's own end state
    (``_air_at_end``: the step flown with a trial wrench), and the wrench applied is the fixed point of
    wrench -> the air at the end state it gives, found by interface quasi-Newton iterations with a
    least-squares inverse Jacobian built from the step's own iterates (IQN-ILS: Degroote, Bathe & Vierendeels,
    Comput. Struct. 87, 2009), each evaluation re-running the air's step from the state it had before the step
    (a stateful air's buffers copied). ``scratch``: an MjData of the same model. ``counts`` (n,) receives each
    step's air evaluations, ``residuals`` (n,) its relative wrench change at the one flown
    (``ITERATION_RTOL``). Returns the steps completed (as ``_compiled_loop``)."""
    ids = wings[:, 4]
    state, w, wb = np.zeros(13), np.zeros(6), np.zeros(3)
    force, moment, aero = np.zeros(3), np.zeros(3), np.zeros((2, 6))
    kept = (coeffs_l.copy(), coeffs_r.copy()) if stateful else None
    args = (kernel, use_aero, wings, gains, free, r, c, dr, rho, coeffs_l, coeffs_r, kept)
    for k in range(ctrl_cmd.shape[0]):
        d.ctrl[:] = ctrl_cmd[k]
        mujoco.mj_step1(m, d)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return k
        if stateful:
            kept[0][:] = coeffs_l
            kept[1][:] = coeffs_r
        t_end = (k0 + k + 1) * dt
        x = d.xfrc_applied[ids].copy()  # the first guess: the step before's wrench (the explicit one's, nearly)
        r_old = g_old = None
        dR, dG, best = [], [], (math.inf, x)
        it = 0
        while True:
            it += 1
            g = _air_at_end(m, d, scratch, x, *args, t_end, state, w, wb, force, moment, aero)
            if g is None:
                return k
            res = g - x
            scale = np.array([np.max(np.abs(g[:, :3])), np.max(np.abs(g[:, 3:]))]) + ITERATION_ATOL
            rel = max(np.max(np.abs(res[:, :3])) / scale[0], np.max(np.abs(res[:, 3:])) / scale[1])
            if rel < best[0]:
                best = (rel, x)
            if rel <= ITERATION_RTOL:
                break
            if it == MAX_ITERATIONS:
                # no fixed point within the tolerance: fly the best iterate
                x = best[1]
                it += 1
                g = _air_at_end(m, d, scratch, x, *args, t_end, state, w, wb, force, moment, aero)
                if g is None:
                    return k
                rel = best[0]
                break
            if r_old is None:
                x = x + FIRST_RELAXATION * res
            else:
                # IQN-ILS: the residual's and the map's changes over the step's iterations, newest first,
                # each component in units of its kind's scale
                dR.insert(0, ((res - r_old) / scale[None, [0, 0, 0, 1, 1, 1]]).ravel())
                dG.insert(0, (g - g_old).ravel())
                coef = np.linalg.lstsq(np.array(dR).T, -(res / scale[None, [0, 0, 0, 1, 1, 1]]).ravel(),
                                       rcond=None)[0]
                x = g + (np.array(dG).T @ coef).reshape(g.shape)
            r_old, g_old = res, g
        counts[k], residuals[k] = it, rel
        d.xfrc_applied[ids] = x         # what the end state evaluated was flown with
        if k % every == 0:
            j = k // every
            out_aero[j] = aero
            out_qpos[j], out_qvel[j], out_force[j], out_moment[j] = d.qpos, d.qvel, force, moment
            out_sensor[j] = d.sensordata
        sums[:3] += force
        sums[3:] += moment
        mujoco.mj_step2(m, d)
    return ctrl_cmd.shape[0]


def rotation_added_inertia(strips, rho: float) -> float:
    """kg m^2, the added inertia of a wing turning about its leading edge as 2-D flat-plate strips: the sum of
    pi rho b^4 (1/8 + a^2) dr with b = c / 2 and the axis a = -1 half-chords from mid-chord (Theodorsen, NACA
    Report 496, 1935), (9 pi / 128) rho c^4 dr; ``strips`` (c, dr m), ``rho`` kg/m^3."""
    c, dr = np.asarray(strips.c, dtype=float), np.asarray(strips.dr, dtype=float)
    return float(9.0 * math.pi / 128.0 * rho * np.sum(c ** 4 * dr))


class FreeFlightRig:
    """A vehicle in free flight, in still air.

    Args:
        vehicle: what flies (``Vehicle``).
        air: the aero model (a spec or an instance; default: the vehicle preset's), or None for vacuum.
            It must be written for kernel API >= ``FREE_FLIGHT_API`` (it sees the body move). A stateful air
            (the vortex lattice) flies one instance per wing (``wing_airs``: ``air`` on the left wing, a copy
            on the right), each with its own wake, returned to rest by ``set_state``.
        rho: kg/m^3, air density, [RHO_MIN, RHO_MAX] (``geometry.wing``).
        split_added_inertia: move the rotation hinges' added-inertia estimate to their side of the coupling
            (module docstring); False (default): the plain explicit coupling.
        coupling: "explicit" (default: each step's air from the step before's accelerations, compiled) or
            "iterated" (sub-iterated to the step's own, through the bindings; module docstring). Not with
            ``split_added_inertia`` (the split is a remedy for the explicit coupling).
    """

    def __init__(self, vehicle: Vehicle, air: str | AeroModel | None = "", *, rho: float = AIR_DENSITY,
                 split_added_inertia: bool = False, coupling: str = "explicit"):
        if not isinstance(vehicle, Vehicle):
            raise InputError(f"vehicle = {shown(vehicle)} must be a Vehicle (model.Vehicle(name) builds one)")
        split_added_inertia = require_bool("split_added_inertia", split_added_inertia)
        rho = require_range("rho", rho, RHO_MIN, RHO_MAX, "kg/m^3")
        if not isinstance(coupling, str) or coupling not in COUPLINGS:
            raise InputError(f"{named('coupling')} = {shown(coupling)} must be one of {', '.join(COUPLINGS)}")
        if coupling == "iterated" and split_added_inertia:
            raise InputError(f"{named('coupling')} = 'iterated' takes the air's added mass in full at every step; the "
                             f"added inertia split ({named('split_added_inertia')}) is for the explicit coupling, not "
                             f"both")
        self.coupling = coupling
        """"explicit" or "iterated" (module docstring)."""
        self.vehicle = vehicle
        spec = air if air != "" else vehicle.preset.air
        self.air = None if spec is None else (spec if isinstance(spec, AeroModel) else get_model(spec))
        self.air_label = None if spec is None else model_label(spec)
        """What the records name the air by: its spec as given, options included (``registry.model_label``;
        an instance's name with `` (instance)``); None in vacuum."""
        if self.air is not None:
            name = getattr(self.air, "name", "") or type(self.air).__name__
            if self.air.kernel_api < FREE_FLIGHT_API:
                raise InputError(f"{named('air')} = {name!r} cannot fly on a free body (its kernel does not see the "
                                 f"body move); the allowed airs are those of kernel API >= {FREE_FLIGHT_API}: paper, "
                                 f"paper-truncated, sane-dickinson, whitney-wood, mujoco-fluid, vortex-lattice, "
                                 f"vortex-lattice-attached")
            if not is_compiled(self.air.kernel()):
                raise InputError(f"{named('air')} = {name!r} has a plain Python kernel; free flight needs a numba "
                                 f"kernel")
        self.wing_airs = (self.air, copy.deepcopy(self.air) if self.air is not None and self.air.stateful
                          else self.air)
        """The air of each wing (left, right): the same instance unless it is stateful."""
        self.wake_start = None
        """None (a stateful air starts every flight from rest), or each wing's air state (``wake_here``) that
        ``set_state`` restores instead: the flights then start in that wake, the body where it was left."""
        self.rho = float(rho)
        self.model = vehicle.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        j = m.joint(FREE_JOINT)
        self._free = np.array([j.qposadr[0], j.dofadr[0], m.body(BODY).id], dtype=np.int64)
        rows = []
        for side in SIDES:
            jf, jr = m.joint(f"{side}_flap"), m.joint(f"{side}_rotation")
            rows.append([jf.qposadr[0], jr.qposadr[0], jf.dofadr[0], jr.dofadr[0], m.body(f"{side}_wing").id,
                         m.body(f"{side}_stroke_plane").id])
        self._wings = np.array(rows, dtype=np.int64)
        self._joint_q = self._wings[:, :2].ravel()      # left flap, left rot, right flap, right rot
        self._joint_v = self._wings[:, 2:4].ravel()
        self._gains = np.ones(2)
        self._split = np.zeros(2)
        if split_added_inertia:
            if vehicle.actuation != "servo":
                raise InputError(f"{named('split_added_inertia')} is for the servo vehicle; a {vehicle.actuation!r} "
                                 f"vehicle's passive rotation is not split (its trim does not converge with it)")
            self._split[:] = rotation_added_inertia(vehicle.strips, self.rho)
            m.dof_armature[self._wings[:, 3]] += self._split
        self.split = float(self._split[0])
        """kg m^2, the added inertia each rotation hinge carries on its side of the coupling (0: none)."""
        self._varied = False
        self._steps = 0
        self._scratch = mujoco.MjData(self.model) if coupling == "iterated" else None
        self._counts = [0, 0, 0, 0, 0.0]        # ``coupling_counts``
        self._code = None           # (kernel, the compiled loop's machine code for it): typing 33 arguments
        #                             costs more than a short flight's physics (an environment's 2 ms step)

    def vary(self, *, mass_factor: float = 1.0, com_shift: np.ndarray = (0.0, 0.0, 0.0),
             wing_gains: tuple = (1.0, 1.0)) -> None:
        """Make the vehicle flown differ from its preset (robustness trials): its whole mass times
        ``mass_factor`` (the fuselage takes the change, its inertia scaled with its mass), its centre of mass
        moved by ``com_shift`` (3,) m in the body frame (exactly at the reference pose, the wings at 0; the
        fuselage's own moved to make it so), each wing's aerodynamic wrench times ``wing_gains`` (left,
        right). Call before ``set_state``, once per rig (a second call is refused)."""
        if self._varied:
            raise InputError("vary: this rig's vehicle was varied already (a second change would compound the "
                             "first); vary a fresh FreeFlightRig")
        gains, shift = np.asarray(wing_gains, dtype=float), np.asarray(com_shift, dtype=float)
        if gains.shape != (2,) or shift.shape != (3,):
            raise InputError(f"vary: wing_gains must be 2 numbers (left, right) and com_shift 3 (m, body frame), "
                             f"not of shapes {gains.shape} and {shift.shape}")
        m, d, b = self.model, self.data, self.model.body(BODY).id
        total, own = self.mass, float(m.body_mass[b])
        new_total = float(mass_factor) * total
        new_own = own + new_total - total
        if not (math.isfinite(new_own) and new_own > 0) or not all(math.isfinite(g) and g > 0 for g in gains) \
                or not np.all(np.isfinite(shift)):
            raise InputError(f"mass_factor = {mass_factor!r}, wing_gains = {wing_gains!r} and com_shift = "
                             f"{com_shift!r} must leave a positive mass, positive gains and a finite shift")
        # in the body frame at the model's reference pose (wings at 0): the whole vehicle's COM c and the
        # wings' first moment w = M c - m_f p_f stay; the fuselage's p_f' makes the new COM c + shift
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        R = d.xmat[b].reshape(3, 3)
        c = R.T @ (d.subtree_com[b] - d.xpos[b])
        wings = total * c - own * m.body_ipos[b]
        m.body_inertia[b] *= new_own / own
        m.body_mass[b] = new_own
        m.body_ipos[b] = (new_total * (c + shift) - wings) / new_own
        mujoco.mj_setConst(m, self.data)
        self._gains = gains.copy()
        self._varied = True

    @property
    def timestep(self) -> float:
        """s, physics step."""
        return float(self.model.opt.timestep)

    @property
    def mass(self) -> float:
        """kg, the whole vehicle's."""
        return float(self.model.body_subtreemass[self.model.body(BODY).id])

    @property
    def weight(self) -> float:
        """N, the vehicle's weight, m |g|."""
        return self.mass * float(np.linalg.norm(self.model.opt.gravity))

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray, joint_acc: np.ndarray | None = None) -> None:
        """Put the vehicle in state (qpos (nq,), qvel (nv,)) (``FlightRecord`` explains the layout) at t = 0.

        The air of a step reads the wing joints' accelerations of the step before (the current ones need the
        very forces being computed), so those four are part of a flight's state too: ``joint_acc`` (4,)
        rad/s^2 (``joint_accelerations``; ``Vehicle.joint_names()`` order), or None for those of the state
        itself in vacuum (``mj_forward``)."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        if joint_acc is not None:
            self.data.qacc[self._joint_v] = joint_acc
        self._steps = 0
        if self.air is not None and self.air.stateful:
            for s, air in enumerate(self.wing_airs):
                air.reset()
                if self.wake_start is not None:
                    kernel_coeffs(air, self.vehicle.strips)[:] = self.wake_start[s]

    def wake_here(self) -> tuple:
        """Each wing's stateful air now, as a flight that starts from here would carry it on (the vortex
        lattice's ``rebased``), for ``wake_start``."""
        if self.air is None or not self.air.stateful:
            raise InputError("wake_here needs a stateful air (the vortex lattice)")
        return tuple(air.rebased(self._steps * self.timestep) for air in self.wing_airs)

    def coupling_counts(self) -> CouplingCounts:
        """The coupling's counts since the rig was made (``CouplingCounts``); ``CouplingCounts.since`` takes
        a stretch's."""
        return CouplingCounts(*self._counts)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(qpos (nq,), qvel (nv,)) now, copies."""
        return self.data.qpos.copy(), self.data.qvel.copy()

    def flight_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qpos, qvel, joint accelerations): everything the next step depends on (``set_state``), copies."""
        return self.data.qpos.copy(), self.data.qvel.copy(), self.joint_accelerations()

    def joint_accelerations(self) -> np.ndarray:
        """(4,) rad/s^2, the wing joints' accelerations of the last step, which the next step's air reads."""
        return self.data.qacc[self._joint_v].copy()

    def joint_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """(qpos addresses (4,), dof addresses (4,)) of the wing joints, ``Vehicle.joint_names()`` order."""
        return self._joint_q.copy(), self._joint_v.copy()

    def fly(self, ctrl: np.ndarray, *, every: int = 1, loop: str | None = None) -> FlightRecord:
        """Fly ``ctrl.shape[0]`` physics steps from the current state with the servo commands ``ctrl``
        (n, nu), recording every ``every``-th step. ``loop`` picks the explicit coupling's loop: "compiled"
        (the native step loop where it is available) or "python" (the plain reference); None (the default):
        the rig's own, "compiled" on the explicit coupling and the sub-iterated loop on the iterated one
        (``coupling="iterated"``), which flies no other: InputError for a ``loop`` given to it. Raises
        SimulationError on a non-finite state or wrench, or on any MuJoCo warning."""
        if loop not in (None, "compiled", "python"):
            raise InputError(f"loop = {shown(loop)} must be None, 'compiled' or 'python'")
        if loop is not None and self.coupling == "iterated":
            raise InputError(f"loop = {loop!r} is a loop of the explicit coupling; this rig's coupling = 'iterated' "
                             f"flies its own sub-iterated loop: leave loop out (None)")
        loop = "compiled" if loop is None else loop
        m, d = self.model, self.data
        ctrl = np.ascontiguousarray(ctrl, dtype=float)
        if ctrl.ndim != 2 or ctrl.shape[0] < 1:
            raise InputError(f"ctrl must be (n, nu) servo commands with n >= 1, not of shape {ctrl.shape}")
        n, every = ctrl.shape[0], require_int("every", every, 1, max(1, ctrl.shape[0]))
        ns = -(-n // every)
        outs = (np.zeros((ns, m.nq)), np.zeros((ns, m.nv)), np.zeros((ns, 2, 6)), np.zeros((ns, 3)),
                np.zeros((ns, 3)), np.zeros((ns, m.nsensordata)))
        sums = np.zeros(6)
        air = self.air if self.air is not None else get_model("paper")
        st = self.vehicle.strips
        geo = (np.ascontiguousarray(st.r, dtype=float), np.ascontiguousarray(st.c, dtype=float),
               np.ascontiguousarray(st.dr, dtype=float), self.rho,
               *(kernel_coeffs(a, st) for a in ((air, air) if self.air is None else self.wing_airs)))
        warned = [int(d.warning[i].number) for i in range(len(d.warning))]
        k0, dt = float(self._steps), self.timestep
        native = mujoco_native.load() if loop == "compiled" and mujoco_native.available() else None
        counts = None
        if self.coupling == "iterated":
            counts, residuals = np.zeros(n, dtype=np.int64), np.zeros(n)
            done = _iterated_loop(m, d, self._scratch, air.kernel(), self.air is not None, ctrl, self._wings,
                                  self._gains, self._free, *geo, self.air is not None and self.air.stateful, k0, dt,
                                  every, *outs, sums, counts, residuals)
        elif native is not None:
            head = (native.mj_step1, native.mj_step2, *mujoco_native.addresses(m, d), air.kernel(),
                    self.air is not None)
            data = (d.ctrl, d.qpos, d.qvel, d.qacc, d.xmat, d.xpos, d.xipos, d.xfrc_applied, d.qfrc_applied,
                    d.sensordata)
            if self._code is None or self._code[0] is not head[4]:
                # the argument types are the same every call (shapes are not part of them)
                self._code = (head[4], compiled_for(_compiled_loop, (*head, ctrl, self._wings, self._gains,
                                                                     self._split, self._free, *geo, k0, dt, every,
                                                                     *data, *outs, sums)))
            fn = self._code[1]
            done = [0]

            def piece(a, b):
                # whole recording periods a..b, so the record's rows and the clock continue across pieces
                s0, s1 = a * every, min(n, b * every)
                k = fn(*head, ctrl[s0:s1], self._wings, self._gains, self._split, self._free, *geo, k0 + s0, dt,
                       every, *data, *(o[a:b] for o in outs), sums)
                done[0] = s0 + k
                return (b - a) if k == s1 - s0 else k // every
            in_chunks(ns, piece)
            done = done[0]
        else:
            done = _python_loop(m, d, air.kernel(), self.air is not None, ctrl, self._wings, self._gains, self._split,
                                self._free, *geo, k0, dt, every, *outs, sums)
        self._steps += done
        if counts is not None:
            counts, residuals = counts[:done], residuals[:done]
            self._counts = [self._counts[0] + done, self._counts[1] + int(counts.sum()),
                            max(self._counts[2], int(counts.max(initial=0))),
                            self._counts[3] + int(np.sum(residuals > ITERATION_RTOL)),
                            max(self._counts[4], float(residuals.max(initial=0.0)))]
        else:
            self._counts = [self._counts[0] + done, self._counts[1] + done, max(self._counts[2], min(done, 1)),
                            *self._counts[3:]]
        failures = [a.failure() for a in self.wing_airs if a is not None]
        if any(failures):
            raise SimulationError(next(f for f in failures if f))
        if done < n:
            raise SimulationError(f"the free flight diverged at t = {(k0 + done) * dt:.6f} s (step {done} of {n}): "
                                  f"the state or the air's wrench became non-finite")
        warnings = {mujoco.mjtWarning(i).name: int(d.warning[i].number) - warned[i]
                    for i in range(len(d.warning)) if d.warning[i].number > warned[i]}
        if warnings:
            raise SimulationError(f"the free flight diverged: MuJoCo warnings {warnings}")
        t = (k0 + np.arange(ns) * every) * dt
        return FlightRecord(t=t, qpos=outs[0], qvel=outs[1], aero=outs[2], force=outs[3], moment=outs[4],
                            sensordata=outs[5], mean_force=sums[:3] / n, mean_moment=sums[3:] / n)

    def poses(self, qpos: np.ndarray, bodies: tuple = (BODY, *(f"{s}_wing" for s in SIDES))) -> dict:
        """The world poses of ``bodies`` at each row of ``qpos`` ((n, nq), a ``FlightRecord``'s), by
        MuJoCo's forward kinematics on a scratch MjData (the flight's own is left alone): {name:
        (position (n, 3) m, world frame; orientation (n, 4) quaternion w, x, y, z)}."""
        m = self.model
        qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
        if qpos.shape[1] != m.nq:
            raise InputError(f"qpos must be (n, {m.nq}) positions of this vehicle, not of shape {qpos.shape}")
        d = mujoco.MjData(m)
        ids = [m.body(name).id for name in bodies]
        out = {name: (np.zeros((qpos.shape[0], 3)), np.zeros((qpos.shape[0], 4))) for name in bodies}
        for k, q in enumerate(qpos):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            for name, i in zip(bodies, ids):
                out[name][0][k] = d.xpos[i]
                out[name][1][k] = d.xquat[i]
        return out
