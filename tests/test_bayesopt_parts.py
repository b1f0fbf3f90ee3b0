"""The BO driver's parts: the fast GP posterior, log EI, ParEGO holes and normalisation."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from pcopt.solvers import _acquisition, _gp, _parego


def test_fast_posterior_matches_sklearn_predict():
    rng = np.random.default_rng(0)
    u = rng.uniform(size=(30, 3))
    y = 50.0 + 10.0 * np.sin(4 * u[:, 0]) + u[:, 1] ** 2
    fitted = _gp.fit(u, y)
    query = rng.uniform(size=(7, 3))
    mean, std = fitted.predict(query)
    ref_mean, ref_std = fitted.gp.predict(query, return_std=True)
    assert np.allclose(mean, fitted.y_mean + fitted.y_std * ref_mean, rtol=1e-9, atol=1e-9)
    assert np.allclose(std, fitted.y_std * ref_std, rtol=1e-6, atol=1e-9)
    assert np.allclose(fitted.predict(u)[0], y, atol=0.05 * np.std(y))  # interpolates its data


def test_log_h_is_the_log_of_the_ei_kernel_and_finite_far_out():
    z = np.array([-8.0, -3.0, -0.5, 0.0, 2.0])
    exact = np.log(z * norm.cdf(z) + norm.pdf(z))
    assert np.allclose(_acquisition.log_h(z), exact, rtol=1e-8)
    far = _acquisition.log_h(np.array([-40.0, -400.0]))
    assert np.all(np.isfinite(far)) and far[0] > far[1]
    assert far[0] == pytest.approx(-0.5 * 40 ** 2 - 0.5 * math.log(2 * math.pi) - 2 * math.log(40), rel=1e-3)


def test_gabriel_edges_of_a_two_objective_front_join_neighbours():
    t = np.array([0.0, 0.1, 0.5, 0.6, 1.0])
    front = np.c_[t, 1 - np.sqrt(t)]
    edges, length = _parego.gaps(front)
    assert sorted(map(tuple, edges)) == [(0, 1), (1, 2), (2, 3), (3, 4)]
    assert np.allclose(length, np.linalg.norm(front[edges[:, 0]] - front[edges[:, 1]], axis=1))


def test_gap_weights_aim_the_chebyshev_ray_at_the_widest_hole():
    front = np.array([[0.05, 1.05], [0.1, 0.6], [0.8, 0.08], [1.05, 0.05]])  # the hole: between rows 1 and 2
    rng = np.random.default_rng(1)
    aimed = [w for w in (_parego.weights(front, np.ones(4, bool), rng, "gaps") for _ in range(40))]
    target = front[1:3].mean(axis=0)
    on_target = [w for w in aimed if np.allclose(w, (1 / target) / np.sum(1 / target))]
    assert 0.75 * 40 <= len(on_target) < 40  # most rounds aim at the hole, a few stay uniform
    s = _parego.chebyshev(np.vstack([front, target]), on_target[0], rho=0.0)
    assert np.argmin(s) == 4  # the hole's midpoint is the best point of that scalarisation


def test_normalisation_spans_the_front_not_the_dominated_designs():
    F = np.array([[0.0, 1.0], [1.0, 0.0], [50.0, 50.0]])
    ideal, scale = _parego.normalisation(F, np.ones(3, bool))
    assert np.allclose(scale, [1.0, 1.0]) and np.allclose(ideal, [-_parego.IDEAL_MARGIN] * 2)
    ideal, scale = _parego.normalisation(F, np.ones(3, bool), ends=np.array([[-1.0, 3.0], [2.0, -1.0]]))
    assert np.allclose(ideal, [-1.0 - 0.05 * 3.0, -1.0 - 0.05 * 4.0])  # predicted ends extend the front
