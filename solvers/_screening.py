"""Pre-screening of the surrogate-assisted NSGA-II: GP surrogates of the told data and the
choice of the most promising candidates (pure functions of their inputs, so driver states
stay plain values).

- :class:`Surrogates`: one GP (:mod:`._gp`) per objective and one of the aggregated constraint
  ``c(x) = max_j g_j(x) / s_j`` over the constraints ever violated (``s_j``: the spread of
  ``g_j`` in the data), so ``c <= 0`` is feasibility; no constraint GP when none was violated.
- :func:`choose`: optimistic predictions (mean − kappa · std) of the candidates, merged with
  the population's true values, ranked as NSGA-II's survival ranks (feasible first by
  non-dominated front then crowding distance, infeasible by violation); picked greedily, one
  at a time, so a chosen candidate crowds its neighbours out of the next picks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from scipy.special import log_ndtr

from . import _gp


def constraint_scales(G: np.ndarray) -> np.ndarray:
    """Per constraint: its spread in the data (std, else the largest |g|, else 1); 0 marks a
    constraint never violated (left out of the aggregate)."""
    scales = np.zeros(G.shape[1])
    for j in range(G.shape[1]):
        if np.any(G[:, j] > 0.0):
            spread = float(np.std(G[:, j])) or float(np.max(np.abs(G[:, j])))
            scales[j] = spread if spread > 0 else 1.0
    return scales


def aggregate(G: np.ndarray, scales: np.ndarray) -> np.ndarray | None:
    """``max_j g_j / s_j`` over the constraints with a scale (None when there is none)."""
    used = scales > 0
    return np.max(G[:, used] / scales[used], axis=1) if used.any() else None


@dataclass(frozen=True, kw_only=True)
class Surrogates:
    """Objective GPs and the aggregated-constraint GP, all on unit-cube inputs."""

    objectives: tuple[_gp.FittedGP, ...]
    constraint: _gp.FittedGP | None
    scales: np.ndarray
    n_data: int  # designs the GPs are conditioned on
    separate: tuple[_gp.FittedGP, ...] = ()  # with ``separate``: one GP per constraint ever violated

    @classmethod
    def fit(cls, u: np.ndarray, F: np.ndarray, G: np.ndarray, *, thetas: list | None,
            fit_points: int, max_iter: int, separate: bool = False) -> "Surrogates":
        """GPs of the successful data ``(u, F, G)``. ``thetas``: the log hyperparameters to keep
        (conditioning only), or None to fit them on the ``fit_points`` latest designs.
        ``separate``: one GP per constraint ever violated instead of the aggregate."""
        scales = constraint_scales(G)
        if separate:
            cons, c = [G[:, j] for j in np.flatnonzero(scales > 0)], None
        else:
            c = aggregate(G, scales)
            cons = [] if c is None else [c]
        targets = [F[:, i] for i in range(F.shape[1])] + cons
        if thetas is not None and len(thetas) != len(targets):  # a constraint became violated: fit afresh
            thetas = None
        if thetas is None:
            tail = slice(max(0, len(u) - fit_points), None)
            thetas = [_gp.fit(u[tail], y[tail], max_iter=max_iter).theta for y in targets]
        models = [_gp.fit(u, y, theta=theta) for y, theta in zip(targets, thetas)]
        n_obj = F.shape[1]
        return cls(objectives=tuple(models[:n_obj]), constraint=models[n_obj] if c is not None else None,
                   scales=scales, n_data=len(u), separate=tuple(models[n_obj:]) if separate else ())

    @property
    def thetas(self) -> list[list[float]]:
        return ([m.theta for m in self.objectives] + ([] if self.constraint is None else [self.constraint.theta])
                + [m.theta for m in self.separate])

    def optimistic(self, u: np.ndarray, kappa: float) -> tuple[np.ndarray, np.ndarray]:
        """Lower confidence bounds at ``u``: objectives (n, m) and violation max(c, 0) (n,)."""
        F = np.column_stack([mean - kappa * std for mean, std in (m.predict(u) for m in self.objectives)])
        if self.constraint is None:
            return F, np.zeros(len(u))
        mean, std = self.constraint.predict(u)
        return F, np.maximum(mean - kappa * std, 0.0)

    def predict(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Objective means and stds (n, m) at ``u`` and the log probability of feasibility (n,):
        that the aggregated constraint, or every separately modelled one, is <= 0 (0 without
        constraint GPs)."""
        moments = [m.predict(u) for m in self.objectives]
        mean, std = np.column_stack([a for a, _ in moments]), np.column_stack([b for _, b in moments])
        log_pof = np.zeros(len(u))
        for gp in ([] if self.constraint is None else [self.constraint]) + list(self.separate):
            c_mean, c_std = gp.predict(u)
            log_pof += log_ndtr(-c_mean / np.maximum(c_std, 1e-12))
        return mean, std, log_pof

    def violation(self, G: np.ndarray) -> np.ndarray:
        """The true aggregated violation of constraint rows (in the surrogate's scaled units)."""
        c = aggregate(G, self.scales)
        return np.zeros(len(G)) if c is None else np.maximum(c, 0.0)


def survival_order(F: np.ndarray, violation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """NSGA-II's constrained ranking of rows: (rank, crowding). Feasible rows get their
    non-dominated front (0, 1, ...) and crowding distance; infeasible ones come after,
    by violation (crowding 0)."""
    rank = np.empty(len(F))
    crowding = np.zeros(len(F))
    feasible = np.flatnonzero(violation <= 0.0)
    if len(feasible):
        fronts = NonDominatedSorting().do(F[feasible])
        for r, front in enumerate(fronts):
            rank[feasible[front]] = r
            crowding[feasible[front]] = calc_crowding_distance(F[feasible[front]])
        base = len(fronts)
    else:
        base = 0
    infeasible = np.flatnonzero(violation > 0.0)
    order = infeasible[np.argsort(violation[infeasible], kind="stable")]
    rank[order] = base + np.arange(len(order))
    return rank, crowding


def choose(F_pop: np.ndarray, v_pop: np.ndarray, F_cand: np.ndarray, v_cand: np.ndarray, n: int) -> list[int]:
    """Indices of the ``n`` most promising candidates, picked one at a time: each pick is the
    remaining candidate that ranks best (lowest rank, then largest crowding) among the
    population, the candidates already picked and the remaining ones."""
    chosen: list[int] = []
    remaining = list(range(len(F_cand)))
    while remaining and len(chosen) < n:
        order = chosen + remaining
        rank, crowding = survival_order(np.vstack([F_pop, F_cand[order]]), np.concatenate([v_pop, v_cand[order]]))
        tail = slice(len(F_pop) + len(chosen), None)
        best = int(np.lexsort((-crowding[tail], rank[tail]))[0])
        chosen.append(remaining.pop(best))
    return chosen
