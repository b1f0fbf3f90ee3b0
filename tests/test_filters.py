"""The scipy-free zero-phase low-pass equals scipy.signal's butter + sosfiltfilt to round-off."""
import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from pcopt import filters
from pcopt.metrics import lowpass


@pytest.mark.parametrize("cutoff_hz, dt", [(20.0, 1e-3), (20.0, 2e-4), (5.0, 1e-3), (200.0, 1e-3)])
def test_sections_equal_scipy_butter(cutoff_hz, dt):
    ours = filters.butter_lowpass_sos(4, cutoff_hz, 1.0 / dt)
    ref = butter(4, cutoff_hz, btype="low", fs=1.0 / dt, output="sos")
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("n, padlen", [(6000, 50), (400, 15), (40, 39), (7, 0)])
def test_filtfilt_equals_scipy(n, padlen):
    x = 120.0 + np.random.default_rng(n).normal(scale=30.0, size=n)
    sos = butter(4, 20.0, btype="low", fs=1000.0, output="sos")
    ref = sosfiltfilt(sos, x, padtype="odd", padlen=padlen)
    np.testing.assert_allclose(filters.sosfiltfilt(sos, x, padlen), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_lowpass_as_documented():
    dt, fc = 1e-3, 20.0
    x = np.sin(2 * np.pi * 3.0 * np.arange(3000) * dt) + np.random.default_rng(1).normal(scale=0.2, size=3000)
    sos = butter(4, fc, btype="low", fs=1 / dt, output="sos")
    ref = sosfiltfilt(sos, x, padtype="odd", padlen=50)
    np.testing.assert_allclose(lowpass(x, dt, fc), ref, rtol=0, atol=1e-12)


def test_simulator_path_does_not_import_scipy_signal():
    import subprocess
    import sys

    code = ("import sys; import pcopt.simulator, pcopt.metrics; "
            "print(any(m == 'scipy.signal' or m.startswith('scipy.signal.') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
