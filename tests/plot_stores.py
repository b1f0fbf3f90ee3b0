"""Small study stores for the figure and notebook tests (not a test module).

Each store is made once per test session by the real ``pcopt study`` command and cached here,
so test modules importing these fixtures share it. ``analytic_store``: two BNH studies and a
ZDT1 study (NSGA-II, a few hundred milliseconds). ``real_store``: a quick study of the
22-parameter problem on the real simulator (a handful of evaluations at 160 km/h).
"""
from __future__ import annotations

from pathlib import Path

import pytest

from pcopt.cli import main

REPO = Path(__file__).resolve().parents[1]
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

REAL = """
[study]
name = "cp22_quick"
store = "{store}"

[problem]
name = "catenary_pantograph22"
speeds_kmh = [160.0]

[driver]
name = "nsga2"
seed = 3
pop_size = 4
n_gen = 2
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
        folder = tmp_path_factory.mktemp("real_store")
        store = folder / "quick.sqlite"
        _study(folder, REAL.format(store=store), "cp22_quick")
        _made["real"] = store
    return _made["real"]
