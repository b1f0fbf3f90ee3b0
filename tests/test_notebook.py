"""The Pareto-front notebook runs top to bottom (nbclient) on a store made by a quick study."""
from __future__ import annotations

import base64
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from plot_stores import real_store  # noqa: E402,F401  (session fixture)

NOTEBOOKS = Path(__file__).resolve().parents[1] / "studies" / "notebooks"


def test_generator_and_notebook_agree():
    """The committed notebook is what the generator script writes (edit the script, regenerate)."""
    import importlib.util

    import nbformat

    spec = importlib.util.spec_from_file_location("make_pareto_front", NOTEBOOKS / "make_pareto_front.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    committed = nbformat.read(NOTEBOOKS / "pareto_front.ipynb", as_version=4)
    assert [c.source for c in committed.cells] == [c.source for c in module.build().cells]


def test_notebook_runs_on_a_quick_study_store(real_store, monkeypatch, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")

    import os

    import pcopt

    monkeypatch.setenv("PCOPT_STORE", str(real_store))
    # the kernel imports the pcopt this test imported (installed, or the checkout in dev mode)
    here = str(Path(pcopt.__file__).resolve().parents[1])
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")])))
    monkeypatch.setenv("MPLBACKEND", "Agg")  # nothing may need a display
    notebook = nbformat.read(NOTEBOOKS / "pareto_front.ipynb", as_version=4)
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [base64.b64decode(o.data["image/png"]) for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 4  # front, design, force histories, speed sweep
    assert all(png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000 for png in images)
    text = "\n".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert str(real_store) in text  # it read the store named by PCOPT_STORE
    assert "reduction (%)" in text and "sigma (N)" in text and "F_d (N)" in text
    for speed in ("100.0", "140.0", "180.0"):
        assert speed in text  # the sweep table covers 100-180 km/h
