"""ParEGO scalarisation for the BO driver: augmented Chebyshev functions of the objectives.

Objectives are normalised, (f - ideal) / scale, and combined as
s(f) = max_i(w_i f_i) + rho sum_i w_i f_i, whose optimum lies where the ray from the ideal
point along (1/w_1, ..., 1/w_m) meets the front. Plain ParEGO draws w uniformly from the
simplex (``rule = "uniform"``). Uniform weights leave holes where the normalised front is
steep or flat, so the default rule ``"gaps"`` aims most rounds' ray at the midpoint of the
widest hole of the current front, extended by the ends the objective GPs predict; a share
``EXPLORE`` of the rounds keeps a uniform weight. All draws come from the round's seeded
generator.
"""
from __future__ import annotations

import numpy as np

from pcopt.pareto import non_dominated  # pcopt's one Pareto rule (equal points all kept)


IDEAL_MARGIN = 0.05  # ideal point below the best value, as a fraction of the front's range
EXPLORE = 0.1  # share of rounds with a plain uniform ParEGO weight


def normalisation(F: np.ndarray, feasible: np.ndarray, ends: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Ideal point and scale of (F - ideal) / scale. The scale spans the non-dominated
    feasible front (extended by the predicted ``ends``), so the front fills [0, 1] in every
    objective however bad the dominated designs are; the ideal lies a margin below the best
    value observed or predicted, so designs beyond the current extremes of the front still
    improve the Chebyshev value."""
    points = F[feasible] if ends is None else np.vstack([F[feasible], ends])
    front = points[non_dominated(points)] if len(points) else F
    best, worst = np.minimum(F.min(axis=0), front.min(axis=0)), front.max(axis=0)
    scale = np.where(worst > best, worst - best, np.where(F.max(axis=0) > best, F.max(axis=0) - best, 1.0))
    return best - IDEAL_MARGIN * scale, scale


def chebyshev(normed: np.ndarray, w: np.ndarray, rho: float) -> np.ndarray:
    return np.max(w * normed, axis=-1) + rho * normed @ w


def gaps(front: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (i, j) of the Gabriel graph of the front points (no other point inside the sphere
    whose diameter is the edge) and their lengths: the holes between neighbouring designs."""
    n = len(front)
    d2 = np.sum((front[:, None, :] - front[None, :, :]) ** 2, axis=2)
    i, j = np.triu_indices(n, 1)
    # k blocks edge (i, j) when it lies strictly inside the diametral sphere: d_ik^2 + d_jk^2 < d_ij^2
    inside = d2[i][:, :] + d2[j][:, :] < d2[i, j][:, None] - 1e-15
    inside[np.arange(len(i)), i] = inside[np.arange(len(i)), j] = False
    keep = ~inside.any(axis=1)
    return np.stack([i[keep], j[keep]], axis=1), np.sqrt(d2[i[keep], j[keep]])


def weights(normed: np.ndarray, feasible: np.ndarray, rng: np.random.Generator, rule: str,
            corners: np.ndarray | None = None) -> np.ndarray:
    """A weight vector on the simplex. ``rule`` "uniform": plain ParEGO. "gaps": with
    probability 1 - EXPLORE, aim the ray at the midpoint of the widest hole of the
    non-dominated feasible front: the edge of its Gabriel graph spanning the largest box in
    its two widest objectives (the hypervolume a hole can lose grows with it). The front is
    extended by ``corners`` (the objective vectors the GPs predict where each objective is
    predicted best), so holes between the current extremes and the predicted ends of the
    front are filled too.
    """
    uniform = rng.dirichlet(np.ones(normed.shape[1]))
    draw = rng.uniform()
    if rule == "uniform" or not feasible.any() or draw < EXPLORE:
        return uniform
    front = normed[feasible] if corners is None else np.vstack([normed[feasible], corners])
    front = np.unique(front[non_dominated(front)], axis=0)
    if len(front) < 2:
        return uniform
    edges, _ = gaps(front)
    spans = np.sort(np.abs(front[edges[:, 0]] - front[edges[:, 1]]), axis=1)
    size = spans[:, -1] * spans[:, -2]
    if not np.any(size > 0):
        return uniform
    chosen = edges[int(np.argmax(size))]
    target = np.maximum(front[chosen].mean(axis=0), 1e-9)  # > 0: the ideal lies below every design
    return (1.0 / target) / np.sum(1.0 / target)
