"""Whether the free-flight loop's one-step-late added mass is stable for a vehicle in an air.

Each step's air reads the wing joints' accelerations of the step before (``rig``: the current ones need the
very forces being computed). An air with added mass (a force -M_a a on the wing, M_a its added inertia)
therefore applies -M_a a_{k-1} at step k, and the step solves M a_k = f - M_a a_{k-1}: the accelerations
obey a_k = G a_{k-1} + ..., G = -M^-1 M_a on the joints, the iteration of a loosely coupled partitioned
scheme. It alternates in sign and grows without bound once the spectral radius of G reaches 1, that is
when the added inertia about a hinge approaches the wing's own, less what the free body's recoil takes
away (the added-mass instability of explicit fluid-structure coupling). ``lagged_acceleration_gain``
measures it on the rig itself: the one-step map's Jacobian (central differences of one physics step in the
flight state's coordinates, lagged accelerations included) at a grid of rotation angles (the added mass
turns with the wing), and the largest modulus of its eigenvalues with a negative real part: a mode that
alternates from step to step, which no physical mode of the vehicle is at its step size, and which grows
once that modulus reaches 1. ``check_added_mass_coupling`` refuses a vehicle and air whose modulus is at
least ``GAIN_LIMIT``: their flights would diverge within a beat.

The measure sees only an added mass the air computes from the joints' accelerations. A stateful air that
carries its added mass in its own state (the vortex lattice: -rho dGamma/dt, its wake reset for each
measure) reads no joint acceleration, so it measures 0 and passes; its step-to-step ringing is not judged
here (docs/background/free-flight.md, "In the vortex lattice"). A rig on the iterated coupling
(``FreeFlightRig(coupling="iterated")``) applies no load a step late, and is not measured.
"""
from __future__ import annotations

import math
import weakref

import numpy as np

from mjflap.errors import InputError, named, setting

from .state import periodicity_error, perturbed_state, scales

ROTATION_GRID_DEG = tuple(range(-80, 81, 20))
"""deg, the rotation angles (both wings, mirrored) at which G is measured; the flap at 0, every rate 0."""
STEP = 1e-6
"""The central differences' step, in units of each coordinate's scale (``state.scales``)."""
GAIN_LIMIT = 1.0
"""The spectral radius of G from which the lagged added mass grows step by step."""
_MEASURED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""``lagged_acceleration_gain`` of each rig already checked: a rig's vehicle, air and step do not change, so a
command that checks before taking its ``--out`` and the trim that checks again measure it once."""


def lagged_acceleration_gain(rig) -> tuple[float, float]:
    """(the largest modulus of an alternating eigenvalue of the one-step map (Re < 0) over
    ``ROTATION_GRID_DEG``, the rotation angle in deg where it is) for ``rig`` (a ``FreeFlightRig``: its
    vehicle, air and step); module docstring. The one-step map is taken by central differences of one
    physics step in the flight state's coordinates (``stability.coordinates``), the body at its rest pose
    and still, the wings' rotation at each angle of the grid (mirrored), the commands those of the
    vehicle's nominal drive's first step."""
    m = rig.model
    jq, _ = rig.joint_indices()
    cmd = rig.vehicle.beat_commands(m, rig.vehicle.nominal_drive())[:1]
    sc = scales(rig)
    n = sc.size
    worst = (0.0, 0.0)
    for deg in ROTATION_GRID_DEG:
        q = m.key("rest").qpos.copy()
        q[jq[1]], q[jq[3]] = math.radians(deg), -math.radians(deg)
        s0 = (q, np.zeros(m.nv), np.zeros(4))
        rig.set_state(*s0)
        rig.fly(cmd)
        end = rig.flight_state()
        J = np.empty((n, n))
        for j in range(n):
            d = np.zeros(n)
            d[j] = STEP * sc[j]
            cols = []
            for sign in (1.0, -1.0):
                rig.set_state(*perturbed_state(s0, sign * d))
                rig.fly(cmd)
                cols.append(periodicity_error(end, rig.flight_state()) / sc)
            J[:, j] = (cols[0] - cols[1]) / (2.0 * STEP)
        mu = np.linalg.eigvals(J)
        alternating = mu[mu.real < 0.0]
        radius = float(np.max(np.abs(alternating))) if alternating.size else 0.0
        if radius > worst[0]:
            worst = (radius, float(deg))
    return worst


def check_added_mass_coupling(rig, iterated_remedy: bool = True) -> None:
    """InputError (one line) when ``rig``'s vehicle and air make the lagged added mass unstable
    (``lagged_acceleration_gain`` >= ``GAIN_LIMIT``); nothing for a rig without air or on the iterated
    coupling (``FreeFlightRig(coupling="iterated")``, which evaluates each step's air at its own
    accelerations). It flies the rig (one step at a time), so call it before a flight, not during one.
    ``iterated_remedy``: whether the message may suggest the iterated coupling (False for a caller that
    cannot fly it, as trials)."""
    if rig.air is None or rig.coupling == "iterated":
        return                          # the iterated coupling applies no load a step late
    if rig not in _MEASURED:
        _MEASURED[rig] = lagged_acceleration_gain(rig)
    radius, deg = _MEASURED[rig]
    if radius >= GAIN_LIMIT:
        raise InputError(f"{named('air')} = {rig.air.name!r} on the {rig.vehicle.preset.name} vehicle: its added "
                         f"mass, applied one physics step late by the free-flight loop, makes a step-to-step "
                         f"alternating mode grow "
                         f"{radius:.3g} times a step (at a wing rotation of {deg:g} deg; the loop is stable below 1): "
                         f"its added inertia is too large against this wing's own; "
                         + (f"fly it on the iterated coupling ({setting('coupling', 'iterated')}) or" if iterated_remedy
                            else "this flight has the explicit coupling only: fly it")
                         + " in an air with less added mass (paper, sane-dickinson)")
