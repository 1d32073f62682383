"""``socialpoint run``: every job of an experiment into one run directory, resumably.

Run directory layout::

    DIR/experiment.toml          the experiment file (its digest binds the directory)
    DIR/results.sqlite           the results store (socialpoint.population.store)
    DIR/memories/CONDITION/seed-N/arm_K/stage-S.json   schema memory at the end of stage S
    DIR/memories/CONDITION/seed-N/arm_K/agent-stage-S.json   the whole robot then (agent file)
    DIR/memories/CONDITION/seed-N/arm_K/policy.json    policy, teacher, evaluation, summary
    DIR/plots/conditions.png     Fig. 3 per condition (mean and spread over seeds) and the
                                 pointing rate over training
    DIR/plots/final_metrics.png  frozen-evaluation metrics by condition, one dot per seed
    DIR/plots/lineages.png       the final numbers by generation (a run with robot teachers)
    DIR/plots/presence.png       pointing with the caregiver attending / turned away / away,
                                 by condition (a table that shows presence)
    DIR/lineage.graphml          who taught whom (networkx)
    DIR/summary.json             per-condition means of the final metrics
    DIR/README.txt               what each file is, how to load it, the command that made it
    DIR/.lock                    held while a ``socialpoint run`` writes the directory

Crash safety: a job's memory checkpoints are written atomically (tmp + rename)
before its rows, the size and SHA-256 of every file it wrote, and its done marker are
committed in one transaction; ``resume`` checks those files, runs again any job whose
files are missing or damaged (saying so), skips the other jobs marked done, and runs a
job killed half-way again. One run at a time per directory: a second ``socialpoint run``
into a directory in use is refused, naming the holder.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import os
import re
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import networkx as nx

from socialpoint.io import (
    json_default,
    remove_temporaries,
    write_bytes_atomic,
    write_json_atomic,
    write_text_atomic,
)
from socialpoint.population.backends import connected, execute
from socialpoint.population.experiment import Experiment
from socialpoint.population.jobs import JobError, JobResult, JobSpec, job_specs, with_teacher_file
from socialpoint.population.lineages import agreement
from socialpoint.population.store import FILENAME, FileRecord, Store, StoreError
from socialpoint.progress import Progress

LOCK = ".lock"


@dataclass(frozen=True, kw_only=True)
class RunSummary:
    """What a call of :func:`run_experiment` did.

    Attributes:
        out: The run directory.
        jobs: Jobs in the experiment.
        skipped: Jobs already done before this call (resume).
        ran: Jobs run by this call.
        wall_seconds: Time taken.
    """

    out: Path
    jobs: int
    skipped: int
    ran: int
    wall_seconds: float


def run_experiment(exp: Experiment, out: str | Path, *, backend: str = "serial",
                   workers: int | None = None, address: str | None = None, resume: bool = False,
                   progress: bool = True, echo: Callable[[str], None] | None = None,
                   command: str | None = None) -> RunSummary:
    """Run (or finish, with ``resume``) an experiment into the run directory ``out``.

    Args:
        command: The command line that asked for the run (written to ``README.txt``).

    Raises:
        StoreError: ``out`` holds another experiment, holds results and ``resume`` is off,
            is in use by another run, or its store is damaged.
        BackendError: The backend cannot start.
        JobError: A job's development cannot be configured as the experiment says.
    """
    t0 = time.perf_counter()
    out = Path(out)
    try:                       # every job's development config, before anything is written
        specs = job_specs(exp)
    except (ValueError, TypeError) as exc:  # (what the file's checks missed: named, no traceback)
        raise JobError(f"experiment {exp.name!r} cannot run: {exc}") from None
    say = echo or (lambda _m: None)
    # the backend starts (Ray connects) before anything is written: one that cannot start
    # leaves no run directory behind
    with connected(backend, workers=workers, address=address), \
            _exclusive(_made(out)), Store(_trusted_store(out)) as store:
        ours = bool(store.meta())          # the directory held a run's store before this call
        if not ours and _has_results(out):
            raise StoreError(_untrusted(out))
        store.claim(name=exp.name, digest=exp.digest, source=exp.source)
        done = store.done_jobs()
        if done and not resume:
            raise StoreError(f"{out} already holds {len(done)} finished job(s) of this experiment; "
                             "pass --resume to finish it, or choose another --out")
        for job, problem in sorted(store.damaged_jobs(out).items()):
            say(f"{job}: {problem}; running it again")
            store.forget_job(job)
            done.discard(job)
        if ours:                           # (claim checked that it is this experiment's)
            _remove_stale_temporaries(out)
        write_text_atomic(out / "experiment.toml", exp.source)
        write_text_atomic(out / "README.txt", run_readme(exp, command, out))
        todo = [s for s in specs if s.job_id not in done]
        say(f"{exp.name}: {len(specs)} jobs ({len(exp.conditions)} conditions x "
            f"{len(exp.seeds)} seeds), {len(done)} already done, {len(todo)} to run on {backend}")
        write_bytes_atomic(out / LINEAGE_FILE, lineage_graphml(specs))
        steps = sum(s.develop.steps for s in todo)
        with Progress(total=max(1, steps), label=f"run {exp.name}",
                      enabled=progress and bool(todo)) as bar:
            per_step = (lambda _s: bar.update(1)) if backend == "serial" else None
            # (a robot's evaluation, after its training: minutes with render vision)
            per_measure = (lambda job, agent, name, done, total: bar.update(
                0, note=f"{job} {agent}: evaluating {name} ({done}/{total})" if name else ""
            )) if backend == "serial" else None
            # a job starts as soon as the jobs it reads have been stored: the job whose
            # student teaches it, and the first job of its lineage (whose answers its drift is
            # measured against; on a resume that one may be running again)
            stored = set(done)

            def needs(s: JobSpec) -> set[str]:
                return {j for j in (s.teacher_job, s.root_job) if j is not None and j != s.job_id}

            waiting = [s for s in todo if needs(s) - stored]
            def seated(s: JobSpec) -> JobSpec:
                if s.teacher_job is None:
                    return s
                path = teacher_file(out, s.teacher_job)
                return with_teacher_file(s, str(path.resolve()), str(path.relative_to(out)))

            ready = [seated(s) for s in todo if s not in waiting]

            def released(res: JobResult) -> list[JobSpec]:
                stored.add(res.spec.job_id)
                now = [s for s in waiting if not needs(s) - stored]
                for s in now:
                    waiting.remove(s)
                return [seated(s) for s in now]

            for res in execute(ready, backend=backend, workers=workers, address=address,
                               on_step=per_step, on_measure=per_measure, more=released):
                res.metrics.extend(drift_metrics(res, store))
                store.write_job(res, backend=backend, files=write_checkpoints(out, res))
                if per_step is None:
                    bar.update(res.spec.develop.steps, note=res.spec.job_id)
        write_outputs(out)
    return RunSummary(out=out, jobs=len(specs), skipped=len(done), ran=len(todo),
                      wall_seconds=time.perf_counter() - t0)


def drift_metrics(res: JobResult, store: Store) -> list[tuple]:
    """Metric rows of a later generation's students: ``agreement_gen0``, the share of the
    probes on which a student answers as the first generation of its lineage did (same seed,
    same probes; that job has run, in an earlier wave), and ``drift``, one minus it. None for
    a first generation."""
    root = res.spec.root_job
    if root is None or root == res.spec.job_id:
        return []
    if root not in store.done_jobs():
        raise StoreError(f"{res.spec.job_id}: the first job of its lineage, {root}, is not "
                         "stored (its answers are what drift is measured against)")
    first = store.answers(root)
    out = []
    finals = {(a, m): (st, step) for a, st, step, m, _ in res.metrics if m == "stage_reached"}
    for agent, *_ in res.agents:
        mine = [row[1:] for row in res.answers if row[0] == agent]
        agree = agreement(mine, first)
        if agree is not None:
            stage, step = finals[(agent, "stage_reached")]
            out += [(agent, stage, step, "agreement_gen0", agree),
                    (agent, stage, step, "drift", 1.0 - agree)]
    return out


#: The lineage graph of a run (who taught whom), GraphML.
LINEAGE_FILE = "lineage.graphml"


def teacher_file(out: Path, job: str, agent: str = "arm_0") -> Path:
    """The agent file of ``job``'s student as it ended its training (the highest stage it
    was saved at), in the run directory ``out``.

    Raises:
        StoreError: The job saved no agent file (its policy cannot be saved, or it has not
            run).
    """
    folder = out / "memories" / job / agent
    stages = sorted(int(p.stem.rsplit("-", 1)[1]) for p in folder.glob("agent-stage-*.json")
                    if p.stem.rsplit("-", 1)[1].isdigit())
    if not stages:
        raise StoreError(f"{job}: no agent file of {agent} in {folder} to teach with (its "
                         "policy cannot be saved, or the job has not run)")
    return folder / f"agent-stage-{stages[-1]}.json"


def lineage_graph(specs: list[JobSpec]) -> nx.DiGraph:
    """Who teaches whom: a node per job (condition, seed, generation, teacher kind) and per
    scripted teacher profile (``teacher:NAME``); an edge from each teacher to the job it
    teaches (a robot teacher is the job whose student it is)."""
    g = nx.DiGraph()
    for s in specs:
        g.add_node(s.job_id, kind="job", condition=s.condition, seed=s.seed,
                   generation=s.generation, teacher_kind=s.teacher_kind)
    for s in specs:
        if s.teacher_job is not None:
            g.add_edge(s.teacher_job, s.job_id, seed=s.seed)
        else:
            node = f"teacher:{s.teacher}"
            if node not in g:
                # a scripted human has no generation; a saved robot its student's less one
                g.add_node(node, kind=s.teacher_kind, condition="", seed=-1,
                           generation=s.generation - 1 if s.teacher_kind == "robot" else -1,
                           teacher_kind=s.teacher_kind)
            g.add_edge(node, s.job_id, seed=s.seed)
    return g


def lineage_graphml(specs: list[JobSpec]) -> bytes:
    """:func:`lineage_graph` as GraphML bytes (the same bytes for the same experiment)."""
    buf = io.BytesIO()
    nx.write_graphml(lineage_graph(specs), buf)
    return buf.getvalue()


def write_checkpoints(out: Path, res: JobResult) -> list[FileRecord]:
    """Write a job's checkpoint files atomically; returns their records (size, SHA-256)."""
    records = []
    for rel, content in res.checkpoints.items():
        path = out / "memories" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            data = (content if isinstance(content, str)
                    else json.dumps(content, indent=2, sort_keys=True, default=json_default)
                    + "\n").encode("utf-8")
        except (TypeError, ValueError) as exc:      # a plug-in's state JSON cannot hold
            raise JobError(f"job {res.spec.job_id}: memories/{rel} cannot be written as JSON: "
                           f"{exc}") from None
        write_bytes_atomic(path, data)
        records.append(FileRecord.of(str(path.relative_to(out)), data))
    return records


