"""The in-step dense solve (pcopt.fem.corrections.dense_solve) against LAPACK's (numpy)."""
import numpy as np
import pytest

from pcopt.fem.corrections import dense_solve


@pytest.mark.parametrize("m", [2, 3, 5, 9, 17])
def test_dense_solve_matches_numpy(m):
    rng = np.random.default_rng(m)
    for _ in range(20):
        A = rng.normal(size=(m, m))
        A[0, 0] = 1e-9  # forces a row exchange at the first column
        b = rng.normal(size=m)
        expected = np.linalg.solve(A, b)
        got = dense_solve(A.copy(), b.copy())
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12 * np.max(np.abs(expected)))


def test_an_exactly_singular_matrix_gives_nans_not_an_exception():
    A = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert np.all(np.isnan(dense_solve(A, np.array([1.0, 1.0]))))
