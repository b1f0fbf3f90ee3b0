"""A stored design written out as a model file, so that ``pcopt simulate FILE.toml`` runs the
simulation the study evaluated.

The models come from the problem's own mapping ``problem.models(x, speed_kmh)``. A problem that
tunes the static uplift per speed (``catenary_pantograph22`` with ``uplift = "target"``) stores
the uplift it ended on as the metric ``static_uplift_<tag>``; that value replaces the first-run
uplift the mapping would give, so the file reproduces the stored run.
"""
from __future__ import annotations

import inspect
import math
from typing import Mapping, Sequence

from ..errors import InputError, PcoptError
from ..model.toml_dump import dump

UPLIFT_METRIC = "static_uplift_"


def speed_tag(speed_kmh: float) -> str:
    """``160kmh``, ``80p5kmh``: how the catenary problems name per-speed metrics."""
    return f"{speed_kmh:g}kmh".replace(".", "p")


def require_models(problem) -> None:
    """A PcoptError unless ``problem`` maps a design to models (``problem.models(x, speed_kmh)``)."""
    if not callable(getattr(problem, "models", None)):
        raise PcoptError(f"problem {problem.name!r} has no models(x, speed_kmh): its designs are not simulations")


def design_models(problem, x: Sequence[float], speed_kmh: float, metrics: Mapping[str, float]):
    """(catenary, pantograph, scenario) of stored design ``x`` as evaluated at ``speed_kmh``."""
    require_models(problem)
    x = tuple(float(v) for v in x)
    tuned = metrics.get(UPLIFT_METRIC + speed_tag(speed_kmh))
    catenary, pantograph, scenario = problem.models(x, float(speed_kmh))
    if tuned is not None and math.isfinite(tuned) and tuned != pantograph.static_uplift:
        if "uplift" not in inspect.signature(problem.models).parameters:
            raise PcoptError(f"problem {problem.name!r} stored a tuned uplift but models() cannot take it")
        catenary, pantograph, scenario = problem.models(x, float(speed_kmh), uplift=float(tuned))
    return catenary, pantograph, scenario


def design_model_text(problem, x: Sequence[float], speed_kmh: float, metrics: Mapping[str, float], *,
                      header: str = "") -> str:
    """Model-file TOML of stored design ``x`` at ``speed_kmh`` (every field written out)."""
    speeds = tuple(getattr(problem, "speeds_kmh", ()) or ())
    if speeds and not any(math.isclose(speed_kmh, v) for v in speeds):
        raise InputError(field="--speed", reason=f"the study evaluated {[float(v) for v in speeds]} km/h "
                                                 f"(got {speed_kmh:g}); the stored run exists only at those")
    catenary, pantograph, scenario = design_models(problem, x, speed_kmh, metrics)
    text = dump(catenary=catenary, pantograph=pantograph, scenario=scenario)
    return "".join(f"# {line}\n" for line in header.splitlines()) + text
