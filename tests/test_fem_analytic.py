"""Analytic checks of the FE building blocks: tensioned-wire statics, string modes, wave speed."""
import math

import numpy as np
import pytest
from scipy.linalg import eigh

from pcopt.fem import band
from pcopt.fem.assemble import constrain
from pcopt.fem.elements import GRAVITY, bending_stiffness, consistent_mass, geometric_stiffness, uniform_load
from pcopt.fem.static import solve_dirichlet

T, RHO, EI = 20e3, 1.35, 195.0  # contact wire of EN 50318:2002


def wire(length, n_el, tension=T, rho=RHO, ei=EI):
    """Band K, M and the gravity load of one pinned wire; DOFs (w, theta) per node."""
    n = 2 * (n_el + 1)
    h = np.full(n_el, length / n_el)
    first = 2 * np.arange(n_el)
    g = np.stack([first, first + 1, first + 2, first + 3], axis=1)
    rows, cols = np.repeat(g, 4, axis=1).ravel(), np.tile(g, (1, 4)).ravel()
    K, M = np.zeros((4, n)), np.zeros((4, n))
    band.add_entries(K, rows, cols, (bending_stiffness(h, ei) + geometric_stiffness(h, tension)).ravel())
    band.add_entries(M, rows, cols, consistent_mass(h, rho).ravel())
    f = np.zeros(n)
    np.add.at(f, g.ravel(), uniform_load(h, -rho * GRAVITY).ravel())
    return K, M, f, np.linspace(0, length, n_el + 1)


def test_sag_under_own_weight_matches_the_string_parabola():
    L = 60.0
    K, _, f, x = wire(L, 120)
    ends = np.array([0, 2 * 120])
    q, reactions = solve_dirichlet(K, f, ends, np.zeros(2))
    exact = -RHO * GRAVITY * x * (L - x) / (2 * T)  # bending adds a boundary layer of sqrt(EI/T) = 0.1 m
    assert np.max(np.abs(q[0::2] - exact)) < 1e-3 * np.max(np.abs(exact))
    assert np.sum(reactions) == pytest.approx(RHO * GRAVITY * L, rel=1e-9)  # the supports carry the weight


def _deflection_under_point_load(n_el, ei, L=60.0, P=500.0, a=20.0):
    K, _, _, x = wire(L, n_el, ei=ei)
    f = np.zeros(K.shape[1])
    node = round(a / L * n_el)
    f[2 * node] = -P
    q, _ = solve_dirichlet(K, f, np.array([0, 2 * n_el]), np.zeros(2))
    return q[2 * node]


def test_point_load_on_a_string_converges_to_the_triangle_at_first_order():
    """A C1 element resolves the kink under the load at first order in h."""
    L, P, a = 60.0, 500.0, 20.0
    exact = -P * a * (L - a) / (T * L)
    errors = [abs(_deflection_under_point_load(n, 1e-6) - exact) for n in (60, 120, 240, 480)]
    slopes = np.diff(np.log(errors)) / np.log(0.5)
    assert np.all((slopes > 0.9) & (slopes < 1.1))
    assert errors[-1] < 1e-3 * abs(exact)


def test_point_load_on_a_tensioned_beam_matches_the_bending_correction():
    """Far from the ends the beam sits P l / (2 T) above the string under the load, l = sqrt(EI / T)."""
    L, P, a = 60.0, 500.0, 20.0
    ell = math.sqrt(EI / T)
    correction = P * ell / (2 * T)
    exact = -P * a * (L - a) / (T * L) + correction
    assert _deflection_under_point_load(1200, EI) == pytest.approx(exact, abs=1e-3 * correction)


def test_string_natural_frequencies_within_one_percent():
    L, n_el = 60.0, 120
    K, M, _, _ = wire(L, n_el, ei=0.0)
    keep = np.setdiff1d(np.arange(K.shape[1]), [0, 2 * n_el])

    def dense(ab):
        n = ab.shape[1]
        A = np.zeros((n, n))
        for k in range(ab.shape[0]):
            A += np.diag(ab[k, : n - k], -k) + (np.diag(ab[k, : n - k], k) if k else 0)
        return A[np.ix_(keep, keep)]

    omega2 = eigh(dense(K), dense(M), eigvals_only=True, subset_by_index=[0, 9])
    f = np.sqrt(omega2) / (2 * math.pi)
    exact = np.arange(1, 11) / (2 * L) * math.sqrt(T / RHO)
    assert np.max(np.abs(f / exact - 1)) < 0.01


def test_free_wave_travels_at_sqrt_tension_over_density():
    """A pulse released on a long wire splits in two fronts moving at c = sqrt(T / rho)."""
    L, n_el, dt = 200.0, 800, 2e-4
    K, M, _, x = wire(L, n_el)
    a0, a2 = 4 / dt**2, 4 / dt
    ends = np.array([0, 2 * n_el])
    keff = constrain(K + a0 * M, ends)
    n = K.shape[1]
    u = np.zeros(n)
    u[0::2] = 0.01 * np.exp(-((x - 100.0) / 1.0) ** 2)
    u[1::2] = np.gradient(u[0::2], x)
    vel, acc = np.zeros(n), np.zeros(n)
    Ku = np.zeros(n)
    band.symv_add(K, u, Ku)
    acc_rhs = -Ku
    acc_rhs[ends] = 0.0
    m_l = band.cholesky(constrain(M, ends))
    band.solve(m_l, acc_rhs, acc)  # initial acceleration from equilibrium
    free = np.ones(n)
    free[ends] = 0.0
    op = band.step_operator(band.cholesky(keff), M, np.zeros_like(M), free)  # undamped: M products only
    steps = 2000  # 0.4 s
    work = np.empty(n)
    for _ in range(steps):
        out = np.empty(n)
        band.step_solve(op, a0 * u + a2 * vel + acc, np.zeros(n), work, out)
        an = a0 * (out - u) - a2 * vel - acc
        vel += 0.5 * dt * (acc + an)
        acc, u = an, out
    w = u[0::2]
    right = x > 100.0
    front = x[right][np.argmax(w[right])]
    c = math.sqrt(T / RHO)
    assert (front - 100.0) / (steps * dt) == pytest.approx(c, rel=0.02)
