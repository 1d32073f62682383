"""The population package runs the simulator only through socialpoint.develop."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

from conftest import assert_imports_only, imported_names

ROOT = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "population"
ALLOWED = ("socialpoint.develop", "socialpoint.agents", "socialpoint.io", "socialpoint.progress",
           "socialpoint.figures", "socialpoint.curriculum", "socialpoint.validation",
           "socialpoint.population", "socialpoint.seating", "socialpoint.vocabulary",
           "socialpoint.development_figures", "socialpoint.processes")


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
        mine = [n for n in imported_names(ROOT / name) if n.startswith("socialpoint")]
        assert mine, f"{name} imports nothing of socialpoint (the check would hold vacuously)"
        for module in mine:                   # `import X` as well as `from X import y`
            assert module.startswith(allowed), f"{name} imports {module}"
    code = "import sys, socialpoint.development_figures; print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parents[1])
    assert out.stdout.strip() == "False"


#: Imports each module in turn, socialpoint and pybullet forgotten before each (the other
#: third-party modules kept); prints module -> the simulator's modules it loaded.
_EACH_ALONE = """
import importlib, json, sys
loaded = {}
for module in json.loads(sys.argv[1]):
    for name in [n for n in sys.modules if n.split(".")[0] in ("socialpoint", "pybullet")]:
        del sys.modules[name]
    importlib.import_module(module)
    sim = sorted(n for n in sys.modules if n.split(".")[0] in ("pybullet", "pybullet_data"))
    if sim:
        loaded[module] = sim
print(json.dumps(loaded))
"""


def test_no_module_of_the_agents_or_the_population_loads_the_simulator_on_import():
    """Every module of socialpoint.agents and socialpoint.population, each imported as the
    first of the package: pybullet is not loaded (it is only when a job runs)."""
    modules = sorted(".".join(p.relative_to(ROOT.parents[1]).with_suffix("").parts)
                     .removesuffix(".__init__")
                     for package in (ROOT, ROOT.parent / "agents") for p in package.glob("*.py"))
    assert {"socialpoint.population.plots", "socialpoint.population.api",
            "socialpoint.agents.policy"} <= set(modules)
    out = subprocess.run([sys.executable, "-c", _EACH_ALONE, json.dumps(modules)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT.parents[1])
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == {}
    # the check can fail: a module that does load it is named
    out = subprocess.run([sys.executable, "-c", _EACH_ALONE, json.dumps(["socialpoint.env"])],
                         capture_output=True, text=True, timeout=300, cwd=ROOT.parents[1])
    assert "socialpoint.env" in json.loads(out.stdout.strip().splitlines()[-1])
