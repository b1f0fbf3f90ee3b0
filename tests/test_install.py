"""In CI (``PCOPT_EXPECT_INSTALLED=<venv>``, set by .ci/run) the tests run against the installed
wheel, not the checkout: the package, its plug-ins and its data files come from the venv."""
from __future__ import annotations

import importlib
import os
from pathlib import Path

import pytest

import pcopt

VENV = os.environ.get("PCOPT_EXPECT_INSTALLED")


def _inside_venv(path: str) -> bool:
    return os.path.realpath(path).startswith(os.path.realpath(VENV) + os.sep)


@pytest.mark.skipif(not VENV, reason="only under .ci/run, which installs pcopt into a fresh venv")
def test_tests_import_the_installed_package():
    assert _inside_venv(pcopt.__file__), pcopt.__file__
    for name in ("pcopt.problems.analytic", "pcopt.solvers", "pcopt.cli.simulate"):
        module = importlib.import_module(name)
        assert _inside_venv(module.__file__), (name, module.__file__)
    example = Path(pcopt.__file__).parent / "studies" / "models" / "example_catenary.toml"
    assert example.is_file()
