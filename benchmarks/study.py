"""The figure that sums issue 14 up: evaluations per hour of two shipped studies, this checkout
against a baseline commit, measured in one run.

    python benchmarks/study.py [--baseline REV] [--repeats 1] [--jobs 2]

``nsga2_160kmh`` at 200 evaluations and ``pssa_80_160kmh`` at 100 (``driver.max_evaluations``),
each on ``--jobs`` loky workers into a fresh store, through ``python -m pcopt study`` of each
checkout: this working tree as it is, and ``--baseline`` exported with ``git archive`` into a
temporary folder (both on PYTHONPATH with the same venv, so the libraries are the same). Each
checkout's numba cache is warmed by one untimed ``pcopt simulate`` first. Runs alternate
baseline / this checkout, study by study; with ``--repeats`` the medians are printed. Figures:
wall time and evaluations per hour (the issue's measure), the CPU time of the study and its
workers per evaluation (less sensitive to other load on shared cores), and the ratios this /
baseline. Goal (issue 14): >= 2x evaluations per hour on each study.

Default baseline: ``f3e9d91``, the commit every branch of the issue-14 work forked from (the
first commit naming the issue, ``e3e492a`` with ``benchmarks/startup.py``, is its child; the
uplift prediction ``0609205`` came later, on ``403e82a``, which holds none of the issue's work).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BASELINE = "f3e9d91"
STUDIES = {"nsga2_160kmh": 200, "pssa_80_160kmh": 100}  # study -> evaluations


def export(rev: str, into: Path) -> Path:
    """``git archive rev`` unpacked into ``into``."""
    archive = into / "baseline.tar"
    with archive.open("wb") as out:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev], stdout=out, check=True)
    tree = into / "baseline"
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    archive.unlink()
    return tree


def pcopt(tree: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(tree))
    return subprocess.run([sys.executable, "-m", "pcopt", *args], cwd=tree, env=env, capture_output=True, text=True)


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_study(tree: Path, study: str, evaluations: int, jobs: int, scratch: Path) -> dict:
    """One study of ``tree`` into a fresh store: wall s, CPU s (study and workers) and evaluations."""
    store = Path(tempfile.mkdtemp(dir=scratch)) / "study.sqlite"
    cpu, start = children_cpu(), time.perf_counter()
    done = pcopt(tree, "study", str(tree / "studies" / f"{study}.toml"), "--store", str(store), "--jobs", str(jobs),
                 "--backend", "loky", "--set", f"driver.max_evaluations={evaluations}", "--quiet")
    wall, cpu = time.perf_counter() - start, children_cpu() - cpu
    if done.returncode != 0:
        raise SystemExit(f"{tree}: pcopt study {study} failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    shown = pcopt(tree, "show", str(store), "--json")
    n = json.loads(shown.stdout)["studies"][0]["n_evaluations"]
    return {"wall_s": wall, "cpu_s": cpu, "n": n, "per_hour": 3600.0 * n / wall, "cpu_per_eval": cpu / n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, metavar="REV", help="commit to compare against")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--studies", default=",".join(STUDIES), help="comma-separated subset")
    args = parser.parse_args()
    studies = [s for s in args.studies.split(",") if s]
    unknown = [s for s in studies if s not in STUDIES]
    if unknown:
        raise SystemExit(f"--studies: unknown {unknown}; known: {list(STUDIES)}")
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.baseline], capture_output=True,
                         text=True, check=True).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="pcopt-study-bench-") as tmp:
        scratch = Path(tmp)
        trees = {f"baseline {rev}": export(rev, scratch), "this checkout": ROOT}
        for label, tree in trees.items():  # numba caches warm, untimed
            warm = pcopt(tree, "simulate", "--speed", "160")
            if warm.returncode != 0:
                raise SystemExit(f"{label}: pcopt simulate failed:\n{warm.stderr[-2000:]}")
        results = {(label, s): [] for label in trees for s in studies}
        for _ in range(args.repeats):
            for study in studies:
                for label, tree in trees.items():
                    r = run_study(tree, study, STUDIES[study], args.jobs, scratch)
                    results[label, study].append(r)
                    print(f"  {study:16s} {label:18s} {r['n']:4d} evaluations  {r['wall_s']:7.1f} s wall  "
                          f"{r['cpu_s']:7.1f} s CPU", flush=True)
    print(f"\n{'study':16s} {'checkout':18s} {'evals':>5s} {'wall s':>8s} {'evals/h':>8s} {'CPU s/eval':>10s}")
    for study in studies:
        medians = {}
        for label in trees:
            rows = results[label, study]
            medians[label] = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
            m = medians[label]
            print(f"{study:16s} {label:18s} {m['n']:5.0f} {m['wall_s']:8.1f} {m['per_hour']:8.0f} {m['cpu_per_eval']:10.3f}")
        base, this = (medians[label] for label in trees)
        print(f"{study:16s} {'ratio this/base':18s} {'':5s} {'':8s} {this['per_hour'] / base['per_hour']:7.2f}x "
              f"{base['cpu_per_eval'] / this['cpu_per_eval']:9.2f}x  (CPU: evaluations per CPU-second)")
    print(f"\n{args.jobs} loky jobs; median of {args.repeats} run(s) each; load average now "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
