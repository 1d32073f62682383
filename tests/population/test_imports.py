"""The population package runs the simulator only through socialpoint.develop."""

from __future__ import annotations

import pathlib
import subprocess
import sys

from conftest import assert_imports_only

ROOT = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "population"
ALLOWED = ("socialpoint.develop", "socialpoint.agents", "socialpoint.io", "socialpoint.progress",
           "socialpoint.figures", "socialpoint.curriculum", "socialpoint.validation",
           "socialpoint.population", "socialpoint.seating", "socialpoint.vocabulary")


def test_population_modules_import_only_the_allowed_parts():
    assert len(assert_imports_only(ROOT, ALLOWED)) >= 7


def test_importing_the_population_api_loads_no_simulator():
    code = ("import sys, socialpoint.population, socialpoint.agents.policy, socialpoint.agents.baselines;"
            "socialpoint.population.load_experiment('populations/default.toml');"
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parents[1])
    assert out.stdout.strip() == "False"
