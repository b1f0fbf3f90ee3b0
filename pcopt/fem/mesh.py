"""Mesh of the wires and the DOF numbering.

Nodes sit at every support and dropper (and, on the messenger, at the stitch-wire clamps), and
every segment between them is divided into equal elements no longer than the requested size.
Contact-wire, messenger and stitch-wire nodes are numbered together in order of position, two
DOFs each (w, theta), which keeps the half-bandwidth of the global matrices small. A stitch
wire's two end nodes are the messenger nodes at its clamps (shared w and theta: clamped), its
inner nodes are its own; the droppers hanging from it have their upper end on it.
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
    dropper_messenger_node: np.ndarray  # messenger node at the dropper's position
    dropper_upper_dof: np.ndarray  # w DOF of the dropper's upper end (messenger or stitch wire)
    dropper_on_stitch: np.ndarray  # bool, hangs from a stitch wire
    dropper_span: np.ndarray  # 0-based span of each dropper
    dropper_span_index: np.ndarray  # index of the dropper within its span
    support_x: np.ndarray  # m
    support_contact_node: np.ndarray
    support_messenger_node: np.ndarray
    stitch_x: tuple[np.ndarray, ...]  # m, nodes of each stitch wire (ends = messenger clamps)
    stitch_dofs: tuple[np.ndarray, ...]  # w DOF of each of those nodes (ends: messenger DOFs)
    n_dof: int
    bandwidth: int  # half-bandwidth (number of sub-diagonals)
    extra_contact_wires: tuple[tuple[np.ndarray, np.ndarray], ...] = ()  # further sections' (x, w DOF), fem.line

    @property
    def contact_wires(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """(node positions in m, w DOF of each node) of every contact wire a head may touch."""
        return ((self.x_contact, self.dof_contact),) + self.extra_contact_wires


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


def _droppers(catenary: Catenary):
    """Support positions, dropper positions, spans and indices within the span."""
    if catenary.spans is None:  # the repeated span, exactly as it always was
        support_x = np.arange(catenary.n_spans + 1) * catenary.span_length
        local = np.asarray(catenary.dropper_positions, float)
        dropper_x = (support_x[:-1, None] + local[None, :]).ravel()
        return (support_x, dropper_x, np.repeat(np.arange(catenary.n_spans), len(local)),
                np.tile(np.arange(len(local)), catenary.n_spans))
    support_x = np.asarray(catenary.support_positions, float)
    spans = catenary.spans
    dropper_x = np.concatenate([support_x[i] + np.asarray(s.dropper_positions, float) for i, s in enumerate(spans)])
    span = np.concatenate([np.full(len(s.dropper_positions), i) for i, s in enumerate(spans)])
    index = np.concatenate([np.arange(len(s.dropper_positions)) for s in spans])
    return support_x, dropper_x, span, index


def _stitched(catenary: Catenary, support_x, dropper_span, dropper_span_index):
    """Per inner support: clamp positions (a, b) and the droppers hanging from the stitch wire."""
    sw = catenary.stitch_wire
    if sw is None:
        return []
    counts = np.bincount(dropper_span, minlength=len(support_x) - 1)
    out = []
    for k in range(1, len(support_x) - 1):
        if counts[k - 1] == 0 or counts[k] == 0:
            continue  # no stitch wire next to an anchoring span
        before = (dropper_span == k - 1) & (dropper_span_index >= counts[k - 1] - sw.droppers_per_side)
        after = (dropper_span == k) & (dropper_span_index < sw.droppers_per_side)
        out.append((support_x[k] - 0.5 * sw.length, support_x[k] + 0.5 * sw.length, np.flatnonzero(before | after)))
    return out


def build_mesh(catenary: Catenary, element_length: float, messenger_element_length: float) -> Mesh:
    """Mesh ``catenary`` with contact elements <= ``element_length`` and messenger (and stitch-wire)
    elements <= the other (m)."""
    support_x, dropper_x, dropper_span, dropper_span_index = _droppers(catenary)
    stitches = _stitched(catenary, support_x, dropper_span, dropper_span_index)
    breaks = np.unique(np.concatenate([support_x, dropper_x]))
    x_c = _nodes(breaks, element_length)
    clamps = np.array([x for a, b, _ in stitches for x in (a, b)])
    x_m = _nodes(np.unique(np.concatenate([breaks, clamps])), messenger_element_length) if stitches \
        else _nodes(breaks, messenger_element_length)
    x_s = [_nodes(np.unique(np.concatenate([[a, b], dropper_x[hung]])), messenger_element_length)
           for a, b, hung in stitches]
    inner = np.concatenate([x[1:-1] for x in x_s]) if x_s else np.zeros(0)
    # joint numbering by position (contact before messenger before stitch wire at equal x)
    keys = np.concatenate([x_c, x_m, inner])
    kind = np.concatenate([np.zeros(len(x_c)), np.ones(len(x_m)), np.full(len(inner), 2.0)])
    order = np.lexsort((kind, keys))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    dof_c = 2 * rank[: len(x_c)]
    dof_m = 2 * rank[len(x_c): len(x_c) + len(x_m)]
    dof_inner = 2 * rank[len(x_c) + len(x_m):]
    dn_c = _index_of(x_c, dropper_x)
    dn_m = _index_of(x_m, dropper_x)
    upper = dof_m[dn_m].copy()
    on_stitch = np.zeros(len(dropper_x), dtype=bool)
    stitch_dofs = []
    start = 0
    for (a, b, hung), x in zip(stitches, x_s):
        n_inner = len(x) - 2
        ends = dof_m[_index_of(x_m, np.array([a, b]))]
        dofs = np.concatenate([ends[:1], dof_inner[start: start + n_inner], ends[1:]])
        start += n_inner
        stitch_dofs.append(dofs)
        upper[hung] = dofs[_index_of(x, dropper_x[hung])]
        on_stitch[hung] = True
    chains = [dof_c, dof_m] + stitch_dofs
    bw = max(max(int(np.max(np.abs(np.diff(d)))) for d in chains), int(np.max(np.abs(dof_c[dn_c] - upper)))) + 1
    return Mesh(x_contact=x_c, x_messenger=x_m, dof_contact=dof_c, dof_messenger=dof_m,
                dropper_x=dropper_x, dropper_contact_node=dn_c, dropper_messenger_node=dn_m,
                dropper_upper_dof=upper, dropper_on_stitch=on_stitch, dropper_span=dropper_span,
                dropper_span_index=dropper_span_index, support_x=support_x,
                support_contact_node=_index_of(x_c, support_x), support_messenger_node=_index_of(x_m, support_x),
                stitch_x=tuple(x_s), stitch_dofs=tuple(stitch_dofs), n_dof=2 * len(keys), bandwidth=bw)
