"""Pantograph-link unknowns of the in-step problem: bump-stop forces and damper corrections.

A link is stage i on stage i - 1 (the roof below the first); its travel is measured from
the static working position. An engaged stop adds sigma = -k_stop * (travel - clearance) (or
+k_stop * (-clearance - travel) on the lower stop); a damper whose coefficient for the present
direction c_dir differs from the symmetric c in the chain matrix adds delta = -(c_dir - c) *
link velocity. Both act as a force pair on the link; the link travel under a pair is the
condensed chain's compliance G, and the Newmark velocity at n+1 moves by
``pans.rate_per_travel`` per metre of displacement. Keys of the unknowns: p * n_s + i for a
stop, n_p * n_s + p * n_s + i for a damper (bundles: Pantographs, State, StepPredictor,
Corrections).
"""
from __future__ import annotations

from .lazy import njit

from .heads import head_force


@njit(cache=True)
def list_links(pans, state, links):
    """Fill ``links`` with the link unknowns of the present sets; returns their number."""
    n_p, n_s = state.stop.shape
    r = 0
    for p in range(n_p):
        for i in range(n_s):
            if state.stop[p, i] != 0:
                links[r] = p * n_s + i
                r += 1
    for p in range(n_p):
        for i in range(n_s):
            extra = pans.extra_damping_extension[i] if state.extending[p, i] else pans.extra_damping_compression[i]
            if extra != 0.0:
                links[r] = n_p * n_s + p * n_s + i
                r += 1
    return r


@njit(cache=True)
def link_rows(pred, pans, state, idx, m0, links, A, b):
    """Rows and columns of the link unknowns (after the m0 contact and dropper ones).

    Stop on link i:   sigma / k_stop + travel_i = clearance (+up / -down), travel_i = predictor
                      + sum_k G_ik f_k - lambda g_i, with f the link forces, G the link
                      compliance and g the link travel under a unit upward head force;
    damper on link i: delta / ((c_dir - c) a) + travel_i - predictor = -rate_i / a, with a the
                      Newmark d(velocity)/d(displacement);
    contact row:      the head rises by h_k per unit link force (-h_k in the penetration).
    """
    n_p, n_s = state.stop.shape
    G, g, h, rate = pans.stage_compliance, pans.stage_head, pans.head_stage, pans.rate_per_travel
    for r in range(A.shape[0] - m0):
        key = links[r]
        damper = key >= n_p * n_s
        p, i = (key % (n_p * n_s)) // n_s, key % n_s
        row = m0 + r
        for c in range(A.shape[0] - m0):
            other = links[c] % (n_p * n_s)
            if other // n_s == p:
                A[row, m0 + c] = G[i, other % n_s]
        for c in range(m0):
            if idx[c] >= 0 and pans.pair_pantograph[idx[c]] == p:  # a contact force on its head (pushes it down)
                A[row, c] = -g[i]
                A[c, row] = -h[i]
        if damper:
            extra = pans.extra_damping_extension[i] if state.extending[p, i] else pans.extra_damping_compression[i]
            A[row, row] += 1.0 / (extra * rate)
            b[row] = -pred.stage_rate[p, i] / rate
        else:
            A[row, row] += 1.0 / pans.stop_stiffness[i]
            target = pans.clearance_up[i] if state.stop[p, i] > 0 else -pans.clearance_down[i]
            b[row] = target - pred.stage_travel[p, i]


@njit(cache=True)
def update_links(pred, pans, state, corr):
    """Stops engaged and damper directions from the present solution; True if a set changed."""
    n_p, n_s = state.stop.shape
    G, g, rate = pans.stage_compliance, pans.stage_head, pans.rate_per_travel
    changed = False
    for p in range(n_p):
        for i in range(n_s):
            moved = -head_force(pans, corr.contact, p) * g[i]
            for k in range(n_s):
                f = corr.stop[p, k] + corr.damper[p, k]
                if f != 0.0:
                    moved += G[i, k] * f
            if pans.stop_stiffness[i] > 0.0:
                travel = pred.stage_travel[p, i] + moved
                now = 1 if travel > pans.clearance_up[i] else (-1 if travel < -pans.clearance_down[i] else 0)
                if now != state.stop[p, i]:
                    state.stop[p, i] = now
                    changed = True
            extending = pred.stage_rate[p, i] + rate * moved > 0.0
            if extending != state.extending[p, i]:
                state.extending[p, i] = extending
                if pans.extra_damping_extension[i] != pans.extra_damping_compression[i]:
                    changed = True
    return changed
