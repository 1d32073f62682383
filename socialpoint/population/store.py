"""The results store of a run directory: one SQLite file, ``results.sqlite``.

Tables (tidy; every row names its run, job, condition, teacher, generation, agent and seed):

* ``meta(key, value)`` — format version, experiment name, digest and text;
* ``jobs(job, condition, seed, teacher, wall_seconds, backend)`` — a row here is the
  *job done* marker, written in the same transaction as the job's rows;
* ``agents(run, job, condition, teacher, teacher_kind, generation, agent, policy, seed)``;
* ``metrics(run, job, condition, teacher, generation, agent, policy, seed, stage, step,
  metric, value)`` — time series (``schemas`` every ``record_every`` steps, windowed
  ``pointing_rate_far_play``, ``touch_rate_play``, ``help_rate_play``) and final numbers
  (frozen evaluation, schema counts, ``stage_reached``, ``stage_N_step``) at step = steps;
* ``events(run, job, condition, teacher, generation, agent, seed, step, stage, event,
  detail)`` — ``stage_lift`` (detail: the constraint), ``pointing`` (detail: its length
  in steps), ``help`` (a fetch);
* ``timeline(job, agent, step, stage, schemas, visual_fields, far_present,
  only_far_present, pointing_far, touched, fetched, choice)`` — one row per robot and step;
* ``answers(job, agent, probe, asked, answer)`` — what each student (and a robot teacher,
  agent ``teacher``) did when asked for an object (:mod:`socialpoint.develop.probes`);
* ``lineage(run, job, condition, seed, generation, teacher, teacher_kind, teacher_job,
  root_job)`` — who taught whom: the job whose student taught this one (empty: a scripted
  or saved teacher) and the first job of its lineage (itself for a first generation);
* ``files(job, path, size, sha256)`` — every file a job wrote (path relative to the run
  directory), recorded in the job's own transaction, so that ``--resume`` and the loaders
  can tell a damaged or missing file.

A kill -9 at any moment leaves either all of a job's rows and its marker or none. A store
that SQLite cannot read (truncated, garbled) raises :class:`StoreError` naming the file.
"""

from __future__ import annotations

import hashlib
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from socialpoint.population.jobs import JobResult

FORMAT = "socialpoint-population-3"
FILENAME = "results.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS jobs (
    job TEXT PRIMARY KEY, condition TEXT NOT NULL, seed INTEGER NOT NULL, teacher TEXT NOT NULL,
    wall_seconds REAL NOT NULL, backend TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS agents (
    run TEXT NOT NULL, job TEXT NOT NULL, condition TEXT NOT NULL, teacher TEXT NOT NULL,
    teacher_kind TEXT NOT NULL, generation INTEGER NOT NULL, agent TEXT NOT NULL,
    policy TEXT NOT NULL, seed INTEGER NOT NULL, PRIMARY KEY (job, agent));
CREATE TABLE IF NOT EXISTS metrics (
    run TEXT NOT NULL, job TEXT NOT NULL, condition TEXT NOT NULL, teacher TEXT NOT NULL,
    generation INTEGER NOT NULL, agent TEXT NOT NULL, policy TEXT NOT NULL, seed INTEGER NOT NULL,
    stage INTEGER NOT NULL, step INTEGER NOT NULL, metric TEXT NOT NULL, value REAL NOT NULL,
    UNIQUE (job, agent, step, metric));