def _untrusted(out: Path) -> str:
    """Why a run directory whose results have lost their store is refused."""
    return (f"{out / FILENAME} holds no experiment although {out} holds a run's files (an "
            "emptied or truncated store); it cannot be trusted — remove the run directory or "
            "choose another --out")


def _made(out: Path) -> Path:
    """``out``, made if it is not there yet."""
    out.mkdir(parents=True, exist_ok=True)
    return out


def _trusted_store(out: Path) -> Path:
    """The store of ``out``, refused while a run's results have lost it (emptied or gone)
    before opening it would write it.

    Raises:
        StoreError: ``out`` holds results but no store, or an empty one.
    """
    db = out / FILENAME
    if _has_results(out) and (not db.is_file() or db.stat().st_size == 0):
        raise StoreError(_untrusted(out))
    return db


def _has_results(out: Path) -> bool:
    memories = out / "memories"
    return memories.is_dir() and any(memories.iterdir())


@contextlib.contextmanager
def _exclusive(out: Path) -> Iterator[None]:
    """Hold the run directory's lock (released when the process ends, even by kill -9)."""
    path = out / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 512, 0).decode("utf-8", "replace").strip() or "another process"
            raise StoreError(f"{out} is in use by another socialpoint run ({holder}); wait for it "
                             "to finish or choose another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}, since "
                      f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode(), 0)
        yield
    finally:
        os.close(fd)


