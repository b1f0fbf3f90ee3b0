"""Model objects to TOML text (every field written out, with units); :func:`pcopt.model.toml_io.loads`
reads it back equal. ``python -m pcopt.model.toml_io NAME`` prints a built-in to start a model file."""
from __future__ import annotations

import dataclasses
import json
from typing import Any

from .catenary import Catenary
from .pantograph import Pantograph, PantographStage
from .scenario import Scenario

UNITS = {"span_length": "m", "encumbrance": "m", "dropper_positions": "m from the span start",
         "dropper_lengths": "m", "presag": "m, positive down", "dropper_stiffness": "N/m", "dropper_axial_stiffness": "N (EA)",
         "dropper_mass_per_length": "kg/m", "clamp_mass_contact": "kg", "clamp_mass_messenger": "kg",
         "steady_arm_stiffness": "N/m", "steady_arm_mass": "kg", "messenger_support_stiffness": "N/m",
         "messenger_support_mass": "kg", "tension_efficiency": "eta: tension at rest = eta T",
         "mass_per_length": "kg/m", "tension": "N", "bending_stiffness": "N m^2 (EI)", "alpha": "1/s", "beta": "s",
         "static_uplift": "N", "aero_coefficient": "N/(m/s)^2", "mass": "kg", "stiffness": "N/m", "damping": "N s/m",
         "stop_clearance_up": "m of extension from the working position to the upper stop",
         "stop_clearance_down": "m of compression from the working position to the lower stop",
         "stop_stiffness": "N/m, both stops", "damping_extension": "N s/m while the stage extends",
         "damping_compression": "N s/m while the stage compresses"}
# optional pantograph-stage fields written as a commented line when unset (what leaving them out means)
UNSET = {"stop_clearance_up": "no upper stop", "stop_clearance_down": "no lower stop",
         "stop_stiffness": "none (must be given with a clearance)", "damping_extension": "the symmetric damping",
         "damping_compression": "the symmetric damping"}


def dump(*, catenary: Catenary | None = None, pantograph: Pantograph | None = None,
         scenario: Scenario | None = None) -> str:
    """TOML text of the given objects, every field written out; :func:`pcopt.model.toml_io.loads` reads it back equal."""
    lines = ["# pcopt model file: SI units (m, N, kg, s) except scenario.speed_kmh (km/h)."]
    if catenary is not None:
        _write_table(lines, "catenary", catenary)
    if pantograph is not None:
        _write_table(lines, "pantograph", pantograph)
    if scenario is not None:
        lines += ["", "[scenario]", f"speed_kmh = {_toml_value(scenario.speed_kmh)}"]
        lines += [f"{f.name} = {_toml_value(getattr(scenario, f.name))}" for f in dataclasses.fields(scenario)
                  if f.name != "speed" and getattr(scenario, f.name) is not None]
    return "\n".join(lines) + "\n"


def _write_table(lines: list[str], header: str, obj: Any, array: bool = False) -> None:
    lines += ["", f"[[{header}]]" if array else f"[{header}]"]
    later = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is None:
            if isinstance(obj, PantographStage) and f.name in UNSET:
                lines.append(f"# {f.name} =  # {UNITS[f.name]}; unset: {UNSET[f.name]}")
            continue
        if dataclasses.is_dataclass(value) or (isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0])):
            later.append((f.name, value))
        else:
            unit = UNITS.get(f.name)
            lines.append(f"{f.name} = {_toml_value(value)}" + (f"  # {unit}" if unit else ""))
    for name, value in later:
        for item in value if isinstance(value, tuple) else (value,):
            _write_table(lines, f"{header}.{name}", item, array=isinstance(value, tuple))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")
