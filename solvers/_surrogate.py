"""Surrogate models of the BO driver: predict (mean, std) of a scalar at unit-cube points and
"believe" a design (Kriging believer: condition on the model's own mean there).

- :class:`GPModel`: one GP of one quantity (an objective, a scalarised cost, a constraint).
- :class:`ChebyshevModel`: the ParEGO augmented Chebyshev value of several objective GPs.
  Its mean and standard deviation are moments over fixed normal samples of the objectives
  (common random numbers from the round's seeded generator), so it is smooth and
  deterministic in u; EI then uses them as a Gaussian.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _gp


@dataclass(frozen=True, kw_only=True)
class GPModel:
    gp: _gp.FittedGP
    u: np.ndarray
    y: np.ndarray

    @classmethod
    def fit(cls, u: np.ndarray, y: np.ndarray, *, max_iter: int = 200, theta=None) -> "GPModel":
        """Hyperparameters fitted, or fixed at ``theta``."""
        return cls(gp=_gp.fit(u, y, max_iter=max_iter, theta=theta), u=u, y=y)

    @property
    def theta(self) -> list[float]:
        return self.gp.theta

    def predict(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.gp.predict(u)

    def believe(self, u: np.ndarray) -> tuple["GPModel", float]:
        value = float(self.predict(u[None])[0][0])
        u_new, y_new = np.vstack([self.u, u]), np.append(self.y, value)
        return GPModel(gp=_gp.condition(self.gp, u_new, y_new), u=u_new, y=y_new), value


@dataclass(frozen=True, kw_only=True)
class ChebyshevModel:
    models: tuple[GPModel, ...]
    weights: np.ndarray
    rho: float
    ideal: np.ndarray
    scale: np.ndarray
    samples: np.ndarray  # (n_samples, n_objectives) standard normals

    def scalarise(self, F: np.ndarray) -> np.ndarray:
        """Augmented Chebyshev value of objective vectors (last axis)."""
        normed = (F - self.ideal) / self.scale
        return np.max(self.weights * normed, axis=-1) + self.rho * normed @ self.weights

    def predict(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        moments = [m.predict(u) for m in self.models]
        mean = np.stack([m for m, _ in moments], axis=1)  # (n, m)
        std = np.stack([s for _, s in moments], axis=1)
        values = self.scalarise(mean[:, None, :] + std[:, None, :] * self.samples[None, :, :])  # (n, n_samples)
        return values.mean(axis=1), np.maximum(values.std(axis=1), 1e-12)

    def believe(self, u: np.ndarray) -> tuple["ChebyshevModel", float]:
        believed = [m.believe(u) for m in self.models]
        f = np.array([v for _, v in believed])
        return (ChebyshevModel(models=tuple(m for m, _ in believed), weights=self.weights, rho=self.rho,
                               ideal=self.ideal, scale=self.scale, samples=self.samples), float(self.scalarise(f)))
