"""Where a time step's time goes: cycle counters of the phases of dynamics.integrate.

``integrate(..., clock=np.zeros(len(PHASES), np.int64))`` adds the processor cycles spent in
each phase to ``clock[phase]`` (benchmarks/step_profile.py prints them); without ``clock`` the
counters are compiled away (``clock is None`` is decided at compile time).
"""
from __future__ import annotations

from .lazy import later, njit

PHASES = ("linear predictor (M p + C q, banded solve)", "pantograph predictors",
          "contact point, gap and response", "contact responses of a new element", "dropper stretch",
          "active set", "corrections added", "Newmark update", "pantograph updates", "recording")
SOLVE, PANTOGRAPH_PREDICTOR, CONTACT, NEW_ELEMENT, DROPPERS, ACTIVE_SET, CORRECTIONS, NEWMARK, \
    PANTOGRAPH_UPDATE, RECORDING = range(len(PHASES))


def _make_cycles():
    """The intrinsic reading the processor's time-stamp counter (llvm.readcyclecounter)."""
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def _cycles(typingctx):
        def codegen(context, builder, signature, args):
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(64), []),
                                                "llvm.readcyclecounter")
            return builder.call(fn, [])
        return types.int64(), codegen

    return _cycles


_cycles = later(_make_cycles)


@njit(cache=True)
def start(clock):
    """The counter now (0 when not timing)."""
    if clock is None:
        return 0
    return _cycles()


@njit(cache=True)
def lap(clock, phase, since):
    """Add the cycles since ``since`` to ``clock[phase]``; returns the counter now."""
    if clock is None:
        return since
    now = _cycles()
    clock[phase] += now - since
    return now
