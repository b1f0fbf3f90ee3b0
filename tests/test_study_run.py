"""The study loop: cache hits, in-batch dedup, failures, a second writer, SIGKILL + resume, dask."""
from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pcopt.store import SQLiteStore, StudyLockedError, open_store
from pcopt.study import load_study, run_study

HERE = Path(__file__).parent
RUNNER = ("import sys, study_problems; study_problems.register(); from pcopt.cli import main; "
          "sys.exit(main(sys.argv[1:]))")

STUDY = """
[study]
name = "{name}"
store = "{store}"

[problem]
name = "slow_zdt1"
n_var = 4
sleep_s = {sleep_s}
fail_above = {fail_above}

[driver]
name = "{driver}"
seed = 7
{driver_settings}

[run]
jobs = {jobs}
"""
NSGA2 = "pop_size = 8\nn_gen = 5"


def study_file(tmp_path, *, name="s", store="store.sqlite", sleep_s=0.0, fail_above=2.0, driver="nsga2",
               driver_settings=NSGA2, jobs=1, file="study.toml"):
    path = tmp_path / file
    path.write_text(STUDY.format(name=name, store=tmp_path / store, sleep_s=sleep_s, fail_above=fail_above,
                                 driver=driver, driver_settings=driver_settings, jobs=jobs))
    return path


def starts(study_problems, log):
    return [x for event, _, x in study_problems.read_log(log) if event == "start"]


def test_finished_study_rerun_evaluates_nothing(helpers, tmp_path):
    spec = load_study(study_file(tmp_path))
    first = run_study(spec, progress=False)
    assert first.status == "finished" and first.summary.n_evaluations == 40 and first.simulated_now == 40
    assert len(first.front) > 0 and first.reference is None
    n_sims = len(starts(helpers, tmp_path / "sim.log"))
    again = run_study(spec, progress=False)
    assert again.simulated_now == 0 and again.cached_now == 0
    assert len(starts(helpers, tmp_path / "sim.log")) == n_sims
    assert again.front.key.tolist() == first.front.key.tolist()


def test_second_study_of_the_same_problem_is_answered_by_the_store(helpers, tmp_path):
    run_study(load_study(study_file(tmp_path, name="a")), progress=False)
    n_sims = len(starts(helpers, tmp_path / "sim.log"))
    b = run_study(load_study(study_file(tmp_path, name="b", file="b.toml")), progress=False)  # same seed: same designs
    assert b.simulated_now == 0 and b.cached_now == 40
    assert (b.summary.n_cached, b.summary.n_simulated) == (40, 0)
    assert len(starts(helpers, tmp_path / "sim.log")) == n_sims


def test_repeated_designs_are_simulated_once(helpers, tmp_path):
    spec = load_study(study_file(tmp_path, driver="repeat", driver_settings="n_rounds = 4\nbatch = 6\nn_distinct = 3"))
    result = run_study(spec, progress=False)
    assert result.summary.n_evaluations == 3 and result.simulated_now == 3
    assert result.cached_now == 4 * 6 - 3  # every other design was a duplicate in its batch or a store hit
    assert len(starts(helpers, tmp_path / "sim.log")) == 3


def test_failed_designs_are_recorded_and_the_study_finishes(helpers, tmp_path):
    result = run_study(load_study(study_file(tmp_path, fail_above=0.5)), progress=False)
    assert result.status == "finished" and result.summary.n_failed > 0
    with open_store(tmp_path / "store.sqlite") as store:
        df = store.evaluations_frame("s")
    failed = df[df.status == "failed"]
    assert (failed.x1 > 0.5).all() and failed.error.str.contains("diverged").all()
    assert not failed.feasible.any() and np.isinf(failed.f1).all()
    assert (result.front.x1 <= 0.5).all()


def test_changed_settings_under_the_same_name_are_refused(helpers, tmp_path):
    path = study_file(tmp_path)
    run_study(load_study(path), progress=False)
    from pcopt.errors import InputError

    with pytest.raises(InputError, match=r"study.name: .*changed: driver.seed"):
        run_study(load_study(path, ["driver.seed=8"]), progress=False)


def subprocess_env(log: Path) -> dict[str, str]:
    import pcopt  # the pcopt under test (installed, or the checkout in dev mode), not the checkout's folder

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), str(Path(pcopt.__file__).resolve().parent.parent)]))
    env["PCOPT_TEST_SIM_LOG"] = str(log)
    return env


