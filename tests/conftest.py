"""Shared fixtures: small cameras keep TinyRenderer cheap in tests."""

from __future__ import annotations

import ast
import pathlib

import pytest

import socialpoint

SMALL = {"camera_width": 156, "camera_height": 116}


@pytest.fixture
def make_env():
    """Factory of small environments that are closed after the test."""
    made = []

    def factory(**kwargs):
        options = {**SMALL, **kwargs}
        env = socialpoint.parallel_env(**options)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()


def imported_names(path: pathlib.Path, tree: ast.AST | None = None) -> list[str]:
    """Every module the source file ``path`` imports, anywhere in it (inside functions too):
    ``import X`` and ``from X import y`` alike, relative imports made absolute."""
    names = []
    for node in ast.walk(tree if tree is not None else ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names.append(_absolute(path, node.level, node.module) if node.level
                         else node.module or "")
    return names


def assert_imports_only(package: pathlib.Path, allowed: tuple[str, ...]) -> list[pathlib.Path]:
    """Every module of ``package`` imports no pybullet and no ``random``, uses no numpy
    global random state, and imports from socialpoint only modules starting with one of
    ``allowed``. Returns the modules checked."""
    paths = sorted(package.glob("*.py"))
    for path in paths:
        src = path.read_text()
        tree = ast.parse(src)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module == "numpy":
                assert "random" not in {a.name for a in node.names}, (
                    f"{path.name} imports numpy.random")
        for n in imported_names(path, tree):
            assert not n.startswith("pybullet"), f"{path.name} imports {n}"
            assert n != "random", f"{path.name} imports random"
            assert not n.startswith("numpy.random"), f"{path.name} imports {n}"
            if n.startswith("socialpoint"):
                assert n.startswith(allowed), f"{path.name} imports {n}"
        for ok in ("random.Generator", "random.PCG64", "random.SeedSequence"):
            src = src.replace("np." + ok, "").replace("numpy." + ok, "")
        assert "np.random." not in src and "numpy.random." not in src, (
            f"{path.name} uses numpy's global random state")
    return paths


def _absolute(path: pathlib.Path, level: int, module: str | None) -> str:
    """The absolute name of a relative import (``from ..x import y`` in ``path``)."""
    parts = list(path.relative_to(pathlib.Path(__file__).resolve().parents[1]).with_suffix("").parts)
    base = parts[: len(parts) - level]
    return ".".join(base + ([module] if module else []))
