"""The measure catalogue: named numbers read off a :class:`SimulationResult`, for problems posed
as data (objectives and constraints written in a study file).

A measure is evaluated for one pantograph in one analysis window of one simulation, read off
its :class:`RunSummary` (the few numbers of a :class:`SimulationResult` the catalogue needs, small
enough to return from a worker):

==================  =====  =====================================================================
name                unit   what
==================  =====  =====================================================================
``mean``            N      F_m, mean of the filtered contact force
``std``             N      sigma, sample standard deviation (N - 1) of the filtered force
``F_d``             N      abs(F_m - F_target(v)), F_target = 0.00097 v^2 + 70 (EN 50367 AC, v in km/h)
``max`` / ``min``   N      actual maximum / minimum of the filtered force
``stat_max``        N      F_m + 3 sigma
``stat_min``        N      F_m - 3 sigma
``contact_loss``    %      share of samples with zero raw force
``uplift_mm``       mm     largest contact-wire uplift at a support in the analysis section
                           (a property of the run: the same for every pantograph)
==================  =====  =====================================================================

Pantographs: ``leading`` (the first in the direction of travel), ``trailing`` (the last),
``any`` (the worst of them: the largest value where larger is worse, the smallest where smaller
is worse — see :func:`select`), or a number 1..n counted from the leading one.
Windows: ``analysis``, the scenario's analysis section.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .errors import InputError
from .results import ContactForceStats, SimulationResult
from .standards import target_mean_force

WINDOWS = ("analysis",)
PANTOGRAPH_CHOICES = ("leading", "trailing", "any")


@dataclass(frozen=True, kw_only=True)
class RunSummary:
    """What the catalogue reads of one simulation."""

    speed: float  # m/s
    stats: tuple[ContactForceStats, ...]  # per pantograph, leading first, over the analysis section
    max_uplift: float  # m, largest contact-wire uplift at a support in the analysis section

    @classmethod
    def of(cls, result: SimulationResult) -> "RunSummary":
        return cls(speed=result.speed, stats=tuple(p.stats for p in result.pantographs), max_uplift=result.max_uplift)


@dataclass(frozen=True, kw_only=True)
class MeasureDefinition:
    name: str
    unit: str
    read: Callable[[RunSummary, int], float]  # (run, pantograph index) -> value


def _stat(name: str) -> Callable[[RunSummary, int], float]:
    return lambda run, p: float(getattr(run.stats[p], name))


CATALOGUE: dict[str, MeasureDefinition] = {d.name: d for d in (
    MeasureDefinition(name="mean", unit="N", read=_stat("mean")),
    MeasureDefinition(name="std", unit="N", read=_stat("std")),
    MeasureDefinition(name="F_d", unit="N", read=lambda r, p: abs(r.stats[p].mean - target_mean_force(r.speed * 3.6))),
    MeasureDefinition(name="max", unit="N", read=_stat("max")),
    MeasureDefinition(name="min", unit="N", read=_stat("min")),
    MeasureDefinition(name="stat_max", unit="N", read=_stat("stat_max")),
    MeasureDefinition(name="stat_min", unit="N", read=_stat("stat_min")),
    MeasureDefinition(name="contact_loss", unit="%", read=_stat("contact_loss_pct")),
    MeasureDefinition(name="uplift_mm", unit="mm", read=lambda r, p: 1000.0 * r.max_uplift),
)}


def definition(name: str) -> MeasureDefinition:
    """The catalogue entry ``name``; an unknown name is an :class:`InputError` listing the nearest."""
    if name not in CATALOGUE:
        import difflib

        near = difflib.get_close_matches(name, list(CATALOGUE), n=3, cutoff=0.4)
        hint = f"nearest: {', '.join(near)}" if near else f"choose from {', '.join(CATALOGUE)}"
        raise InputError(field="measure", reason=f"unknown measure {name!r}; {hint}")
    return CATALOGUE[name]


def pantograph_indices(selector: str | int, n_pantographs: int) -> tuple[int, ...]:
    """Indices (0 = leading) that ``selector`` names in a run of ``n_pantographs``."""
    if selector == "leading":
        return (0,)
    if selector == "trailing":
        return (n_pantographs - 1,)
    if selector == "any":
        return tuple(range(n_pantographs))
    if isinstance(selector, int) and not isinstance(selector, bool) and 1 <= selector <= n_pantographs:
        return (selector - 1,)
    raise InputError(field="pantograph", reason=f"must be one of {list(PANTOGRAPH_CHOICES)} or a number "
                                                f"1..{n_pantographs} (got {selector!r})")


def select(run: RunSummary, name: str, selector: str | int, window: str, *, worst: str = "max") -> float:
    """Measure ``name`` of the pantographs ``selector`` names in ``window``; several are reduced to the
    worst (``worst`` = "max" or "min")."""
    if window not in WINDOWS:
        raise InputError(field="window", reason=f"unknown window {window!r}; choose from {list(WINDOWS)}")
    read = definition(name).read
    values = [read(run, p) for p in pantograph_indices(selector, len(run.stats))]
    return max(values) if worst == "max" else min(values)
