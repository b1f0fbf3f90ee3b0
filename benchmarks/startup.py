"""Start-up cost of the ``pcopt`` command: fresh processes against ``python -c pass``.

    python benchmarks/startup.py [--repeats 7]

Each case runs in a new interpreter from the repository root (the checkout's pcopt), with a
warm numba cache (one untimed run first). Prints the median wall time of each case, its ratio
to the ``python -c pass`` baseline measured in the same run, and for ``pcopt simulate --speed
300 --json`` the median of (process time - the wall_s it reports): the start-up a user pays on
top of the simulation. Also lists which heavy modules ``pcopt --help`` imports (none wanted).
Targets (issue 14): ``pcopt --help`` under 0.3 s; simulate within 0.5 s of its wall_s.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("numpy", "numba", "scipy", "scipy.signal", "pandas", "matplotlib", "sklearn", "pymoo", "dask", "tqdm",
         "joblib")
CASES = {"python -c pass": ["-c", "pass"],
         "pcopt --help": ["-m", "pcopt", "--help"],
         "pcopt --version": ["-m", "pcopt", "--version"],
         "pcopt simulate --speed 300 --json": ["-m", "pcopt", "simulate", "--speed", "300", "--json"]}
IMPORTED = ("import sys\nfrom pcopt.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            "print('\\n' + ' '.join(m for m in {heavy!r} if m in sys.modules))")


def timed(args: list[str]) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True)
    return time.perf_counter() - start, done.stdout


def heavy_imports(argv: list[str]) -> list[str]:
    code = IMPORTED.format(argv=argv, heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True).stdout
    return out.strip().splitlines()[-1].split() if out.strip() else []


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    for case in CASES.values():  # warm the numba cache and the OS file cache
        timed(case)
    times: dict[str, list[float]] = {name: [] for name in CASES}
    overhead = []
    for _ in range(args.repeats):  # interleaved, so that load changes hit every case alike
        for name, case in CASES.items():
            seconds, out = timed(case)
            times[name].append(seconds)
            if "simulate" in name:
                overhead.append(seconds - json.loads(out)["wall_s"])
    base = statistics.median(times["python -c pass"])
    print(f"fresh processes, median of {args.repeats}; baseline python -c pass = {base:.3f} s")
    print(f"{'case':<36}{'median s':>10}{'x baseline':>12}")
    for name, values in times.items():
        med = statistics.median(values)
        print(f"{name:<36}{med:10.3f}{med / base:12.1f}")
    print(f"pcopt simulate --speed 300 --json: process time - its wall_s = {statistics.median(overhead):.3f} s (median)")
    for argv in (["--help"], ["--version"]):
        print(f"heavy modules imported by pcopt {' '.join(argv)}: {' '.join(heavy_imports(argv)) or 'none'}")


if __name__ == "__main__":
    main()
