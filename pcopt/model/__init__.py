"""Model description: catenary, pantograph and scenario as frozen dataclasses."""
from .builtins import builtin_catenary, builtin_pantograph, mirrored_droppers
from .catenary import Catenary, DampingDroppers, Irregularity, RayleighDamping, Span, StitchWire, Wire
from .overlap import Overlap
from .pantograph import Pantograph, PantographStage
from .scenario import KMH, LineLayout, Scenario

__all__ = ["Catenary", "Overlap", "DampingDroppers", "Irregularity", "RayleighDamping", "Span", "StitchWire", "Wire", "Pantograph", "PantographStage", "Scenario", "LineLayout", "KMH",
           "builtin_catenary", "builtin_pantograph", "mirrored_droppers"]
