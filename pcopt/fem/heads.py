"""Contact pairs (pantograph head, contact wire): what the kernels need to know about them.

A pair is a contact unknown of the in-step problem. A pantograph may have several heads (a tree
of stages, pcopt.model.pantograph); a head assigned to a wire (``stage.wire``) has one pair, with
that wire, and an unassigned head one pair with every contact wire it is over (an overlap), its
pairs' forces adding on that head. Pairs are numbered pantograph-major, then head by head in
stage order, then wire by wire: with one head and one wire, pair c is pantograph c.
"""
from __future__ import annotations

import numpy as np
from .lazy import njit


def contact_pairs(heads: tuple[int, ...], wires: tuple[int | None, ...], n_pantographs: int,
                  n_wires: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pair_pantograph, pair_wire, pair_head) for ``n_pantographs`` copies of a pantograph whose
    heads are the stages ``heads``, each touching wire ``wires[k]`` (None: every one of the
    ``n_wires``). A one-head pantograph with no assignment pairs its head with every wire: with one
    wire, pair c is pantograph c."""
    rows = [(p, w, h) for p in range(n_pantographs) for h, wire in zip(heads, wires)
            for w in (range(n_wires) if wire is None else (wire,))]
    bad = [wire for wire in wires if wire is not None and wire >= n_wires]
    if bad:
        from ..errors import InputError

        raise InputError(field="pantograph.stages.wire", reason=f"wire {bad[0]} does not exist: the line has "
                         f"{n_wires} contact wire(s) (wire 1 is a catenary's parallel line)")
    pair_p, pair_w, pair_h = (np.array([r[k] for r in rows], dtype=np.int64) for k in range(3))
    return pair_p, pair_w, pair_h


@njit(cache=True)
def head_force(pans, lam, p):
    """N, the sum of the contact forces ``lam`` of pantograph p's pairs (on all its heads)."""
    f = 0.0
    for c in range(len(lam)):
        if pans.pair_pantograph[c] == p:
            f += lam[c]
    return f


@njit(cache=True)
def stage_contact_force(pans, lam, p, s):
    """N, the sum of the contact forces ``lam`` of pantograph p's pairs on its head stage s."""
    f = 0.0
    for c in range(len(lam)):
        if pans.pair_pantograph[c] == p and pans.pair_head[c] == s:
            f += lam[c]
    return f


@njit(cache=True)
def head_push(pans, lam, c):
    """m, how far the contact forces ``lam`` on pair c's pantograph push pair c's head down
    through the condensed chain (sum over its heads s of force_s * Kinv[head_c, s])."""
    p, hc = pans.pair_pantograph[c], pans.pair_head[c]
    out = 0.0
    for s in pans.heads:
        out += stage_contact_force(pans, lam, p, s) * pans.Kinv[hc, s]
    return out


def head_reference(pantograph, wires, q: np.ndarray, first_height: float, x_start: float,
                   k_contact: float) -> np.ndarray:
    """(n_h,) m, each head's reference height: the static height of its wire at the first support
    (``first_height`` for wire 0; ``wires`` the (x, w DOF) of every contact wire, ``q`` the static
    shape), pressed in by the head's equal share of the static uplift (an unassigned head shares it
    among the wires it rests on there)."""
    over = [w for w, (x, _) in enumerate(wires) if x[0] <= x_start <= x[-1]]
    share = pantograph.static_uplift / len(pantograph.head_indices)
    out = []
    for head in pantograph.heads:
        on = over if head.wire is None else [head.wire]
        x, dofs = wires[on[0]]
        height = first_height if on[0] == 0 else float(q[dofs[int(np.argmin(np.abs(x - x_start)))]])
        out.append(height + share / (k_contact * len(on)))
    return np.array(out)


def roll_rows(pantograph, alpha: np.ndarray, alpha_rate: np.ndarray) -> np.ndarray:
    """(n_p, n_rows, n_s, 2) kernel rows of the rolled links from the base roll ``alpha`` (rad) and
    its rate (rad/s), each (n_p, n_rows): link i (on stage j) is at rest when y_i - y_j equals
    d_i = alpha * lateral_offset_i, so it pushes k_i d_i + c_i dd_i/dt up on stage i and as much down
    on j; column 1 holds d_i (taken out of the reported travel). The first link's roll is in the
    base motion (z + alpha * its lateral position)."""
    n_s = len(pantograph.stages)
    out = np.zeros(alpha.shape + (n_s, 2))
    for i, (stage, j) in enumerate(zip(pantograph.stages, pantograph.parents)):
        if j < 0 or stage.lateral_offset == 0.0:
            continue
        d, dd = alpha * stage.lateral_offset, alpha_rate * stage.lateral_offset
        f = stage.stiffness * d + stage.damping * dd
        out[..., i, 0] += f
        out[..., j, 0] -= f
        out[..., i, 1] = d
    return out
