"""Backends give identical results; a run killed with SIGKILL and resumed equals an
uninterrupted one, without redoing finished jobs or duplicating rows."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from socialpoint.population import Store, load_run, loads_experiment, run_experiment
from socialpoint.population.store import FILENAME, RESULT_TABLES

from .conftest import tiny

STEPS = 100


def dump(out: Path) -> dict[str, list[tuple]]:
    with Store(out / FILENAME) as store:
        tables = {t: store.dump(t) for t in RESULT_TABLES}
        tables["jobs"] = sorted(r[:4] for r in store.rows("SELECT * FROM jobs"))
    tables["memories"] = sorted((str(p.relative_to(out)), p.read_bytes())
                                for p in (out / "memories").rglob("*") if p.is_file())
    return tables


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, list[tuple]]:
    out = tmp_path_factory.mktemp("serial")
    run_experiment(loads_experiment(tiny(STEPS)), out, progress=False)
    return dump(out)


def test_reference_is_complete(reference):
    assert len(reference["jobs"]) == 6
    assert len(reference["timeline"]) == 6 * STEPS
    assert {r[1] for r in reference["metrics"]} == {f"{c}/seed-{s}" for c in ("helpful", "never")
                                                     for s in range(3)}


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["process", "ray"])
def test_backends_give_identical_results(backend, reference, tmp_path):
    run_experiment(loads_experiment(tiny(STEPS)), tmp_path, backend=backend, workers=2,
                   progress=False)
    got = dump(tmp_path)
    for table, rows in reference.items():
        assert got[table] == rows, f"{backend}: {table} differs from serial"
    assert set(load_run(tmp_path).jobs()["backend"]) == {backend}


def _start(path: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "socialpoint", "run", str(path), "--out", str(out),
                             "--quiet", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _done(out: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{out / FILENAME}?mode=ro", uri=True, timeout=30)
        try:
            return conn.execute("SELECT COUNT(*) FROM jobs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def _kill(proc: subprocess.Popen) -> None:
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["serial", "process"])
def test_kill_9_then_resume_equals_an_uninterrupted_run(backend, reference, tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(tiny(STEPS))
    out = tmp_path / "run"
    workers = [] if backend == "serial" else ["--workers", "2"]   # (serial refuses --workers)
    # 1. killed during start-up or the first job (once the run directory is there: before
    #    it, --resume rightly refuses a directory that does not exist)
    proc = _start(path, out, "--backend", backend, *workers)
    deadline = time.monotonic() + 120
    while not (out / ".lock").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.5)
    _kill(proc)
    # 2. killed right after some jobs finished, at a few different moments
    before: dict[str, float] = {}
    for target in (1, 3):
        proc = _start(path, out, "--backend", backend, *workers, "--resume")
        deadline = time.monotonic() + 120
        while _done(out) < target and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        _kill(proc)
        with Store(out / FILENAME) as store:
            rows = store.rows("SELECT job, wall_seconds FROM jobs")
            counts = store.rows("SELECT job, COUNT(*) FROM timeline GROUP BY job")
        assert len(rows) >= target
        assert all(n == STEPS for _, n in counts)              # no partial job in the store
        assert {j for j, _ in counts} == {j for j, _ in rows}
        for job, wall in before.items():
            assert dict(rows)[job] == wall                       # finished jobs are never redone
        before = dict(rows)
    # 3. finish
    proc = _start(path, out, "--backend", backend, *workers, "--resume")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert f"{len(before)} already done" in stdout
    with Store(out / FILENAME) as store:
        for job, wall in store.rows("SELECT job, wall_seconds FROM jobs"):
            if job in before:
                assert wall == before[job]
    assert dump(out) == reference
    assert not list(out.rglob("*.tmp"))                          # no temporary file left


def _lineage_text(steps: int) -> str:
    from .test_lineage import LINEAGE

    return LINEAGE.replace("steps = 30", f"steps = {steps}")


def _final(out: Path):
    return load_run(out).final().sort_values("job").reset_index(drop=True)


@pytest.mark.slow
def test_a_lineage_on_ray_and_after_kill_9_equals_a_serial_run(tmp_path):
    """Generations on Ray give the serial run's figures; a lineage killed with SIGKILL once
    generation 0 has finished resumes without redoing it and ends as the serial run did."""
    text = _lineage_text(STEPS)
    run_experiment(loads_experiment(text), tmp_path / "serial", progress=False)
    reference = _final(tmp_path / "serial")
    run_experiment(loads_experiment(text), tmp_path / "ray", backend="ray", workers=2,
                   progress=False)
    assert _final(tmp_path / "ray").equals(reference)
    assert dump(tmp_path / "ray") == dump(tmp_path / "serial")     # every table, files' bytes too
    path = tmp_path / "lineage.toml"
    path.write_text(text)
    out = tmp_path / "killed"
    proc = _start(path, out)
    deadline = time.monotonic() + 120
    while _done(out) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    _kill(proc)
    with Store(out / FILENAME) as store:
        before = dict(store.rows("SELECT job, wall_seconds FROM jobs"))
    assert {"gen-0/seed-0", "gen-0/seed-1"} <= set(before)
    proc = _start(path, out, "--resume")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert f"{len(before)} already done" in stdout
    with Store(out / FILENAME) as store:
        after = dict(store.rows("SELECT job, wall_seconds FROM jobs"))
    assert all(after[j] == w for j, w in before.items())        # finished jobs never redone
    assert _final(out).equals(reference)
    assert dump(out) == dump(tmp_path / "serial")


@pytest.mark.parametrize("backend", ["process", "ray"])
def test_a_failed_job_lets_the_running_ones_finish_and_starts_no_more(backend, tmp_path):
    """A job that fails stops the run, but what the other worker was running is finished
    and handed over (to be stored: a resumed run does not make it again) before the failure
    is raised, and the queued jobs do not start (before, the running job's result was
    dropped; on Ray every job was started at once and the failure raised at once)."""
    from socialpoint.population.backends import run_process, run_ray
    from socialpoint.population.jobs import JobError

    from ._backend_jobs import sleep_or_fail

    run = run_process if backend == "process" else run_ray
    if backend == "ray":      # Ray's workers do not have the tests on their path: send it whole
        import sys

        from ray import cloudpickle
        cloudpickle.register_pickle_by_value(sys.modules[sleep_or_fail.__module__])
    got = []
    with pytest.raises(JobError, match="cannot take its seat"):
        # the first job queued is the first a worker takes: it fails while the next runs
        # (which ends only once the failure has happened, however late its worker started)
        for res in run([f"fails {tmp_path}", *[f"waits {tmp_path}"] * 5], workers=2,
                       job=sleep_or_fail):
            got.append(res)
    assert got == ["waits"]               # what was running is handed over, nothing more


def test_process_workers_leave_an_interrupt_to_the_run():
    """A Ctrl-C reaches every process of the run's group: a worker unpickling its first job
    or importing the package printed a traceback of its own beside the run's one line. They
    ignore SIGINT from their start (the run stops them)."""
    from socialpoint.population.backends import run_process

    from ._backend_jobs import interrupt_self

    # (a runner started as a background job ignores SIGINT, and so would the workers
    # whatever the run did: with Python's own handler here the test can fail)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        got = list(run_process(["a", "b", "c"], workers=2, job=interrupt_self))
        after = signal.getsignal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, before)
    assert got == [(True, "slept")] * 3
    assert after is signal.default_int_handler     # the run's own handler, back


def test_a_serial_run_names_each_measure_of_its_evaluations_on_a_terminal(tmp_path, monkeypatch):
    # (a job's evaluation, after its training, ran without a word: minutes with render)
    import io

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    screen = Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    text = tiny(30).replace("seeds = [0, 1, 2]", "seeds = [0]")
    run_experiment(loads_experiment(text), tmp_path, progress=True)
    drawn = screen.getvalue()
    assert "helpful/seed-0 arm_0: evaluating " in drawn or "never/seed-0 arm_0: evaluating " in drawn
    assert "(0/" in drawn
