"""Target-mode uplift tuning: the mean lands in [target - 0.5 N, target] when it follows the uplift."""
from __future__ import annotations

import math

import pytest

from pcopt.problems.cp22_uplift import MAX_TUNING_RUNS, TARGET_TOLERANCE, run_on_target

TARGET = 76.208  # N, F_target(80 km/h)


def tune(mean_of_uplift):
    calls = []

    def run(uplift):
        calls.append(uplift)
        return mean_of_uplift(uplift)

    result, uplift, n_runs = run_on_target(run, lambda mean: mean, TARGET)
    assert n_runs == len(calls) and uplift == calls[-1] and result == mean_of_uplift(uplift)
    return result, n_runs


@pytest.mark.parametrize("mean_of_uplift, runs", [
    (lambda f: f, 1),  # a rigid wire: the mean is the uplift
    (lambda f: f + 0.49, 2),  # the benchmark at 80 km/h, 0.5 N above
    (lambda f: 0.95 * f + 3.0, 2),  # frame spring: slope below one
    (lambda f: 0.6 * f + 25.0, 3),  # far from slope one: the secant finishes it
    (lambda f: f + 2.0 * math.sin(f / 10.0), 2),  # mildly non-linear, 1.9 N off at first
])
def test_mean_lands_below_the_target(mean_of_uplift, runs):
    mean, n_runs = tune(mean_of_uplift)
    assert TARGET - 2 * TARGET_TOLERANCE <= mean <= TARGET
    assert n_runs == runs


def test_a_mean_that_ignores_the_uplift_stops_after_the_budget():
    mean, n_runs = tune(lambda f: 80.0)
    assert n_runs == MAX_TUNING_RUNS and mean == 80.0  # reported as it is; the Fm_high constraint says the rest
