"""The time step's linear algebra (band.step_solve, band.window_columns) against the plain banded
Cholesky solve, over the row widths the kernels are compiled for and rows with extra entries."""
import numpy as np
import pytest

from pcopt.fem import band


def _spd_band(n: int, bw: int, rng, *, mass_dominated: bool = False) -> np.ndarray:
    """A random symmetric positive-definite band matrix (lower storage) with a sparse band."""
    ab = np.zeros((bw + 1, n))
    for k in range(1, bw + 1):
        keep = rng.random(n - k) < 0.6
        ab[k, : n - k] = np.where(keep, rng.uniform(-1.0, 1.0, n - k), 0.0)
    rows = np.zeros(n)
    for k in range(1, bw + 1):
        rows[: n - k] += np.abs(ab[k, : n - k])
        rows[k:] += np.abs(ab[k, : n - k])
    ab[0] = rows + (20.0 if mass_dominated else 0.5) * (1.0 + rng.random(n))
    return ab


def _product(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros(len(x))
    band.symv_add(ab, x, out)
    return out


@pytest.mark.parametrize("bw", [2, 7, 11, 14, 20])
def test_step_solve_equals_the_banded_cholesky_solve(bw):
    """Keff^-1 (M p + C q) with constrained rows zeroed, for every compiled row width and a wider
    band (plain loops), odd and even n."""
    rng = np.random.default_rng(bw)
    n = 400 + bw % 2
    keff, M, C = _spd_band(n, bw, rng), _spd_band(n, bw, rng), _spd_band(n, bw, rng)
    free = np.ones(n)
    free[[0, 1, n - 1]] = 0.0
    op = band.step_operator(band.cholesky(keff), M, C, free)
    assert op.forward.shape[1] >= bw and (bw < 4 or len(op.extra_cols) > 0)  # wide rows spill into the extras
    p, q = rng.standard_normal(n), rng.standard_normal(n)
    out, work = np.empty(n), np.empty(n)
    band.step_solve(op, p, q, work, out)
    expected = np.empty(n)
    band.solve(band.cholesky(keff), (_product(M, p) + _product(C, q)) * free, expected)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("bw", [7, 11, 20])
def test_window_columns_are_the_full_responses_inside_the_window(bw):
    """Unit-load responses from substitutions cut at the window equal the full solve where the
    response has decayed below round-off at the window's edges."""
    rng = np.random.default_rng(10 + bw)
    n, half = 1000, 15 * bw  # the window: the loads +- half DOFs
    keff = _spd_band(n, bw, rng, mass_dominated=True)
    L = band.cholesky(keff)
    op = band.step_operator(L, keff, keff, np.ones(n))
    dofs = np.array([497, 498, 501, 502], dtype=np.int64)
    full = np.empty((4, n))
    for k, g in enumerate(dofs):
        e = np.zeros(n)
        e[g] = 1.0
        band.solve(L, e, full[k])
    lo, hi = 497 - half, 502 + half
    peak = np.abs(full).max()
    assert np.abs(full[:, :lo]).max() < 1e-14 * peak and np.abs(full[:, hi + 1:]).max() < 1e-14 * peak  # decayed
    Z = np.zeros((4, hi - lo + 1 + 5))
    band.window_columns(op, lo, hi, dofs, Z)
    np.testing.assert_allclose(Z[:, : hi - lo + 1], full[:, lo: hi + 1], rtol=0, atol=1e-13 * peak)
    assert not Z[:, hi - lo + 1:].any()  # nothing written past the window
