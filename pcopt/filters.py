"""Zero-phase Butterworth low-pass without importing :mod:`scipy.signal` (which alone costs a
fresh ``pcopt simulate`` process some 0.6 s of start-up).

The same filter as ``scipy.signal.butter(order, cutoff, fs=1/dt, output="sos")`` followed by
``scipy.signal.sosfiltfilt(sos, x, padtype="odd", padlen=padlen)``: analog Butterworth poles,
pre-warped and mapped by the bilinear transform, cascaded second-order sections (direct form II
transposed) run forward and backward from steady-state initial conditions;
``tests/test_filters.py`` compares both with scipy to round-off.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


def butter_lowpass_sos(order: int, cutoff_hz: float, fs_hz: float) -> np.ndarray:
    """Second-order sections ``[b0, b1, b2, 1, a1, a2]`` (rows) of a digital Butterworth low-pass;
    ``order`` even. The overall gain sits in the first section, poles nearest the unit circle last."""
    if order < 2 or order % 2:
        raise ValueError(f"order must be even and >= 2 (got {order})")
    warped = 4.0 * math.tan(math.pi * cutoff_hz / fs_hz)  # bilinear pre-warp at an internal fs of 2
    k = np.arange(-order + 1, order, 2)
    analog = -np.exp(1j * math.pi * k / (2 * order)) * warped
    digital = (4.0 + analog) / (4.0 - analog)
    gain = warped ** order * float(np.real(1.0 / np.prod(4.0 - analog)))
    upper = sorted((p for p in digital if p.imag > 0), key=abs)  # one of each conjugate pair
    sos = np.zeros((order // 2, 6))
    for row, p in zip(sos, upper):
        row[:] = (1.0, 2.0, 1.0, 1.0, -2.0 * p.real, abs(p) ** 2)
    sos[0, :3] *= gain
    return sos


def steady_state(sos: np.ndarray) -> np.ndarray:
    """Initial conditions (n_sections x 2) of a unit step's steady state (``scipy.signal.sosfilt_zi``)."""
    zi = np.empty((len(sos), 2))
    scale = 1.0
    for s, (b0, b1, b2, a0, a1, a2) in enumerate(sos):
        system = np.array([[1.0 + a1, -1.0], [a2, 1.0]])
        zi[s] = scale * np.linalg.solve(system, np.array([b1 - a1 * b0, b2 - a2 * b0]))
        scale *= (b0 + b1 + b2) / (a0 + a1 + a2)
    return zi


@njit(cache=True)
def _sosfilt(sos, x, zi):
    """Run the sections ``sos`` over ``x`` from states ``zi`` (n_sections x 2, updated in place)."""
    y = np.empty_like(x)
    for n in range(x.size):
        value = x[n]
        for s in range(sos.shape[0]):
            out = sos[s, 0] * value + zi[s, 0]
            zi[s, 0] = sos[s, 1] * value - sos[s, 4] * out + zi[s, 1]
            zi[s, 1] = sos[s, 2] * value - sos[s, 5] * out
            value = out
        y[n] = value
    return y


def sosfiltfilt(sos: np.ndarray, x: np.ndarray, padlen: int) -> np.ndarray:
    """Forward-backward filtering of ``x`` (1-D, more than ``padlen`` samples), ends padded by odd
    reflection over ``padlen`` samples."""
    x = np.asarray(x, dtype=float)
    if padlen > 0:
        x = np.concatenate((2.0 * x[0] - x[padlen:0:-1], x, 2.0 * x[-1] - x[-2:-(padlen + 2):-1]))
    zi = steady_state(sos)
    y = _sosfilt(sos, x, zi * x[0])
    y = _sosfilt(sos, y[::-1].copy(), zi * y[-1])[::-1]
    return np.ascontiguousarray(y[padlen:len(y) - padlen] if padlen > 0 else y)