CREATE TABLE IF NOT EXISTS events (
    run TEXT NOT NULL, job TEXT NOT NULL, condition TEXT NOT NULL, teacher TEXT NOT NULL,
    generation INTEGER NOT NULL, agent TEXT NOT NULL, seed INTEGER NOT NULL, step INTEGER NOT NULL,
    stage INTEGER NOT NULL, event TEXT NOT NULL, detail TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS timeline (
    job TEXT NOT NULL, agent TEXT NOT NULL, step INTEGER NOT NULL, stage INTEGER NOT NULL,
    schemas INTEGER NOT NULL, visual_fields INTEGER NOT NULL, far_present INTEGER NOT NULL,
    only_far_present INTEGER NOT NULL, pointing_far INTEGER NOT NULL, touched INTEGER NOT NULL,
    fetched INTEGER NOT NULL, choice TEXT NOT NULL, PRIMARY KEY (job, agent, step));
CREATE TABLE IF NOT EXISTS answers (
    job TEXT NOT NULL, agent TEXT NOT NULL, probe INTEGER NOT NULL, asked TEXT NOT NULL,
    answer TEXT NOT NULL, PRIMARY KEY (job, agent, probe));
CREATE TABLE IF NOT EXISTS lineage (
    run TEXT NOT NULL, job TEXT PRIMARY KEY, condition TEXT NOT NULL, seed INTEGER NOT NULL,
    generation INTEGER NOT NULL, teacher TEXT NOT NULL, teacher_kind TEXT NOT NULL,
    teacher_job TEXT NOT NULL, root_job TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS files (
    job TEXT NOT NULL, path TEXT NOT NULL, size INTEGER NOT NULL, sha256 TEXT NOT NULL,
    PRIMARY KEY (job, path));
CREATE INDEX IF NOT EXISTS metrics_by_metric ON metrics (metric, condition);
CREATE INDEX IF NOT EXISTS events_by_job ON events (job, agent);
"""

#: Tables whose content is the result (``jobs`` also holds wall times and the backend).
RESULT_TABLES = ("agents", "metrics", "events", "timeline", "answers", "lineage", "files")
#: Tables with a ``job`` column (what forgetting a job deletes).
_JOB_TABLES = ("agents", "metrics", "events", "timeline", "answers", "lineage", "files", "jobs")


@dataclass(frozen=True)
class FileRecord:
    """A file a job wrote: its path relative to the run directory, size and SHA-256."""

    path: str
    size: int
    sha256: str

    @classmethod
    def of(cls, path: str, data: bytes) -> FileRecord:
        """The record of ``data`` written at relative ``path``."""
        return cls(path, len(data), hashlib.sha256(data).hexdigest())

    def problem(self, root: Path) -> str | None:
        """What is wrong with the file under ``root`` now (None if it is as written)."""
        p = root / self.path
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            return f"{p} is missing"
        except OSError as exc:
            return f"{p} cannot be read ({exc.strerror or exc})"
        if len(data) != self.size:
            return f"{p} has {len(data)} bytes, {self.size} were written (truncated or changed)"
        if hashlib.sha256(data).hexdigest() != self.sha256:
            return f"{p} does not match the checksum recorded when it was written (damaged)"
        return None


class StoreError(Exception):
    """The run directory's store cannot be used for this experiment."""


class Store:
    """The SQLite results store of one run directory.

    Args:
        path: The ``results.sqlite`` file (created if missing).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.conn = sqlite3.connect(self.path, timeout=60)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open the results store ({exc})") from None
        try:
            check = self.conn.execute("PRAGMA quick_check").fetchone()
            if check is None or check[0] != "ok":
                raise sqlite3.DatabaseError(f"integrity check says {check!r}")
            self.conn.execute("PRAGMA synchronous=FULL")
            with self.conn:
                self.conn.executescript(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            raise StoreError(f"{self.path}: damaged results store ({exc}); it cannot be trusted — "
                             "remove the run directory or choose another --out") from None

    def close(self) -> None:
        """Close the connection."""
        self.conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- meta -----------------------------------------------------------------------------

    def meta(self) -> dict[str, str]:
        """The ``meta`` table as a dict."""
        return dict(self.conn.execute("SELECT key, value FROM meta"))

    def claim(self, *, name: str, digest: str, source: str) -> None:
        """Bind the store to an experiment, or check that it already is bound to this one."""
        meta = self.meta()
        if not meta:
            with self.conn:
                self.conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("format", FORMAT), ("experiment", name), ("digest", digest), ("source", source)])
            return
        if meta.get("format") != FORMAT:
            raise StoreError(f"{self.path} has format {meta.get('format')!r}, expected {FORMAT!r}")
        if meta.get("digest") != digest:
            raise StoreError(f"{self.path.parent} holds results of another experiment file "
                             f"({meta.get('experiment')!r} with different content); "
                             "choose another --out")

    # -- jobs -----------------------------------------------------------------------------

    def done_jobs(self) -> set[str]:
        """Ids of the finished jobs."""
        return {j for (j,) in self.conn.execute("SELECT job FROM jobs")}

    def write_job(self, res: JobResult, *, backend: str, files: Iterable[FileRecord] = ()) -> None:
        """Write a finished job's rows, the records of the files it wrote, and its done marker
        in one transaction."""
        try:
            self._write_job(res, backend=backend, files=files)
        except sqlite3.OperationalError as exc:     # (a full disk, a store gone read-only)
            raise StoreError(f"{self.path}: cannot store job {res.spec.job_id} ({exc}); "
                             f"the jobs stored before it are kept: rerun with --resume") from None

    def _write_job(self, res: JobResult, *, backend: str, files: Iterable[FileRecord]) -> None:
        s = res.spec
        head = (s.run, s.job_id, s.condition, s.teacher, s.generation)
        policy = {a: p for a, p, *_ in res.agents}
        with self.conn:
            if self.conn.execute("SELECT 1 FROM jobs WHERE job = ?", (s.job_id,)).fetchone():
                return                                   # already there: never duplicate
            self.conn.executemany(
                "INSERT INTO agents VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(s.run, s.job_id, s.condition, s.teacher, kind, gen, a, p, s.seed)
                 for a, p, _, kind, gen in res.agents])
            self.conn.executemany(
                "INSERT INTO metrics VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(*head, a, policy[a], s.seed, stage, step, m, v) for a, stage, step, m, v in res.metrics])
            self.conn.executemany(
                "INSERT INTO events VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(*head, a, s.seed, step, stage, e, d) for a, step, stage, e, d in res.events])
            self.conn.executemany(
                "INSERT INTO timeline VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(s.job_id, *row) for row in res.timeline])
            self.conn.executemany("INSERT INTO answers VALUES (?, ?, ?, ?, ?)",
                                  [(s.job_id, *row) for row in res.answers])
            self.conn.execute("INSERT INTO lineage VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                              (s.run, s.job_id, s.condition, s.seed, s.generation, s.teacher,
                               s.teacher_kind, s.teacher_job or "", s.root_job or s.job_id))
            self.conn.executemany("INSERT INTO files VALUES (?, ?, ?, ?)",
                                  [(s.job_id, f.path, f.size, f.sha256) for f in files])
            self.conn.execute("INSERT INTO jobs VALUES (?, ?, ?, ?, ?, ?)",
                              (s.job_id, s.condition, s.seed, s.teacher, res.wall_seconds, backend))

    def answers(self, job: str, agent: str = "arm_0") -> list[tuple[int, str, str]]:
        """(probe, asked, answer) of one robot of a finished job, by probe."""
        return self.conn.execute("SELECT probe, asked, answer FROM answers WHERE job = ? AND "
                                 "agent = ? ORDER BY probe", (job, agent)).fetchall()

    def files(self, job: str | None = None) -> list[FileRecord]:
        """Records of the files written by one job (or by every job), sorted by path."""
        sql = "SELECT path, size, sha256 FROM files"
        rows = self.conn.execute(sql + (" WHERE job = ? ORDER BY path" if job else " ORDER BY path"),
                                 (job,) if job else ()).fetchall()
        return [FileRecord(*r) for r in rows]

    def damaged_jobs(self, root: Path) -> dict[str, str]:
        """Finished jobs whose files are missing or damaged under ``root``: job -> what is wrong
        (the first problem found)."""
        out: dict[str, str] = {}
        for job, path, size, sha in self.conn.execute(
                "SELECT job, path, size, sha256 FROM files ORDER BY job, path"):
            if job not in out:
                problem = FileRecord(path, size, sha).problem(root)
                if problem:
                    out[job] = problem
        return out

    def forget_job(self, job: str) -> None:
        """Delete every row of a job (to run it again), in one transaction."""
        with self.conn:
            for table in _JOB_TABLES:
                self.conn.execute(f"DELETE FROM {table} WHERE job = ?", (job,))

    # -- reading --------------------------------------------------------------------------

    def rows(self, sql: str, params: tuple[Any, ...] = ()) -> list[tuple]:
        """Run a read-only query."""
        return self.conn.execute(sql, params).fetchall()

    def dump(self, table: str) -> list[tuple]:
        """Every row of a result table, sorted (for comparing runs)."""
        if table not in RESULT_TABLES:
            raise ValueError(f"unknown result table {table!r}")
        return sorted(self.conn.execute(f"SELECT * FROM {table}").fetchall(),
                      key=lambda r: tuple("" if x is None else str(x) for x in r))
