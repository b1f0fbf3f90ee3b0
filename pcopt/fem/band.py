"""Symmetric banded matrices in LAPACK lower storage: ``ab[k, j] = A[j + k, j]``.

numba kernels for Cholesky factorisation, solves, windowed (local) solves and products.
"""
from __future__ import annotations

import numpy as np
from numba import njit


def add_entries(ab: np.ndarray, rows: np.ndarray, cols: np.ndarray, values: np.ndarray) -> None:
    """ab += values at (rows, cols) of the full matrix; only the lower triangle is kept."""
    keep = rows >= cols
    np.add.at(ab, (rows[keep] - cols[keep], cols[keep]), values[keep])


@njit(cache=True)
def cholesky(ab):
    """Lower band Cholesky factor L (same storage) of the SPD band matrix ``ab``."""
    bw = ab.shape[0] - 1
    n = ab.shape[1]
    L = ab.copy()
    for j in range(n):
        d = L[0, j]
        for k in range(max(0, j - bw), j):
            d -= L[j - k, k] * L[j - k, k]
        if not d > 0.0:
            raise ValueError("matrix is not positive definite")
        d = np.sqrt(d)
        L[0, j] = d
        for i in range(j + 1, min(n - 1, j + bw) + 1):
            s = L[i - j, j]
            for k in range(max(0, i - bw), j):
                s -= L[i - k, k] * L[j - k, k]
            L[i - j, j] = s / d
    return L


@njit(cache=True)
def solve(L, b, out):
    """out = A^-1 b for A = L L^T (forward then backward substitution)."""
    bw = L.shape[0] - 1
    n = L.shape[1]
    for i in range(n):
        s = b[i]
        for j in range(max(0, i - bw), i):
            s -= L[i - j, j] * out[j]
        out[i] = s / L[0, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for j in range(i + 1, min(n - 1, i + bw) + 1):
            s -= L[j - i, i] * out[j]
        out[i] = s / L[0, i]


@njit(cache=True)
def symv_add(ab, x, out):
    """out += A x for the symmetric band matrix A."""
    bw = ab.shape[0] - 1
    n = ab.shape[1]
    for j in range(n):
        xj = x[j]
        out[j] += ab[0, j] * xj
        for k in range(1, min(bw, n - 1 - j) + 1):
            a = ab[k, j]
            out[j + k] += a * xj
            out[j] += a * x[j + k]


@njit(cache=True)
def window_solve(ab, lo, hi, idx, vals):
    """Solve A z = f on the DOF window [lo, hi] with z = 0 outside; f is sparse (idx, vals).

    The response of the time-stepping matrix to a point load decays within a few elements,
    so with a window padded past that decay this equals the full solve to round-off.
    """
    bw = ab.shape[0] - 1
    m = hi - lo + 1
    sub = np.zeros((bw + 1, m))
    for j in range(m):
        for k in range(min(bw, m - 1 - j) + 1):
            sub[k, j] = ab[k, lo + j]
    L = cholesky(sub)
    f = np.zeros(m)
    for t in range(len(idx)):
        f[idx[t] - lo] += vals[t]
    z = np.empty(m)
    solve(L, f, z)
    return z
