"""What ``mjflap trim`` writes: a hover orbit (``trim.Trim``) and its stability (``stability.Stability``)
as one output folder.

Files: ``trim.json`` (``TrimRecord``, the marker), ``stability.json`` (``StabilityRecord``) and its
figure ``stability.png`` (``stability_figure``), both absent when the result holds no stability analysis,
and
``orbit.csv``, the orbit's beat at every physics step: t (s), the body's position (m, world frame), its
attitude quaternion (w, x, y, z), velocity (m/s, world frame) and angular velocity (rad/s, body frame),
the four wing joints' angles (rad) and the wings' aerodynamic force (N, world frame); a thorax vehicle's
adds its two excitation hinges' angles (rad), left and right.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mjflap import records
from mjflap.output.atomic import SavedAsFolder, csv_text

from .model import Vehicle
from .stability import Stability
from .stability_figure import stability_figure
from .trim import Trim

TRIM_MARKER = "trim.json"


@dataclass(frozen=True)
class TrimResult(SavedAsFolder):
    """A trimmed hover orbit and its stability, as ``mjflap trim --out`` saves them."""
    MARKER: ClassVar[str] = TRIM_MARKER
    orbit: Trim
    stability: Stability | None

    def files(self) -> dict:
        b = self.orbit.beat
        cols = ["t", "x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "p", "q", "r",
                *Vehicle.joint_names(), "Fx", "Fy", "Fz"]
        o = self.orbit
        if o.joint_qpos is None:
            data = [b.t, *b.qpos[:, :7].T, *b.qvel[:, :6].T, *b.qpos[:, 7:11].T, *b.force.T]
        else:       # a thorax vehicle's qpos interleaves its excitation hinges: each joint by its address
            cols += list(Vehicle.excitation_names())
            data = [b.t, *b.qpos[:, :7].T, *b.qvel[:, :6].T, *b.qpos[:, o.joint_qpos].T, *b.force.T,
                    *b.qpos[:, o.excitation_qpos].T]
        out = {} if self.stability is None else {"stability.json": records.dumps(self.stability.record),
                                                 "stability.png": stability_figure(self.stability)}
        return {**out, "orbit.csv": csv_text(cols, [np.asarray(c) for c in data]),
                TRIM_MARKER: records.dumps(self.orbit.record)}
