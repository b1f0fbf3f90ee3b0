"""Public simulator API: model description in, results out. Pure function of frozen inputs.

(Interface fixed; implementation in progress in pcopt.fem.)
"""
from __future__ import annotations

from .model import Catenary, Pantograph, Scenario
from .results import SimulationResult, StaticShape


def simulate(catenary: Catenary, pantograph: Pantograph, scenario: Scenario) -> SimulationResult:
    """Simulate ``scenario.n_pantographs`` copies of ``pantograph`` running along ``catenary``.

    Raises :class:`pcopt.errors.InputError` for inputs the model cannot accept (e.g. a speed
    at or above the wave speed) and :class:`pcopt.errors.SimulationError` when the
    integration diverges (naming time and position).
    """
    raise NotImplementedError("simulator under construction")


def static_shape(catenary: Catenary, scenario: Scenario | None = None) -> StaticShape:
    """Non-linear static equilibrium of ``catenary`` (no pantograph)."""
    raise NotImplementedError("simulator under construction")
