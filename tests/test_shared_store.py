"""Drivers sharing one store and one evaluator, and PSSA / BO resuming after SIGKILL.

(NSGA-II's SIGKILL + resume is covered in test_study_run.py; the same checks run here for
the two other drivers, through the CLI in a subprocess.)
"""
from __future__ import annotations

import json
import os
import signal
import sys
import types
from pathlib import Path

import pytest

from pcopt.cli import main as cli_main
from pcopt.store import SQLiteStore, open_store
from pcopt.study import load_study, run_study

HERE = Path(__file__).parent

STUDY = """
[study]
name = "{name}"
store = "{store}"

[problem]
name = "{problem}"
n_var = 4
sleep_s = {sleep_s}

[driver]
name = "{driver}"
seed = 3
{settings}

[run]
jobs = {jobs}
"""
SETTINGS = {
    "nsga2": "pop_size = 8\nn_gen = 3\ninclude_reference = true",
    "pssa": "weights = [1.0, 1.0]\nn_particles = 6\nmin_particles = 3\nn_temperatures = 3\ninclude_reference = true",
    "bo": "n_init = 6\nn_iterations = 5\nbatch_size = 2\nn_candidates = 100\nn_starts = 2\ninclude_reference = true",
}
REFERENCE = (0.5, 0.25, 0.25, 0.25)


@pytest.fixture
def ref_zdt1(helpers, monkeypatch):
    """slow_zdt1 with a reference (benchmark) design, which every driver is told to start from."""

    class RefZDT1(helpers.SlowZDT1):
        name = "ref_zdt1"

        def reference_design(self):
            return REFERENCE

    module = types.ModuleType("pcopt_test_ref_zdt1")
    module.RefZDT1 = RefZDT1
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(helpers.BUILTIN_PROBLEMS, "ref_zdt1", f"{module.__name__}:RefZDT1")
    return RefZDT1


def study_file(tmp_path, *, name, driver, problem="ref_zdt1", store="store.sqlite", sleep_s=0.0, jobs=1, file=None):
    path = tmp_path / (file or f"{name}.toml")
    path.write_text(STUDY.format(name=name, store=tmp_path / store, problem=problem, sleep_s=sleep_s,
                                 driver=driver, settings=SETTINGS[driver], jobs=jobs))
    return path


def starts(helpers, log):
    return [x for event, _, x in helpers.read_log(log) if event == "start"]


def test_drivers_share_one_store_and_never_simulate_a_design_twice(helpers, ref_zdt1, tmp_path, capsys):
    """BO, then PSSA, then NSGA-II on one store; then a second BO. PSSA's first swarm and BO's
    initial design are the same seeded Latin hypercube, so PSSA finds all of it in the store;
    the reference design (evaluated before the first study) is a hit for every driver asking it;
    the second BO warm-starts from everything stored and asks none of it again."""
    results = {}
    for name, driver, seed in (("bo", "bo", 3), ("pssa", "pssa", 3), ("nsga2", "nsga2", 3), ("bo2", "bo", 4)):
        path = study_file(tmp_path, name=name, driver=driver)
        results[name] = run_study(load_study(path, [f"driver.seed={seed}"]), progress=False)
    simulated = starts(helpers, tmp_path / "sim.log")
    assert len(simulated) == len(set(simulated))  # no design simulated twice, whichever driver asked
    with open_store(tmp_path / "store.sqlite") as store:
        rows = {name: store.study_evaluations(name) for name in results}
        n_stored = len(store.problem_evaluations(store.study("bo").problem_id))
    assert len(simulated) == n_stored  # every stored evaluation was simulated exactly once
    first_swarm = {r.evaluation.key for r in rows["pssa"] if r.generation == 0}
    bo_initial = {r.evaluation.key for r in rows["bo"] if r.generation == 0}
    assert len(first_swarm) == 6 and first_swarm == bo_initial
    assert {r.evaluation.key for r in rows["pssa"] if r.cached} == first_swarm  # simulated for BO, cached for PSSA
    assert [r.evaluation.x for r in rows["nsga2"] if r.cached] == [REFERENCE]
    earlier = {r.evaluation.key for name in ("bo", "pssa", "nsga2") for r in rows[name]}
    assert results["bo2"].summary.n_cached == 0 and not {r.evaluation.key for r in rows["bo2"]} & earlier
    assert results["bo2"].summary.n_evaluations == 5 * 2  # its initial design was covered by the warm start
    assert cli_main(["show", str(tmp_path / "store.sqlite"), "--json"]) == 0
    shown = {s["name"]: s for s in json.loads(capsys.readouterr().out)["studies"]}
    assert (shown["pssa"]["n_cached"], shown["bo"]["n_cached"], shown["nsga2"]["n_cached"]) == (6, 1, 1)
    for name, result in results.items():
        assert shown[name]["n_evaluations"] == len(rows[name]) == result.summary.n_evaluations
        assert shown[name]["n_simulated"] + shown[name]["n_cached"] == shown[name]["n_evaluations"]
    assert sum(s["n_simulated"] for s in shown.values()) + 1 == len(simulated)  # + the reference evaluation


