"""The damping comparison (mjflap's finite differences per unit beat-averaged motion against Cheng & Deng's
analytic counter-force, ``mjflap.vehicle.damping``) in every air it knows, for both presets, and for
``sane-dickinson`` what its rotational circulation adds.

Sane & Dickinson's rotational force, n C_rot rho |V| c^2 dr dalpha/dt along the normal (C_rot - pi where
the trailing edge leads; ``mjflap.aero.sane_dickinson``), grows with |V|, so the body's motion changes it;
the analytic model leaves it out. This script linearises that term the same way (its change with |V|
on the orbit's own dalpha/dt; the body's turn about the span left out) and prints the translational
ratios with it added to the analytic values. It is a check of the explanation the docs give, not a part
of the library.

Run: python benchmarks/damping_airs.py
"""
import math

import numpy as np

from mjflap.errors import InputError, SimulationError
from mjflap.vehicle import damping
from mjflap.vehicle.model import PRESETS, Vehicle
from mjflap.vehicle.rig import FreeFlightRig
from mjflap.vehicle.stability import stability
from mjflap.vehicle.trim import trim

AIRS = ("paper", "paper-truncated", "whitney-wood", "sane-dickinson")


def rotational_circulation_damping(orbit, rig) -> np.ndarray:
    """(3, 3) d(beat-averaged force, body frame)/d(u, v, w) of Sane & Dickinson's rotational circulation
    through |V| alone, on the orbit's kinematics."""
    st, rho, c_rot = rig.vehicle.strips, rig.rho, rig.air.c_rot
    _, jv = rig.joint_indices()
    out = np.zeros((3, 3))
    r, c, dr = st.r[None, :], st.c[None, :], st.dr[None, :]
    for w, wing in enumerate(damping.orbit_wings(orbit, rig)):
        xw, _, zw = wing.axes()
        th, dthr = wing.theta_r, orbit.beat.qvel[:, jv[2 * w + 1]]
        rate = np.where(th > 0, -dthr, np.where(th < 0, dthr, -np.abs(dthr)))[:, None]     # pitch-up rate
        vx = -r * wing.dtheta_f[:, None] * np.cos(th)[:, None]
        vz = -r * wing.dtheta_f[:, None] * np.sin(th)[:, None]
        u = np.hypot(vx, vz)
        n = -np.sign(vx)
        k = np.where(vz < 0, c_rot - math.pi, c_rot)
        for j in range(3):
            e = np.eye(3)[j]
            du = (vx * (xw @ e)[:, None] + vz * (zw @ e)[:, None]) / np.where(u > 0, u, 1.0)
            df = (n * k * rho * rate * c * c * dr * du).sum(axis=1)
            out[:, j] += (df[:, None] * xw).mean(axis=0)
    return out


def main():
    for name in PRESETS:
        for air in AIRS:
            rig = FreeFlightRig(Vehicle(name), air)
            try:
                orbit = trim(rig=rig)
            except (SimulationError, InputError) as e:       # no orbit, or an air this vehicle's loop refuses
                print(f"{name:12s} {air:16s} no orbit: {e}")
                continue
            s = stability(orbit, rig)
            ratios = " ".join(f"{c.derivative} {c.ratio:.3f}" for c in s.record.damping)
            print(f"{name:12s} {air:16s} Theta_f {orbit.record.amplitude_deg:6.2f} deg  {ratios}")
            if air == "sane-dickinson":
                extra = rotational_circulation_damping(orbit, rig)
                with_rot = " ".join(f"{d} {s.aero_derivatives[i, i] / (s.analytic[i, i] + extra[i, i]):.3f}"
                                    for i, d in enumerate(("X_u", "Y_v", "Z_w")))
                print(f"{'':12s} {'':16s} with its rotational circulation's change: {with_rot}")


if __name__ == "__main__":
    main()
