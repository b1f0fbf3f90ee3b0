"""Problem plug-ins: variables, objectives, constraints and the frozen :class:`Evaluation`.

A problem turns a design vector into objectives and constraints (g <= 0 is feasible). It
never caches, parallelises or stores: the :mod:`pcopt.evaluator` does that. Subclasses fill
``_evaluate``; the public :meth:`Problem.evaluate` times it and wraps the outcome.
"""
from __future__ import annotations

import enum
import importlib
import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from .errors import InputError, PcoptError, require


@dataclass(frozen=True, kw_only=True)
class Variable:
    """A design variable with bounds, unit and resolution (the step below which designs are equal)."""

    name: str
    lower: float
    upper: float
    unit: str = ""
    resolution: float = 1e-9

    def __post_init__(self) -> None:
        require(math.isfinite(self.lower) and math.isfinite(self.upper), field=self.name, reason="bounds must be finite")
        require(self.lower < self.upper, field=self.name,
                reason=f"lower bound {self.lower} must be below upper bound {self.upper}")
        require(math.isfinite(self.resolution) and self.resolution > 0, field=f"{self.name}.resolution",
                reason=f"must be > 0 (got {self.resolution})")

    def snap(self, value: float) -> float:
        """``value`` clipped to the bounds and rounded to the resolution grid anchored at ``lower``."""
        clipped = min(max(float(value), self.lower), self.upper)
        steps = round((clipped - self.lower) / self.resolution)
        digits = max(0, -math.floor(math.log10(self.resolution))) + 3  # drop float noise, keep the grid
        return float(min(round(self.lower + steps * self.resolution, digits), self.upper))


@dataclass(frozen=True, kw_only=True)
class Objective:
    """A minimised objective."""

    name: str
    unit: str = ""


@dataclass(frozen=True, kw_only=True)
class Constraint:
    """An inequality constraint g(x) <= 0."""

    name: str
    unit: str = ""
    description: str = ""


class Status(str, enum.Enum):
    """Outcome of one evaluation. Failures are data, not crashes."""

    OK = "ok"
    FAILED = "failed"


@dataclass(frozen=True, kw_only=True)
class Evaluation:
    """One evaluated design. ``key`` is set by the evaluator (empty when evaluated directly)."""

    x: tuple[float, ...]
    objectives: tuple[float, ...]  # inf when failed
    constraints: tuple[float, ...]  # inf when failed
    metrics: Mapping[str, float] = field(default_factory=dict)
    status: Status = Status.OK
    error: str | None = None
    wall_s: float = 0.0
    key: str = ""

    @property
    def feasible(self) -> bool:
        return self.status is Status.OK and all(g <= 0.0 for g in self.constraints)


@dataclass(frozen=True, kw_only=True)
class Outcome:
    """What ``Problem._evaluate`` returns: objective and constraint values and free-form metrics."""

    objectives: Sequence[float]
    constraints: Sequence[float] = ()
    metrics: Mapping[str, float] = field(default_factory=dict)


class Problem(ABC):
    """Base of all problems. Subclasses set ``name`` and ``simulator_version``, build their
    ``variables``, ``objectives`` and ``constraints`` in ``__init__`` from validated settings,
    and implement ``_evaluate``."""

    name: ClassVar[str]
    simulator_version: ClassVar[str] = "none"

    variables: tuple[Variable, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...] = ()

    def __init__(self, *, settings: Mapping[str, Any] | None = None):
        self.settings: dict[str, Any] = dict(settings or {})

    # -- public API -------------------------------------------------------------------
    @property
    def n_var(self) -> int:
        return len(self.variables)

    @property
    def lower(self) -> np.ndarray:
        return np.array([v.lower for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        return np.array([v.upper for v in self.variables])

    def snap(self, x: Sequence[float]) -> tuple[float, ...]:
        """``x`` clipped to the bounds and snapped to each variable's resolution."""
        require(len(x) == self.n_var, field="x", reason=f"{len(x)} values for {self.n_var} variables")
        return tuple(v.snap(xi) for v, xi in zip(self.variables, x))

    def reference_design(self) -> tuple[float, ...] | None:
        """A design to compare against (the benchmark), or None."""
        return None

    def evaluate(self, x: Sequence[float]) -> Evaluation:
        """Evaluate ``x``; a :class:`PcoptError` (unphysical input, diverged run) becomes a FAILED evaluation."""
        x = tuple(float(v) for v in x)
        start = time.perf_counter()
        try:
            outcome = self._evaluate(np.asarray(x))
        except PcoptError as exc:
            return self.failed(x, str(exc), wall_s=time.perf_counter() - start)
        objectives = tuple(float(v) for v in outcome.objectives)
        constraints = tuple(float(v) for v in outcome.constraints)
        wall_s = time.perf_counter() - start
        if not all(math.isfinite(v) for v in objectives + constraints):
            return self.failed(x, f"non-finite objective or constraint: {objectives} {constraints}", wall_s=wall_s)
        return Evaluation(x=x, objectives=objectives, constraints=constraints,
                          metrics={k: float(v) for k, v in outcome.metrics.items()}, wall_s=wall_s)

    def failed(self, x: Sequence[float], reason: str, *, wall_s: float = 0.0) -> Evaluation:
        """A FAILED evaluation of ``x``: objectives and constraints are +inf (infeasible)."""
        return Evaluation(x=tuple(float(v) for v in x), objectives=(math.inf,) * len(self.objectives),
                          constraints=(math.inf,) * len(self.constraints),
                          status=Status.FAILED, error=reason, wall_s=wall_s)

    # -- hook -------------------------------------------------------------------------
    @abstractmethod
    def _evaluate(self, x: np.ndarray) -> Outcome:
        """Objectives, constraints and metrics of the design ``x`` (in the variables' units)."""


# -- registry ---------------------------------------------------------------------------
BUILTIN_PROBLEMS = {
    "catenary_pantograph22": "pcopt.problems.catenary_pantograph22:CatenaryPantograph22",
    "model": "pcopt.problems.model_problem:ModelProblem",
    "zdt1": "pcopt.problems.analytic:ZDT1",
    "bnh": "pcopt.problems.analytic:BNH",
    "rastrigin": "pcopt.problems.analytic:Rastrigin",
}


def _load(target: str):
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def problem_class(name: str) -> type[Problem]:
    """The problem class registered as ``name`` (built-in or entry point group ``pcopt.problems``)."""
    if name in BUILTIN_PROBLEMS:
        return _load(BUILTIN_PROBLEMS[name])
    from importlib.metadata import entry_points

    for ep in entry_points(group="pcopt.problems"):
        if ep.name == name:
            return ep.load()
    known = sorted(set(BUILTIN_PROBLEMS) | {ep.name for ep in entry_points(group="pcopt.problems")})
    raise InputError(field="problem.name", reason=f"unknown problem {name!r}; choose from {known}")


def make_problem(name: str, settings: Mapping[str, Any] | None = None) -> Problem:
    """An instance of the problem ``name`` built from ``settings`` (validated by the class)."""
    return problem_class(name)(settings=settings)
