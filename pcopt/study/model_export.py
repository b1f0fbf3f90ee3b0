"""A stored design written out as a model file, so that ``pcopt simulate FILE.toml`` runs the
simulation the study evaluated.

The models are the problem's own :meth:`Problem.evaluated_models` of the stored evaluation (for a
problem that tunes the static uplift per speed, with the uplift it stored), so the file
reproduces the stored run.
"""
from __future__ import annotations

import math

from ..errors import InputError
from ..model.toml_dump import dump


def design_model_text(problem, evaluation, speed_kmh: float, *, header: str = "") -> str:
    """Model-file TOML of the stored ``evaluation`` at ``speed_kmh`` (every field written out): the
    models :meth:`Problem.evaluated_models` rebuilds, so the file runs the stored simulation."""
    speeds = tuple(problem.speeds_kmh)
    if speeds and not any(math.isclose(speed_kmh, v) for v in speeds):
        raise InputError(field="--speed", reason=f"the study evaluated {[float(v) for v in speeds]} km/h "
                                                 f"(got {speed_kmh:g}); the stored run exists only at those")
    catenary, pantograph, scenario = problem.evaluated_models(evaluation, float(speed_kmh))
    text = dump(catenary=catenary, pantograph=pantograph, scenario=scenario)
    return "".join(f"# {line}\n" for line in header.splitlines()) + text
