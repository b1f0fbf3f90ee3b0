"""Dotted paths to the numeric fields of a model: ``catenary.contact_wire.tension``,
``pantograph.stages.head.mass``, ``catenary.dropper_lengths[3]``.

A path starts at ``catenary`` or ``pantograph``, follows dataclass fields, addresses a
pantograph stage by its name and an element of a tuple of numbers by ``[index]``. Only numeric
leaves (floats, ints; not booleans) are paths. :func:`replace_at` returns a new, re-validated
model with one leaf changed; :func:`numeric_paths` lists every valid path of a model, and a
path that does not exist is an :class:`InputError` naming the nearest valid ones.
"""
from __future__ import annotations

import dataclasses
import difflib
import re
from typing import Any, Iterator

from ..errors import InputError

ROOTS = ("catenary", "pantograph")
_INDEX = re.compile(r"^(?P<name>[A-Za-z_]\w*)\[(?P<index>\d+)\]$")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _children(obj: Any) -> Iterator[tuple[str, Any]]:
    """(segment, value) of the addressable children of a model object."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.name == "stages" and isinstance(value, tuple):
            for stage in value:
                yield f"stages.{stage.name}", stage
        elif isinstance(value, tuple) and value and all(_is_number(v) for v in value):
            for i, v in enumerate(value):
                yield f"{f.name}[{i}]", v
        else:
            yield f.name, value


def numeric_leaves(root_name: str, obj: Any) -> Iterator[tuple[str, float]]:
    """(path, value) of every numeric leaf below ``obj`` (a catenary or pantograph), paths prefixed by ``root_name``."""
    for segment, value in _children(obj):
        path = f"{root_name}.{segment}"
        if _is_number(value):
            yield path, float(value)
        elif dataclasses.is_dataclass(value):
            yield from numeric_leaves(path, value)


def numeric_paths(root_name: str, obj: Any) -> list[str]:
    """Every numeric leaf path below ``obj``, prefixed by ``root_name``."""
    return [path for path, _ in numeric_leaves(root_name, obj)]


def _unknown(path: str, valid: list[str]) -> InputError:
    near = difflib.get_close_matches(path, valid, n=3, cutoff=0.5)
    hint = f"; nearest: {', '.join(near)}" if near else f"; valid paths start with {', '.join(ROOTS)}"
    return InputError(field=path, reason=f"no such numeric model field{hint}")


def _replace(obj: Any, segments: list[str], value: float, path: str, valid: list[str]) -> Any:
    head, rest = segments[0], segments[1:]
    if head == "stages" and rest and hasattr(obj, "stages"):
        names = [s.name for s in obj.stages]
        if rest[0] not in names:
            raise _unknown(path, valid)
        stages = tuple(_replace(s, rest[1:], value, path, valid) if s.name == rest[0] else s for s in obj.stages)
        return dataclasses.replace(obj, stages=stages)
    match = _INDEX.match(head)
    name = match["name"] if match else head
    if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
        raise _unknown(path, valid)
    current = getattr(obj, name)
    if match:
        index = int(match["index"])
        if rest or not isinstance(current, tuple) or index >= len(current) or not _is_number(current[index]):
            raise _unknown(path, valid)
        new = current[:index] + (float(value),) + current[index + 1:]
    elif rest:
        if not dataclasses.is_dataclass(current):
            raise _unknown(path, valid)
        new = _replace(current, rest, value, path, valid)
    else:
        if not _is_number(current):
            raise _unknown(path, valid)
        new = int(round(value)) if isinstance(current, int) else float(value)
    return dataclasses.replace(obj, **{name: new})


def split_root(path: str) -> tuple[str, list[str]]:
    """(root, remaining segments) of ``path``; the root must be ``catenary`` or ``pantograph``."""
    segments = path.split(".")
    if segments[0] not in ROOTS or len(segments) < 2:
        raise InputError(field=path, reason=f"a model path starts with {' or '.join(ROOTS)} and names a field")
    return segments[0], segments[1:]


def replace_at(obj: Any, path: str, value: float) -> Any:
    """``obj`` (the model named by the path's root) with the leaf at ``path`` set to ``value``; the
    new model is validated on construction (an :class:`InputError` names the field)."""
    root, segments = split_root(path)
    valid = numeric_paths(root, obj)
    if path not in valid:
        raise _unknown(path, valid)
    try:
        return _replace(obj, segments, value, path, valid)
    except InputError as exc:
        if exc.field == path:
            raise
        raise InputError(field=path, reason=exc.reason) from None


def value_at(obj: Any, path: str) -> float:
    """The current value of the leaf at ``path`` in ``obj`` (the model named by the path's root)."""
    root, _ = split_root(path)
    leaves = dict(numeric_leaves(root, obj))
    if path not in leaves:
        raise _unknown(path, list(leaves))
    return leaves[path]
