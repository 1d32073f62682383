"""Damaged run directories are detected, never trusted; one run per directory; bounded
waits; every error one line naming the file. (Each class of fault found by trying the
project as a new user would.)"""

from __future__ import annotations

import contextlib
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from socialpoint.cli import main
from socialpoint.population import RunError, Store, StoreError, load_run, loads_experiment, run_experiment
from socialpoint.population.backends import BackendError, check_reachable
from socialpoint.population.runner import _exclusive
from socialpoint.population.store import FILENAME

from .conftest import tiny

STEPS = 30


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished tiny run (6 jobs of 30 steps), copied by each test that damages it."""
    out = tmp_path_factory.mktemp("finished")
    run_experiment(loads_experiment(tiny(STEPS)), out, progress=False)
    return out


def _copy(finished: Path, tmp_path: Path) -> tuple[Path, Path]:
    out = tmp_path / "run"
    shutil.copytree(finished, out)
    (tmp_path / "tiny.toml").write_text(tiny(STEPS))
    return out, tmp_path / "tiny.toml"


def _one_line_exit_2(args: list[str], needle: str, capsys) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_every_file_a_job_wrote_is_recorded_with_size_and_checksum(finished):
    with Store(finished / FILENAME) as store:
        files = store.files()
        assert {f.path for f in files} == {str(p.relative_to(finished))
                                           for p in (finished / "memories").rglob("*") if p.is_file()}
        assert store.damaged_jobs(finished) == {}
    assert "load_run" in (finished / "README.txt").read_text()


@pytest.mark.parametrize("damage", ["truncate", "garble", "empty", "delete"])
def test_resume_redoes_a_job_whose_memory_file_is_damaged(finished, tmp_path, damage, capsys):
    out, toml = _copy(finished, tmp_path)
    victim = out / "memories" / "helpful" / "seed-1" / "arm_0" / "stage-1.json"
    good = victim.read_bytes()
    if damage == "truncate":
        victim.write_bytes(good[: len(good) // 2])
    elif damage == "garble":
        victim.write_bytes(good.replace(b"1", b"7", 3))
    elif damage == "empty":
        victim.write_bytes(b"")
    else:
        victim.unlink()
    with pytest.raises(RunError, match=str(victim)):
        load_run(out).memory("helpful/seed-1", stage=1)
    assert main(["run", str(toml), "--out", str(out), "--resume", "--quiet"]) == 0
    assert victim.read_bytes() == good                     # run again, same bytes
    with Store(out / FILENAME) as store:
        assert store.damaged_jobs(out) == {}
        assert len(store.done_jobs()) == 6
    assert load_run(out).memory("helpful/seed-1", stage=1) is not None


def test_resume_says_which_job_it_redoes_and_why(finished, tmp_path):
    out, toml = _copy(finished, tmp_path)
    victim = out / "memories" / "never" / "seed-2" / "arm_0" / "policy.json"
    victim.write_text("{")
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(toml), "--out", str(out),
                           "--resume"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "never/seed-2" in proc.stdout and "running it again" in proc.stdout
    assert "5 already done, 1 to run" in proc.stdout


@pytest.mark.parametrize("damage", ["truncate", "garble", "empty"])
def test_a_damaged_store_is_refused_with_one_line(finished, tmp_path, damage, capsys):
    out, toml = _copy(finished, tmp_path)
    db = out / FILENAME
    data = db.read_bytes()
    db.write_bytes({"truncate": data[: len(data) // 3], "garble": b"\x00garbage" * 500 + data[4000:],
                    "empty": b""}[damage])
    with pytest.raises(RunError, match=str(db)):
        load_run(out)
    _one_line_exit_2(["run", str(toml), "--out", str(out), "--resume", "--quiet"], str(db), capsys)
    if damage == "empty":          # the refusal left it as it was (it wrote an empty store)
        assert db.stat().st_size == 0
        with pytest.raises(RunError, match="empty results store"):
            load_run(out)
    with pytest.raises(StoreError, match=str(db)) if damage != "empty" else _nothing():
        Store(db).close()


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_a_store_killed_while_committing_a_job_is_read(finished, tmp_path):
    """A run killed with SIGKILL while SQLite commits a job (its pages half written to the
    store) leaves a hot journal, which the next connection that may write rolls back. The
    loader read the store read-only, so until a --resume opened it load_run raised 'cannot
    read the results store (attempt to write a readonly database)'; it now reads the jobs
    that were stored, as they were."""
    out, _ = _copy(finished, tmp_path)
    before = load_run(out).final()
    killed = ("import os, sqlite3, sys\n"
              "c = sqlite3.connect(sys.argv[1]); c.execute('PRAGMA cache_size = 1')\n"
              "c.execute('BEGIN'); c.execute('DELETE FROM timeline'); c.execute('DELETE FROM metrics')\n"
              "c.execute(\"INSERT INTO jobs VALUES ('x/seed-0', 'x', 0, 'h', 1.0, 'serial')\")\n"
              "os._exit(0)                     # (as a kill: no rollback, no commit)\n")
    subprocess.run([sys.executable, "-c", killed, str(out / FILENAME)], check=True, timeout=60)
    assert (out / f"{FILENAME}-journal").is_file()
    run = load_run(out)
    assert sorted(run.jobs()["job"]) == sorted(before["job"])
    assert run.final().equals(before)
    assert not (out / f"{FILENAME}-journal").exists()       # rolled back


@pytest.mark.parametrize("name", ["r#1", "r?x", "r%41"])
def test_a_run_directory_whose_name_has_uri_characters(name, tmp_path, capsys):
    """The store was read through the URI file:PATH?mode=ro unquoted, so a '#' or '?' in the
    run directory's name cut the path short (file:.../r#1/results.sqlite opened .../r,
    making an empty database there, outside the run) and a '%' was decoded: every job was
    trained and stored, then the run failed writing its plots ('no meta table'), exit 2."""
    (tmp_path / "tiny.toml").write_text(tiny(STEPS).replace("seeds = [0, 1, 2]", "seeds = [0]"))
    out = tmp_path / name
    assert main(["run", str(tmp_path / "tiny.toml"), "--out", str(out), "--quiet"]) == 0, \
        capsys.readouterr().err
    assert sorted(load_run(out).jobs()["job"]) == ["helpful/seed-0", "never/seed-0"]
    assert (out / "plots" / "final_metrics.png").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["tiny.toml", name])


def test_a_directory_in_use_is_refused_naming_the_holder(tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text(tiny(STEPS))
    out = tmp_path / "run"
    out.mkdir()
    with _exclusive(out):
        _one_line_exit_2(["run", str(tmp_path / "tiny.toml"), "--out", str(out), "--quiet"],
                         "in use by another socialpoint run (pid", capsys)
    assert not (out / FILENAME).exists()                  # nothing was written by the refused run


@pytest.mark.slow
def test_two_runs_at_once_one_is_refused(tmp_path):
    (tmp_path / "tiny.toml").write_text(tiny(120))
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "socialpoint", "run", str(tmp_path / "tiny.toml"), "--out", str(out),
           "--quiet"]
    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / ".lock").exists() or not (out / ".lock").read_text():
        assert time.monotonic() < deadline and first.poll() is None
        time.sleep(0.05)
    second = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert second.returncode == 2
    assert f"pid {first.pid}" in second.stderr and len(second.stderr.strip().splitlines()) == 1
    assert first.wait(timeout=300) == 0


def test_resume_of_a_directory_that_does_not_exist_and_an_empty_out(tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text(tiny(STEPS))
    missing = tmp_path / "nowhere"
    _one_line_exit_2(["run", str(tmp_path / "tiny.toml"), "--out", str(missing), "--resume"],
                     "no run directory", capsys)
    assert not missing.exists()
    _one_line_exit_2(["run", str(tmp_path / "tiny.toml"), "--out", ""], "--out", capsys)


@contextlib.contextmanager
def _listener(reply: bytes | None):
    """A local TCP server that accepts every connection and then says ``reply`` (None:
    nothing, the connection held open) — a port that answers but is not a Ray cluster."""
    srv = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            held.append(conn)
            if reply is not None:
                conn.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield f"127.0.0.1:{srv.getsockname()[1]}"
    finally:
        srv.close()
        for conn in held:
            conn.close()


def test_a_port_that_answers_but_is_not_ray_fails_fast_and_leaves_nothing(tmp_path):
    """Ray would wait minutes on a server that accepts and says nothing (measured: more
    than 300 s) and on one that speaks another protocol; both are refused within the
    timeout, in one line, before the run directory is made."""
    with _listener(None) as silent:
        t0 = time.monotonic()
        with pytest.raises(BackendError, match="accepts connections but does not answer"):
            check_reachable(silent, timeout=2)
        assert time.monotonic() - t0 < 20
    with _listener(b"HTTP/1.1 400 Bad Request\r\n\r\n") as http:
        with pytest.raises(BackendError, match="answers, but not as a Ray cluster"):
            check_reachable(http, timeout=5)
        (tmp_path / "tiny.toml").write_text(tiny(STEPS))
        out = tmp_path / "deep" / "r"
        proc = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(tmp_path / "tiny.toml"),
                               "--out", str(out), "--backend", "ray", "--address", http],
                              capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and http in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "deep").exists()        # nothing written: not even the directory
    # a gRPC-shaped answer (a SETTINGS frame header) passes the check
    with _listener(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])) as grpc_like:
        check_reachable(grpc_like, timeout=5)


def test_an_unreachable_ray_cluster_fails_fast(tmp_path, capsys):
    t0 = time.monotonic()
    with pytest.raises(BackendError, match="cannot reach a Ray cluster at '127.0.0.1:1'"):
        check_reachable("127.0.0.1:1", timeout=5)
    assert time.monotonic() - t0 < 30
    with pytest.raises(BackendError, match="HOST:PORT"):
        check_reachable("nonsense")
    (tmp_path / "tiny.toml").write_text(tiny(STEPS))
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(tmp_path / "tiny.toml"),
                           "--out", str(tmp_path / "r"), "--backend", "ray", "--address", "127.0.0.1:1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "127.0.0.1:1" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("target", ["/proc/forbidden/bench.json", "{tmp}"])
def test_bench_checks_its_output_before_the_work(target, tmp_path):
    target = target.replace("{tmp}", str(tmp_path))            # a directory, not a file
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "bench", "--json", target],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and target in proc.stderr and "Traceback" not in proc.stderr
    assert time.monotonic() - t0 < 60                          # refused before the benchmark ran


def test_a_damaged_lineage_graph_or_missing_schema_tables_are_named(finished, tmp_path):
    out, _ = _copy(finished, tmp_path)
    run = load_run(out)
    assert run.lineage().number_of_nodes() > 0
    (out / "lineage.graphml").write_text("garbage<")
    with pytest.raises(RunError, match="lineage.graphml: damaged lineage graph"):
        run.lineage()
    job = run.jobs()["job"].iloc[0]
    assert "Motor action" in run.schema_tables(job)
    (out / "memories" / job / "arm_0" / "schemas.txt").unlink()
    with pytest.raises(RunError, match=r"schemas.txt: missing"):
        run.schema_tables(job)


#: Temporaries named as the run's own atomic writes name theirs (socialpoint.io).
_OWN_TEMPORARIES = (".summary.json.k2x_9abc.tmp", "plots/.conditions.png.0a1b2c3d.tmp",
                    "memories/helpful/seed-0/arm_0/.stage-1.json.zz99yy88.tmp")
#: Hidden temporaries of someone else's (a name the run never writes, or not mkstemp's).
_FOREIGN_TEMPORARIES = (".x.tmp", "sub/.x.tmp", "sub/deeper/.summary.json.k2x_9abc.tmp",
                        ".notes.txt.abcdefgh.tmp", "memories/helpful/.x.tmp")


def _put(out: Path, names: tuple[str, ...]) -> None:
    for name in names:
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("keep me?")


def test_a_fresh_run_removes_no_temporary_file_it_did_not_leave(tmp_path, capsys):
    toml = tmp_path / "one.toml"
    toml.write_text(tiny(10).replace("seeds = [0, 1, 2]", "seeds = [0]"))
    out = tmp_path / "run"
    # no store yet, so none is this run's (and a fresh run refuses a non-empty memories/)
    there = tuple(n for n in _FOREIGN_TEMPORARIES + _OWN_TEMPORARIES if "memories" not in n)
    _put(out, there)
    assert main(["run", str(toml), "--out", str(out), "--quiet"]) == 0
    for name in there:
        assert (out / name).read_text() == "keep me?", name


def test_resume_removes_its_own_stale_temporaries_and_only_those(finished, tmp_path):
    out, toml = _copy(finished, tmp_path)
    _put(out, _OWN_TEMPORARIES + _FOREIGN_TEMPORARIES)
    assert main(["run", str(toml), "--out", str(out), "--resume", "--quiet"]) == 0
    for name in _OWN_TEMPORARIES:
        assert not (out / name).exists(), name
    for name in _FOREIGN_TEMPORARIES:
        assert (out / name).read_text() == "keep me?", name


@pytest.mark.slow
def test_a_process_run_killed_with_sigkill_leaves_no_worker_behind(tmp_path, killed_run_left):
    """Its pool's workers lived on after the run was killed, developing into its directory."""
    (tmp_path / "tiny.toml").write_text(tiny(3000))
    left = killed_run_left(["run", str(tmp_path / "tiny.toml"), "--out", str(tmp_path / "r"),
                            "--backend", "process", "--workers", "2", "--quiet"], children=2)
    assert left == [], f"processes of the killed run still alive: {left}"


@pytest.mark.slow
def test_a_process_run_interrupted_alone_stops_its_jobs_at_once(tmp_path):
    """SIGINT to the run alone (``kill -INT``, a supervisor) waited for the running jobs to
    finish and then dropped them (62 s for jobs of 3,000 steps, nothing stored)."""
    from conftest import default_sigint

    (tmp_path / "tiny.toml").write_text(tiny(20000))
    proc = subprocess.Popen([sys.executable, "-m", "socialpoint", "run", str(tmp_path / "tiny.toml"),
                             "--out", str(tmp_path / "r"), "--backend", "process", "--workers", "2",
                             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)   # (a background runner ignores SIGINT)
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "r" / "README.txt").exists() and time.monotonic() < deadline:
            time.sleep(0.5)
        time.sleep(5.0)                                  # the workers are developing
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=90)                       # (jobs of 20,000 steps take minutes)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 130, proc.stderr.read()
