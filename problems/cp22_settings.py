"""Variables and settings of the 22-parameter problem (:mod:`catenary_pantograph22`).

Variable names (units): ``d1..d5`` dropper lengths (m) and ``L1..L5`` dropper spacings (m),
support to mid-span, mirrored about mid-span; ``T_cw``, ``T_mw`` contact and messenger wire
tensions (N); ``F_static`` static uplift (N); pantograph ``m_*`` masses (kg), ``c_*`` dampings
(N s/m), ``k_*`` stiffnesses (N/m) of the ``frame`` (roof side, physics m1/c1/k1), ``upper``
(m2/c2/k2) and ``head`` (m3/c3/k3) stages.

Default bounds (no bounds were published; chosen as a designer would defend them, all
overridable in ``[problem.bounds]``): dropper lengths +-8 cm around the benchmark (beyond that
the contact wire leaves any sane height band); spacings 2-7.5 m before normalisation (the
optimised designs reported 2-7 m); contact wire 16-35 kN (optimised designs reached 32-33 kN,
within what a 150 mm^2 CuMg wire carries), messenger 10-22 kN; static uplift 60-140 N (admits
the target mean force 0.00097 v^2 + 70 up to 268 km/h); masses, dampings and stiffnesses
about +-50 % around the benchmark with masses not below 3 kg; the upper-stage damping, 0.1
N s/m in the benchmark, ranges over 0-10 N s/m.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from pcopt.errors import InputError
from pcopt.evaluation import Variable

from .settings_checks import finite_number, setting_error

# name: (benchmark value, default lower, default upper, unit, resolution)
VARIABLES: dict[str, tuple[float, float, float, str, float]] = {
    "d1": (1.017, 0.94, 1.10, "m", 1e-3), "d2": (0.896, 0.82, 0.98, "m", 1e-3),
    "d3": (0.810, 0.73, 0.89, "m", 1e-3), "d4": (0.758, 0.68, 0.84, "m", 1e-3),
    "d5": (0.741, 0.66, 0.82, "m", 1e-3),
    "L1": (4.5, 2.0, 7.5, "m", 1e-2), "L2": (5.75, 2.0, 7.5, "m", 1e-2), "L3": (5.75, 2.0, 7.5, "m", 1e-2),
    "L4": (5.75, 2.0, 7.5, "m", 1e-2), "L5": (5.75, 2.0, 7.5, "m", 1e-2),
    "T_cw": (22e3, 16e3, 35e3, "N", 10.0), "T_mw": (16e3, 10e3, 22e3, "N", 10.0),
    "F_static": (95.0, 60.0, 140.0, "N", 0.1),
    "m_frame": (6.0, 3.0, 9.0, "kg", 0.01), "m_upper": (9.0, 4.5, 13.5, "kg", 0.01),
    "m_head": (7.5, 3.0, 11.0, "kg", 0.01),
    "c_frame": (100.0, 50.0, 150.0, "N s/m", 0.1), "c_upper": (0.1, 0.0, 10.0, "N s/m", 0.01),
    "c_head": (45.0, 20.0, 70.0, "N s/m", 0.1),
    "k_frame": (160.0, 80.0, 240.0, "N/m", 1.0), "k_upper": (15500.0, 8000.0, 23000.0, "N/m", 10.0),
    "k_head": (7000.0, 3500.0, 10500.0, "N/m", 10.0),
}
BASELINE = {name: spec[0] for name, spec in VARIABLES.items()}
HALF_SPAN = 27.5  # m: the spacings L1..L5 are scaled to sum to it
ENCUMBRANCE = 1.2  # m, of the benchmark catenary: droppers must be shorter
UPLIFT_MODES = ("variable", "target")
KNOWN = ("speeds_kmh", "weights", "constraints", "filter_hz", "bounds", "variables", "uplift", "height_band_mm",
         "wave_screen")


_err = setting_error
_number = finite_number


def number_list(value: Any, field: str, *, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise _err(field, f"must be a non-empty list of numbers (got {value!r})")
    numbers = tuple(_number(v, f"{field}[{i}]") for i, v in enumerate(value))
    if length is not None and len(numbers) != length:
        raise _err(field, f"needs {length} values (got {len(numbers)})")
    return numbers


def active_names(settings: Mapping[str, Any], uplift: Any) -> tuple[str, ...]:
    """The design variables of this study, in the canonical order."""
    chosen = settings.get("variables")
    if chosen is None:
        names = list(VARIABLES)
    else:
        if not isinstance(chosen, list) or not chosen or not all(isinstance(n, str) for n in chosen):
            raise _err("variables", f"must be a non-empty list of variable names (got {chosen!r})")
        unknown = [n for n in chosen if n not in VARIABLES]
        if unknown:
            raise _err("variables", f"unknown variable {unknown[0]!r}; known: {list(VARIABLES)}")
        if len(set(chosen)) != len(chosen):
            raise _err("variables", "names repeat")
        names = [n for n in VARIABLES if n in chosen]
    if uplift != "variable" and "F_static" in names:
        if chosen is not None:
            raise _err("variables", f"F_static cannot be a variable with uplift = {uplift!r}")
        names.remove("F_static")
    return tuple(names)


def build_variables(names: tuple[str, ...], bounds: Any) -> tuple[Variable, ...]:
    """Variables with the default bounds, overridden by ``[problem.bounds]``, checked for the model."""
    bounds = {} if bounds is None else bounds
    if not isinstance(bounds, dict):
        raise _err("bounds", "must be a table of name = [lower, upper]")
    for name in bounds:
        if name not in VARIABLES:
            raise _err(f"bounds.{name}", f"unknown variable; known: {list(VARIABLES)}")
        if name not in names:
            raise _err(f"bounds.{name}", "is not a design variable of this study (see problem.variables / uplift)")
    variables = []
    for name in names:
        _, lower, upper, unit, resolution = VARIABLES[name]
        if name in bounds:
            lower, upper = number_list(bounds[name], f"bounds.{name}", length=2)
        if lower >= upper:
            raise _err(f"bounds.{name}", f"lower bound {lower:g} must be below upper bound {upper:g} {unit}")
        _check_admissible(name, lower, upper)
        variables.append(Variable(name=name, lower=lower, upper=upper, unit=unit, resolution=resolution))
    return tuple(variables)


def _check_admissible(name: str, lower: float, upper: float) -> None:
    """Bounds the model cannot accept (the wave-speed and uplift checks need the speeds: see the problem)."""
    field = f"bounds.{name}"
    strictly_positive = name[0] in "dLTmF"
    if strictly_positive and lower <= 0:
        raise _err(field, f"lower bound must be > 0 (got {lower:g})")
    if lower < 0:
        raise _err(field, f"lower bound must be >= 0 (got {lower:g})")
    if name[0] == "d" and upper >= ENCUMBRANCE:
        raise _err(field, f"a dropper of {upper:g} m is not shorter than the encumbrance {ENCUMBRANCE} m")
