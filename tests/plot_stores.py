"""Small study stores for the figure and notebook tests (not a test module).

Each store is made once per test session by the real ``pcopt study`` command and cached here,
so test modules importing these fixtures share it. ``analytic_store``: two BNH studies and a
ZDT1 study (NSGA-II, a few hundred milliseconds). ``real_store``: the shipped quick study
(``pcopt study quick``) of the 22-parameter problem on the real simulator, on a smaller budget.
``target_store``: the 22-parameter problem with ``uplift = "target"`` at 160 and 80 km/h (the
static uplift tuned per speed, as in the shipped ``pssa_80_160kmh``), the benchmark and one
other design.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from pcopt.cli import main

_made: dict[str, Path] = {}

ANALYTIC = """
[study]
name = "{name}"
store = "{store}"

[problem]
name = "{problem}"

[driver]
name = "nsga2"
seed = {seed}
pop_size = 12
n_gen = 4
"""

# the shipped quick study (studies/quick.toml: the real problem near the benchmark, 160 km/h),
# with a smaller budget so the session stays short
QUICK_OVERRIDES = ("driver.pop_size=6", "driver.n_gen=2")


# the shipped pssa_80_160kmh problem (target mode, two speeds) on two variables, two designs:
# the benchmark (asked for by the driver, and evaluated by the loop as the reference) and one other
TARGET = """
[study]
name = "target"
store = "{store}"

[problem]
name = "catenary_pantograph22"
speeds_kmh = [160, 80]
weights = [0.5, 0.5]
uplift = "target"
variables = ["d1", "T_cw"]

[problem.bounds]
d1 = [1.00, 1.03]
T_cw = [21000.0, 24000.0]

[driver]
name = "nsga2"
seed = 3
pop_size = 4
n_gen = 1
max_evaluations = 2
include_reference = true
"""


def _study(folder: Path, text: str, name: str) -> None:
    path = folder / f"{name}.toml"
    path.write_text(text)
    assert main(["study", str(path), "--quiet"]) == 0


@pytest.fixture(scope="session")
def analytic_store(tmp_path_factory) -> Path:
    if "analytic" not in _made:
        folder = tmp_path_factory.mktemp("analytic_store")
        store = folder / "analytic.sqlite"
        for name, problem, seed in (("bnh_a", "bnh", 1), ("bnh_b", "bnh", 2), ("zdt", "zdt1", 1)):
            _study(folder, ANALYTIC.format(name=name, store=store, problem=problem, seed=seed), name)
        _made["analytic"] = store
    return _made["analytic"]


@pytest.fixture(scope="session")
def real_store(tmp_path_factory) -> Path:
    if "real" not in _made:
        store = tmp_path_factory.mktemp("real_store") / "quick.sqlite"
        overrides = [arg for item in QUICK_OVERRIDES for arg in ("--set", item)]
        assert main(["study", "quick", "--store", str(store), *overrides, "--quiet"]) == 0
        _made["real"] = store
    return _made["real"]


@pytest.fixture(scope="session")
def target_store(tmp_path_factory) -> Path:
    if "target" not in _made:
        folder = tmp_path_factory.mktemp("target_store")
        store = folder / "target.sqlite"
        _study(folder, TARGET.format(store=store), "target")
        _made["target"] = store
    return _made["target"]
