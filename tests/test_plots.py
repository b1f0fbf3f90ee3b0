"""Figures: the pure helpers (front, knee, hypervolume) and every figure writing a real PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pcopt.plots import design, history, pareto

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path: Path, *, min_bytes: int = 10_000) -> None:
    """``path`` is a PNG (signature, IHDR chunk) of a real figure, not an empty canvas."""
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 400 and height >= 300, (width, height)
    assert len(data) >= min_bytes, f"{path}: only {len(data)} bytes"


# ------------------------------------------------------------------ front and knee

def test_non_dominated_matches_pymoo():
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    values = np.random.default_rng(3).uniform(size=(200, 2))
    expected = NonDominatedSorting().do(values, only_non_dominated_front=True)
    assert set(np.flatnonzero(pareto.non_dominated(values))) == set(expected)


def test_knee_of_an_obvious_corner_and_of_a_convex_curve():
    assert pareto.knee_index(np.array([[10.0, 0.0], [0.0, 10.0], [1.0, 1.0], [5.0, 0.5]])) == 2
    # f2 = 1 - sqrt(f1): the distance to the chord is sqrt(f1) - f1, largest at f1 = 0.25
    f1 = np.linspace(0.0, 1.0, 41)
    front = np.column_stack([f1, 1.0 - np.sqrt(f1)])
    assert f1[pareto.knee_index(front)] == pytest.approx(0.25)


def test_knee_does_not_depend_on_the_units_of_an_objective():
    front = np.column_stack([np.linspace(0.0, 1.0, 30), (1.0 - np.linspace(0.0, 1.0, 30)) ** 3])
    scaled = front * np.array([1000.0, 0.01])
    assert pareto.knee_index(front) == pareto.knee_index(scaled)


def test_knee_of_a_concave_front_is_closest_to_utopia():
    # f2 = 1 - f1^2 bulges away from the utopia point; |(f1, f2)| is smallest at f1 = sqrt(1/2)
    f1 = np.linspace(0.0, 1.0, 101)
    front = np.column_stack([f1, 1.0 - f1 ** 2])
    assert f1[pareto.knee_index(front)] == pytest.approx(np.sqrt(0.5), abs=0.006)


def synthetic_evaluations(n: int = 120, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    f1 = rng.uniform(0.0, 20.0, n)
    f2 = 30.0 - 5.0 * np.sqrt(f1) + rng.exponential(4.0, n)
    status = np.where(rng.uniform(size=n) < 0.05, "failed", "ok")
    feasible = (rng.uniform(size=n) > 0.3) & (status == "ok")
    f1, f2 = np.where(status == "ok", f1, np.inf), np.where(status == "ok", f2, np.inf)
    return pd.DataFrame({"key": [f"{i:032x}" for i in range(n)], "status": status, "feasible": feasible,
                         "F_d": f1, "sigma": f2})


def test_front_is_feasible_and_non_dominated_and_knee_is_on_it():
    frame = synthetic_evaluations()
    front = pareto.pareto_front(frame, ["F_d", "sigma"])
    assert len(front) >= 3 and front["feasible"].all() and (front["status"] == "ok").all()
    feasible = frame[frame["feasible"]][["F_d", "sigma"]].to_numpy()
    for a, b in front[["F_d", "sigma"]].to_numpy():
        assert not np.any((feasible[:, 0] <= a) & (feasible[:, 1] <= b) & ((feasible[:, 0] < a) | (feasible[:, 1] < b)))
    assert pareto.knee_key(frame, ["F_d", "sigma"]) in set(front["key"])


# ------------------------------------------------------------------ history

def test_best_so_far_ignores_infeasible_and_starts_with_a_gap():
    curve = history.best_so_far(np.array([5.0, 1.0, 3.0, 0.5, 2.0]), np.array([False, False, True, False, True]))
    assert np.isnan(curve[:2]).all()
    assert curve[2:].tolist() == [3.0, 3.0, 2.0]


def test_incremental_hypervolume_equals_pymoo_on_the_whole_set():
    from pymoo.indicators.hv import HV

    rng = np.random.default_rng(5)
    values = rng.uniform(size=(150, 2)) ** 2
    feasible = rng.uniform(size=150) > 0.2
    reference = np.array([1.0, 1.0])
    curve = history.hypervolume_history(values, feasible, reference)
    assert np.all(np.diff(curve) >= -1e-12)
    for n in (10, 75, 150):
        inside = values[:n][feasible[:n] & np.all(values[:n] < reference, axis=1)]
        assert curve[n - 1] == pytest.approx(HV(ref_point=reference)(inside))


# ------------------------------------------------------------------ figures from data

def test_pareto_history_design_figures_from_synthetic_data(tmp_path):
    from pcopt.problem import Variable

    frame = synthetic_evaluations()
    pareto.plot_pareto(frame, ["F_d", "sigma"], tmp_path / "pareto.png", reference={"F_d": 12.0, "sigma": 30.0})
    traces = [history.StudyTrace.from_frame("a", frame, ["F_d", "sigma"], unit="N"),
              history.StudyTrace.from_frame("b", synthetic_evaluations(seed=1), ["F_d", "sigma"], unit="N")]
    history.plot_history(traces, tmp_path / "history.png")
    variables = [Variable(name=f"x{i}", lower=0.0, upper=10.0 ** i, unit="m") for i in range(6)]
    design.plot_design(variables, {"knee": [0.5 * 10.0 ** i for i in range(6)],
                                   "benchmark": [0.2 * 10.0 ** i for i in range(6)]}, tmp_path / "design.png")
    for name in ("pareto", "history", "design"):
        assert_png(tmp_path / f"{name}.png")


def test_an_unknown_image_format_is_an_input_error(tmp_path):
    from pcopt.errors import InputError

    with pytest.raises(InputError, match="must end in"):
        pareto.plot_pareto(synthetic_evaluations(), ["F_d", "sigma"], tmp_path / "front.jpeg2000")
