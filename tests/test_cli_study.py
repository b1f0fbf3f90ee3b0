"""pcopt study / show / export: outputs, JSON shape, CSV columns, one-line errors."""
from __future__ import annotations

import csv
import json

import pytest

from pcopt.cli import main
from pcopt.store import open_store

STUDY = """
[study]
name = "bnh_nsga2"
store = "{store}"

[problem]
name = "bnh"

[driver]
name = "nsga2"
seed = 1
pop_size = 10
n_gen = 3
"""


@pytest.fixture
def finished(tmp_path, capsys):
    store = tmp_path / "store.sqlite"
    path = tmp_path / "bnh.toml"
    path.write_text(STUDY.format(store=store))
    assert main(["study", str(path)]) == 0
    out, err = capsys.readouterr()
    return path, store, out, err


def test_study_prints_front_and_progress(finished):
    _, _, out, err = finished
    assert "30/30" in err and "hits=0 failed=0 best f1=" in err  # tqdm bar on stderr
    assert "study 'bnh_nsga2' (finished)" in out and "30 evaluations: 30 simulated, 0 cached" in out
    lines = out.splitlines()
    n_front = int(lines[2].split()[2])  # "Pareto front: N designs"
    assert lines[3].split() == ["design", "f1", "f2", "feasible"] and len(lines) == 4 + n_front


def test_a_single_objective_run_reports_its_best_design(tmp_path, capsys):
    """PSSA minimising f2 of BNH: the report names the best feasible f2 and where it was found."""
    study = STUDY.format(store=tmp_path / "store.sqlite").replace('name = "bnh_nsga2"', 'name = "bnh_pssa"')
    study = study.replace('name = "nsga2"', 'name = "pssa"').replace("pop_size = 10\nn_gen = 3",
                                                                     'objective = "f2"\nn_particles = 6\nn_temperatures = 2')
    (tmp_path / "pssa.toml").write_text(study)
    assert main(["study", str(tmp_path / "pssa.toml")]) == 0
    out, err = capsys.readouterr()
    assert "best f2=" in err and "f1=" not in err  # the progress bar follows the minimised objective
    with open_store(tmp_path / "store.sqlite") as store:
        frame = store.evaluations_frame("bnh_pssa")
    feasible = frame[frame.feasible]
    best = feasible.f2.idxmin()
    position = list(frame.index).index(best) + 1
    line = next(line for line in out.splitlines() if line.startswith("best "))
    assert line == (f"best f2 (what the driver minimised): {feasible.f2.min():.4g}; design {frame.key[best][:12]}, "
                    f"evaluation {position} of {len(frame)}")
    assert len(frame) > 6
    assert main(["show", str(tmp_path / "store.sqlite")]) == 0
    assert f"  best f2: {feasible.f2.min():.4g} (design {frame.key[best][:12]}, evaluation {position})" in capsys.readouterr().out


def test_rerun_evaluates_nothing(finished, capsys):
    path, _, _, _ = finished
    assert main(["study", str(path), "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert "this run simulated 0" in out and err == ""


def test_show_json_shape(finished, capsys):
    _, store, _, _ = finished
    assert main(["show", str(store), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data) == ["studies"] and len(data["studies"]) == 1
    s = data["studies"][0]
    assert list(s) == ["name", "driver", "status", "n_evaluations", "n_simulated", "n_cached", "n_failed", "pareto"]
    assert (s["name"], s["driver"], s["status"], s["n_evaluations"], s["n_simulated"], s["n_cached"], s["n_failed"]) == \
        ("bnh_nsga2", "nsga2", "finished", 30, 30, 0, 0)
    assert s["pareto"] and all(list(p) == ["key", "x", "objectives"] for p in s["pareto"])
    assert set(s["pareto"][0]["x"]) == {"x1", "x2"} and set(s["pareto"][0]["objectives"]) == {"f1", "f2"}
    with open_store(store, create=False) as st:
        front = st.pareto_frame("bnh_nsga2")
    assert [p["key"] for p in s["pareto"]] == front.key.tolist()


def test_show_text_and_one_study(finished, capsys):
    _, store, _, _ = finished
    assert main(["show", str(store), "--study", "bnh_nsga2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("bnh_nsga2: driver nsga2, finished; 30 evaluations (30 simulated")


def test_export_csv(finished, tmp_path, capsys):
    _, store, _, _ = finished
    target = tmp_path / "out.csv"
    assert main(["export", str(store), "--study", "bnh_nsga2", "--csv", str(target)]) == 0
    rows = list(csv.DictReader(target.open()))
    assert len(rows) == 30
    assert list(rows[0])[:9] == ["key", "status", "feasible", "generation", "x1", "x2", "f1", "f2", "c1"]
    assert "c2" in rows[0] and {r["generation"] for r in rows} == {"0", "1", "2"}
    assert "30 evaluations" in capsys.readouterr().out


@pytest.mark.parametrize("argv,fragment", [
    (["show", "{tmp}/missing.sqlite"], "no store at"),
    (["show", "{store}", "--study", "nope"], "--study: no study 'nope'"),
    (["export", "{store}", "--study", "nope", "--csv", "{tmp}/x.csv"], "--study: no study 'nope'"),
    (["study", "{tmp}/nope.toml"], "FILE: no such study file"),
    (["study", "{study}", "--jobs", "0"], "--jobs: must be >= 1"),
    (["study", "{study}", "--set", "driver.pop_size=1"], "driver.pop_size: must be >= 4"),
    (["study", "{study}", "--set", "driver.seed=2"], "study.name: a study 'bnh_nsga2' with other settings"),
])
def test_errors_are_one_line(finished, tmp_path, capsys, argv, fragment):
    path, store, _, _ = finished
    argv = [a.format(tmp=tmp_path, store=store, study=path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err
    assert err.startswith(f"pcopt {argv[0]}: error: ")


def test_a_closed_pipe_ends_the_output_quietly(finished, tmp_path):
    """``pcopt export STORE --study S --csv - | head -1``: no traceback when the reader leaves early."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import pcopt

    _, store, _, _ = finished
    many = tmp_path / "many.sqlite"
    study = (tmp_path / "bnh.toml").read_text().replace(str(store), str(many)).replace("n_gen = 3", "n_gen = 60")
    (tmp_path / "many.toml").write_text(study)
    assert main(["study", str(tmp_path / "many.toml"), "--quiet"]) == 0
    env = dict(os.environ, PYTHONPATH=str(Path(pcopt.__file__).resolve().parent.parent))
    proc = subprocess.Popen([sys.executable, "-m", "pcopt", "export", str(many), "--study", "bnh_nsga2", "--csv", "-"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=tmp_path)
    proc.stdout.readline()
    proc.stdout.close()  # the reader goes away with most of the 600 rows (well over a pipe buffer) unread
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and "Traceback" not in err, err
