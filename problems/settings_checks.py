"""Checks shared by the problems' settings: errors addressed to the study file's ``[problem]`` keys."""
from __future__ import annotations

import math
from typing import Any

from pcopt.errors import InputError


def setting_error(field: str, reason: str) -> InputError:
    """An :class:`InputError` for the study-file key ``problem.<field>``."""
    return InputError(field=f"problem.{field}", reason=reason)


def finite_number(value: Any, field: str) -> float:
    """``value`` as a float; anything but a finite number (booleans included) is refused."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise setting_error(field, f"must be a finite number (got {value!r})")
    return float(value)
