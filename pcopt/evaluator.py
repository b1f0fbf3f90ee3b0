"""The evaluator: keys, store look-up, in-batch deduplication, parallel runs, failure capture.

It is the only caller of :meth:`Problem.evaluate` and the only writer of evaluations.

* ``problem_id`` = sha256 of canonical JSON ``{"problem": name, "settings": settings,
  "simulator": simulator_version}`` (keys sorted, ints written as floats so that ``160`` and
  ``160.0`` are one setting); ``key`` = sha256 of ``problem_id`` + canonical JSON of x snapped to
  the variables' resolutions. Changing the physics bumps the simulator version: old results
  are then never reused.
* A batch: snap, key, look every key up in the store (one query); hits are linked to the study
  as cached; each distinct missing key is simulated once (``jobs`` in parallel, joblib loky by
  default, or a dask.distributed cluster); every result is written to the store the moment it
  arrives, so a kill loses only what was running.
* Any exception raised by a design becomes a FAILED evaluation with its reason (infeasible:
  +inf objectives and constraints); a design never stops a study.
* A store that cannot be written (disk full, file removed) stops the batch with its one-line
  :class:`~pcopt.store.StoreError`; what was stored before stays, so a re-run resumes.
* A read-only store (``open_store(..., create=False)``: plots, notebooks) is only looked up:
  what is simulated is returned, not stored.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import time
import traceback
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from .errors import PcoptError
from .problem import Evaluation, Problem
from .store import Link, Store

BACKENDS = ("loky", "dask")
ResultCallback = Callable[[Evaluation, str], None]  # (evaluation, "simulated" | "cached" | "duplicate")


def _canonical(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_canonical(v) for v in value]
    return str(value)  # TOML dates and times


def canonical_json(value: Any) -> str:
    """Deterministic JSON of settings-like values (sorted keys, numbers as floats, repr-exact)."""
    return json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"))


def problem_id(problem: Problem) -> str:
    """Identity of a problem: name, settings and simulator version."""
    text = canonical_json({"problem": problem.name, "settings": problem.settings,
                           "simulator": problem.simulator_version})
    return hashlib.sha256(text.encode()).hexdigest()


def evaluation_key(pid: str, x_snapped: Sequence[float]) -> str:
    """Key of the snapped design ``x_snapped`` of the problem ``pid``."""
    return hashlib.sha256((pid + canonical_json(list(x_snapped))).encode()).hexdigest()


def evaluate_safely(problem: Problem, x: tuple[float, ...], key: str) -> Evaluation:
    """``problem.evaluate(x)`` with its key; an unexpected exception becomes a FAILED evaluation."""
    start = time.perf_counter()
    try:
        evaluation = problem.evaluate(x)
    except Exception as exc:  # noqa: BLE001 - failures are data
        frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        where = f" (at {frame.filename}:{frame.lineno} in {frame.name})" if frame else ""
        evaluation = problem.failed(x, f"unexpected {type(exc).__name__}: {exc}{where}",
                                    wall_s=time.perf_counter() - start)
    return dataclasses.replace(evaluation, key=key, x=x)


class Evaluator:
    """Evaluates batches of designs of ``problem`` through ``store``.

    ``study``/``driver``: the evaluations are linked to that study (writer lock held by the
    caller). ``jobs``: parallel simulations (loky processes; with dask, at most this many tasks
    at once, ``jobs <= 1`` meaning every worker). ``on_result(evaluation, source)`` is called for
    every design of a batch as soon as its evaluation is known.
    """

    def __init__(self, problem: Problem, store: Store, *, study: str | None = None, driver: str = "",
                 jobs: int = 1, backend: str = "loky", scheduler: str | None = None,
                 on_result: ResultCallback | None = None):
        if backend not in BACKENDS:
            raise PcoptError(f"unknown backend {backend!r}; choose from {list(BACKENDS)}")
        if backend == "dask" and not scheduler:
            raise PcoptError("the dask backend needs a scheduler address (--scheduler tcp://HOST:PORT)")
        self.problem, self.store, self.study, self.driver = problem, store, study, driver
        self.jobs, self.backend, self.scheduler = max(1, int(jobs)), backend, scheduler
        self.on_result = on_result
        self.problem_id = problem_id(problem)
        self._client = None

    def key(self, x: Sequence[float]) -> str:
        return evaluation_key(self.problem_id, self.problem.snap(x))

    def evaluate(self, x: Sequence[float], *, generation: int = 0) -> Evaluation:
        return self.evaluate_batch(np.atleast_2d(x), generation=generation)[0]

    def evaluate_batch(self, designs: np.ndarray | Sequence[Sequence[float]], *, generation: int = 0) -> list[Evaluation]:
        """Evaluations of ``designs`` (same order); x in each is the snapped design, key set."""
        snapped = [self.problem.snap(x) for x in designs]
        keys = [evaluation_key(self.problem_id, x) for x in snapped]
        first: dict[str, tuple[float, ...]] = {}
        for k, x in zip(keys, snapped):
            first.setdefault(k, x)
        found = self.store.get_many(first)
        if self.study is not None and found and not self.store.readonly:
            self.store.link(list(found), study=self.study, driver=self.driver, generation=generation, cached=True)
        results: dict[str, Evaluation] = dict(found)
        for k in found:
            self._notify(found[k], "cached")
        todo = [(k, x) for k, x in first.items() if k not in found]
        link = None if self.study is None else Link(study=self.study, driver=self.driver, generation=generation,
                                                     cached=False)
        for evaluation in self._run(todo):
            if not self.store.readonly:
                self.store.put(evaluation, problem=self.problem.name, problem_id=self.problem_id, link=link)
            results[evaluation.key] = evaluation
            self._notify(evaluation, "simulated")
        if len(keys) > len(first):
            seen: set[str] = set()
            for k in keys:
                if k in seen:
                    self._notify(results[k], "duplicate")
                seen.add(k)
        return [results[k] for k in keys]

    def _notify(self, evaluation: Evaluation, source: str) -> None:
        if self.on_result is not None:
            self.on_result(evaluation, source)

    # -- execution -----------------------------------------------------------------------
    def _run(self, todo: list[tuple[str, tuple[float, ...]]]) -> Iterator[Evaluation]:
        if not todo:
            return
        if self.backend == "loky" and (self.jobs == 1 or len(todo) == 1):
            for k, x in todo:
                yield evaluate_safely(self.problem, x, k)
            return
        done = 0
        try:
            for evaluation in (self._on_dask(todo) if self.backend == "dask" else self._on_loky(todo)):
                done += 1
                yield evaluation
        except (KeyboardInterrupt, GeneratorExit, PcoptError):
            raise
        except Exception as exc:  # a worker died, the cluster went away, the problem does not pickle...
            raise PcoptError(f"evaluation workers failed ({type(exc).__name__}: {exc}); {done} of {len(todo)} "
                             "evaluations of this batch were stored, the rest were lost in flight: re-run to resume")

    def _on_loky(self, todo: list[tuple[str, tuple[float, ...]]]) -> Iterator[Evaluation]:
        from joblib import Parallel, delayed, parallel_config

        with parallel_config(backend="loky"):
            # the same n_jobs every batch, so that loky keeps (and never respawns) its warm workers
            parallel = Parallel(n_jobs=self.jobs, return_as="generator_unordered", batch_size=1, pre_dispatch="n_jobs")
            yield from parallel(delayed(evaluate_safely)(self.problem, x, k) for k, x in todo)

    def _on_dask(self, todo: list[tuple[str, tuple[float, ...]]]) -> Iterator[Evaluation]:
        """Results in completion order, at most ``jobs`` tasks at once (``jobs <= 1``: two per worker
        thread). Straight on the dask client, not through joblib: joblib's unordered dask results
        wait forever for a task dask gave up on (a worker killed too often), and a result is released
        once received, so that dask never recomputes it when the worker holding it dies."""
        from distributed import as_completed

        client = self._dask_client()
        limit = self.jobs if self.jobs > 1 else max(2, 2 * sum(client.nthreads().values()))
        waiting = iter(todo)
        submitted = []

        def submit_next():
            item = next(waiting, None)
            if item is None:
                return None
            submitted.append(client.submit(evaluate_safely, self.problem, item[1], item[0], pure=False))
            return submitted[-1]

        first = [f for f in (submit_next() for _ in range(limit)) if f is not None]
        running = as_completed(first, loop=client.loop)
        try:
            for future in running:
                evaluation = future.result()  # a task dask gave up on raises here (KilledWorker)
                future.release()
                following = submit_next()
                if following is not None:
                    running.add(following)
                yield evaluation
        finally:
            client.cancel([f for f in submitted if not f.done()])  # what was still queued or running

    def _dask_client(self):
        if self._client is None:
            try:
                from distributed import Client
            except ImportError:
                raise PcoptError("the dask backend needs dask.distributed: pip install 'pcopt[dask]'") from None
            try:
                self._client = Client(self.scheduler, set_as_default=False, timeout=30)
            except (OSError, TimeoutError) as exc:
                raise PcoptError(f"cannot reach the dask scheduler at {self.scheduler}: {exc}") from None
        return self._client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None

    def __enter__(self) -> "Evaluator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

