"""Catenary description: frozen, keyword-only, validated on construction. SI units."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import InputError, require


@dataclass(frozen=True, kw_only=True)
class RayleighDamping:
    """Rayleigh damping C = alpha M + beta K of one component group."""

    alpha: float  # 1/s
    beta: float  # s

    def __post_init__(self) -> None:
        require(math.isfinite(self.alpha) and self.alpha >= 0, field="alpha", reason=f"must be >= 0 (got {self.alpha})")
        require(math.isfinite(self.beta) and self.beta >= 0, field="beta", reason=f"must be >= 0 (got {self.beta})")


@dataclass(frozen=True, kw_only=True)
class Wire:
    """A tensioned wire modelled as an Euler-Bernoulli beam with geometric stiffness."""

    mass_per_length: float  # kg/m
    tension: float  # N (nominal, before tensioning-device efficiency)
    bending_stiffness: float  # EI, N m^2
    damping: RayleighDamping | None = None  # None: the catenary-wide damping

    def __post_init__(self) -> None:
        _positive(self.mass_per_length, "mass_per_length", "kg/m")
        _positive(self.tension, "tension", "N")
        require(math.isfinite(self.bending_stiffness) and self.bending_stiffness >= 0,
                field="bending_stiffness", reason=f"must be >= 0 N m^2 (got {self.bending_stiffness})")

    def wave_speed(self, efficiency: float = 1.0) -> float:
        """Free transverse wave speed sqrt(T / rho), m/s."""
        return math.sqrt(efficiency * self.tension / self.mass_per_length)


@dataclass(frozen=True, kw_only=True)
class Catenary:
    """A simple catenary of ``n_spans`` equal spans between supports.

    Dropper geometry is given per span (mirrored spans are written out in full). Either
    ``dropper_lengths`` (m, unstretched) or ``presag`` (m, contact-wire sag below the
    support height at each dropper, positive down) is given; with ``presag`` the
    lengths are designed by :func:`pcopt.fem.static.design_dropper_lengths`.
    """

    name: str
    span_length: float  # m
    n_spans: int
    encumbrance: float  # m, messenger height above the contact wire at a support
    dropper_positions: tuple[float, ...]  # m from the start of the span
    contact_wire: Wire
    messenger_wire: Wire
    dropper_lengths: tuple[float, ...] | None = None  # m
    presag: tuple[float, ...] | None = None  # m, positive down
    dropper_stiffness: float | None = None  # N/m (used when given)
    dropper_axial_stiffness: float | None = None  # EA, N: stiffness EA / length otherwise
    dropper_mass_per_length: float = 0.0  # kg/m, split to the two ends
    clamp_mass_contact: float = 0.0  # kg, at the contact wire end of each dropper
    clamp_mass_messenger: float = 0.0  # kg, at the messenger end of each dropper
    steady_arm_stiffness: float = 300.0  # N/m, contact wire support
    steady_arm_mass: float = 0.0  # kg
    messenger_support_stiffness: float = 50e3  # N/m
    messenger_support_mass: float = 0.0  # kg
    damping: RayleighDamping = field(default_factory=lambda: RayleighDamping(alpha=0.0125, beta=1e-4))
    dropper_damping: RayleighDamping | None = None  # None: the catenary-wide damping
    tension_efficiency: float = 1.0  # eta: wire tension at rest is eta * T (tensioning device)
    tension_only_droppers: bool = True  # False: droppers also push (a bilateral spring), for comparison

    def __post_init__(self) -> None:
        require(bool(self.name), field="name", reason="must not be empty")
        _positive(self.span_length, "span_length", "m")
        require(isinstance(self.n_spans, int) and self.n_spans >= 1, field="n_spans",
                reason=f"must be a whole number >= 1 (got {self.n_spans!r})")
        _positive(self.encumbrance, "encumbrance", "m")
        require(len(self.dropper_positions) >= 1, field="dropper_positions", reason="at least one dropper is needed")
        previous = 0.0
        for i, x in enumerate(self.dropper_positions):
            require(math.isfinite(x) and 0.0 < x < self.span_length, field=f"dropper_positions[{i}]",
                    reason=f"{x} m is outside the span (0, {self.span_length}) m")
            require(x > previous or i == 0, field=f"dropper_positions[{i}]",
                    reason=f"positions must increase ({x} m after {previous} m)")
            previous = x
        n = len(self.dropper_positions)
        if (self.dropper_lengths is None) == (self.presag is None):
            raise InputError(field="dropper_lengths", reason="give exactly one of dropper_lengths and presag")
        if self.dropper_lengths is not None:
            require(len(self.dropper_lengths) == n, field="dropper_lengths",
                    reason=f"{len(self.dropper_lengths)} lengths for {n} droppers")
            for i, d in enumerate(self.dropper_lengths):
                require(math.isfinite(d) and d > 0, field=f"dropper_lengths[{i}]", reason=f"must be > 0 m (got {d})")
                require(d < self.encumbrance, field=f"dropper_lengths[{i}]",
                        reason=f"{d} m is not shorter than the encumbrance {self.encumbrance} m")
        if self.presag is not None:
            require(len(self.presag) == n, field="presag", reason=f"{len(self.presag)} values for {n} droppers")
            for i, s in enumerate(self.presag):
                require(math.isfinite(s) and abs(s) < self.encumbrance, field=f"presag[{i}]",
                        reason=f"{s} m is not a sane pre-sag for encumbrance {self.encumbrance} m")
        if (self.dropper_stiffness is None) == (self.dropper_axial_stiffness is None):
            raise InputError(field="dropper_stiffness", reason="give exactly one of dropper_stiffness and dropper_axial_stiffness")
        if self.dropper_stiffness is not None:
            _positive(self.dropper_stiffness, "dropper_stiffness", "N/m")
        if self.dropper_axial_stiffness is not None:
            _positive(self.dropper_axial_stiffness, "dropper_axial_stiffness", "N")
        for name in ("dropper_mass_per_length", "clamp_mass_contact", "clamp_mass_messenger",
                     "steady_arm_mass", "messenger_support_mass"):
            value = getattr(self, name)
            require(math.isfinite(value) and value >= 0, field=name, reason=f"must be >= 0 (got {value})")
        _positive(self.steady_arm_stiffness, "steady_arm_stiffness", "N/m")
        _positive(self.messenger_support_stiffness, "messenger_support_stiffness", "N/m")
        require(math.isfinite(self.tension_efficiency) and 0.5 <= self.tension_efficiency <= 1.5,
                field="tension_efficiency", reason=f"must be within [0.5, 1.5] (got {self.tension_efficiency})")

    @property
    def length(self) -> float:
        """Total modelled length, m."""
        return self.span_length * self.n_spans

    @property
    def support_positions(self) -> tuple[float, ...]:
        """Positions of the supports (span ends), m."""
        return tuple(i * self.span_length for i in range(self.n_spans + 1))

    def dropper_stiffness_of(self, length: float) -> float:
        """Axial stiffness of a dropper of the given length, N/m."""
        if self.dropper_stiffness is not None:
            return self.dropper_stiffness
        return self.dropper_axial_stiffness / length  # type: ignore[operator]

    def wave_speed(self) -> float:
        """Contact-wire wave speed sqrt(eta T / rho), m/s."""
        return self.contact_wire.wave_speed(self.tension_efficiency)


def _positive(value: float, name: str, unit: str) -> None:
    require(isinstance(value, (int, float)) and math.isfinite(value) and value > 0, field=name,
            reason=f"must be > 0 {unit} (got {value!r})")
