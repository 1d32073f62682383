"""Shared fixtures: small cameras keep TinyRenderer cheap in tests; a killed run's leftovers."""

from __future__ import annotations

import ast
import contextlib
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

import socialpoint

SMALL = {"camera_width": 156, "camera_height": 116}

#: The slow suite's longest files, longest first (one worker's seconds, 2026-12-25: 245, 143,
#: 105, 104, 69, 65, 65, 57; the others 35 at most). ``-m slow`` hands them to the workers
#: first, so that the two finish together: xdist's ``--dist loadfile`` gives out files in
#: the order they are collected (and by default reorders them by how many tests each has,
#: which put the longest, with few tests, last).
SLOW_LONGEST_FIRST = (
    "tests/develop/test_stages_5_6.py", "tests/develop/test_stage4.py",
    "tests/population/test_backends_resume.py", "tests/develop/test_development.py",
    "tests/develop/test_develop_workers.py", "tests/population/test_notebooks.py",
    "tests/develop/test_resume.py", "tests/develop/test_presence_development.py",
)


def _slow_run(config: pytest.Config) -> bool:
    return (config.getoption("markexpr", default="") or "").strip() == "slow"


def pytest_configure(config: pytest.Config) -> None:
    if _slow_run(config) and hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False     # (xdist: keep the order collected)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """In the slow suite, :data:`SLOW_LONGEST_FIRST` first, in that order; the rest after
    them as collected."""
    if not _slow_run(config):
        return
    rank = {name: i for i, name in enumerate(SLOW_LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))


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


def default_sigint() -> None:
    """A subprocess's ``preexec_fn``: SIGINT back to its default disposition. A test runner
    started as a background job inherits SIGINT ignored (POSIX), and so would the run a test
    means to interrupt; Python then installs no KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _children(pid: int) -> list[int]:
    """The live processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and _alive(int(stat.parent.name)):
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")           # (a zombie nobody reaps has exited)


@pytest.fixture
def killed_run_left():
    """``left(argv, children=n)``: start ``socialpoint *argv``, wait until it has ``n`` live
    child processes, kill it with SIGKILL, and return those of them still alive 30 s later
    (then killed, so that no test leaves any behind)."""
    if not pathlib.Path("/proc/self/stat").exists():
        pytest.skip("reads /proc")

    def left(argv: list[str], *, children: int) -> list[int]:
        proc = subprocess.Popen([sys.executable, "-m", "socialpoint", *argv],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        kids: list[int] = []
        try:
            deadline = time.monotonic() + 120
            while len(kids) < children and time.monotonic() < deadline:
                time.sleep(0.5)
                kids = _children(proc.pid)
            assert len(kids) >= children, f"the run started {kids}, not {children} processes"
            time.sleep(2.0)                                  # at work
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while any(_alive(k) for k in kids) and time.monotonic() < deadline:
            time.sleep(0.5)
        alive = [k for k in kids if _alive(k)]
        for k in alive:
            with contextlib.suppress(OSError):
                os.kill(k, signal.SIGKILL)
        return alive

    return left
