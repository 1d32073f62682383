"""docs/architecture.md's data flow: nothing in ``world/`` imports ``agents/`` (nor the
layers above it), and only ``world/sim.py`` imports pybullet, apart from ``bench.py``'s
bare-camera baseline. (That ``agents/`` and ``population/`` never import pybullet is held
by tests/agents/test_conditions.py and tests/population/test_imports.py.)"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import imported_names

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "socialpoint"
#: What the world may not import: the layers that sit on it.
ABOVE_THE_WORLD = ("socialpoint.agents", "socialpoint.develop", "socialpoint.population",
                   "socialpoint.env", "socialpoint.cli")


def test_no_world_module_imports_the_agents_or_anything_above_the_world():
    paths = sorted((PACKAGE / "world").glob("*.py"))
    assert len(paths) >= 8
    for path in paths:
        for name in imported_names(path):          # inside functions too
            assert not name.startswith(ABOVE_THE_WORLD), f"world/{path.name} imports {name}"


def test_only_the_sim_facade_and_bench_import_pybullet():
    importers = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                       if any(n.split(".")[0] in ("pybullet", "pybullet_utils", "pybullet_data")
                              for n in imported_names(p)))
    assert importers == ["bench.py", "world/sim.py"]


_WORLD_ALONE = """
import importlib, json, pkgutil, sys
import socialpoint.world as world
for m in pkgutil.iter_modules(world.__path__):
    importlib.import_module("socialpoint.world." + m.name)
print(json.dumps(sorted(n for n in sys.modules if n.startswith(tuple(json.loads(sys.argv[1]))))))
"""


def test_importing_every_world_module_loads_no_agent():
    out = subprocess.run([sys.executable, "-c", _WORLD_ALONE, json.dumps(ABOVE_THE_WORLD)],
                         capture_output=True, text=True, timeout=120, cwd=ROOT, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_the_slow_files_scheduled_first_exist():
    """tests/conftest.py hands the slow suite's longest files out first; a file renamed
    there would silently lose its place."""
    from conftest import SLOW_LONGEST_FIRST

    root = Path(__file__).resolve().parents[1]
    assert [f for f in SLOW_LONGEST_FIRST if not (root / f).is_file()] == []
