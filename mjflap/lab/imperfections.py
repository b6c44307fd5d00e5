"""What makes the virtual F/T sensor a real one beyond noise and quantisation: its bias and the
bias's drift, and the per-point seeds that keep sweep points independent yet reproducible.

Sources and choices:
- Noise and quantisation: sensor.ft_sensor_reading; switched off together (``ft_reading``).
- Bias. An unloaded strain-gauge transducer never reads zero: ATI's F/T manuals tell the user to
  "bias" (tare) the sensor at rest before each measurement, because the offset is arbitrary and
  moves with temperature. ATI publishes no offset figure for the Nano17; we draw each run's offset
  per axis with sigma = FT_BIAS_COUNTS resolution steps (0.062 N, 0.31 N mm). Its size does not
  matter to a lab that tares, which is the point: the tare (lab/tare.py) estimates and removes it.
- Drift. What the tare cannot remove is the change of the offset after it. ATI gives no drift rate
  for the Nano17 either (the manuals only say that readings drift with temperature and that one
  should re-bias often); we take a linear drift whose rate per axis has sigma = FT_DRIFT_COUNTS_PER_S
  resolution steps per second (0.31 mN/s, 1.6 uN m/s): about one resolution step over a 3 s flight,
  small beside the noise sample by sample but coherent over the whole record. These two figures are
  this project's assumption, not a datasheet value.
- Seeds. ``point_seed`` derives a point's noise seed from its id with SHA-256 (Python's ``hash()``
  of a string changes from one process to the next).
"""
from __future__ import annotations

import hashlib

import numpy as np

from mjflap.lab import sensor

FT_BIAS_COUNTS = 20.0
"""1-sigma F/T offset per axis at rest, in resolution steps (our assumption, see module doc)."""
FT_DRIFT_COUNTS_PER_S = 0.1
"""1-sigma F/T drift rate per axis, resolution steps per second (our assumption, see module doc)."""
RESOLUTION = np.array([sensor.FORCE_RESOLUTION] * 3 + [sensor.TORQUE_RESOLUTION] * 3)
"""(6,) N, N m: one resolution step per axis, [F, M]."""

NOISE_STREAM, TARE_STREAM, BIAS_STREAM, INERTIA_ID_STREAM = 0, 1, 2, 3
"""Independent random streams of one run's seed: the flight's noise (numpy default_rng(seed) itself,
so a seed gives the flight the same noise whether or not its lab tares), the tare's noise, the bias,
the identification flight's noise (lab/inertia_id.py)."""


def expected_force_drift(seconds: float) -> float:
    """N, the 1-sigma drift of one force axis ``seconds`` s after the tare (FT_DRIFT_COUNTS_PER_S):
    what a lab expects from its sensor's specification without knowing this run's draw."""
    return float(FT_DRIFT_COUNTS_PER_S * RESOLUTION[0] * seconds)


def stream(seed: int, which: int) -> np.random.Generator:
    """The run's random stream ``which`` (NOISE_STREAM, TARE_STREAM, BIAS_STREAM, INERTIA_ID_STREAM)."""
    return np.random.default_rng(seed if which == NOISE_STREAM else [int(seed), int(which)])


def point_seed(key: str) -> int:
    """A 63-bit seed from a point's id (stable across processes and machines)."""
    return int.from_bytes(hashlib.sha256(key.encode("utf-8")).digest()[:8], "big") >> 1


class FTBias:
    """One run's F/T offset b(t) = b0 + rate t, site frame, t in s from the end of the tare.

    Attributes:
        b0: (6,) N, N m, the offset at t = 0.
        rate: (6,) N/s, N m/s, the drift rate.
    """

    def __init__(self, seed: int, enabled: bool = True):
        rng = stream(seed, BIAS_STREAM)
        draw = rng.standard_normal(12)
        on = 1.0 if enabled else 0.0
        self.b0 = on * FT_BIAS_COUNTS * RESOLUTION * draw[:6]
        self.rate = on * FT_DRIFT_COUNTS_PER_S * RESOLUTION * draw[6:]

    def at(self, t) -> np.ndarray:
        """(n, 6) the offset at times t (n,) s."""
        return self.b0[None, :] + np.asarray(t, dtype=float)[:, None] * self.rate[None, :]



def ft_reading(force, torque, t, bias: FTBias, rng, noise: bool = True, skip: int = 0) -> np.ndarray:
    """Exact site-frame readings (n, 3) N, (n, 3) N m at times t (n,) s -> the F/T output (n, 6):
    plus the offset b(t), plus white noise, quantised. ``noise=False`` drops noise and quantisation
    together: the Nano17's resolution is noise-limited (sensor.FORCE_NOISE), and a quantiser without
    its noise would add a systematic rounding error no real reading has. ``skip``: the readings are
    the last n of a record of ``skip`` + n samples (a run's unrecorded settling beats), with the noise
    that record's reading would have had (sensor.ft_sensor_reading_tail)."""
    b = bias.at(t)
    f, m = np.asarray(force) + b[:, :3], np.asarray(torque) + b[:, 3:]
    # Draws the noise either way: the stream stays aligned.
    reading = sensor.ft_sensor_reading_tail(f, m, rng, skip=skip) if skip else sensor.ft_sensor_reading(f, m, rng)
    return reading if noise else np.concatenate([f, m], axis=1)
