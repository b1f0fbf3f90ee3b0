"""Contact pairs (pantograph head, contact wire): what the kernels need to know about them.

A pair is a contact unknown of the in-step problem; a head may have several (an overlap: every
contact wire it is over), their forces adding on the head. Today every pantograph has one head
touching every contact wire it is over; a head assigned to one wire is a pair list with only
that wire (bundles.Pantographs.pair_pantograph / pair_wire).
"""
from __future__ import annotations

import numpy as np
from numba import njit


def every_wire_pairs(n_pantographs: int, n_wires: int) -> tuple[np.ndarray, np.ndarray]:
    """(pair_pantograph, pair_wire) with every pantograph paired with every contact wire,
    pantograph-major (with one wire, pair c is pantograph c)."""
    pair_p = np.repeat(np.arange(n_pantographs, dtype=np.int64), n_wires)
    pair_w = np.tile(np.arange(n_wires, dtype=np.int64), n_pantographs)
    return pair_p, pair_w


@njit(cache=True)
def head_force(pans, lam, p):
    """N, the sum of the contact forces ``lam`` of pantograph p's pairs (the force on its head)."""
    f = 0.0
    for c in range(len(lam)):
        if pans.pair_pantograph[c] == p:
            f += lam[c]
    return f
