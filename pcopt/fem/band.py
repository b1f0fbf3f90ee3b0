"""Symmetric banded matrices in LAPACK lower storage: ``ab[k, j] = A[j + k, j]``.

numba kernels for Cholesky factorisation, solves, windowed (local) solves and products, and the
time step's solve (:func:`step_solve`: the product with M and C fused into a forward substitution
whose rows keep their last values in registers, then the backward substitution).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .bundles import StepOperator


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


def row_storage(ab: np.ndarray, bw: int) -> np.ndarray:
    """Full rows of the symmetric band matrix ``ab`` (half-bandwidth <= bw): ``rows[i, bw + d] = A[i, i + d]``."""
    n = ab.shape[1]
    rows = np.zeros((n, 2 * bw + 1))
    for k in range(ab.shape[0]):
        rows[: n - k, bw + k] = ab[k, : n - k]  # A[j, j + k] = ab[k, j]
        rows[k:, bw - k] = ab[k, : n - k]  # A[j + k, j]
    return rows


ROW_ENTRIES = 6  # M/C entries per row stored in the fixed-width rows of a StepOperator; more go to its extras
WIDTHS = (8, 12, 16, 24, 32)  # row widths W of the step kernels (each compiled, W >= the half-bandwidth)


def step_operator(L: np.ndarray, M: np.ndarray, C: np.ndarray, free: np.ndarray) -> StepOperator:
    """The arrays of :func:`step_solve` for the factor ``L`` (:func:`cholesky`) and band matrices M, C.

    L L^T = U D U^T with U = L diag(1/L_jj) unit lower triangular, D = diag(L_jj^2).
    """
    bw, n = L.shape[0] - 1, L.shape[1]
    W = next((w for w in WIDTHS if w >= max(bw, M.shape[0] - 1, C.shape[0] - 1)), None)
    if W is None:
        raise ValueError(f"half-bandwidth {bw} is above the step kernels' widest rows ({WIDTHS[-1]})")
    d = L[0]
    forward, backward = np.zeros((n, W)), np.zeros((n, W))
    for k in range(1, bw + 1):
        u = L[k, : n - k] / d[: n - k]  # U[j + k, j], j = 0 .. n - k - 1
        forward[k:, W - k] = u
        backward[n - 1 - np.arange(n - k), W - k] = u
    # M and C on their joint sparsity, row by row: the first ROW_ENTRIES entries in fixed-width rows
    wide = max(M.shape[0], C.shape[0]) - 1
    rm, rc = row_storage(M, wide), row_storage(C, wide)
    r, off = np.nonzero((rm != 0.0) | (rc != 0.0))  # row-major: by row, then by column
    c, vals = r + off - wide, np.stack([rm[r, off], rc[r, off]], axis=1)
    counts = np.bincount(r, minlength=n)
    slot = np.arange(len(r)) - np.repeat(np.cumsum(counts) - counts, counts)
    main, extra = slot < ROW_ENTRIES, slot >= ROW_ENTRIES
    mc = np.zeros((n, ROW_ENTRIES, 2))
    mc_cols = np.repeat(np.arange(n, dtype=np.int64)[:, None], ROW_ENTRIES, axis=1)
    mc[r[main], slot[main]] = vals[main]
    mc_cols[r[main], slot[main]] = c[main]
    extra_ptr = np.concatenate([[0], np.cumsum(np.bincount(r[extra], minlength=n))]).astype(np.int64)
    return StepOperator(forward=forward, backward=np.ascontiguousarray(backward), inv_d2=1.0 / d**2,
                        free=np.asarray(free, dtype=float), mc=mc, mc_cols=mc_cols, extra_ptr=extra_ptr,
                        extra_cols=c[extra].astype(np.int64), extra_mc=np.ascontiguousarray(vals[extra]))


@njit(cache=True, fastmath={"contract"})
def _forward(op, pq, w, window):
    """w = U^-1 (M p + C q), zero on constrained rows; ``pq`` (n, 2) holds [p, q] per DOF.

    ``window`` (zeros) carries the last W values of w in registers, oldest first; its length, a
    compile-time constant, is the row width W. Only the newest value is on the row-to-row
    dependency chain (one multiply-add per row).
    """
    fw, mc, cols, free = op.forward, op.mc, op.mc_cols, op.free
    xp, xc, xmc = op.extra_ptr, op.extra_cols, op.extra_mc
    W = len(window)
    for i in range(fw.shape[0]):
        r = 0.0
        for e in range(ROW_ENTRIES):
            j = cols[i, e]
            r += mc[i, e, 0] * pq[j, 0] + mc[i, e, 1] * pq[j, 1]
        for t in range(xp[i], xp[i + 1]):
            j = xc[t]
            r += xmc[t, 0] * pq[j, 0] + xmc[t, 1] * pq[j, 1]
        s = 0.0
        for k in range(W - 1):
            s += fw[i, k] * window[k]
        s = (r * free[i] - s) - fw[i, W - 1] * window[W - 1]
        window = window[1:] + (s,)
        w[i] = s


@njit(cache=True, fastmath={"contract"})
def _backward(op, w, out, window):
    """out = U^-T D^-1 w, the rows last to first (see :func:`_forward` for ``window``)."""
    bk, inv_d2 = op.backward, op.inv_d2
    n, W = bk.shape[0], len(window)
    for r in range(n):
        i = n - 1 - r
        s = 0.0
        for k in range(W - 1):
            s += bk[r, k] * window[k]
        s = (w[i] * inv_d2[i] - s) - bk[r, W - 1] * window[W - 1]
        window = window[1:] + (s,)
        out[i] = s


@njit(cache=True)
def step_solve(op, pq, w, out):
    """out = Keff^-1 (M p + C q) for the StepOperator ``op`` (bundles.StepOperator); ``pq`` (n, 2)
    holds [p, q] per DOF, ``w`` (n,) is work. The product is fused into the forward substitution."""
    W = op.forward.shape[1]
    if W == 8:
        _forward(op, pq, w, (0.0,) * 8)
        _backward(op, w, out, (0.0,) * 8)
    elif W == 12:
        _forward(op, pq, w, (0.0,) * 12)
        _backward(op, w, out, (0.0,) * 12)
    elif W == 16:
        _forward(op, pq, w, (0.0,) * 16)
        _backward(op, w, out, (0.0,) * 16)
    elif W == 24:
        _forward(op, pq, w, (0.0,) * 24)
        _backward(op, w, out, (0.0,) * 24)
    else:
        _forward(op, pq, w, (0.0,) * 32)
        _backward(op, w, out, (0.0,) * 32)


@njit(cache=True)
def window_columns(op, lo, hi, dofs, Z):
    """Z[k, : hi - lo + 1] = Keff^-1 e_dofs[k] on the DOF window [lo, hi] (lo <= dofs <= hi).

    The substitutions with the global factor start at the loads and stop at the window's edges:
    the response of the mass-dominated Keff decays within the window (initial.influence_pad),
    so what is left out is below the window tolerance.
    """
    fw, bk, inv_d2 = op.forward, op.backward, op.inv_d2
    n, W = fw.shape
    m, K = hi - lo + 1, len(dofs)
    y = np.zeros((K, W + m + W))  # row i of the window at W + i - lo; zeros either side
    first = dofs.min()
    for i in range(first, hi + 1):
        at = W + i - lo
        for k in range(K):
            s = 1.0 if i == dofs[k] else 0.0
            for d in range(1, W + 1):
                s -= fw[i, W - d] * y[k, at - d]
            y[k, at] = s
    for i in range(first, hi + 1):
        for k in range(K):
            y[k, W + i - lo] *= inv_d2[i]
    for i in range(hi, lo - 1, -1):
        at = W + i - lo
        for k in range(K):
            s = y[k, at]
            for d in range(1, W + 1):
                s -= bk[n - 1 - i, W - d] * y[k, at + d]
            y[k, at] = s
    Z[:, :m] = y[:, W: W + m]