def run_cli(args, log, **kw):
    return subprocess.Popen([sys.executable, "-c", RUNNER, *args], env=subprocess_env(log), cwd=log.parent,
                            start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def count_evaluations(path: Path) -> int:
    try:
        with sqlite3.connect(path, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def wait_for_evaluations(path: Path, n: int, proc) -> None:
    deadline = time.monotonic() + 120
    while count_evaluations(path) < n:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "timeout"
        time.sleep(0.02)


def final_population(path: Path, name: str):
    with SQLiteStore(path, create=False) as store:
        X, F = (store.load_checkpoint(name).state["driver"]["algorithm"].pop.get(k) for k in ("X", "F"))
        stored = {r.evaluation.key: r.evaluation for r in store.study_evaluations(name)}
        front = store.pareto_frame(name)[["f1", "f2"]].to_numpy()
    return X, F, stored, front


def test_sigkill_mid_generation_then_resume_loses_nothing(helpers, tmp_path):
    """Kill a 2-job study with SIGKILL in its second generation; the resume re-simulates only what
    was in flight and ends with the same population and front as an uninterrupted run."""
    reference = study_file(tmp_path, name="s", store="ref.sqlite", sleep_s=0.4, jobs=2, file="ref.toml")
    killed = study_file(tmp_path, name="s", store="killed.sqlite", sleep_s=0.4, jobs=2, file="killed.toml")
    ref_proc = run_cli(["study", str(reference), "--quiet"], tmp_path / "ref.log")
    proc = run_cli(["study", str(killed), "--quiet"], tmp_path / "run1.log")
    try:
        wait_for_evaluations(tmp_path / "killed.sqlite", 1, proc)
        # a second writer on the same study is refused with a clear message while the first runs
        with pytest.raises(StudyLockedError, match=rf"pid {proc.pid} .*a second writer is refused"):
            run_study(load_study(killed), progress=False)
        wait_for_evaluations(tmp_path / "killed.sqlite", 11, proc)  # generation 2 of 5 (8 designs each) under way
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    with SQLiteStore(tmp_path / "killed.sqlite", create=False) as store:
        before = {r.evaluation.key: r.evaluation for r in store.study_evaluations("s")}
        checkpoint_round = store.load_checkpoint("s").round
    assert 8 < len(before) < 40 and len(before) % 8 != 0 and checkpoint_round == 0
    run1 = helpers.read_log(tmp_path / "run1.log")
    started1 = {x for e, _, x in run1 if e == "start"}
    # in flight at the kill: started but not stored, i.e. running in a worker or finished there with
    # its result not yet received; with two workers, at most one of each per worker
    in_flight = started1 - {ev.x for ev in before.values()}
    assert len(in_flight) <= 2 * 2

    resume = run_cli(["study", str(killed), "--quiet"], tmp_path / "run2.log")
    out, err = resume.communicate(timeout=120)
    assert resume.returncode == 0, err
    assert "Pareto front" in out
    ref_out, ref_err = ref_proc.communicate(timeout=120)
    assert ref_proc.returncode == 0, ref_err

    started2 = [x for e, _, x in helpers.read_log(tmp_path / "run2.log") if e == "start"]
    assert len(started2) == len(set(started2))
    assert set(started2) & started1 <= in_flight  # at most the in-flight designs were simulated again
    assert not set(started2) & {ev.x for ev in before.values()}  # nothing completed was re-simulated
    X, F, after, front = final_population(tmp_path / "killed.sqlite", "s")
    assert all(after[k] == ev for k, ev in before.items())  # nothing completed was lost or changed
    X_ref, F_ref, after_ref, front_ref = final_population(tmp_path / "ref.sqlite", "s")
    assert np.array_equal(X, X_ref) and np.array_equal(F, F_ref)
    assert set(after) == set(after_ref) and np.array_equal(front, front_ref)
    assert len(after) - len(before) == len(started2)  # the resume simulated exactly what was missing


def test_study_on_a_dask_local_cluster_matches_loky(helpers, tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = run_study(load_study(study_file(tmp_path, name="serial", store="a.sqlite", file="a.toml")), progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        spec = load_study(study_file(tmp_path, name="dask", store="b.sqlite", file="b.toml"),
                          ["run.backend=dask", f'run.scheduler="{cluster.scheduler_address}"'])
        on_dask = run_study(spec, progress=False)
    assert on_dask.simulated_now == 40
    assert np.array_equal(on_dask.front[["f1", "f2"]].to_numpy(), serial.front[["f1", "f2"]].to_numpy())
