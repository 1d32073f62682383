"""The notebooks run top to bottom on a small run (executed with nbclient)."""

from __future__ import annotations

import ast
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["compare_conditions", "development", "compare_lineages"])
def test_notebook_executes(name, request, monkeypatch):
    run = request.getfixturevalue("small_lineage_run" if name == "compare_lineages" else "small_run")
    monkeypatch.setenv("SOCIALPOINT_RUN", str(run))
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= (4 if name == "compare_conditions" else 2)
    text = "".join(o.get("text", "") for o in outputs)
    if name == "development":
        assert "## A. Motor babbling" in text
    if name == "compare_lineages":
        html = "".join(o.get("data", {}).get("text/html", "") for o in outputs)
        assert "gen-0 &gt; noisy-1 &gt; noisy-2" in html and "agreement_teacher" in html


@pytest.mark.parametrize("name", ["compare_conditions", "development", "compare_lineages"])
def test_notebooks_only_call_the_public_api(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    for cell in nb.cells:
        assert not cell.get("outputs"), "notebooks are committed without outputs"
        if cell.cell_type != "code":
            continue
        for node in ast.walk(ast.parse(cell.source)):
            if isinstance(node, ast.ImportFrom):
                assert node.module in ("socialpoint.population", "IPython.display"), node.module
            elif isinstance(node, ast.Import):
                assert [a.name for a in node.names] == ["os"]
            elif isinstance(node, ast.FunctionDef | ast.ClassDef | ast.For | ast.While):
                raise AssertionError(f"{name}: logic belongs in the API, not the notebook")
