"""Improvement screening of the surrogate-assisted NSGA-II: which candidates the GPs predict to
add most to the feasible front (pure functions of their inputs).

Objectives are normalised as (f - ideal) / scale: ideal the minimum of the feasible
non-dominated front of the data, scale the range of the front itself or of all feasible data
(the default: a front that happens to be narrow in one objective does not make tiny gains in it
count as much as real ones in another); the hypervolume reference lies ``REFERENCE - 1`` scales
beyond the front's worst values, so its ends can still be extended.

- :func:`hypervolume_improvement`: the hypervolume a point adds to a front, exact for one and
  two objectives (the staircase of the front clipped to the point's box), estimated from fixed
  uniform samples of the box for three or more.
- :func:`choose`: candidates picked one at a time by improvement of their optimistic
  prediction times their probability of feasibility; each pick's predicted mean joins the
  front, so the next picks must improve on it (spread along the front). Candidates without
  improvement come after, by how far they are from the front (additive epsilon), those
  predicted feasible first. With no feasible design yet: by the probability of feasibility.
"""
from __future__ import annotations

import numpy as np

from pcopt.pareto import non_dominated

REFERENCE = 1.1  # reference at the front's worst + 0.1 scales (*assumption*, the usual 10 % margin)
MC_SAMPLES = 4096  # uniform samples of the box for three or more objectives


def normalisation(front: np.ndarray, spread_of: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ideal point, scale and reference of (f - ideal) / scale: the front's minimum, the range
    of ``spread_of`` (the front itself or all feasible data; 1 where flat) and the front's
    worst values plus ``REFERENCE - 1`` scales."""
    ideal = front.min(axis=0)
    spread = spread_of.max(axis=0) - spread_of.min(axis=0)
    scale = np.where(spread > 0, spread, np.maximum(np.abs(ideal), 1.0))
    return ideal, scale, (front.max(axis=0) - ideal) / scale + (REFERENCE - 1.0)


def _hv2(front: np.ndarray, points: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per point y: the volume of the box [y, ref] not dominated by ``front`` (two objectives)."""
    front = front[np.argsort(front[:, 0], kind="stable")]
    # the front's staircase clipped to each point's box: f1 ascending, f2 non-increasing after the clip
    q1 = np.minimum(np.maximum(front[None, :, 0], points[:, None, 0]), ref[0])
    q2 = np.minimum(np.maximum(np.minimum.accumulate(front[:, 1])[None, :], points[:, None, 1]), ref[1])
    widths = np.diff(np.concatenate([q1, np.full((len(points), 1), ref[0])], axis=1), axis=1)
    covered = np.sum(widths * (ref[1] - q2), axis=1)
    box = np.prod(np.maximum(ref - points, 0.0), axis=1)
    return np.maximum(box - covered, 0.0)


def hypervolume_improvement(front: np.ndarray, points: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The hypervolume each point (row) adds to ``front`` (rows, minimised) up to ``ref``."""
    m = front.shape[1]
    if m == 1:
        return np.maximum(np.minimum(front[:, 0].min(), ref[0]) - points[:, 0], 0.0)
    if m == 2:
        return _hv2(front, points, ref)
    low = np.minimum(front.min(axis=0), points.min(axis=0))
    samples = low + np.random.default_rng(0).uniform(size=(MC_SAMPLES, m)) * (ref - low)
    free = ~np.any(np.all(front[:, None, :] <= samples[None, :, :], axis=2), axis=0)  # not dominated by the front
    gained = np.all(points[:, None, :] <= samples[None, free, :], axis=2)
    return gained.sum(axis=1) * (np.prod(ref - low) / MC_SAMPLES)


def epsilon_distance(front: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per point: the smallest shift, equal in every objective, that makes it non-dominated
    by ``front`` (0 for a point the front does not dominate)."""
    return np.maximum(np.min(np.max(points[:, None, :] - front[None, :, :], axis=2), axis=1), 0.0)


def score(F_feasible: np.ndarray, lcb: np.ndarray, log_pof: np.ndarray, scale: str = "front") -> np.ndarray:
    """Each candidate's own promise, as :func:`choose` ranks its first pick: the improvement of
    its optimistic prediction over the feasible front times its probability of feasibility;
    candidates without improvement get minus their epsilon distance to the front (scaled units),
    minus a further 1,000 when predicted infeasible, so they rank after every improving one.
    With no feasible design yet: the log probability of feasibility."""
    if len(F_feasible) == 0:
        return np.asarray(log_pof, dtype=float)
    front = F_feasible[non_dominated(F_feasible)]
    ideal, spread, ref = normalisation(front, front if scale == "front" else F_feasible)
    front, lcb = (front - ideal) / spread, (lcb - ideal) / spread
    gain = np.exp(log_pof) * hypervolume_improvement(front, lcb, ref)
    return np.where(gain > 0, gain, -(epsilon_distance(front, lcb) + 1000.0 * (np.exp(log_pof) < 0.5)))


def choose(F_feasible: np.ndarray, lcb: np.ndarray, mean: np.ndarray, log_pof: np.ndarray, n: int,
           scale: str = "front") -> list[int]:
    """Indices of ``n`` candidates. ``F_feasible``: objectives of the feasible designs told
    (may be empty); ``lcb``, ``mean``: predicted optimistic bounds and means (rows);
    ``log_pof``: log probability of feasibility (0 without constraints). ``scale``: objectives scaled by the range of the "front" or
    of all feasible "data"."""
    if len(F_feasible) == 0:
        return [int(i) for i in np.argsort(-log_pof, kind="stable")[:n]]
    front = F_feasible[non_dominated(F_feasible)]
    ideal, spread, ref = normalisation(front, front if scale == "front" else F_feasible)
    front, lcb, mean = ((a - ideal) / spread for a in (front, lcb, mean))
    pof = np.exp(log_pof)
    chosen: list[int] = []
    remaining = np.arange(len(lcb))
    while len(remaining) and len(chosen) < n:
        score = pof[remaining] * hypervolume_improvement(front, lcb[remaining], ref)
        if score.max() > 0:
            best = int(np.argmax(score))
        else:
            best = int(np.lexsort((epsilon_distance(front, lcb[remaining]), pof[remaining] < 0.5))[0])
        pick = int(remaining[best])
        chosen.append(pick)
        remaining = np.delete(remaining, best)
        if pof[pick] >= 0.5:  # believed feasible: the next picks must improve on its prediction
            front = np.vstack([front, mean[pick]])
    return chosen
