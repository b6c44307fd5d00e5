"""A free-flight vehicle's state against a reference state, in the perturbation coordinates that the trim,
the stability analysis and the coupling check share (``stability.coordinates`` names them): position (3) m,
attitude (3) rad, the hinges' angles rad, the body's velocity (3) m/s and angular velocity (3) rad/s, the
hinges' rates rad/s, the wing joints' lagged accelerations (4) rad/s^2; and each coordinate's scale.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np


def periodicity_error(s0: tuple, s1: tuple) -> np.ndarray:
    """(nq - 1 + nv + 4,) the change of the whole state from ``s0`` to ``s1`` (each ``(qpos, qvel,
    joint_acc)``, ``FreeFlightRig.flight_state``): position (3) m, orientation (3) rad (the rotation from
    the start's to the end's attitude, body frame), the wing joints' angles (4) rad, the body's velocity (3)
    m/s and angular velocity (3) rad/s, the joints' rates (4) rad/s, their lagged accelerations (4) rad/s^2."""
    (q0, v0, a0), (q1, v1, a1) = s0, s1
    rot = np.zeros(3)
    dq = np.zeros(4)
    neg = np.zeros(4)
    mujoco.mju_negQuat(neg, q0[3:7])
    mujoco.mju_mulQuat(dq, neg, q1[3:7])
    mujoco.mju_quat2Vel(rot, dq, 1.0)
    return np.concatenate([q1[:3] - q0[:3], rot, q1[7:] - q0[7:], v1 - v0, a1 - a0])


def scales(rig) -> np.ndarray:
    """The periodicity error's scales for ``rig`` (a ``FreeFlightRig``), as ``periodicity_error`` orders it:
    the body's lengths in the wing's length L, its times in the beat's 1 / (2 pi f)."""
    v = rig.vehicle
    L, W = v.strips.length, 2.0 * math.pi * v.f
    nj = rig.model.nq - 7               # the hinges: the wings' four, and a thorax vehicle's excitations
    return np.array([L] * 3 + [1.0] * 3 + [1.0] * nj + [W * L] * 3 + [W] * 3 + [W] * nj + [W * W] * 4)


def perturbed_state(s0: tuple, d: np.ndarray) -> tuple:
    """(qpos, qvel, joint_acc) of the state s* + d (d in the coordinates, ``stability.coordinates``)."""
    q, v, a = (x.copy() for x in s0)
    nj, nv = q.size - 7, v.size
    q[:3] += d[:3]
    mujoco.mju_quatIntegrate(q[3:7], d[3:6].copy(), 1.0)        # a turn d[3:6] rad in the body frame
    q[7:] += d[6:6 + nj]
    v += d[6 + nj:6 + nj + nv]
    a += d[6 + nj + nv:]
    return q, v, a
