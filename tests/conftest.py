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


def assert_imports_only(package: pathlib.Path, allowed: tuple[str, ...]) -> list[pathlib.Path]:
    """Every module of ``package`` imports no pybullet and no ``random``, uses no numpy
    global random state, and imports from socialpoint only modules starting with one of
    ``allowed``. Returns the modules checked."""
    paths = sorted(package.glob("*.py"))
    for path in paths:
        src = path.read_text()
        for node in ast.walk(ast.parse(src)):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for n in names:
                assert not n.startswith("pybullet"), f"{path.name} imports {n}"
                assert n != "random", f"{path.name} imports random"
                if n.startswith("socialpoint"):
                    assert n.startswith(allowed), f"{path.name} imports {n}"
        for ok in ("np.random.Generator", "np.random.PCG64", "np.random.SeedSequence"):
            src = src.replace(ok, "")
        assert "np.random." not in src, f"{path.name} uses numpy's global random state"
    return paths
