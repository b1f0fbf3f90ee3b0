"""Faults while a study writes (issue 9 §1, §5): a failing disk, a removed store file, SIGKILL
at random moments (chaos), a dask worker killed mid-study. Each stops with one line or goes on;
nothing stored before is lost, and the study resumes to the result of an uninterrupted run."""
from __future__ import annotations

import contextlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pcopt.cli import main
from pcopt.store import SQLiteStore, StoreError, open_store
from pcopt.study import load_study, run_study

STUDY = """
[study]
name = "s"
store = "{store}"

[problem]
name = "slow_zdt1"
n_var = 4
sleep_s = {sleep_s}

[driver]
name = "nsga2"
seed = 3
pop_size = 8
n_gen = 5

[run]
jobs = {jobs}
"""
TOTAL = 40  # evaluations of STUDY


def study_file(tmp_path: Path, store: str, *, sleep_s: float = 0.0, jobs: int = 1) -> Path:
    path = tmp_path / f"{Path(store).stem}.toml"
    path.write_text(STUDY.format(store=tmp_path / store, sleep_s=sleep_s, jobs=jobs))
    return path


def stored(path: Path, study: str = "s"):
    """(every stored evaluation by key, the study's front as (key, f1, f2) rows, its checkpoint)."""
    with open_store(path, create=False) as store:
        record = store.study(study)
        evaluations = {} if record is None else {e.key: e for e in store.problem_evaluations(record.problem_id)}
        front = [] if record is None else [tuple(r) for r in
                                           store.pareto_frame(study)[["key", *record.objectives]].to_numpy()]
        return evaluations, front, store.load_checkpoint(study)


def same_result(a: Path, b: Path) -> None:
    """The studies in stores ``a`` and ``b`` hold the same designs, results and front (wall times aside)."""
    ev_a, front_a, cp_a = stored(a)
    ev_b, front_b, cp_b = stored(b)
    assert set(ev_a) == set(ev_b)
    for key, e in ev_a.items():
        assert (e.x, e.objectives, e.constraints, e.status) == (ev_b[key].x, ev_b[key].objectives,
                                                               ev_b[key].constraints, ev_b[key].status)
    assert front_a == front_b and len(front_a) > 0
    assert cp_a.round == cp_b.round


@pytest.fixture
def reference(helpers, tmp_path):
    """The uninterrupted study, in ref.sqlite."""
    run_study(load_study(study_file(tmp_path, "ref.sqlite")), progress=False)
    return tmp_path / "ref.sqlite"


# -- I/O errors while writing -------------------------------------------------------------------------
def fail_after(monkeypatch, n_puts: int, fault) -> None:
    """``fault(store)`` runs at the (n_puts+1)-th evaluation write of any SQLite store, and at each after."""
    real = SQLiteStore._put_columns
    calls = {"n": 0}

    def put_columns(self, *args):
        calls["n"] += 1
        if calls["n"] > n_puts:
            fault(self)
        return real(self, *args)

    monkeypatch.setattr(SQLiteStore, "_put_columns", put_columns)


def disk_full(store) -> None:
    raise sqlite3.OperationalError("database or disk is full")


def test_disk_full_stops_the_study_with_one_line_and_it_resumes_exactly(helpers, reference, tmp_path, capsys):
    path = study_file(tmp_path, "full.sqlite")
    with pytest.MonkeyPatch.context() as patch:
        fail_after(patch, 13, disk_full)
        assert main(["study", str(path), "--quiet"]) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"pcopt study: error: cannot write to the store {tmp_path / 'full.sqlite'} "
                          "(database or disk is full); everything stored before is kept")
    assert "re-run the same command to resume" in err
    with contextlib.closing(sqlite3.connect(tmp_path / "full.sqlite")) as db:
        assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    before, _, checkpoint = stored(tmp_path / "full.sqlite")
    assert len(before) == 13 and checkpoint.round == 0  # generation 0 (8) told, 5 of generation 1 stored
    assert not (tmp_path / "full.sqlite.s.lock").exists()

    # the cause is fixed (the patch is gone): re-run
    starts_before = len(helpers.read_log(tmp_path / "sim.log"))
    assert main(["study", str(path), "--quiet"]) == 0
    resumed = [e for e in helpers.read_log(tmp_path / "sim.log")[starts_before:] if e[0] == "start"]
    assert len(resumed) == TOTAL - 13  # only what was not stored: the write that failed and the rest
    after, _, _ = stored(tmp_path / "full.sqlite")
    assert all(after[k] == e for k, e in before.items())
    same_result(tmp_path / "full.sqlite", reference)


