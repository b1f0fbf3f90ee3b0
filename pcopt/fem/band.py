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
def window_factor(ab, lo, hi):
    """Cholesky factor of A restricted to the DOF window [lo, hi] (z = 0 outside the window).

    The response of the time-stepping matrix to a point load decays within a few elements,
    so with a window padded past that decay a windowed solve equals the full one to round-off.
    """
    bw = ab.shape[0] - 1
    m = hi - lo + 1
    sub = np.zeros((bw + 1, m))
    for j in range(m):
        for k in range(min(bw, m - 1 - j) + 1):
            sub[k, j] = ab[k, lo + j]
    return cholesky(sub)


@njit(cache=True)
def window_apply(L, lo, idx, vals, out):
    """out[:m] = windowed A^-1 f for the sparse f = (idx, vals), with L from :func:`window_factor`."""
    m = L.shape[1]
    f = np.zeros(m)
    for t in range(len(idx)):
        f[idx[t] - lo] += vals[t]
    z = np.empty(m)
    solve(L, f, z)
    out[:m] = z


@njit(cache=True)
def window_solve(ab, lo, hi, idx, vals):
    """Windowed solve of A z = f on [lo, hi]; see :func:`window_factor`."""
    out = np.zeros(hi - lo + 1)
    window_apply(window_factor(ab, lo, hi), lo, idx, vals, out)
    return out


def row_storage(ab: np.ndarray) -> np.ndarray:
    """Full rows of the symmetric band matrix: ``rows[i, bw + d] = A[i, i + d]`` for |d| <= bw."""
    bw, n = ab.shape[0] - 1, ab.shape[1]
    rows = np.zeros((n, 2 * bw + 1))
    for k in range(bw + 1):
        rows[: n - k, bw + k] = ab[k, : n - k]  # A[j, j + k] = ab[k, j]
        rows[k:, bw - k] = ab[k, : n - k]  # A[j + k, j]
    return np.ascontiguousarray(rows)


def csr_pair(a: np.ndarray, b: np.ndarray):
    """Two symmetric band matrices as CSR rows on their joint sparsity: (indptr, indices, a_values, b_values)."""
    ra, rb = row_storage(a), row_storage(b)
    bw, n = a.shape[0] - 1, a.shape[1]
    keep = (ra != 0.0) | (rb != 0.0)
    rows, offsets = np.nonzero(keep)
    indptr = np.concatenate([[0], np.cumsum(np.count_nonzero(keep, axis=1))]).astype(np.int64)
    return indptr, (rows + offsets - bw).astype(np.int64), ra[keep].copy(), rb[keep].copy()


def factor_layouts(L: np.ndarray):
    """Contiguous layouts of a band Cholesky factor for fast substitution.

    Returns ``lrow[i, k] = L[i, i - bw + k]`` (k < bw), ``lcol[i, k] = L[i + k, i]`` (k >= 1)
    and the inverse diagonal.
    """
    bw, n = L.shape[0] - 1, L.shape[1]
    lrow = np.zeros((n, bw + 1))
    lcol = np.zeros((n, bw + 1))
    for k in range(1, bw + 1):
        lcol[: n - k, k] = L[k, : n - k]
        lrow[k:, bw - k] = L[k, : n - k]
    return np.ascontiguousarray(lrow), np.ascontiguousarray(lcol), 1.0 / L[0]


@njit(cache=True, fastmath=True)
def step_solve(indptr, indices, m_values, c_values, p_pad, q_pad, free, lrow, lcol, inv_diag, y_pad, out):
    """out = A^-1 (M p + C q): M and C as CSR rows (:func:`csr_pair`), the product fused into the
    forward substitution.

    ``p_pad``/``q_pad``/``y_pad`` hold their n values at offset bw with bw zeros either side;
    ``free`` is 0 at constrained DOFs (right-hand side zeroed) and 1 elsewhere. Both
    substitutions are written column-wise (each new value updates the next bw right-hand
    sides at once), which keeps the serial dependency per row to one multiply-add.
    """
    n = len(inv_diag)
    bw = lrow.shape[1] - 1
    y_pad[:] = 0.0  # accumulates the updates of the forward pass
    for i in range(n):
        r = 0.0
        for t in range(indptr[i], indptr[i + 1]):
            j = indices[t] + bw
            r += m_values[t] * p_pad[j] + c_values[t] * q_pad[j]
        yi = (r * free[i] - y_pad[i + bw]) * inv_diag[i]
        y_pad[i + bw] = yi
        for k in range(1, bw + 1):
            y_pad[i + bw + k] += lcol[i, k] * yi
    for i in range(n - 1, -1, -1):
        xi = y_pad[i + bw] * inv_diag[i]
        out[i] = xi
        for k in range(bw):
            y_pad[i + k] -= lrow[i, k] * xi
