"""``uplift = "target"`` of the 22-parameter problem: the static uplift tuned per speed so that the
simulated mean contact force lands on the target, as overhead-line studies do (physics §1).

The mean force is not the static uplift: the frame spring (k_frame, N/m) pushes less as the wire
under the head rises or falls on average, and the dynamics add a little, so the benchmark at
80 km/h with F_static = F_target(v) runs 0.5 N above the target. In the EN 50367 AC window the
target is also the upper limit, so a mean "on the target" must be reached from below.

Rule (assumptions, fixed once for every design, speed and study):

* aim at ``F_target(v) - TARGET_TOLERANCE`` and accept a mean within ``TARGET_TOLERANCE`` of the
  aim, i.e. F_m in [F_target - 0.5 N, F_target]: the target met to 0.5 N (0.5 % of the force, far
  finer than a pantograph's uplift is set in service), never above it. The band is wide enough
  that one correction is enough as a rule (two simulations per speed); a 0.1 N band took three;
* the first run uses F_static = aim; the next one moves F_static by the error (the mean follows
  the uplift with a slope near 1); later runs use the secant slope of the last two, clipped to
  [0.5, 2];
* at most ``MAX_TUNING_RUNS`` simulations per speed. A design whose mean still misses the band
  (a contact-losing design whose mean is not linear in the uplift) keeps its last run, and the
  ``Fm_*`` constraints report what that run did: nothing is forced.
"""
from __future__ import annotations

from typing import Callable

TARGET_TOLERANCE = 0.25  # N: aim 0.25 N below the target, accept +-0.25 N around the aim
MAX_TUNING_RUNS = 4  # simulations per speed, at most
SLOPE_RANGE = (0.5, 2.0)  # d F_m / d F_static accepted from the secant


def run_on_target(run: Callable[[float], object], mean_of: Callable[[object], float], target: float):
    """``run(uplift)`` repeated, tuning ``uplift`` (N) until ``mean_of(result)`` is in
    [target - 2 TARGET_TOLERANCE, target]. Returns (result, uplift, number of runs)."""
    aim = target - TARGET_TOLERANCE
    uplift = aim
    result = run(uplift)
    mean = mean_of(result)
    previous = None
    n_runs = 1
    while abs(mean - aim) > TARGET_TOLERANCE and n_runs < MAX_TUNING_RUNS:
        slope = 1.0
        if previous is not None and previous[0] != uplift:
            slope = min(max((mean - previous[1]) / (uplift - previous[0]), SLOPE_RANGE[0]), SLOPE_RANGE[1])
        previous = (uplift, mean)
        uplift = uplift + (aim - mean) / slope
        result = run(uplift)
        mean = mean_of(result)
        n_runs += 1
    return result, uplift, n_runs
