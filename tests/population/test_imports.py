"""The population package runs the simulator only through socialpoint.develop."""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

from conftest import assert_imports_only

ROOT = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "population"
ALLOWED = ("socialpoint.develop", "socialpoint.agents", "socialpoint.io", "socialpoint.progress",
           "socialpoint.figures", "socialpoint.curriculum", "socialpoint.validation",
           "socialpoint.population", "socialpoint.seating", "socialpoint.vocabulary",
           "socialpoint.development_figures")


def test_population_modules_import_only_the_allowed_parts():
    assert len(assert_imports_only(ROOT, ALLOWED)) >= 7


def test_importing_the_population_api_loads_no_simulator():
    code = ("import sys, socialpoint.population, socialpoint.agents.policy, socialpoint.agents.baselines;"
            "socialpoint.population.load_experiment('populations/default.toml');"
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parents[1])
    assert out.stdout.strip() == "False"


def test_the_read_only_api_and_its_plots_import_no_simulator_even_when_drawing():
    """``Run``'s figures (Figs. 3 and 4 of a stored robot) are drawn without the simulator:
    ``api`` and ``plots`` import nothing of ``socialpoint.develop``, not even inside a
    function."""
    allowed = tuple(a for a in ALLOWED if a != "socialpoint.develop") + (
        "socialpoint.development_figures",)
    for name in ("api.py", "plots.py"):
        for node in ast.walk(ast.parse((ROOT / name).read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("socialpoint"):
                assert node.module.startswith(allowed), f"{name} imports {node.module}"
    code = "import sys, socialpoint.development_figures; print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parents[1])
    assert out.stdout.strip() == "False"
