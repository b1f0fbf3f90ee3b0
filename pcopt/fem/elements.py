"""Declarative element matrices: Hermite (Euler-Bernoulli) beam with tension, consistent mass.

DOFs per node: vertical displacement w (m, up positive) and rotation theta = dw/dx (rad).
All functions are vectorised over element lengths ``h`` (m).
"""
from __future__ import annotations

import numpy as np

GRAVITY = 9.81  # m/s^2


def bending_stiffness(h: np.ndarray, ei: float) -> np.ndarray:
    """EI/h^3 [[12, 6h, -12, 6h], ...]: shape (n, 4, 4), N/m."""
    h = np.asarray(h, float)[:, None, None]
    one = np.ones_like(h)
    k = np.block([[12 * one, 6 * h, -12 * one, 6 * h],
                  [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                  [-12 * one, -6 * h, 12 * one, -6 * h],
                  [6 * h, 2 * h**2, -6 * h, 4 * h**2]])
    return ei / h**3 * k


def geometric_stiffness(h: np.ndarray, tension: float) -> np.ndarray:
    """T/(30h) [[36, 3h, -36, 3h], ...]: the string stiffness of an axially tensioned beam."""
    h = np.asarray(h, float)[:, None, None]
    one = np.ones_like(h)
    k = np.block([[36 * one, 3 * h, -36 * one, 3 * h],
                  [3 * h, 4 * h**2, -3 * h, -h**2],
                  [-36 * one, -3 * h, 36 * one, -3 * h],
                  [3 * h, -h**2, -3 * h, 4 * h**2]])
    return tension / (30.0 * h) * k


def consistent_mass(h: np.ndarray, rho: float) -> np.ndarray:
    """rho h/420 [[156, 22h, 54, -13h], ...]: distributed (consistent) mass, kg."""
    h = np.asarray(h, float)[:, None, None]
    one = np.ones_like(h)
    m = np.block([[156 * one, 22 * h, 54 * one, -13 * h],
                  [22 * h, 4 * h**2, 13 * h, -3 * h**2],
                  [54 * one, 13 * h, 156 * one, -22 * h],
                  [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])
    return rho * h / 420.0 * m


def uniform_load(h: np.ndarray, q: float) -> np.ndarray:
    """Consistent nodal loads of a uniform line load q (N/m): shape (n, 4)."""
    h = np.asarray(h, float)
    return q * np.stack([h / 2, h**2 / 12, h / 2, -(h**2) / 12], axis=1)

