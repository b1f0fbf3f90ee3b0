"""Start-up cost of the ``pcopt`` command: fresh processes against ``python -c pass``.

    python benchmarks/startup.py [--repeats 7] [--before OTHER_CHECKOUT]

Each case runs in a new interpreter from the repository root (that checkout's pcopt), with a
warm numba cache (one untimed run first). Prints the median wall time of each case and its
ratio to the ``python -c pass`` baseline measured in the same run, and for ``pcopt simulate
--speed 300 --json`` the median of (process time - the wall_s it reports): the start-up a user
pays on top of the simulation. ``--before`` times another checkout (e.g. ``git archive COMMIT``
unpacked) in the same run, interleaved, for a before/after table. Also lists the heavy modules
``pcopt --help`` imports. Targets (issue 14): ``pcopt --help`` under 0.3 s; simulate within
0.5 s of its own wall_s.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("numpy", "numba", "scipy", "scipy.signal", "pandas", "matplotlib", "sklearn", "pymoo", "dask", "tqdm",
         "joblib")
CASES = {"pcopt --help": ["-m", "pcopt", "--help"],
         "pcopt simulate --speed 300 --json": ["-m", "pcopt", "simulate", "--speed", "300", "--json"]}
BASELINE = ["-c", "pass"]
IMPORTED = ("import sys\nfrom pcopt.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            "print('HEAVY:', *[m for m in {heavy!r} if m in sys.modules])")


def timed(args: list[str], root: Path) -> tuple[float, str]:
    env = dict(os.environ, PYTHONPATH=str(root))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=root, env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, done.stdout


def heavy_imports(argv: list[str], root: Path) -> list[str]:
    code = IMPORTED.format(argv=argv, heavy=HEAVY)
    _, out = timed(["-c", code], root)
    return [line for line in out.splitlines() if line.startswith("HEAVY:")][-1].split()[1:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--before", type=Path, help="another checkout to time in the same run")
    args = parser.parse_args()
    roots = {"this": ROOT} if args.before is None else {"before": args.before.resolve(), "this": ROOT}
    for root in roots.values():  # warm the numba cache and the OS file cache
        for case in CASES.values():
            timed(case, root)
    base: list[float] = []
    times = {(label, name): [] for label in roots for name in CASES}
    overhead: dict[str, list[float]] = {label: [] for label in roots}
    jit: dict[str, list[float]] = {label: [] for label in roots}
    for _ in range(args.repeats):  # interleaved, so that load changes hit every case alike
        base.append(timed(BASELINE, ROOT)[0])
        for label, root in roots.items():
            for name, case in CASES.items():
                seconds, out = timed(case, root)
                times[label, name].append(seconds)
                if "simulate" in name:
                    run = json.loads(out)
                    overhead[label].append(seconds - run["wall_s"])
                    jit[label].append(run.get("jit_s", math.nan))
    baseline = statistics.median(base)
    print(f"fresh processes, median of {args.repeats}; baseline python -c pass = {baseline:.3f} s; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'checkout':<9}{'case':<36}{'median s':>10}{'x baseline':>12}")
    for (label, name), values in times.items():
        med = statistics.median(values)
        print(f"{label:<9}{name:<36}{med:10.3f}{med / baseline:12.1f}")
    for label in roots:
        loading = statistics.median(jit[label])
        print(f"{label:<9}simulate: process time - its wall_s = {statistics.median(overhead[label]):.3f} s"
              + (f" (of which jit_s, loading the kernels before the clock: {loading:.3f} s)" if math.isfinite(loading)
                 else " (its wall_s includes loading the kernels)"))
    for label, root in roots.items():
        print(f"{label:<9}heavy modules imported by pcopt --help: {' '.join(heavy_imports(['--help'], root)) or 'none'}")


if __name__ == "__main__":
    main()
