"""The population package runs the simulator only through socialpoint.develop."""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "population"
ALLOWED = ("socialpoint.develop", "socialpoint.agents", "socialpoint.io", "socialpoint.progress",
           "socialpoint.figures",
           "socialpoint.population")


def test_population_modules_import_only_the_allowed_parts():
    paths = sorted(ROOT.glob("*.py"))
    assert len(paths) >= 7
    for path in paths:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for n in names:
                assert not n.startswith("pybullet"), f"{path.name} imports {n}"
                if n.startswith("socialpoint"):
                    assert n.startswith(ALLOWED), f"{path.name} imports {n}"
                assert n != "random", f"{path.name} imports random"
        src = path.read_text()
        for ok in ("np.random.Generator", "np.random.PCG64", "np.random.SeedSequence"):
            src = src.replace(ok, "")
        assert "np.random." not in src, f"{path.name} uses numpy's global random state"


def test_importing_the_population_api_loads_no_simulator():
    code = ("import sys, socialpoint.population, socialpoint.agents.policy, socialpoint.agents.baselines;"
            "socialpoint.population.load_experiment('populations/default.toml');"
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parents[1])
    assert out.stdout.strip() == "False"
