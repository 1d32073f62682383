"""Every module of the package imports on its own, as the package's first import (a
circular import shows only when a module is imported first). One fresh interpreter
imports each in turn, with the package forgotten before each (third-party modules kept)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODULES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    for p in (ROOT / "socialpoint").rglob("*.py") if p.name != "__main__.py")

_EACH_FIRST = """
import importlib, json, sys, traceback
failed = {}
for module in json.loads(sys.argv[1]):
    for name in [n for n in sys.modules if n == "socialpoint" or n.startswith("socialpoint.")]:
        del sys.modules[name]
    try:
        importlib.import_module(module)
    except Exception as exc:
        failed[module] = f"{type(exc).__name__}: {exc}"
print(json.dumps(failed))
"""


def test_every_module_imports_first():
    assert "socialpoint.agents.saved" in MODULES and "socialpoint.world.sim" in MODULES
    proc = subprocess.run([sys.executable, "-c", _EACH_FIRST, json.dumps(MODULES)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == {}
