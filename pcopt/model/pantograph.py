"""Lumped-mass pantograph: a chain of masses from the roof up; the last one is the head."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import require


@dataclass(frozen=True, kw_only=True)
class PantographStage:
    """One lumped mass and the spring/damper that ties it to the stage below (the roof for the first).

    Optional non-linearities of that link (all off by default): a bump stop that engages when
    the stage's travel relative to the stage below, measured from the static working position
    (the head pressing its static uplift on the contact wire at support height), exceeds
    ``stop_clearance_up`` (extension) or ``stop_clearance_down`` (compression), pushing back with
    ``stop_stiffness`` times the excess; and a damper with its own coefficient when the stage
    extends (relative velocity up) or compresses (None: the symmetric ``damping``).
    """

    name: str  # e.g. "frame", "upper", "head"
    mass: float  # kg
    stiffness: float  # N/m
    damping: float  # N s/m
    stop_clearance_up: float | None = None  # m of extension before the upper stop, None = no stop
    stop_clearance_down: float | None = None  # m of compression before the lower stop, None = no stop
    stop_stiffness: float | None = None  # N/m, both stops (required with a clearance)
    damping_extension: float | None = None  # N s/m while the stage extends, None = damping
    damping_compression: float | None = None  # N s/m while the stage compresses, None = damping

    def __post_init__(self) -> None:
        require(isinstance(self.mass, (int, float)) and math.isfinite(self.mass) and self.mass > 0,
                field=f"{self.name}.mass", reason=f"must be > 0 kg (got {self.mass!r})")
        require(isinstance(self.stiffness, (int, float)) and math.isfinite(self.stiffness) and self.stiffness >= 0,
                field=f"{self.name}.stiffness", reason=f"must be >= 0 N/m (got {self.stiffness!r})")
        require(isinstance(self.damping, (int, float)) and math.isfinite(self.damping) and self.damping >= 0,
                field=f"{self.name}.damping", reason=f"must be >= 0 N s/m (got {self.damping!r})")
        for key in ("stop_clearance_up", "stop_clearance_down"):
            value = getattr(self, key)
            require(value is None or (_number(value) and value > 0), field=f"{self.name}.{key}",
                    reason=f"must be > 0 m, or left out for no stop (got {value!r})")
        require(self.stop_stiffness is None or (_number(self.stop_stiffness) and self.stop_stiffness > 0),
                field=f"{self.name}.stop_stiffness", reason=f"must be > 0 N/m (got {self.stop_stiffness!r})")
        require(self.stop_stiffness is not None or not self.has_stops, field=f"{self.name}.stop_stiffness",
                reason="is required when stop_clearance_up or stop_clearance_down is given")
        for key in ("damping_extension", "damping_compression"):
            value = getattr(self, key)
            require(value is None or (_number(value) and value >= 0), field=f"{self.name}.{key}",
                    reason=f"must be >= 0 N s/m, or left out for the symmetric damping (got {value!r})")

    @property
    def has_stops(self) -> bool:
        return self.stop_clearance_up is not None or self.stop_clearance_down is not None

    @property
    def clearances(self) -> tuple[float, float]:
        """(up, down) clearances in m; inf where there is no stop."""
        up, down = self.stop_clearance_up, self.stop_clearance_down
        return (math.inf if up is None else float(up)), (math.inf if down is None else float(down))

    @property
    def directional_damping(self) -> tuple[float, float]:
        """(extension, compression) damping coefficients, N s/m."""
        ext, comp = self.damping_extension, self.damping_compression
        return (self.damping if ext is None else ext), (self.damping if comp is None else comp)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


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
    lateral_offset: float = 0.0  # m, head's lateral position from the base's roll axis (+ left); sees z + alpha y

    def __post_init__(self) -> None:
        require(_number(self.lateral_offset) and abs(self.lateral_offset) <= 5.0, field="lateral_offset",
                reason=f"must be a finite number of m within [-5, 5] (got {self.lateral_offset!r})")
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