def run_readme(exp: Experiment, command: str | None, out: Path) -> str:
    """The run directory's ``README.txt``."""
    return f"""socialpoint run directory of experiment {exp.name!r}
{exp.description}

Made by: {command or "socialpoint.population.run_experiment(...)"}
Resume after an interruption: the same command with --resume.

Files
  experiment.toml      the experiment file (its SHA-256 binds this directory)
  results.sqlite       the results store (SQLite, tidy tables): metrics, events, timeline,
                       answers (what each robot did when asked, for agreement and drift),
                       lineage, agents, jobs (done markers), files (size and SHA-256 of
                       every file a job wrote), meta
  lineage.graphml      who taught whom (networkx; teachers -> students)
  memories/CONDITION/seed-N/arm_K/
      stage-S.json         the robot's schema memory at the end of stage S
      agent-stage-S.json   the whole robot at the end of stage S (an agent file)
      policy.json          policy, teacher, generation, frozen evaluation, summary
      schemas.txt          representative schemas in the paper's table form (§V)
  plots/conditions.png     schema growth (Fig. 3) per condition and pointing during training
  plots/final_metrics.png  frozen evaluation by condition, one dot per seed
  plots/lineages.png       the final numbers by generation, one line per lineage (a run
                           with robot teachers)
  plots/presence.png       pointing with the caregiver attending / turned away / away (a
                           table that shows presence)
  summary.json             per-condition means of the final numbers
  .lock                    held while a socialpoint run writes here

Load it
  from socialpoint.population import load_run
  run = load_run("{out}")
  run.final(); run.series("pointing_rate_far_play"); run.memory("CONDITION/seed-N")
  run.agent("CONDITION/seed-N").policy        # the trained robot itself
  socialpoint evaluate --agent memories/CONDITION/seed-N/arm_0/agent-stage-3.json --seed S

Documentation: docs/populations.md of socialpoint.
"""