def test_a_real_sqlite_disk_full_rolls_back_cleanly_and_resumes_exactly(helpers, reference, tmp_path):
    """SQLite's own SQLITE_FULL (the file may not grow: PRAGMA max_page_count), wherever it hits
    (an evaluation, a link, a checkpoint): the transaction is rolled back, the study stops."""
    def no_more_pages(store) -> None:
        (pages,) = store._db.execute("PRAGMA page_count").fetchone()
        store._db.execute(f"PRAGMA max_page_count = {pages}")

    spec = load_study(study_file(tmp_path, "full.sqlite"))
    with pytest.MonkeyPatch.context() as patch, \
            pytest.raises(StoreError, match=r"\(database or disk is full\); everything stored before is kept"):
        fail_after(patch, 10, no_more_pages)
        run_study(spec, progress=False)
    before, _, _ = stored(tmp_path / "full.sqlite")
    assert 10 <= len(before) < TOTAL
    run_study(load_study(study_file(tmp_path, "full.sqlite")), progress=False)
    after, _, _ = stored(tmp_path / "full.sqlite")
    assert all(after[k] == e for k, e in before.items())
    same_result(tmp_path / "full.sqlite", reference)


def test_a_store_file_removed_while_written_stops_the_study(helpers, reference, tmp_path, capsys):
    removed = {}

    def remove(store) -> None:
        if not removed:
            removed["at"] = time.time()
            os.unlink(store.path)

    path = study_file(tmp_path, "gone.sqlite")
    with pytest.MonkeyPatch.context() as patch:
        fail_after(patch, 6, remove)
        assert main(["study", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"the store file {tmp_path / 'gone.sqlite'} was removed or replaced" in err
    assert not (tmp_path / "gone.sqlite").exists()  # nothing was silently written into a deleted file
    assert main(["study", str(path), "--quiet"]) == 0  # re-run: starts again in a new file
    same_result(tmp_path / "gone.sqlite", reference)


# -- chaos: SIGKILL at random moments -------------------------------------------------------------
RUNNER = ("import sys, study_problems, fault_problems; study_problems.register(); fault_problems.register(); "
          "from pcopt.cli import main; sys.exit(main(sys.argv[1:]))")


def run_cli(args, log: Path, cwd: Path) -> subprocess.Popen:
    import kill_resume

    return subprocess.Popen([sys.executable, "-c", RUNNER, *args], env=kill_resume.subprocess_env(log), cwd=cwd,
                            start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def all_evaluations(path: Path) -> dict[str, tuple[float, ...]]:
    """key -> x of every evaluation in the file (read-only; {} before the store exists)."""
    if not path.exists() or path.stat().st_size == 0:
        return {}
    with contextlib.closing(sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=10)) as db:
        with contextlib.suppress(sqlite3.OperationalError):  # schema not written yet
            return {k: tuple(json.loads(x)) for k, x in db.execute("SELECT key, x FROM evaluations")}
    return {}


def starts(log: Path) -> list[tuple[float, ...]]:
    import study_problems

    return [x for event, _, x in study_problems.read_log(log) if event == "start"]


def chaos(tmp_path: Path, args: list[str], store: Path, *, kills: int, max_step: int, max_delay_s: float, jobs: int,
          seed: int) -> tuple[list[set], subprocess.Popen]:
    """Run ``pcopt ARGS`` and SIGKILL it ``kills`` times at random moments (after a random number
    of further evaluations stored, plus a random delay), resuming each time; check after each kill
    that nothing stored was lost or changed and that at most the designs in flight were simulated
    again. Returns the in-flight sets of every kill."""
    rng = np.random.default_rng(seed)
    in_flight: list[set] = []
    stored_xs: set = set()
    previous: dict = {}
    total_starts = 0
    for run in range(kills + 1):
        log = tmp_path / f"run{run}.log"
        proc = run_cli(args, log, tmp_path)
        if run < kills:
            target = len(previous) + int(rng.integers(1, max_step + 1))
            deadline = time.monotonic() + 300
            while len(all_evaluations(store)) < target and proc.poll() is None:
                assert time.monotonic() < deadline, "timeout"
                time.sleep(0.01)
            time.sleep(float(rng.uniform(0.0, max_delay_s)))
            assert proc.poll() is None, f"the study ended before kill {run + 1}: choose a larger budget"
            os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=600)
        assert (proc.returncode == -signal.SIGKILL) if run < kills else (proc.returncode == 0), err
        started = starts(log)
        total_starts += len(started)
        assert not set(started) & stored_xs  # nothing stored before was simulated again
        now = all_evaluations(store)
        with open_store(store, create=False) as reader:  # nothing stored was lost or changed
            kept = reader.get_many(previous)
            assert set(kept) == set(previous) and all(kept[k].x == x for k, x in previous.items())
        if run < kills:
            in_flight.append(set(started) - set(now.values()))
            assert len(in_flight[-1]) <= 2 * jobs
        stored_xs = set(now.values())
        previous = now
    # every simulation produced a stored evaluation, except at most those in flight at each kill
    assert total_starts - len(previous) <= sum(len(s) for s in in_flight)
    return in_flight, proc


def test_chaos_sigkill_at_random_moments_then_resume_ends_like_an_uninterrupted_run(helpers, tmp_path):
    """Four SIGKILLs of a study through the CLI at random moments (also mid-write and before the
    first checkpoint); the resumed study ends with the uninterrupted run's evaluations and front.
    (One job, to keep it cheap: the 2-job kills are in test_study_run / test_shared_store and the
    slow real-problem version below.)"""
    path = study_file(tmp_path, "chaos.sqlite", sleep_s=0.05)
    reference = run_cli(["study", str(study_file(tmp_path, "ref.sqlite", sleep_s=0.05)), "--quiet"],
                        tmp_path / "ref.log", tmp_path)
    in_flight, _ = chaos(tmp_path, ["study", str(path), "--quiet"], tmp_path / "chaos.sqlite", kills=4, max_step=7,
                         max_delay_s=0.1, jobs=1, seed=11)
    assert len(in_flight) == 4
    assert reference.wait(timeout=300) == 0
    same_result(tmp_path / "chaos.sqlite", tmp_path / "ref.sqlite")
    assert not (tmp_path / "chaos.sqlite.s.lock").exists()  # the last run ended normally and removed its lock


@pytest.mark.slow
def test_chaos_on_the_real_160kmh_quick_study(helpers, tmp_path):
    """The shipped ``quick`` study (the real 22-parameter problem at 160 km/h, 2 jobs, 3 generations
    of 10) killed with SIGKILL at 10 random moments and resumed each time: the same evaluations and
    front as an uninterrupted run, at most the designs in flight at each kill simulated again."""
    monkey = ["--set", 'problem.name="logged_catenary_pantograph22"', "--set", "driver.n_gen=3", "--quiet"]
    ref = run_cli(["study", "quick", "--store", str(tmp_path / "ref.sqlite"), *monkey], tmp_path / "ref.log", tmp_path)
    chaos(tmp_path, ["study", "quick", "--store", str(tmp_path / "chaos.sqlite"), *monkey], tmp_path / "chaos.sqlite",
          kills=10, max_step=2, max_delay_s=0.5, jobs=2, seed=5)
    _, err = ref.communicate(timeout=1800)
    assert ref.returncode == 0, err
    assert len(starts(tmp_path / "ref.log")) == len(all_evaluations(tmp_path / "ref.sqlite"))
    with open_store(tmp_path / "chaos.sqlite", create=False) as a, open_store(tmp_path / "ref.sqlite",
                                                                              create=False) as b:
        assert set(a.get_many(all_evaluations(tmp_path / "chaos.sqlite"))) == set(all_evaluations(tmp_path / "ref.sqlite"))
        objectives = list(a.study("quick").objectives)
        front_a = a.pareto_frame("quick")[["key", *objectives]].to_numpy()
        front_b = b.pareto_frame("quick")[["key", *objectives]].to_numpy()
    assert front_a.shape == front_b.shape and (front_a == front_b).all()


# -- dask: a worker killed mid-study ----------------------------------------------------------------
@pytest.mark.parametrize("allowed_failures", [3, 0], ids=["dask-resubmits", "dask-gives-up"])
def test_a_dask_worker_killed_mid_study_loses_nothing_completed(helpers, tmp_path, allowed_failures):
    """A real LocalCluster of two worker processes; one is SIGKILLed in the middle of a simulation.
    Dask resubmits its task and the study goes on (default), or, allowed no failure, gives up and
    the study stops with one line and resumes; either way it ends with the uninterrupted result,
    nothing stored before the kill is changed, and the resume simulates nothing stored."""
    distributed = pytest.importorskip("distributed")
    import dask

    stack = contextlib.ExitStack()
    stack.enter_context(dask.config.set({"distributed.scheduler.allowed-failures": allowed_failures}))
    path = study_file(tmp_path, "dask.sqlite", sleep_s=0.2, jobs=2)
    reference = run_cli(["study", str(study_file(tmp_path, "ref.sqlite", sleep_s=0.2, jobs=2)), "--quiet"],
                        tmp_path / "ref.log", tmp_path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        args = ["study", str(path), "--quiet", "--backend", "dask", "--scheduler", cluster.scheduler_address]
        proc = run_cli(args, tmp_path / "run1.log", tmp_path)
        workers = set(client.run(os.getpid).values())
        log = tmp_path / "sim.log"  # the workers' simulation log (they run with this process's environment)
        deadline = time.monotonic() + 120
        while True:
            assert proc.poll() is None, proc.communicate()[1]
            assert time.monotonic() < deadline, "timeout"
            events = helpers.read_log(log)
            last = {pid: event for event, pid, _ in events}
            running = [pid for pid, event in last.items() if event == "start" and pid in workers]
            if len(all_evaluations(tmp_path / "dask.sqlite")) >= 6 and running:
                break
            time.sleep(0.01)
        before = all_evaluations(tmp_path / "dask.sqlite")
        os.kill(running[0], signal.SIGKILL)  # a worker in the middle of a simulation
        out, err = proc.communicate(timeout=120)
        assert (proc.returncode == 0) == (allowed_failures > 0), err
        if proc.returncode != 0:  # stopped: one line, then the re-run resumes
            assert proc.returncode == 2 and err.count("\n") == 1 and "Traceback" not in err, err
            assert "re-run" in err
            stopped = err
            client.wait_for_workers(2, timeout=60)
            resumed_at = len(helpers.read_log(log))
            resume = run_cli(args, tmp_path / "run2.log", tmp_path)
            _, err = resume.communicate(timeout=120)
            assert resume.returncode == 0, err
    after = all_evaluations(tmp_path / "dask.sqlite")
    assert all(after[k] == x for k, x in before.items())
    if proc.returncode != 0:  # the re-run simulated nothing that was stored
        assert not {x for event, _, x in helpers.read_log(log)[resumed_at:] if event == "start"} & set(before.values())
    # (while the study goes on, dask itself may recompute results the dead worker held; their stored
    # evaluations stay as they were: checked above)
    again = {x for event, _, x in helpers.read_log(log)[len(events):] if event == "start"} & set(before.values())
    print(f"dask worker killed: the study {'went on' if proc.returncode == 0 else 'stopped: ' + stopped.strip()}; "
          f"{len(again)} of the {len(before)} designs stored before the kill were simulated again")
    stack.close()
    assert reference.wait(timeout=120) == 0
    same_result(tmp_path / "dask.sqlite", tmp_path / "ref.sqlite")
