"""The in-step non-linear problem: contact forces, slack-dropper and pantograph-link corrections.

Unknowns are the force of every contact pair (pantograph head, contact wire) in contact
(lambda = k_c * penetration; the forces of a head's pairs add on the head), the
correction s_j = T_j - T_lin,j of every slack dropper (the actual tension-only force minus
the linear spring in the factorised matrix) and, for non-linear pantographs, the force of
every engaged bump stop (sigma = -k_stop * travel beyond the clearance) and the correction
delta = -(c_dir - c) * link velocity of every direction-dependent damper (the coefficient of
the direction the link moves in, minus the symmetric one in the chain matrix). Their
responses are known (windowed solves; the condensed chain for the links, with the Newmark
velocity affine in the displacement at n+1), so for a guess of the sets (contact, slack,
stops, damper directions) the problem is a small dense linear system; the sets are updated
from the solution until they no longer change.
"""
from __future__ import annotations

import numpy as np
from .lazy import njit

from .heads import head_push
from .links import link_rows, list_links, update_links

MAX_ITERATIONS = 60


@njit(cache=True)
def _at(z, lo, dof):
    i = dof - lo
    if i < 0 or i >= len(z):
        return 0.0
    return z[i]


@njit(cache=True)
def _seen_by_contact(z, lo, g, N):
    out = 0.0
    for q in range(4):
        out += N[q] * _at(z, lo, g[q])
    return out


@njit(cache=True)
def _seen_by_dropper(z, lo, dc, dm):
    return _at(z, lo, dm) - _at(z, lo, dc)


@njit(cache=True)
def dense_solve(A, b):
    """A^-1 b for a small dense square A by Gaussian elimination with partial pivoting (LAPACK
    dgesv's algorithm; in the kernel so that the compiled module calls no LAPACK, whose first call
    imports scipy.linalg, 0.1-0.2 s of a fresh process). Overwrites A and b and returns b; an
    exactly singular A gives NaNs (the integration then stops as diverged)."""
    m = b.size
    for k in range(m):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, m):
            if abs(A[i, k]) > big:
                p, big = i, abs(A[i, k])
        if big == 0.0:
            b[:] = np.nan
            return b
        if p != k:  # columns < k are never read again
            for j in range(k, m):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        inverse = 1.0 / A[k, k]
        for i in range(k + 1, m):
            factor = A[i, k] * inverse
            if factor != 0.0:
                for j in range(k + 1, m):
                    A[i, j] -= factor * A[k, j]
                b[i] -= factor * b[k]
    for k in range(m - 1, -1, -1):
        total = b[k]
        for j in range(k + 1, m):
            total -= A[k, j] * b[j]
        b[k] = total / A[k, k]
    return b


