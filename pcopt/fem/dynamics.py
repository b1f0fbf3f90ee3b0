"""Implicit time integration (Newmark, average acceleration) about the static shape.

The catenary's time-stepping matrix K + a0 M + a1 C is factorised once. The two
non-linearities, unilateral penalty contact at the exact point along the element (Hermite
interpolation) and tension-only droppers, enter as a few correction forces whose responses
are local (the time-stepping matrix is mass-dominated, so a point load's response decays
within a few elements): each correction's response is a windowed solve, and a small dense
active-set problem for the contact forces and slack-dropper corrections is solved inside
every step until the contact and slack sets stop changing (nothing is lagged by a step).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import band


@njit(cache=True)
def _shape(x_nodes, x, dof_contact):
    n_el = len(x_nodes) - 1
    lo, hi = 0, n_el
    while hi - lo > 1:  # bisection for the element containing x
        mid = (lo + hi) // 2
        if x_nodes[mid] <= x:
            lo = mid
        else:
            hi = mid
    e = lo
    h = x_nodes[e + 1] - x_nodes[e]
    xi = (x - x_nodes[e]) / h
    xi2 = xi * xi
    xi3 = xi2 * xi
    N = np.array([1 - 3 * xi2 + 2 * xi3, h * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, h * (xi3 - xi2)])
    g = np.array([dof_contact[e], dof_contact[e] + 1, dof_contact[e + 1], dof_contact[e + 1] + 1])
    return g, N


@njit(cache=True)
def _zval(z, lo, dof):
    i = dof - lo
    if i < 0 or i >= len(z):
        return 0.0
    return z[i]


@njit(cache=True)
def integrate(L, Keff, M, C, fixed, q_static, x_nodes, dof_contact, consts,
              d_c, d_m, d_k, d_e0, Zd, Zd_lo, pan_Kinv, pan_M, pan_C, pan_f, x0, speed,
              z_ref, k_contact, pad, n_steps, u, v, a, y, yv, ya, active, slack,
              out_force, out_x, out_dropper, sup_dofs, out_uplift):
    """Advance n_steps of Newmark; returns the step of divergence or -1. State arrays are updated in place."""
    a0, a1, a2, dt = consts[0], consts[1], consts[2], consts[3]
    n = len(u)
    n_p = len(x0)
    n_d = len(d_c)
    n_s = pan_M.shape[0]
    head = n_s - 1
    pv = a0 * u + a2 * v + a
    qv = a1 * u + v
    r = np.zeros(n)
    u_lin = np.empty(n)
    u_new = np.empty(n)
    ghh = pan_Kinv[head, head]
    n_unk_max = n_p + n_d
    for step in range(n_steps):
        t = (step + 1) * dt
        r[:] = 0.0
        band.symv_add(M, pv, r)
        band.symv_add(C, qv, r)
        for k in range(len(fixed)):
            r[fixed[k]] = 0.0
        band.solve(L, r, u_lin)
        # pantographs: linear predictors and contact influences
        y_lin = np.empty((n_p, n_s))
        gs = np.empty((n_p, 4), dtype=np.int64)
        Ns = np.empty((n_p, 4))
        zp = np.zeros((n_p, 2 * pad + 8))
        zp_lo = np.empty(n_p, dtype=np.int64)
        cp = np.empty(n_p)
        for p in range(n_p):
            xp = x0[p] + speed * t
            g, N = _shape(x_nodes, xp, dof_contact)
            gs[p] = g
            Ns[p] = N
            rp = pan_f + pan_M @ (a0 * y[p] + a2 * yv[p] + ya[p]) + pan_C @ (a1 * y[p] + yv[p])
            y_lin[p] = pan_Kinv @ rp
            lo = max(0, g[0] - pad)
            hi = min(n - 1, g[3] + pad)
            z = band.window_solve(Keff, lo, hi, g, N)
            zp[p, : len(z)] = z
            zp_lo[p] = lo
            w = 0.0
            for k in range(4):
                w += N[k] * (q_static[g[k]] + u_lin[g[k]])
            cp[p] = z_ref + y_lin[p, head] - w
            out_x[step + 1, p] = xp
        # dropper elongation change from the linear predictor
        dlin = np.empty(n_d)
        for j in range(n_d):
            dlin[j] = u_lin[d_m[j]] - u_lin[d_c[j]]
        # active-set iteration on contact and slack sets
        lam = np.zeros(n_p)
        s = np.zeros(n_d)
        for it in range(60):
            idx = np.empty(n_unk_max, dtype=np.int64)  # >= 0: pantograph p; < 0: dropper -(j+1)
            m = 0
            for p in range(n_p):
                if active[p]:
                    idx[m] = p
                    m += 1
            for j in range(n_d):
                if slack[j]:
                    idx[m] = -(j + 1)
                    m += 1
            # constant corrections of droppers slack at rest but now taut
            s[:] = 0.0
            for j in range(n_d):
                if (not slack[j]) and d_e0[j] < 0.0:
                    s[j] = d_k[j] * d_e0[j]
            A = np.zeros((m, m))
            b = np.zeros(m)
            for i in range(m):
                ai = idx[i]
                for k in range(m):
                    ak = idx[k]
                    # value of correction ak's response measured by row ai
                    if ai >= 0:
                        meas = 0.0
                        for q in range(4):
                            dof = gs[ai, q]
                            meas += Ns[ai, q] * (_zval(zp[ak], zp_lo[ak], dof) if ak >= 0
                                                 else _zval(Zd[-ak - 1], Zd_lo[-ak - 1], dof))
                    else:
                        j = -ai - 1
                        if ak >= 0:
                            meas = _zval(zp[ak], zp_lo[ak], d_m[j]) - _zval(zp[ak], zp_lo[ak], d_c[j])
                        else:
                            meas = _zval(Zd[-ak - 1], Zd_lo[-ak - 1], d_m[j]) - _zval(Zd[-ak - 1], Zd_lo[-ak - 1], d_c[j])
                    A[i, k] = meas
                if ai >= 0:
                    A[i, i] += 1.0 / k_contact + ghh
                    b[i] = cp[ai]
                else:
                    j = -ai - 1
                    A[i, i] += 1.0 / d_k[j]
                    b[i] = -(max(0.0, d_e0[j]) + dlin[j])
            # known constant corrections enter the right-hand side
            for i in range(m):
                ai = idx[i]
                for j in range(n_d):
                    if s[j] != 0.0:
                        if ai >= 0:
                            meas = 0.0
                            for q in range(4):
                                meas += Ns[ai, q] * _zval(Zd[j], Zd_lo[j], gs[ai, q])
                        else:
                            jj = -ai - 1
                            meas = _zval(Zd[j], Zd_lo[j], d_m[jj]) - _zval(Zd[j], Zd_lo[j], d_c[jj])
                        b[i] -= s[j] * meas
            sol = np.linalg.solve(A, b) if m > 0 else np.zeros(0)
            lam[:] = 0.0
            for i in range(m):
                if idx[i] >= 0:
                    lam[idx[i]] = sol[i]
                else:
                    s[-idx[i] - 1] = sol[i]
            changed = False
            for p in range(n_p):  # penetration with the forces found
                pen = cp[p] - lam[p] * ghh
                for q in range(4):
                    dof = gs[p, q]
                    acc = 0.0
                    for pp in range(n_p):
                        if lam[pp] != 0.0:
                            acc += lam[pp] * _zval(zp[pp], zp_lo[pp], dof)
                    for j in range(n_d):
                        if s[j] != 0.0:
                            acc += s[j] * _zval(Zd[j], Zd_lo[j], dof)
                    pen -= Ns[p, q] * acc
                now = pen > 0.0
                if now != active[p]:
                    active[p] = now
                    changed = True
            for j in range(n_d):
                dj = dlin[j]
                for pp in range(n_p):
                    if lam[pp] != 0.0:
                        dj += lam[pp] * (_zval(zp[pp], zp_lo[pp], d_m[j]) - _zval(zp[pp], zp_lo[pp], d_c[j]))
                for jj in range(n_d):
                    if s[jj] != 0.0:
                        dj += s[jj] * (_zval(Zd[jj], Zd_lo[jj], d_m[j]) - _zval(Zd[jj], Zd_lo[jj], d_c[j]))
                now = d_e0[j] + dj < 0.0
                if now != slack[j]:
                    slack[j] = now
                    changed = True
            if not changed:
                break
        # assemble the new state
        u_new[:] = u_lin
        for p in range(n_p):
            if lam[p] != 0.0:
                lo = zp_lo[p]
                for i in range(min(2 * pad + 8, n - lo)):
                    u_new[lo + i] += lam[p] * zp[p, i]
        for j in range(n_d):
            if s[j] != 0.0:
                lo = Zd_lo[j]
                for i in range(min(Zd.shape[1], n - lo)):
                    u_new[lo + i] += s[j] * Zd[j, i]
        for i in range(n):
            an = a0 * (u_new[i] - u[i]) - a2 * v[i] - a[i]
            v[i] += 0.5 * dt * (a[i] + an)
            a[i] = an
            u[i] = u_new[i]
            pv[i] = a0 * u[i] + a2 * v[i] + a[i]
            qv[i] = a1 * u[i] + v[i]
        for p in range(n_p):
            y_new = y_lin[p] - lam[p] * pan_Kinv[:, head]
            an = a0 * (y_new - y[p]) - a2 * yv[p] - ya[p]
            yv[p] += 0.5 * dt * (ya[p] + an)
            ya[p] = an
            y[p] = y_new
            out_force[step + 1, p] = lam[p]
            if not (np.isfinite(lam[p]) and abs(lam[p]) < 1e6 and abs(y_new[head]) < 100.0):
                return step + 1
        for j in range(n_d):
            out_dropper[step + 1, j] = d_k[j] * max(0.0, d_e0[j] + u[d_m[j]] - u[d_c[j]])
        for k in range(len(sup_dofs)):
            out_uplift[step + 1, k] = u[sup_dofs[k]]
        if not np.isfinite(u[d_c[0]]):
            return step + 1
    return -1