@pytest.mark.parametrize("driver", ["pssa", "bo"])
def test_sigkill_then_resume_loses_nothing_and_ends_like_an_uninterrupted_run(helpers, tmp_path, driver):
    from test_study_run import run_cli, wait_for_evaluations  # the subprocess helpers of the NSGA-II test

    reference = study_file(tmp_path, name="s", driver=driver, problem="slow_zdt1", store="ref.sqlite",
                           sleep_s=0.25, jobs=2, file="ref.toml")
    killed = study_file(tmp_path, name="s", driver=driver, problem="slow_zdt1", store="killed.sqlite",
                        sleep_s=0.25, jobs=2, file="killed.toml")
    ref_proc = run_cli(["study", str(reference), "--quiet"], tmp_path / "ref.log")
    proc = run_cli(["study", str(killed), "--quiet"], tmp_path / "run1.log")
    try:
        wait_for_evaluations(tmp_path / "killed.sqlite", 9, proc)  # past the first round (6 designs)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    with SQLiteStore(tmp_path / "killed.sqlite", create=False) as store:
        before = {r.evaluation.key: r.evaluation for r in store.study_evaluations("s")}
        assert store.load_checkpoint("s") is not None
    started1 = {x for e, _, x in helpers.read_log(tmp_path / "run1.log") if e == "start"}
    in_flight = started1 - {ev.x for ev in before.values()}  # started, result not stored when killed
    assert len(in_flight) <= 3  # two jobs running, and one result on its way to the store

    resume = run_cli(["study", str(killed), "--quiet"], tmp_path / "run2.log")
    out, err = resume.communicate(timeout=180)
    assert resume.returncode == 0, err
    ref_out, ref_err = ref_proc.communicate(timeout=180)
    assert ref_proc.returncode == 0, ref_err

    started2 = [x for e, _, x in helpers.read_log(tmp_path / "run2.log") if e == "start"]
    assert len(started2) == len(set(started2))
    assert set(started2) & started1 <= in_flight  # at most the in-flight designs were simulated again
    assert not set(started2) & {ev.x for ev in before.values()}  # nothing completed was simulated again
    with SQLiteStore(tmp_path / "killed.sqlite", create=False) as store:
        after = {r.evaluation.key: r.evaluation for r in store.study_evaluations("s")}
        front = store.pareto_frame("s")[["f1", "f2"]].to_numpy()
    with SQLiteStore(tmp_path / "ref.sqlite", create=False) as store:
        uninterrupted = {r.evaluation.key for r in store.study_evaluations("s")}
        front_ref = store.pareto_frame("s")[["f1", "f2"]].to_numpy()
    assert all(after[k] == ev for k, ev in before.items())  # nothing completed was lost or changed
    assert set(after) == uninterrupted  # the same designs as the uninterrupted run
    assert len(after) - len(before) == len(started2)  # the resume simulated exactly what was missing
    assert front.shape == front_ref.shape and (front == front_ref).all()