#: The files a run writes at the top of its directory, in ``plots/`` and in a job's folder
#: under ``memories/`` (what a temporary beside them may be of).
_TOP_FILES = frozenset({"experiment.toml", "README.txt", LINEAGE_FILE, "summary.json"})
_PLOT_FILE = re.compile(r"[a-z_]+\.png")
_MEMORY_FILE = re.compile(r"(agent-)?stage-\d+\.json|policy\.json|schemas\.txt")


def _remove_stale_temporaries(out: Path) -> None:
    """Temporary files of this run's atomic writes cut short by a kill (never a finished
    file, nor a file the run does not write): at the top of ``out``, in ``plots/`` and under
    ``memories/``."""
    remove_temporaries(out.glob(".*.tmp"), _TOP_FILES.__contains__)
    remove_temporaries((out / "plots").glob(".*.tmp"), _PLOT_FILE.fullmatch)
    remove_temporaries((out / "memories").rglob(".*.tmp"), _MEMORY_FILE.fullmatch)


def write_outputs(out: str | Path) -> None:
    """(Re)write the plots and ``summary.json`` of a run directory from its store."""
    from socialpoint.population.api import load_run
    from socialpoint.population.plots import (
        conditions_png,
        final_metrics_png,
        has_lineage,
        has_presence,
        lineages_png,
        presence_png,
    )

    out = Path(out)
    run = load_run(out)
    (out / "plots").mkdir(exist_ok=True)
    write_bytes_atomic(out / "plots" / "conditions.png", conditions_png(run))
    write_bytes_atomic(out / "plots" / "final_metrics.png", final_metrics_png(run))
    if (out / LINEAGE_FILE).is_file() and has_lineage(run):
        write_bytes_atomic(out / "plots" / "lineages.png", lineages_png(run))
    if has_presence(run):
        write_bytes_atomic(out / "plots" / "presence.png", presence_png(run))
    write_json_atomic(out / "summary.json", run.summary())
