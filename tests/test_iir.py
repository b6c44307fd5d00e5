"""The lab's own Butterworth filters against SciPy's (the plain reference, imported here only):
the same sections, the same causal and zero-phase outputs, and the analytic response."""
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.signal as ss

from mjflap.lab import iir

CASES = [(4, 60.0, 4000.0), (4, 8.0, 20000.0), (1, 1000.0, 20000.0), (2, 100.0, 1000.0),
         (3, 10.0, 100.0), (5, 1.0, 3.0), (8, 0.49, 1.0)]


@pytest.mark.parametrize("order,fc,fs", CASES)
def test_sections_and_outputs_equal_scipys(order, fc, fs):
    ours = iir.butter_lowpass_sos(order, fc, fs)
    ref = ss.butter(order, fc, fs=fs, output="sos")
    assert ours.shape == ref.shape
    # One filter, whatever the order of its sections: the same frequency response.
    w = np.linspace(0, math.pi, 257)
    np.testing.assert_allclose(np.abs(ss.sosfreqz(ours, w)[1]), np.abs(ss.sosfreqz(ref, w)[1]), rtol=0, atol=1e-12)
    x = np.random.default_rng(order).standard_normal((3000, 6)).cumsum(axis=0)
    scale = np.max(np.abs(x))
    np.testing.assert_allclose(iir.sosfilt(ours, x), ss.sosfilt(ref, x, axis=0), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(iir.sosfiltfilt(ours, x), ss.sosfiltfilt(ref, x, axis=0, padtype=None),
                               rtol=0, atol=1e-12 * scale)
    if order % 2 == 0:                       # even orders: SciPy's very sections, in its order
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(iir.sosfilt_zi(ours), ss.sosfilt_zi(ref), rtol=1e-9, atol=1e-12)


def test_first_order_is_scipys_lfilter():
    b, a = ss.butter(1, 1000.0, fs=20000.0)
    x = np.random.default_rng(3).standard_normal((500, 3))
    np.testing.assert_allclose(iir.sosfilt(iir.butter_lowpass_sos(1, 1000.0, 20000.0), x),
                               ss.lfilter(b, a, x, axis=0), rtol=0, atol=1e-14)


def test_a_filter_started_at_its_zi_holds_a_constant_and_the_response_is_butterworths():
    sos = iir.butter_lowpass_sos(4, 50.0, 1000.0)
    y = iir.sosfilt(sos, np.full((200, 1), 3.0), iir.sosfilt_zi(sos)[:, :, None] * 3.0)
    np.testing.assert_allclose(y, 3.0, rtol=1e-12)
    # |H(f)|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2 n)): the bilinear map of the prototype.
    f = np.array([0.0, 10.0, 50.0, 120.0, 400.0])
    h = ss.sosfreqz(sos, 2 * math.pi * f / 1000.0)[1]
    expect = 1 / (1 + (np.tan(math.pi * f / 1000.0) / math.tan(math.pi * 50.0 / 1000.0)) ** 8)
    np.testing.assert_allclose(np.abs(h) ** 2, expect, rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("order,fc,fs", [(0, 10.0, 100.0), (2, 0.0, 100.0), (2, 50.0, 100.0), (2, -1.0, 100.0)])
def test_a_filter_outside_its_range_is_refused(order, fc, fs):
    with pytest.raises(ValueError, match="order >= 1 and 0 < cutoff < fs / 2"):
        iir.butter_lowpass_sos(order, fc, fs)


def test_flying_imports_no_scipy_signal():
    """The reason this module exists: a process that flies (a sweep's worker) never pays for
    ``scipy.signal``."""
    code = ("import sys\nfrom mjflap import run, RunConfig\nrun(config=RunConfig(cycles=2, settle_cycles=1))\n"
            "print(sorted(m for m in sys.modules if m.startswith('scipy.signal')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"
