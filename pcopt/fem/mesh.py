"""Mesh of the two wires and the DOF numbering.

Nodes sit at every support and dropper, and every segment between them is divided into
equal elements no longer than the requested size. Contact-wire and messenger nodes are
numbered together in order of position, two DOFs each (w, theta), which keeps the
half-bandwidth of the global matrices small.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Catenary


@dataclass(frozen=True, kw_only=True)
class Mesh:
    x_contact: np.ndarray  # m, contact-wire node positions
    x_messenger: np.ndarray  # m
    dof_contact: np.ndarray  # first DOF (w) of each contact node; theta is dof + 1
    dof_messenger: np.ndarray
    dropper_x: np.ndarray  # m, all droppers along the line
    dropper_contact_node: np.ndarray  # contact node index of each dropper
    dropper_messenger_node: np.ndarray
    dropper_span_index: np.ndarray  # index of the dropper within its span
    support_x: np.ndarray  # m
    support_contact_node: np.ndarray
    support_messenger_node: np.ndarray
    n_dof: int
    bandwidth: int  # half-bandwidth (number of sub-diagonals)


def _nodes(breaks: np.ndarray, h: float) -> np.ndarray:
    pieces = []
    for a, b in zip(breaks[:-1], breaks[1:]):
        n = max(1, int(np.ceil((b - a) / h - 1e-9)))
        pieces.append(np.linspace(a, b, n + 1)[:-1])
    pieces.append(breaks[-1:])
    return np.concatenate(pieces)


def _index_of(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(nodes, x - 1e-9)
    if not np.allclose(nodes[idx], x, atol=1e-9):  # pragma: no cover - construction guarantees it
        raise RuntimeError("mesh lost a dropper or support node")
    return idx


def build_mesh(catenary: Catenary, element_length: float, messenger_element_length: float) -> Mesh:
    """Mesh ``catenary`` with contact elements <= ``element_length`` and messenger elements <= the other (m)."""
    span = catenary.span_length
    support_x = np.arange(catenary.n_spans + 1) * span
    local = np.asarray(catenary.dropper_positions, float)
    dropper_x = (support_x[:-1, None] + local[None, :]).ravel()
    breaks = np.unique(np.concatenate([support_x, dropper_x]))
    x_c = _nodes(breaks, element_length)
    x_m = _nodes(breaks, messenger_element_length)
    # joint numbering by position (contact before messenger at equal x)
    keys = np.concatenate([x_c, x_m])
    kind = np.concatenate([np.zeros(len(x_c)), np.ones(len(x_m))])
    order = np.lexsort((kind, keys))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    dof_c = 2 * rank[: len(x_c)]
    dof_m = 2 * rank[len(x_c):]
    dn_c = _index_of(x_c, dropper_x)
    dn_m = _index_of(x_m, dropper_x)
    bw = max(int(np.max(np.abs(np.diff(dof_c)))), int(np.max(np.abs(np.diff(dof_m)))),
             int(np.max(np.abs(dof_c[dn_c] - dof_m[dn_m])))) + 1
    return Mesh(x_contact=x_c, x_messenger=x_m, dof_contact=dof_c, dof_messenger=dof_m,
                dropper_x=dropper_x, dropper_contact_node=dn_c, dropper_messenger_node=dn_m,
                dropper_span_index=np.tile(np.arange(len(local)), catenary.n_spans),
                support_x=support_x, support_contact_node=_index_of(x_c, support_x),
                support_messenger_node=_index_of(x_m, support_x), n_dof=2 * len(keys), bandwidth=bw)
