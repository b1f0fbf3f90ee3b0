"""The simulator's numba kernels at the command line: tell a cold on-disk cache (the first run
compiles for some 20-60 s) and load or compile them before a run's clock starts."""
from __future__ import annotations

import dataclasses
import sys
import time

COLD_NOTE = "compiling the simulator on first use (about 20-60 s; cached afterwards)"


def _entry_kernels():
    """The jitted functions the simulator calls from Python (the others are compiled into them)."""
    from ..fem import band, dynamics

    return (dynamics.integrate, band.cholesky, band.window_solve)


def cache_is_cold() -> bool | None:
    """True if some kernel has no compiled version in numba's on-disk cache for this source
    (so the next run compiles), False if all have one, None if it cannot be told."""
    try:
        return any(not kernel.signatures and not kernel._cache._cache_file._load_index()
                   for kernel in _entry_kernels())
    except (AttributeError, OSError):  # another numba layout: say nothing rather than guess
        return None


def announce_compilation(command: str) -> None:
    """One line on stderr when the next run will compile the simulator."""
    if cache_is_cold():
        print(f"pcopt {command}: {COLD_NOTE}", file=sys.stderr, flush=True)


def warm_up(command: str) -> float:
    """Load (or, on a cold cache, compile) every kernel a run calls, by a run of a 3-span line on
    a coarse mesh and time step; returns the seconds it took. Announces a cold cache first."""
    from ..errors import PcoptError
    from ..model import Scenario, builtin_catenary, builtin_pantograph
    from ..simulator import simulate

    announce_compilation(command)
    start = time.perf_counter()
    line = dataclasses.replace(builtin_catenary("en50318-2002"), n_spans=3)
    coarse = Scenario.at_kmh(200.0, dt=0.01, element_length=5.0, messenger_element_length=10.0, analysis_spans=(2, 2))
    try:
        simulate(line, builtin_pantograph("en50318-2002"), coarse)
    except PcoptError:  # the kernels ran (and are loaded) even if this crude run is rejected
        pass
    return time.perf_counter() - start
