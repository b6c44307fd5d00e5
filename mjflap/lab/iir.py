"""Digital Butterworth low-pass filters: design, causal and forward-backward filtering.

The same filters as ``scipy.signal.butter(..., output="sos")``, ``sosfilt`` and
``sosfiltfilt(..., padtype=None)`` (tests/test_iir.py holds them to SciPy's to 1e-12), written
here because importing ``scipy.signal`` is slow and every process that flies, each worker of a sweep
included, would pay it (docs/developers/dependencies.md; ``benchmarks/startup.py`` prints it), while
the lab needs only these few lines.

Second-order sections: an ``(s, 6)`` array of rows ``[b0, b1, b2, 1, a1, a2]``; each section is
the transfer function ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``, applied in order.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from mjflap.resources import use_user_numba_cache

use_user_numba_cache()


def butter_lowpass_sos(order: int, cutoff_hz: float, fs_hz: float) -> np.ndarray:
    """A digital Butterworth low-pass of ``order`` (>= 1) with its -3 dB point at ``cutoff_hz``
    for a sample rate ``fs_hz`` (0 < cutoff < fs / 2): the analog prototype, pre-warped and mapped
    by the bilinear transform, as ``(ceil(order / 2), 6)`` second-order sections with the gain in
    the first. Sections are ordered with the poles nearest the unit circle last."""
    order = int(order)
    if order < 1 or not 0.0 < cutoff_hz < fs_hz / 2:
        raise ValueError(f"a Butterworth low-pass needs order >= 1 and 0 < cutoff < fs / 2; "
                         f"got order {order}, cutoff {cutoff_hz} Hz, fs {fs_hz} Hz")
    warped = 4.0 * math.tan(math.pi * (2.0 * cutoff_hz / fs_hz) / 2.0)       # rad/s at fs = 2
    m = np.arange(-order + 1, order, 2)
    analog = -np.exp(1j * math.pi * m / (2 * order)) * warped
    poles = (4.0 + analog) / (4.0 - analog)                                   # bilinear, fs = 2
    gain = float(np.real(warped ** order / np.prod(4.0 - analog)))
    upper = sorted((p for p in poles if p.imag > 0), key=lambda p: -abs(1.0 - abs(p)))
    sections = []
    if order % 2:
        real = float(np.real(poles[np.argmin(np.abs(poles.imag))]))
        sections.append([1.0, 1.0, 0.0, 1.0, -real, 0.0])
    for p in upper:
        sections.append([1.0, 2.0, 1.0, 1.0, -2.0 * p.real, abs(p) ** 2])
    sos = np.array(sections)
    sos[0, :3] *= gain
    return sos


def sosfilt_zi(sos: np.ndarray) -> np.ndarray:
    """``(s, 2)`` initial states of a step response's steady state: scaled by a signal's first
    value, a filter started with them begins in equilibrium with it."""
    zi = np.empty((sos.shape[0], 2))
    scale = 1.0
    for k, (b0, b1, b2, _, a1, a2) in enumerate(np.asarray(sos, dtype=float)):
        # The transposed direct form's state at rest under a unit input: (I - A^T) zi = b[1:] - a[1:] b0.
        i_minus_at = np.array([[1.0 + a1, -1.0], [a2, 1.0]])
        zi[k] = scale * np.linalg.solve(i_minus_at, [b1 - a1 * b0, b2 - a2 * b0])
        scale *= (b0 + b1 + b2) / (1.0 + a1 + a2)
    return zi


@numba.njit(cache=True)
def _sosfilt(sos, x, zi):                      # pragma: no cover - compiled
    y = x.copy()
    n, m = y.shape
    for s in range(sos.shape[0]):
        b0, b1, b2, a1, a2 = sos[s, 0], sos[s, 1], sos[s, 2], sos[s, 4], sos[s, 5]
        for j in range(m):
            z0 = zi[s, j, 0]
            z1 = zi[s, j, 1]
            for i in range(n):
                xi = y[i, j]
                yi = b0 * xi + z0
                z0 = b1 * xi - a1 * yi + z1
                z1 = b2 * xi - a2 * yi
                y[i, j] = yi
    return y


def sosfilt(sos: np.ndarray, x, zi=None) -> np.ndarray:
    """Causal filtering of ``x`` (n, ...) along axis 0 through the sections (transposed direct
    form II). ``zi``: ``(s, 2)`` or ``(s, 2, ...)`` states to start from; None starts at rest."""
    x = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(x.reshape(x.shape[0], -1))
    sos = np.ascontiguousarray(sos, dtype=float)
    states = np.zeros((sos.shape[0], flat.shape[1], 2))
    if zi is not None:
        zi = np.asarray(zi, dtype=float).reshape(sos.shape[0], 2, -1)
        states[:] = np.broadcast_to(np.moveaxis(zi, 1, 2), states.shape)
    return _sosfilt(sos, flat, states).reshape(x.shape)


def sosfiltfilt(sos: np.ndarray, x) -> np.ndarray:
    """Zero-phase filtering of ``x`` (n, ...) along axis 0: forward, then backward, each pass
    started in equilibrium with its first sample and with no padding (``scipy.signal.sosfiltfilt``
    with ``padtype=None``). The response is the sections' |H|^2 with no phase."""
    x = np.asarray(x, dtype=float)
    zi = sosfilt_zi(sos)[:, :, None]
    flat = x.reshape(x.shape[0], -1)
    y = sosfilt(sos, flat, zi * flat[0])
    y = sosfilt(sos, y[::-1], zi * y[-1])[::-1]
    return np.ascontiguousarray(y).reshape(x.shape)