@njit(cache=True)
def solve_active_set(pred, pans, drop, state, corr):
    """Fill ``corr`` (contact forces, dropper corrections; for non-linear pantographs also stop
    forces and damper corrections) and update the sets of ``state`` (contact, slack, stops,
    damper directions) for the predictor ``pred`` (bundles.StepPredictor). False if they do
    not settle within MAX_ITERATIONS."""
    gs, Ns, zp, zp_lo, cp, dlin = pred.dofs, pred.shape, pred.response, pred.response_lo, pred.gap, pred.dropper_stretch
    d_c, d_m, d_k, d_e0, Zd, Zd_lo = (drop.contact_dof, drop.messenger_dof, drop.stiffness, drop.elongation,
                                      drop.response, drop.response_lo)
    tension_only, k_contact = drop.tension_only, pans.k_contact
    active, slack, lam, s = state.active, state.slack, corr.contact, corr.dropper
    pair_p = pans.pair_pantograph
    n_c, n_d = len(cp), len(d_c)
    n_p = state.y.shape[0]
    n_s, nonlinear = pans.Kinv.shape[0], pans.nonlinear
    idx = np.empty(n_c + n_d, dtype=np.int64)  # >= 0: contact pair c; < 0: dropper -(j + 1)
    links = np.empty(2 * n_p * n_s if nonlinear else 0, dtype=np.int64)  # p * n_s + i, + n_p * n_s for a damper
    for _ in range(MAX_ITERATIONS):
        m = 0
        for c in range(n_c):
            if active[c]:
                idx[m] = c
                m += 1
        for j in range(n_d):
            if slack[j]:
                idx[m] = -(j + 1)
                m += 1
        s[:] = 0.0
        for j in range(n_d):  # droppers slack at rest but taut now: a constant correction
            if (not slack[j]) and d_e0[j] < 0.0:
                s[j] = d_k[j] * d_e0[j]
        m0 = m
        if nonlinear:
            m = m0 + list_links(pans, state, links)
        A = np.zeros((m, m))
        b = np.zeros(m)
        for i in range(m0):
            ai = idx[i]
            for k in range(m0):
                ak = idx[k]
                z = zp[ak] if ak >= 0 else Zd[-ak - 1]
                lo = zp_lo[ak] if ak >= 0 else Zd_lo[-ak - 1]
                if ai >= 0:
                    A[i, k] = _seen_by_contact(z, lo, gs[ai], Ns[ai])
                    if ak >= 0 and ak != ai and pair_p[ak] == pair_p[ai]:  # the same pantograph: pushed down together
                        A[i, k] += pans.Kinv[pans.pair_head[ai], pans.pair_head[ak]]
                else:
                    A[i, k] = _seen_by_dropper(z, lo, d_c[-ai - 1], d_m[-ai - 1])
            if ai >= 0:
                A[i, i] += 1.0 / k_contact + pans.Kinv[pans.pair_head[ai], pans.pair_head[ai]]
                b[i] = cp[ai]
            else:
                j = -ai - 1
                A[i, i] += 1.0 / d_k[j]
                b[i] = -(max(0.0, d_e0[j]) + dlin[j])
            for j in range(n_d):
                if s[j] != 0.0:
                    if ai >= 0:
                        b[i] -= s[j] * _seen_by_contact(Zd[j], Zd_lo[j], gs[ai], Ns[ai])
                    else:
                        b[i] -= s[j] * _seen_by_dropper(Zd[j], Zd_lo[j], d_c[-ai - 1], d_m[-ai - 1])
        if m > m0:
            link_rows(pred, pans, state, idx, m0, links, A, b)
        if m == 1:
            sol = b / A[0, 0]
        elif m > 1:
            sol = dense_solve(A, b)
        else:
            sol = b
        lam[:] = 0.0
        for i in range(m0):
            if idx[i] >= 0:
                lam[idx[i]] = sol[i]
            else:
                s[-idx[i] - 1] = sol[i]
        if nonlinear:
            corr.stop[:] = 0.0
            corr.damper[:] = 0.0
            for r in range(m - m0):
                key = links[r]
                if key < n_p * n_s:
                    corr.stop[key // n_s, key % n_s] = sol[m0 + r]
                else:
                    corr.damper[(key - n_p * n_s) // n_s, key % n_s] = sol[m0 + r]
        nz = np.flatnonzero(s)
        changed = False
        for c in range(n_c):
            p = pair_p[c]
            pen = cp[c] - head_push(pans, lam, c)
            if nonlinear:
                for i in range(n_s):
                    f = corr.stop[p, i] + corr.damper[p, i]
                    if f != 0.0:
                        pen += f * pans.head_stage[i]
            for pp in range(n_c):
                if lam[pp] != 0.0:
                    pen -= lam[pp] * _seen_by_contact(zp[pp], zp_lo[pp], gs[c], Ns[c])
            for j in nz:
                pen -= s[j] * _seen_by_contact(Zd[j], Zd_lo[j], gs[c], Ns[c])
            if (pen > 0.0) != active[c]:
                active[c] = pen > 0.0
                changed = True
        for j in range(n_d):
            dj = dlin[j]
            for pp in range(n_c):
                if lam[pp] != 0.0:
                    dj += lam[pp] * _seen_by_dropper(zp[pp], zp_lo[pp], d_c[j], d_m[j])
            for jj in nz:
                dj += s[jj] * _seen_by_dropper(Zd[jj], Zd_lo[jj], d_c[j], d_m[j])
            now = tension_only and d_e0[j] + dj < 0.0
            if now != slack[j]:
                slack[j] = now
                changed = True
        if nonlinear and update_links(pred, pans, state, corr):
            changed = True
        if not changed:
            return True
    return False

