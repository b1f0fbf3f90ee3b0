"""``pcopt study`` (run or resume a study file), ``pcopt show`` (studies in a store, text or JSON)
and ``pcopt export`` (one CSV row per evaluation)."""
from __future__ import annotations

import argparse
import json
import math
import sys

from ..errors import InputError


def add_parsers(subparsers) -> None:
    run = subparsers.add_parser("study", help="run or resume a study file",
                                description="Run a study, or resume it after an interruption; a finished study "
                                            "evaluates nothing and prints its result. A bare NAME that is not a file "
                                            "here is a study shipped with pcopt (e.g. quick, nsga2_160kmh).")
    run.add_argument("file", metavar="FILE.toml", help="study file, or the name of a shipped study")
    run.add_argument("--store", metavar="PATH", help="result store (SQLite file); default: [study] store")
    run.add_argument("--jobs", type=int, metavar="N", help="parallel simulations; default: [run] jobs")
    run.add_argument("--backend", choices=("loky", "dask"), help="where to run them; default: [run] backend (loky)")
    run.add_argument("--scheduler", metavar="ADDRESS", help="dask scheduler address, e.g. tcp://10.0.0.5:8786")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a study-file key (value read as TOML); repeatable")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=run_study_command)

    show = subparsers.add_parser("show", help="list the studies of a store with their Pareto fronts",
                                 description="Studies in a store: counts and Pareto front (objectives in problem units).")
    show.add_argument("store", metavar="STORE", help="result store (SQLite file)")
    show.add_argument("--study", metavar="NAME", help="only this study")
    show.add_argument("--json", action="store_true", help="print exactly one JSON object")
    show.set_defaults(func=run_show)

    export = subparsers.add_parser("export", help="export the evaluations of a study to CSV",
                                   description="One row per evaluation: key, status, feasible, generation, every "
                                               "variable, objective and constraint (then error, wall time, metrics).")
    export.add_argument("store", metavar="STORE", help="result store (SQLite file)")
    export.add_argument("--study", metavar="NAME", required=True, help="study to export")
    export.add_argument("--csv", metavar="FILE", required=True, help="CSV file to write, or - for standard output")
    export.set_defaults(func=run_export)


def run_study_command(args: argparse.Namespace) -> int:
    from ..study import format_report, load_study, resolve_study_file, run_study

    overrides = list(args.overrides)
    if args.jobs is not None:
        if args.jobs < 1:
            raise InputError(field="--jobs", reason=f"must be >= 1 (got {args.jobs})")
        overrides.append(f"run.jobs={args.jobs}")
    if args.backend is not None:
        overrides.append(f'run.backend="{args.backend}"')
    if args.scheduler is not None:
        overrides.append(f"run.scheduler={json.dumps(args.scheduler)}")
    if args.store is not None:
        overrides.append(f"study.store={json.dumps(args.store)}")
    spec = load_study(resolve_study_file(args.file), overrides)
    result = run_study(spec, progress=not args.quiet)
    print(format_report(result))
    return 0


def _open(path: str):
    from ..store import open_store

    return open_store(path, create=False)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def study_json(store, name: str, frame) -> dict:
    """One study as in ``pcopt show --json``; ``frame``: its :meth:`evaluations_frame`."""
    from ..store.frames import pareto_frame

    record = store.study(name)
    summary = store.summary(name)
    front = pareto_frame(frame, record.objectives)
    status = record.status
    if status == "running" and not store.writer_active(name):
        status = "interrupted"
    names_x = [v.name for v in record.variables]
    pareto = [{"key": row["key"], "x": {n: float(row[n]) for n in names_x},
               "objectives": {o: _finite(float(row[o])) for o in record.objectives}} for _, row in front.iterrows()]
    return {"name": record.name, "driver": record.driver, "status": status, "n_evaluations": summary.n_evaluations,
            "n_simulated": summary.n_simulated, "n_cached": summary.n_cached, "n_failed": summary.n_failed,
            "pareto": pareto}


def best_of(record, frame):
    """The best feasible design of a study (``frame``: its evaluations) whose driver minimised
    one objective, else None."""
    from ..driver import minimised_in
    from ..study.loop import best_design

    return best_design(frame, minimised_in(record))


def run_show(args: argparse.Namespace) -> int:
    with _open(args.store) as store:
        names = [s.name for s in store.studies()]
        if args.study is not None:
            if args.study not in names:
                raise InputError(field="--study", source=args.store, reason=f"no study {args.study!r}; studies: {names}")
            names = [args.study]
        frames = {n: store.evaluations_frame(n) for n in names}
        studies = [study_json(store, n, frames[n]) for n in names]
        best = {n: best_of(store.study(n), frames[n]) for n in names}  # text only: the JSON shape is documented
    if args.json:
        print(json.dumps({"studies": studies}))
        return 0
    if not studies:
        print(f"{args.store}: no studies")
    for s in studies:
        print(f"{s['name']}: driver {s['driver']}, {s['status']}; {s['n_evaluations']} evaluations "
              f"({s['n_simulated']} simulated, {s['n_cached']} cached, {s['n_failed']} failed); "
              f"Pareto front: {len(s['pareto'])} designs")
        if best[s["name"]] is not None:
            b = best[s["name"]]
            print(f"  best {b.objective}: {b.value:.4g} (design {b.key[:12]}, evaluation {b.evaluation})")
        for p in s["pareto"]:
            objs = "  ".join(f"{k}={v:.4g}" if v is not None else f"{k}=inf" for k, v in p["objectives"].items())
            print(f"  {p['key'][:12]}  {objs}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    with _open(args.store) as store:
        record = store.study(args.study)
        if record is None:
            raise InputError(field="--study", source=args.store,
                             reason=f"no study {args.study!r}; studies: {[s.name for s in store.studies()]}")
        frame = store.evaluations_frame(args.study)
    first = ["key", "status", "feasible", "generation", *[v.name for v in record.variables], *record.objectives,
             *record.constraints, "error", "wall_s"]
    frame = frame[first + [c for c in frame.columns if c not in first and c not in ("seq", "driver", "cached")]]
    if args.csv == "-":
        frame.to_csv(sys.stdout, index=False)
        return 0
    try:
        frame.to_csv(args.csv, index=False)
    except OSError as exc:
        raise InputError(field="--csv", source=args.csv, reason=f"cannot write: {exc.strerror}") from None
    print(f"{len(frame)} evaluations of {args.study!r} written to {args.csv}")
    return 0
