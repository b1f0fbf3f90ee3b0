"""Implicit time integration (Newmark, average acceleration) about the static shape.

The catenary's time-stepping matrix K + a0 M + a1 C is factorised once. The two
non-linearities, unilateral penalty contact at the exact point along the element (Hermite
interpolation) and tension-only droppers, enter as a few correction forces whose responses
are local (the time-stepping matrix is mass-dominated, so a point load's response decays
within a few elements): each correction's response is a windowed solve, and a small dense
active-set problem for the contact forces and slack-dropper corrections is solved inside
every step until the contact and slack sets stop changing (nothing is lagged by a step).
Contact unknowns are (pantograph head, contact wire) pairs: a head over several contact wires
(an overlap) touches each unilaterally with its own penalty, the forces adding on the head.
The pantographs are condensed chains; bump stops and direction-dependent dampers of their
stages are further unknowns of the same in-step problem (see corrections.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import band
from .bundles import Corrections, Droppers, StepPredictor
from .corrections import solve_active_set
from .heads import stage_contact_force


@njit(cache=True)
def contact_shape(x_nodes, x, dof_contact):
    """DOFs and Hermite shape values of the contact-wire point at x (m)."""
    lo, hi = 0, len(x_nodes) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x_nodes[mid] <= x:
            lo = mid
        else:
            hi = mid
    h = x_nodes[lo + 1] - x_nodes[lo]
    xi = (x - x_nodes[lo]) / h
    xi2 = xi * xi
    xi3 = xi2 * xi
    N = np.array([1 - 3 * xi2 + 2 * xi3, h * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, h * (xi3 - xi2)])
    g = np.array([dof_contact[lo], dof_contact[lo] + 1, dof_contact[lo + 1], dof_contact[lo + 1] + 1])
    return g, N


@njit(cache=True)
def _widest_element(dof_contact, wire_start):
    """The largest g[3] - g[0] of a contact-wire element (at least 7): nodes of all wires are numbered
    together by position, so messenger and stitch-wire nodes may lie inside a contact element."""
    widest = 7
    for w in range(len(wire_start) - 1):
        for i in range(wire_start[w], wire_start[w + 1] - 1):
            widest = max(widest, dof_contact[i + 1] + 1 - dof_contact[i])
    return widest


@njit(cache=True)
def _small_matvec(A, x):
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * x[j]
    return out


@njit(cache=True)
def _pantograph_predictor(pans, scheme, state, p, y_lin, pred, row):
    """Fill ``y_lin`` with pantograph p's linear predictor at output ``row``; its link travel and rate
    if the chain is non-linear. A moving base (pans.excited) pulls the first stage by k1 z_b + c1 dz_b/dt."""
    a0, a1, a2, dt = scheme.a0, scheme.a1, scheme.a2, scheme.dt
    y, yv, ya = state.y[p], state.yv[p], state.ya[p]
    rp = pans.force + _small_matvec(pans.M, a0 * y + a2 * yv + ya) + _small_matvec(pans.C, a1 * y + yv)
    if pans.excited:
        rp[0] += pans.base[p, row, 0]
    if pans.rolled:  # links whose lower end the base roll moves (a head beside the frame)
        for i in range(len(rp)):
            rp[i] += pans.roll[p, row, i, 0]
    y_lin[:] = _small_matvec(pans.Kinv, rp)
    if pans.nonlinear:
        below_y, below_v = (pans.base[p, row, 1], pans.base[p, row, 2]) if pans.excited else (0.0, 0.0)
        for i in range(len(y)):
            an = a0 * (y_lin[i] - y[i]) - a2 * yv[i] - ya[i]
            vi = yv[i] + 0.5 * dt * (ya[i] + an)
            pred.stage_travel[p, i] = y_lin[i] - below_y
            pred.stage_rate[p, i] = vi - below_v
            below_y, below_v = y_lin[i], vi


@njit(cache=True)
def _pantograph_update(pans, scheme, state, corr, p, y_lin, out, row):
    """Newmark update of pantograph p from its predictor and the corrections; fills output ``row``.
    Returns the head displacement (m)."""
    a0, a2, dt = scheme.a0, scheme.a2, scheme.dt
    head = len(y_lin) - 1
    y_new = y_lin.copy()
    for h in pans.heads:
        y_new -= stage_contact_force(pans, corr.contact, p, h) * pans.Kinv[:, h]
    if pans.nonlinear:
        for i in range(len(y_lin)):
            f = corr.stop[p, i] + corr.damper[p, i]
            if f != 0.0:
                y_new += f * pans.stage_response[:, i]
    y, yv, ya = state.y[p], state.yv[p], state.ya[p]
    an = a0 * (y_new - y) - a2 * yv - ya
    yv += 0.5 * dt * (ya + an)
    ya[:] = an
    y[:] = y_new
    base = pans.base[p, row, 1] if pans.excited else 0.0
    for i in range(len(y_new)):
        below = base if pans.parent[i] < 0 else y_new[pans.parent[i]]
        out.stage_travel[row, p, i] = y_new[i] - below - (pans.roll[p, row, i, 1] if pans.rolled else 0.0)
        out.stop_force[row, p, i] = corr.stop[p, i]
    return y_new[head]


@njit(cache=True)
def integrate(cat, scheme, drop, pans, state, out, n_steps):
    """Advance ``n_steps``; returns the step at which the state ran away, or -1.

    ``cat`` bundles.FactorisedCatenary, ``scheme`` bundles.Newmark, ``drop`` bundles.Droppers,
    ``pans`` bundles.Pantographs; ``state`` (bundles.State) and ``out`` (bundles.Outputs) are
    updated in place.
    """
    lrow, lcol, inv_diag, Keff = cat.lrow, cat.lcol, cat.inv_diag, cat.keff
    mc_indptr, mc_indices, m_values, c_values = cat.mc_indptr, cat.mc_indices, cat.m_values, cat.c_values
    free, q_static, x_nodes, dof_contact, sup_dofs, pad = (cat.free, cat.q_static, cat.x_contact, cat.dof_contact,
                                                           cat.support_dofs, cat.pad)
    wire_start, pair_p, pair_w = cat.wire_start, pans.pair_pantograph, pans.pair_wire
    a0, a1, a2, dt = scheme.a0, scheme.a1, scheme.a2, scheme.dt
    d_c, d_m, d_k, d_e0, Zd, Zd_lo = (drop.contact_dof, drop.messenger_dof, drop.stiffness, drop.elongation,
                                      drop.response, drop.response_lo)
    tension_only = drop.tension_only
    x0, speed = pans.x0, pans.speed
    u, v, a = state.u, state.v, state.a
    out_force, out_x, out_dropper, out_uplift = out.force, out.x, out.dropper, out.uplift
    n, n_p, n_d, n_s, n_c = len(u), len(x0), len(d_c), pans.M.shape[0], len(pair_p)
    bw = lrow.shape[1] - 1
    pv = np.zeros(n + 2 * bw)
    qv = np.zeros(n + 2 * bw)
    y_pad = np.zeros(n + 2 * bw)
    for i in range(n):
        pv[bw + i] = a0 * u[i] + a2 * v[i] + a[i]
        qv[bw + i] = a1 * u[i] + v[i]
    u_lin = np.empty(n)
    width = 2 * pad + 1 + _widest_element(dof_contact, wire_start)
    zp = np.zeros((n_c, width))
    zp_lo = np.full(n_c, -1, dtype=np.int64)
    win_lo = np.full(n_c, -1, dtype=np.int64)
    win_L = np.zeros((n_c, bw + 1, width))
    gs = np.zeros((n_c, 4), dtype=np.int64)
    Ns = np.zeros((n_c, 4))
    cp = np.empty(n_c)
    y_lin = np.empty((n_p, n_s))
    dlin = np.empty(n_d)
    pred = StepPredictor(gs, Ns, zp, zp_lo, cp, dlin, np.zeros((n_p, n_s)), np.zeros((n_p, n_s)))
    corr = Corrections(np.zeros(n_c), np.zeros(n_d), np.zeros((n_p, n_s)), np.zeros((n_p, n_s)))
    lam, s = corr.contact, corr.dropper
    for step in range(n_steps):
        t = (step + 1) * dt
        band.step_solve(mc_indptr, mc_indices, m_values, c_values, pv, qv, free, lrow, lcol, inv_diag, y_pad, u_lin)
        for p in range(n_p):  # pantograph predictors
            _pantograph_predictor(pans, scheme, state, p, y_lin[p], pred, step + 1)
            out_x[step + 1, p] = x0[p] + speed * t
        for c in range(n_c):  # the contact pairs' gaps and contact-force responses
            p = pair_p[c]
            xp = x0[p] + speed * t
            w0, w1 = wire_start[pair_w[c]], wire_start[pair_w[c] + 1]
            if xp < x_nodes[w0] or xp > x_nodes[w1 - 1]:  # the head is not over this wire
                cp[c] = -np.inf
                state.active[c] = False
                zp_lo[c] = 0
                zp[c, :] = 0.0
                continue
            g, N = contact_shape(x_nodes[w0:w1], xp, dof_contact[w0:w1])
            gs[c] = g
            Ns[c] = N
            lo = max(0, g[0] - pad)
            hi = min(n - 1, g[3] + pad)
            if g[0] != win_lo[c]:  # a new element: factorise its window once
                win_L[c, :, : hi - lo + 1] = band.window_factor(Keff, lo, hi)
                win_lo[c] = g[0]
            zp[c, :] = 0.0
            band.window_apply(win_L[c, :, : hi - lo + 1], lo, g, N * free[g], zp[c])
            zp_lo[c] = lo
            w = 0.0
            for k in range(4):
                w += N[k] * (q_static[g[k]] + u_lin[g[k]])
            cp[c] = pans.pair_z_ref[c] + y_lin[p, pans.pair_head[c]] - w
        for j in range(n_d):
            dlin[j] = u_lin[d_m[j]] - u_lin[d_c[j]]
        ok = solve_active_set(pred, pans, drop, state, corr)
        if not ok:
            return step + 1
        for c in range(n_c):  # corrections added to the linear predictor
            if lam[c] != 0.0:
                lo = zp_lo[c]
                for i in range(min(width, n - lo)):
                    u_lin[lo + i] += lam[c] * zp[c, i]
        for j in range(n_d):
            if s[j] != 0.0:
                lo = Zd_lo[j]
                for i in range(min(Zd.shape[1], n - lo)):
                    u_lin[lo + i] += s[j] * Zd[j, i]
        for i in range(n):  # Newmark update
            an = a0 * (u_lin[i] - u[i]) - a2 * v[i] - a[i]
            v[i] += 0.5 * dt * (a[i] + an)
            a[i] = an
            u[i] = u_lin[i]
            pv[bw + i] = a0 * u[i] + a2 * v[i] + a[i]
            qv[bw + i] = a1 * u[i] + v[i]
        for p in range(n_p):
            z_head = _pantograph_update(pans, scheme, state, corr, p, y_lin[p], out, step + 1)
            if not abs(z_head) < 100.0:
                return step + 1
        for c in range(n_c):
            out_force[step + 1, c] = lam[c]
            if not (np.isfinite(lam[c]) and abs(lam[c]) < 1e6):
                return step + 1
        for j in range(n_d):
            e = d_e0[j] + u[d_m[j]] - u[d_c[j]]
            out_dropper[step + 1, j] = d_k[j] * (max(0.0, e) if tension_only else e)
        for k in range(len(sup_dofs)):
            out_uplift[step + 1, k] = u[sup_dofs[k]]
        if not np.isfinite(u[d_c[0]]):
            return step + 1
    return -1


@njit(cache=True)
def advance_free_pantographs(scheme, pans, state, out, n_steps):
    """Advance pantographs that touch no wire over ``n_steps`` with the predictor, in-step solve
    (stops and damper directions) and update of :func:`integrate`, for checks of the chain
    alone. ``state.u``/``v``/``a`` and ``out.force``/``x``/``dropper``/``uplift`` are not used.
    Returns the step at which the in-step solve did not settle, or -1."""
    n_p, n_s = state.y.shape
    n_c = len(pans.pair_pantograph)
    drop = Droppers(np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0), np.empty(0),
                    np.zeros((0, 1)), np.empty(0, dtype=np.int64), False)
    pred = StepPredictor(np.zeros((n_c, 4), dtype=np.int64), np.zeros((n_c, 4)), np.zeros((n_c, 1)),
                         np.zeros(n_c, dtype=np.int64), np.full(n_c, -np.inf), np.empty(0), np.zeros((n_p, n_s)),
                         np.zeros((n_p, n_s)))
    corr = Corrections(np.zeros(n_c), np.empty(0), np.zeros((n_p, n_s)), np.zeros((n_p, n_s)))
    y_lin = np.empty((n_p, n_s))
    state.active[:] = False
    for step in range(n_steps):
        for p in range(n_p):
            _pantograph_predictor(pans, scheme, state, p, y_lin[p], pred, step + 1)
        if not solve_active_set(pred, pans, drop, state, corr):
            return step + 1
        for p in range(n_p):
            _pantograph_update(pans, scheme, state, corr, p, y_lin[p], out, step + 1)
    return -1
