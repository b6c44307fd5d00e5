"""Rigid-body mass properties of the wing, for the model and for the sensor pipeline's
Newton-Euler subtraction."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of a rigid body, in the body's own frame.

    Attributes:
        mass: kg.
        com: (3,) m, centre of mass.
        inertia: (3, 3) kg m^2, inertia tensor about the centre of mass.
    """
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def inertia_about_origin(self) -> np.ndarray:
        """(3, 3) kg m^2, inertia tensor about the frame origin (parallel-axis theorem)."""
        c = self.com
        return self.inertia + self.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))


LAMINA_THICKNESS = 25.4e-6
"""m, thickness of the wing lamina: the Mylar film's 1 mil (the carbon frame is not resolved).
A plate of zero thickness sits exactly on the triangle inequality (I_normal = I_span + I_chord),
which rounding breaks either way, and MuJoCo refuses an inertia with A + B < C (any planform,
the default wing.csv included, could be refused so). The thickness adds m t^2 / 12 about both
in-plane axes: ~1e-7 of the smallest moment, a margin ~1e8 times the rounding, and far below
what the sensor resolves."""


def lamina_mass_properties(planform, mass: float, strips: int = 4000,
                           thickness: float = LAMINA_THICKNESS) -> MassProperties:
    """A uniform lamina of the planform, ``thickness`` m thick, in the wing frame (mid-plane
    x_w = 0, span along +y_w, chord from the leading edge towards -z_w). The result depends on
    the planform's numbers only, never on where the table came from."""
    s = planform.strips(strips)
    dm = mass * s.c * s.dr / np.sum(s.c * s.dr)
    # Per strip: y = r (width dr), z uniform on [-c, 0], x uniform on [-t/2, t/2].
    y1, y2 = np.sum(dm * s.r), np.sum(dm * (s.r**2 + s.dr**2 / 12))
    z1, z2 = np.sum(dm * -s.c / 2), np.sum(dm * s.c**2 / 3)
    x2 = mass * thickness**2 / 12
    yz = np.sum(dm * s.r * -s.c / 2)
    I_origin = np.array([[y2 + z2, 0.0, 0.0], [0.0, z2 + x2, -yz], [0.0, -yz, y2 + x2]])
    com = np.array([0.0, y1 / mass, z1 / mass])
    I_com = I_origin - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
    return MassProperties(mass=float(mass), com=com, inertia=I_com)
