"""What the figures need from a store: a study's evaluations, its benchmark, a chosen design,
and the problem rebuilt from the study's stored settings (to re-simulate a design)."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Mapping

import pandas as pd

from ..errors import InputError, PcoptError
from ..problem import Problem

KNEE = "knee"


@dataclass(frozen=True, kw_only=True)
class StudyData:
    """One study as the figures see it."""

    name: str
    record: object  # pcopt.store.StudyRecord
    frame: pd.DataFrame  # pcopt.store.frames.evaluations_frame, evaluation order

    @property
    def objectives(self) -> tuple[str, ...]:
        return tuple(self.record.objectives)

    @property
    def variables(self):
        return tuple(self.record.variables)

    @property
    def driven_objectives(self) -> tuple[str, ...]:
        """What the driver minimised: the one objective named by ``[driver] objective`` (PSSA, BO on
        one objective of several), else every objective."""
        from ..driver import minimised_in

        return minimised_in(self.record)


def open_existing(path: str | os.PathLike):
    """The existing store at ``path``, read-only (an error naming the path if it is not one)."""
    from ..store import open_store

    text = os.fspath(path)
    if not text.startswith("memory://") and not os.path.lexists(text):
        raise InputError(field="STORE", reason=f"{text!r}: no such store file")
    return open_store(text, create=False)


def study_names(store) -> list[str]:
    return [s.name for s in store.studies()]


def load_study(store, name: str | None) -> StudyData:
    """The study ``name``; with None, the store's only study."""
    names = study_names(store)
    if name is None:
        if len(names) != 1:
            raise InputError(field="--study", reason=f"the store holds {len(names)} studies, name one of {names}")
        name = names[0]
    record = store.study(name)
    if record is None:
        raise InputError(field="--study", reason=f"no study {name!r} in {store.location}; studies: {names}")
    return StudyData(name=name, record=record, frame=store.evaluations_frame(name))


@dataclass(frozen=True, kw_only=True)
class Choice:
    """A design picked from a study, and the rule that picked it (for legends and notes)."""

    key: str
    rule: str

    @property
    def label(self) -> str:
        """``knee (1a2b3c4d)``, ``best (...)`` or ``design (...)``."""
        kind = {"knee of the feasible front": "knee", "best feasible design": "best"}.get(self.rule, "design")
        return f"{kind} ({self.key[:8]})"


def choose_design(study: StudyData, which: str) -> Choice:
    """The design ``which`` names: a key / unique key prefix, or ``knee``.

    ``knee``: the knee of the feasible front (rule in :mod:`pcopt.plots.pareto`); with a single
    objective, the best feasible design; with no feasible design yet, the successful design of
    least total constraint violation (sum of the positive g, each in its constraint's unit).
    """
    from .pareto import knee_key, pareto_front

    frame = study.frame
    if which == KNEE:
        if pareto_front(frame, study.objectives).empty:
            ok = frame[frame["status"].astype(str) == "ok"] if len(frame) else frame
            if ok.empty:
                raise InputError(field="--design", reason=f"study {study.name!r} has no successful evaluation yet")
            violation = ok[list(study.record.constraints)].clip(lower=0.0).sum(axis=1) if study.record.constraints \
                else pd.Series(0.0, index=ok.index)
            best = ok.loc[violation.idxmin()]
            return Choice(key=str(best["key"]), rule=f"no feasible design yet: least constraint violation "
                                                     f"({float(violation.min()):.3g})")
        if len(study.objectives) == 1:
            return Choice(key=str(pareto_front(frame, study.objectives)["key"].iloc[0]), rule="best feasible design")
        return Choice(key=knee_key(frame, study.objectives), rule="knee of the feasible front")
    keys = frame["key"].astype(str)
    matches = keys[keys.str.startswith(which)] if which else keys.iloc[0:0]
    if len(matches) == 1:
        return Choice(key=str(matches.iloc[0]), rule="given key")
    reason = (f"no evaluation of study {study.name!r} has a key starting with {which!r}" if not len(matches)
              else f"{len(matches)} keys start with {which!r}; give more characters")
    raise InputError(field="--design", reason=reason + " (or use 'knee')")


def design_x(study: StudyData, key: str) -> tuple[float, ...]:
    row = study.frame[study.frame["key"].astype(str) == key].iloc[0]
    return tuple(float(row[v.name]) for v in study.variables)


def design_row(study: StudyData, key: str) -> pd.Series:
    return study.frame[study.frame["key"].astype(str) == key].iloc[0]


def reference_x(study: StudyData) -> tuple[float, ...] | None:
    """The benchmark design stored with the study (None if the problem has none)."""
    ref = study.record.reference_x
    return None if ref is None else tuple(float(v) for v in ref)


