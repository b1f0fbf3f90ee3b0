"""Lumped-mass pantograph: a chain of masses from the roof up; the last one is the head."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import require


@dataclass(frozen=True, kw_only=True)
class PantographStage:
    """One lumped mass and the spring/damper that ties it to the stage below (the roof for the first)."""

    name: str  # e.g. "frame", "upper", "head"
    mass: float  # kg
    stiffness: float  # N/m
    damping: float  # N s/m

    def __post_init__(self) -> None:
        require(isinstance(self.mass, (int, float)) and math.isfinite(self.mass) and self.mass > 0,
                field=f"{self.name}.mass", reason=f"must be > 0 kg (got {self.mass!r})")
        require(isinstance(self.stiffness, (int, float)) and math.isfinite(self.stiffness) and self.stiffness >= 0,
                field=f"{self.name}.stiffness", reason=f"must be >= 0 N/m (got {self.stiffness!r})")
        require(isinstance(self.damping, (int, float)) and math.isfinite(self.damping) and self.damping >= 0,
                field=f"{self.name}.damping", reason=f"must be >= 0 N s/m (got {self.damping!r})")


@dataclass(frozen=True, kw_only=True)
class Pantograph:
    """A pantograph with ``stages`` ordered from the roof up (frame first, head last).

    The static uplift force (plus an optional aerodynamic force ``aero_coefficient * v^2``)
    acts upward on the first stage. Pantograph weight is taken as balanced by the
    mechanism: the uplift is the net upward force (assumption, as in EN 50318 models).
    """

    name: str
    stages: tuple[PantographStage, ...]
    static_uplift: float  # N
    aero_coefficient: float = 0.0  # N / (m/s)^2

    def __post_init__(self) -> None:
        require(len(self.stages) >= 1, field="stages", reason="at least one mass is needed")
        names = [s.name for s in self.stages]
        require(len(set(names)) == len(names), field="stages", reason=f"stage names repeat: {names}")
        require(isinstance(self.static_uplift, (int, float)) and math.isfinite(self.static_uplift)
                and self.static_uplift > 0, field="static_uplift", reason=f"must be > 0 N (got {self.static_uplift!r})")
        require(math.isfinite(self.aero_coefficient), field="aero_coefficient", reason="must be finite")

    @property
    def head(self) -> PantographStage:
        return self.stages[-1]

    def uplift_at(self, speed: float) -> float:
        """Upward force on the frame at ``speed`` (m/s), N."""
        return self.static_uplift + self.aero_coefficient * speed * speed
