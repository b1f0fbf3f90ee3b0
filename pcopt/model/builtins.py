"""Built-in catenaries and pantographs (physics reference §3 and §4)."""
from __future__ import annotations

from ..errors import InputError
from .catenary import Catenary, RayleighDamping, Wire
from .pantograph import Pantograph, PantographStage

RAYLEIGH_2002 = RayleighDamping(alpha=0.0125, beta=1e-4)  # assumption for both models: the 2002 reference damping


def en50318_2002_catenary() -> Catenary:
    """EN 50318:2002 reference catenary: 10 spans of 60 m, run without pre-sag."""
    return Catenary(
        name="en50318-2002",
        span_length=60.0,
        n_spans=10,
        encumbrance=1.2,  # assumption (not fixed by the public sources)
        dropper_positions=(5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0),
        presag=(0.0,) * 9,  # the 2002 case is run without pre-sag
        contact_wire=Wire(mass_per_length=1.35, tension=20e3, bending_stiffness=195.0),
        messenger_wire=Wire(mass_per_length=1.07, tension=16e3, bending_stiffness=131.7),
        dropper_stiffness=100e3,
        dropper_mass_per_length=0.0,  # the reference model lists no dropper or clamp masses
        steady_arm_stiffness=300.0,
        steady_arm_mass=0.0,
        messenger_support_stiffness=50e3,
        damping=RAYLEIGH_2002,
    )


def en50318_2002_pantograph() -> Pantograph:
    """EN 50318:2002 two-mass reference pantograph, 120 N static uplift."""
    return Pantograph(
        name="en50318-2002",
        stages=(
            PantographStage(name="frame", mass=15.0, stiffness=50.0, damping=90.0),
            PantographStage(name="head", mass=7.2, stiffness=4200.0, damping=10.0),
        ),
        static_uplift=120.0,
    )


BENCHMARK_DROPPER_SPACINGS = (4.5, 5.75, 5.75, 5.75, 5.75)  # m, support to mid-span
BENCHMARK_DROPPER_LENGTHS = (1.017, 0.896, 0.810, 0.758, 0.741)  # m, support to mid-span


def mirrored_droppers(spacings, lengths) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Full-span dropper positions and lengths from half-span spacings L1..Ln and lengths d1..dn.

    The last spacing reaches the mid-span dropper, which is not repeated.
    """
    half = []
    x = 0.0
    for s in spacings:
        x += s
        half.append(x)
    span = 2.0 * half[-1]
    positions = tuple(half) + tuple(span - p for p in reversed(half[:-1]))
    full_lengths = tuple(lengths) + tuple(reversed(tuple(lengths)[:-1]))
    return positions, full_lengths


def benchmark_catenary() -> Catenary:
    """The 55 m-span benchmark catenary of the 22-parameter study."""
    positions, lengths = mirrored_droppers(BENCHMARK_DROPPER_SPACINGS, BENCHMARK_DROPPER_LENGTHS)
    return Catenary(
        name="benchmark",
        span_length=55.0,
        n_spans=10,  # assumption: 10 spans, analysis on the central ones
        encumbrance=1.2,
        dropper_positions=positions,
        dropper_lengths=lengths,
        contact_wire=Wire(mass_per_length=1.35, tension=22e3, bending_stiffness=195.0),
        messenger_wire=Wire(mass_per_length=1.08, tension=16e3, bending_stiffness=131.7),
        dropper_axial_stiffness=200e3,
        dropper_mass_per_length=0.117,
        clamp_mass_contact=0.165,
        clamp_mass_messenger=0.195,
        steady_arm_stiffness=2673.58,
        steady_arm_mass=1.0,  # assumption: a light registration arm, ~1 kg at the contact wire
        messenger_support_stiffness=500e3,
        damping=RAYLEIGH_2002,
    )


def benchmark_pantograph() -> Pantograph:
    """Three-mass benchmark pantograph (frame / upper / head)."""
    return Pantograph(
        name="benchmark",
        stages=(
            PantographStage(name="frame", mass=6.0, stiffness=160.0, damping=100.0),
            PantographStage(name="upper", mass=9.0, stiffness=15500.0, damping=0.1),
            PantographStage(name="head", mass=7.5, stiffness=7000.0, damping=45.0),
        ),
        # assumption: not published; the EN 50367 AC target mean force at 160 km/h
        # (0.00097 * 160^2 + 70 = 94.8 N), rounded
        static_uplift=95.0,
    )


CATENARIES = {"en50318-2002": en50318_2002_catenary, "benchmark": benchmark_catenary}
PANTOGRAPHS = {"en50318-2002": en50318_2002_pantograph, "benchmark": benchmark_pantograph}


def builtin_catenary(name: str) -> Catenary:
    """The built-in catenary called ``name``."""
    try:
        return CATENARIES[name]()
    except KeyError:
        raise InputError(field="catenary", reason=f"unknown built-in {name!r}; choose from {sorted(CATENARIES)}") from None


def builtin_pantograph(name: str) -> Pantograph:
    """The built-in pantograph called ``name``."""
    try:
        return PANTOGRAPHS[name]()
    except KeyError:
        raise InputError(field="pantograph", reason=f"unknown built-in {name!r}; choose from {sorted(PANTOGRAPHS)}") from None
