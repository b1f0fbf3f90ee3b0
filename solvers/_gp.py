"""Gaussian-process surrogates for the BO driver (scikit-learn's GaussianProcessRegressor).

Inputs are in the unit cube; outputs are standardised here (mean 0, standard deviation 1)
before the regressor sees them. Kernel: constant x Matérn-5/2 with one length scale per
input (ARD) + white noise. The hyperparameters maximise the log marginal likelihood by
L-BFGS-B from the same default start (a start carried over from an earlier fit can stay
trapped, e.g. in an input wrongly judged irrelevant), so a fit is a function of the data
alone; between refits the BO driver keeps them fixed (``theta``) and only conditions on the
new data. :meth:`FittedGP.predict` evaluates the fitted posterior
directly from the regressor's factors (the same formulas as ``predict(return_std=True)``,
without its per-call input checks, which dominate the cost of the acquisition search).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence
import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Kernel, Matern, WhiteKernel

LENGTH_SCALE_BOUNDS = (1e-2, 1e2)  # unit-cube lengths
NOISE_BOUNDS = (1e-8, 1e-1)  # variance, in standardised output units
AMPLITUDE_BOUNDS = (1e-3, 1e3)
JITTER = 1e-8  # added to the kernel diagonal


def kernel(n_var: int) -> Kernel:
    """The surrogate's kernel, at the hyperparameters' starting values."""
    return (ConstantKernel(1.0, AMPLITUDE_BOUNDS) * Matern(np.full(n_var, 0.3), LENGTH_SCALE_BOUNDS, nu=2.5)
            + WhiteKernel(1e-4, NOISE_BOUNDS))


def _lbfgs(max_iter: int):
    def optimise(objective, theta0, bounds):
        result = minimize(objective, theta0, jac=True, method="L-BFGS-B", bounds=bounds,
                          options={"maxiter": max_iter})
        return result.x, result.fun

    return optimise


@dataclass(frozen=True, kw_only=True)
class FittedGP:
    """A fitted regressor and the standardisation of its outputs."""

    gp: GaussianProcessRegressor
    y_mean: float
    y_std: float

    @property
    def theta(self) -> list[float]:
        """The fitted log hyperparameters."""
        return self.gp.kernel_.theta.tolist()

    def predict(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation (output units) at ``u`` (m, n_var)."""
        k = self.gp.kernel_
        amplitude, length, noise = k.k1.k1.constant_value, k.k1.k2.length_scale, k.k2.noise_level
        r = math.sqrt(5.0) * cdist(np.atleast_2d(u) / length, self.gp.X_train_ / length)
        k_trans = amplitude * (1.0 + r + r * r / 3.0) * np.exp(-r)
        mean = k_trans @ self.gp.alpha_
        v = solve_triangular(self.gp.L_, k_trans.T, lower=True, check_finite=False)
        var = np.maximum(amplitude + noise - np.einsum("ij,ij->j", v, v), 1e-24)
        return self.y_mean + self.y_std * mean, self.y_std * np.sqrt(var)


def _standardise(y: np.ndarray) -> tuple[np.ndarray, float, float]:
    mean, std = float(np.mean(y)), float(np.std(y))
    std = std if std > 0 else 1.0
    return (y - mean) / std, mean, std


def fit(u: np.ndarray, y: np.ndarray, *, max_iter: int = 200, theta: Sequence[float] | None = None) -> FittedGP:
    """A GP of ``y`` at unit-cube inputs ``u``: hyperparameters fitted, or fixed at ``theta``
    (log hyperparameters of an earlier fit; the outputs are standardised afresh either way)."""
    z, mean, std = _standardise(np.asarray(y, dtype=float))
    if theta is None:
        gp = GaussianProcessRegressor(kernel(u.shape[1]), alpha=JITTER, normalize_y=False,
                                      optimizer=_lbfgs(max_iter), n_restarts_optimizer=0)
    else:
        gp = GaussianProcessRegressor(kernel(u.shape[1]).clone_with_theta(np.asarray(theta, dtype=float)),
                                      alpha=JITTER, normalize_y=False, optimizer=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(u, z)
    return FittedGP(gp=gp, y_mean=mean, y_std=std)


def condition(fitted: FittedGP, u: np.ndarray, y: np.ndarray) -> FittedGP:
    """The same hyperparameters and standardisation, conditioned on the data ``(u, y)``."""
    gp = GaussianProcessRegressor(fitted.gp.kernel_, alpha=JITTER, normalize_y=False, optimizer=None)
    gp.fit(u, (np.asarray(y, dtype=float) - fitted.y_mean) / fitted.y_std)
    return FittedGP(gp=gp, y_mean=fitted.y_mean, y_std=fitted.y_std)
