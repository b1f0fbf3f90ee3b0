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


REPO = Path(__file__).resolve().parent.parent


def test_checkout_imports_a_complete_pcopt():
    """From a checkout (python started at the root, pytest, a notebook kernel) the plug-ins and
    shipped studies come from the top-level folders beside pcopt/; from a wheel, from inside it."""
    import pcopt.problems
    import pcopt.solvers
    from pcopt.study import STUDIES_DIR, shipped_studies

    base = Path(pcopt.__file__).resolve().parent
    in_checkout = (base.parent / "pyproject.toml").is_file()
    expected = base.parent if in_checkout else base
    assert Path(pcopt.problems.__path__[0]).resolve() == expected / "problems"
    assert Path(pcopt.solvers.__path__[0]).resolve() == expected / "solvers"
    assert STUDIES_DIR.resolve() == expected / "studies"
    assert "quick" in shipped_studies()


def _copy_checkout(dest: Path) -> None:
    import shutil
    import subprocess

    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    for name in files:
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, target)


@pytest.mark.skipif(not (REPO / ".git").exists(), reason="needs the git checkout")
def test_editable_install_sees_plugin_edits(tmp_path):
    """``pip install -e .`` gives a complete pcopt, and an edit in problems/ takes effect without
    reinstalling (of the dependencies only the import hook's ``editables`` is installed: the new venv
    sees this one's site-packages)."""
    import subprocess
    import sys
    import sysconfig
    import venv

    checkout = tmp_path / "checkout"
    _copy_checkout(checkout)
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    deps = tmp_path / "deps"  # this venv's packages without pcopt itself (in CI an installed pcopt is there)
    deps.mkdir()
    for entry in Path(sysconfig.get_paths()["purelib"]).iterdir():
        if "pcopt" not in entry.name.lower():
            (deps / entry.name).symlink_to(entry)
    Path(site, "outer_site.pth").write_text(f"import site; site.addsitedir({str(deps)!r})\n")
    install = subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-deps", "editables", "-e", str(checkout)],
                             capture_output=True, text=True)
    assert install.returncode == 0, install.stderr[-2000:]
    probe = ("import pcopt, pcopt.problems.analytic as a, pcopt.solvers.nsga2, pcopt.study as s; "
             "print(pcopt.__file__); print(a.__file__); print(s.STUDIES_DIR); print(getattr(a, 'EDITED', 0))")
    outside = tmp_path / "elsewhere"
    outside.mkdir()

    def run():
        out = subprocess.run([python, "-c", probe], cwd=outside, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.split()

    where, analytic, studies, edited = run()
    assert Path(where).resolve() == checkout / "pcopt" / "__init__.py"
    assert Path(analytic).resolve() == checkout / "problems" / "analytic.py"
    assert Path(studies).resolve() == checkout / "studies"
    assert edited == "0"
    with open(checkout / "problems" / "analytic.py", "a") as f:
        f.write("\nEDITED = 1\n")
    assert run()[3] == "1"
    top = subprocess.run([python, "-c", "import problems"], cwd=outside, capture_output=True, text=True)
    assert top.returncode != 0, "the editable install must not claim the top-level name 'problems'"