def reference_row(study: StudyData, store=None, *, evaluate: bool = False) -> pd.Series | None:
    """The evaluation of the benchmark design: the study's or the store's; with ``evaluate``, a
    benchmark not stored yet is evaluated through the evaluator (and so cached in ``store``)."""
    ref = reference_x(study)
    if ref is None:
        return None
    snapped = [v.snap(r) for v, r in zip(study.variables, ref)]
    frame = study.frame
    if len(frame):
        same = pd.Series(True, index=frame.index)
        for v, value in zip(study.variables, snapped):
            same &= (frame[v.name] - value).abs() <= 0.5 * v.resolution
        if same.any():
            return frame[same].iloc[0]
    if store is not None:
        evaluation = _stored_reference(store, study, snapped)
        if evaluation is not None:
            return _row(study, evaluation)
        if evaluate:
            return evaluate_reference(study, store)
    return None


def _row(study: StudyData, evaluation) -> pd.Series:
    """An evaluation as a row like those of the study's frame."""
    row = {"key": evaluation.key, "status": evaluation.status.value, "feasible": evaluation.feasible,
           "error": evaluation.error}
    row.update(zip([v.name for v in study.variables], evaluation.x))
    row.update(zip(study.objectives, evaluation.objectives))
    row.update(zip(study.record.constraints, evaluation.constraints))
    row.update(evaluation.metrics)
    return pd.Series(row)


def _stored_reference(store, study: StudyData, snapped):
    """The benchmark's evaluation under the study's evaluation key, if the evaluator stored one."""
    from ..evaluator import evaluation_key

    return store.get(evaluation_key(study.record.problem_id, snapped))


def reference_objectives(study: StudyData, store=None, *, evaluate: bool = False) -> Mapping[str, float] | None:
    """The benchmark's objectives (by name) from :func:`reference_row`; None if it failed."""
    row = reference_row(study, store, evaluate=evaluate)
    if row is None or str(row["status"]) != "ok":
        return None
    values = {o: float(row[o]) for o in study.objectives}
    return values if all(math.isfinite(v) for v in values.values()) else None


def evaluate_reference(study: StudyData, store) -> pd.Series:
    """Evaluate the benchmark design through the evaluator (one simulation per study speed for the
    catenary problems); the result is stored under its key, unlinked to any study."""
    from ..evaluator import Evaluator

    evaluation = Evaluator(make_study_problem(study), store).evaluate(reference_x(study))
    return _row(study, evaluation)


def make_study_problem(study: StudyData) -> Problem:
    """The problem instance rebuilt from the study's stored (parsed) settings."""
    from ..problem import make_problem

    spec = study.record.spec
    problem_table = dict(spec.get("problem", {})) if isinstance(spec, Mapping) else {}
    problem_table.pop("name", None)
    return make_problem(study.record.problem, problem_table)


def objective_unit(study: StudyData) -> str:
    """The objectives' unit when the problem gives all of them the same one (N for the catenary problems)."""
    try:
        problem = make_study_problem(study)
    except PcoptError:  # a unit is a nicety: a figure without one is still right
        return ""
    units = {o.unit for o in problem.objectives}
    return units.pop() if len(units) == 1 else ""


def study_speeds(problem: Problem) -> tuple[float, ...]:
    """The speeds (km/h) the problem simulates each design at."""
    speeds = getattr(problem, "speeds_kmh", None)
    if not speeds:
        raise PcoptError(f"problem {problem.name!r} does not simulate at a speed: it has no contact force to plot")
    return tuple(float(v) for v in speeds)


def simulate_design(problem: Problem, x, speed_kmh: float):
    """The :class:`pcopt.results.SimulationResult` of design ``x`` at ``speed_kmh`` through the
    problem's public API: ``problem.simulate(x, speed_kmh)`` if it has one, else the simulator
    run on ``problem.models(x, speed_kmh)`` (the models the study evaluated)."""
    x = tuple(float(v) for v in x)
    if callable(getattr(problem, "simulate", None)):
        return problem.simulate(x, float(speed_kmh))
    if not callable(getattr(problem, "models", None)):
        raise PcoptError(f"problem {problem.name!r} cannot re-simulate a design "
                         "(it has neither simulate(x, speed_kmh) nor models(x, speed_kmh))")
    from ..simulator import simulate

    return simulate(*problem.models(x, float(speed_kmh)))


def mean_force_window_name(problem: Problem) -> str | None:
    """Name of the problem's EN 50367 mean-force window preset, if it has one."""
    window = getattr(problem, "window", None)
    name = getattr(window, "name", None)
    return name if isinstance(name, str) else None
