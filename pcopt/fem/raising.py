"""The first contact of a pantograph raised to the wires (the "raising" force peak).

A separate short run from the same start point and with the same bundles as the main run, but
with the pantographs out of contact: every stage rigidly ``RAISING_GAP`` below its working
position (so each head is that far below its reference height), at rest, the static uplift
acting; the catenary at its static shape. The heads rise, strike their wires and settle; the
peak is the largest contact force of each head within ``RAISING_S`` of the start (raw and
low-passed as the main run's). Both values are *assumptions* (the study does not give its
raising gap): 50 mm is a pantograph raised close under the wire before contact, 1 s covers the
strike and the first rebounds at every speed we run.
"""
from __future__ import annotations

import numpy as np

from .bundles import Outputs, State
from .dynamics import integrate

RAISING_GAP = 0.05  # m below the working position at the start (assumption)
RAISING_S = 1.0  # s simulated (assumption)


def raising_forces(cat, scheme, drop, pans, pan, slack_at_rest: np.ndarray,
                   lift: np.ndarray | None) -> tuple[np.ndarray, int]:
    """(force of every contact pair, (n_rows, n_c) N; the step that ran away or -1) of the raising
    run. ``pan`` the PantographMatrices, ``lift`` (n_p,) or (n_p, n_s) m the base's rigid offset at
    the start (None: 0)."""
    n_p, n_s, n_c, n = len(pans.x0), pan.M.shape[0], len(pans.pair_pantograph), len(cat.q_static)
    n_steps = int(round(RAISING_S / scheme.dt))
    if pans.excited:  # the main run's base rows (it is always longer than RAISING_S)
        n_steps = min(n_steps, pans.base.shape[1] - 1)
    y0 = np.zeros((n_p, n_s)) if lift is None else np.broadcast_to(
        np.asarray(lift, float).reshape(n_p, -1), (n_p, n_s)).copy()
    y0 -= RAISING_GAP
    ya0 = np.empty_like(y0)
    for p in range(n_p):  # a consistent start acceleration: M a = f - K y (at rest)
        f = pan.force.copy()
        if pans.excited:
            f[0] += pans.base[p, 0, 0]
        if pans.rolled:
            f += pans.roll[p, 0, :, 0]
        ya0[p] = np.linalg.solve(pan.M, f - pan.K @ y0[p])
    run = State(u=np.zeros(n), v=np.zeros(n), a=np.zeros(n), y=y0, yv=np.zeros_like(y0), ya=ya0,
                active=np.zeros(n_c, dtype=bool), slack=slack_at_rest.copy(),
                stop=np.zeros((n_p, n_s), dtype=np.int64), extending=np.zeros((n_p, n_s), dtype=bool))
    n_d, n_sup = len(drop.contact_dof), len(cat.support_dofs)
    out = Outputs(force=np.zeros((n_steps + 1, n_c)), x=np.zeros((n_steps + 1, n_p)),
                  dropper=np.zeros((n_steps + 1, n_d)), uplift=np.zeros((n_steps + 1, n_sup)),
                  stage_travel=np.zeros((n_steps + 1, n_p, n_s)), stop_force=np.zeros((n_steps + 1, n_p, n_s)))
    bad = integrate(cat, scheme, drop, pans, run, out, n_steps)
    return out.force[: n_steps + 1], bad
