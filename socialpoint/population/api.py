"""Reading a run directory: tidy pandas DataFrames, memories, figures.

::

    from socialpoint.population import load_run

    run = load_run("runs/default")
    run.final()                         # one row per job and robot, a column per final metric
    run.series("pointing_rate_far_play")  # condition, teacher, seed, agent, policy, stage, step, value
    run.plot_conditions()               # matplotlib Figure: Fig. 3 per condition + pointing
    run.memory("helpful/seed-0")        # the student's SchemaMemory at the end of its last stage
    run.agent("helpful/seed-0").policy  # the whole trained robot, from its agent file
    run.lineages()                      # one row per lineage and seed, with its drift
    run.by_generation("pointing_rate_far")  # lineage, seed, generation, value

Everything here reads the store and the checkpoints; nothing runs the simulator.
"""

from __future__ import annotations

import io
import json
import numbers
import re
import sqlite3
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pandas as pd

from socialpoint.agents.persistence import SchemaFormatError, memory_from_dict
from socialpoint.population.experiment import Experiment, ExperimentError, loads_experiment
from socialpoint.population.jobs import EVENTS
from socialpoint.population.store import FILENAME, FileRecord
from socialpoint.population.store import FORMAT as STORE_FORMAT

_ID_COLUMNS = ["run", "job", "condition", "teacher", "generation", "agent", "policy", "seed"]


#: The columns of :meth:`Run.series`.
SERIES_COLUMNS = ("condition", "teacher", "seed", "agent", "policy", "stage", "step", "value")


class RunError(Exception):
    """Not a run directory, a damaged one, or no such job / agent / stage in it. The message
    names the file and what is wrong with it."""


class Run:
    """A run directory (see :mod:`socialpoint.population.runner` for its layout).

    Args:
        path: The run directory.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        db = self.path / FILENAME
        if not db.is_file():
            raise RunError(f"{self.path} is not a run directory (no {FILENAME})")
        self._db = db
        if db.stat().st_size == 0:
            raise RunError(f"{db}: empty results store (truncated or never written)")
        check = self._query("PRAGMA quick_check")
        if check.empty or check.iloc[0, 0] != "ok":
            raise RunError(f"{db}: damaged results store (integrity check: "
                           f"{'nothing' if check.empty else check.iloc[0, 0]})")
        try:
            meta = dict(self._query("SELECT key, value FROM meta").itertuples(index=False))
        except RunError:
            raise RunError(f"{db}: not a socialpoint results store (no meta table)") from None
        if meta.get("format") != STORE_FORMAT or "source" not in meta:
            raise RunError(f"{db}: not a socialpoint results store of format {STORE_FORMAT!r} "
                           f"(format {meta.get('format')!r})")
        try:
            self.experiment: Experiment = loads_experiment(
                meta["source"], where=str(self.path / "experiment.toml"), reading=True)
        except ExperimentError as exc:
            raise RunError(f"{db}: the experiment recorded in the store is invalid: {exc}") from None

    def _query(self, sql: str, params: tuple[Any, ...] = ()) -> pd.DataFrame:
        try:
            # (the path as a URI, percent-encoded: a '#', '?' or '%' in a directory's name is
            # part of the name, not the URI's fragment or query; mode=rw, never creating the
            # file: a store whose run was killed while committing a job holds a hot journal,
            # which only a connection that may write rolls back — a read-only one cannot
            # read the store at all — and reading writes nothing else)
            conn = sqlite3.connect(f"{self._db.resolve().as_uri()}?mode=rw", uri=True,
                                   timeout=60)
            try:
                return pd.read_sql_query(sql, conn, params=params)
            finally:
                conn.close()
        except (sqlite3.Error, pd.errors.DatabaseError) as exc:
            cause = exc.__cause__ if isinstance(exc, pd.errors.DatabaseError) and exc.__cause__ else exc
            raise RunError(f"{self._db}: cannot read the results store ({cause})") from None

    def _read_checked(self, path: Path) -> bytes:
        """A file a job wrote, checked against the size and SHA-256 recorded for it."""
        rel = str(path.relative_to(self.path))
        rows = self._query("SELECT path, size, sha256 FROM files WHERE path = ?", (rel,))
        if rows.empty:
            raise RunError(f"{path}: not recorded in the store (written by no finished job)")
        record = FileRecord(*rows.iloc[0].tolist())
        problem = record.problem(self.path)
        if problem:
            raise RunError(problem)
        return path.read_bytes()

    def _json(self, path: Path) -> Any:
        data = self._read_checked(path)
        try:
            return json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RunError(f"{path}: not valid JSON ({exc})") from None
        except RecursionError:
            raise RunError(f"{path}: not valid JSON (nested too deeply)") from None

    # -- tables ---------------------------------------------------------------------------

    @property
    def conditions(self) -> list[str]:
        """Condition names in the experiment's order."""
        return [c.name for c in self.experiment.conditions]

    def jobs(self) -> pd.DataFrame:
        """Finished jobs: job, condition, seed, teacher, wall_seconds, backend."""
        return self._query("SELECT * FROM jobs ORDER BY condition, seed")

    def agents(self) -> pd.DataFrame:
        """Every robot of every finished job, with its policy, teacher and generation."""
        return self._query("SELECT * FROM agents ORDER BY job, agent")

    def metrics(self, metric: str | None = None, *, agent: str | None = None) -> pd.DataFrame:
        """The tidy metrics table (optionally one metric, one agent)."""
        if metric is not None:
            self._check_metric(metric)
        self._check_agent(agent)
        return self._metric_rows(metric, agent)

    def _metric_rows(self, metric: str | None, agent: str | None) -> pd.DataFrame:
        return self._ordered(self._filtered("metrics", "condition, seed, agent, metric, step",
                                            metric=metric, agent=agent))

    def final(self, agent: str | None = "arm_0") -> pd.DataFrame:
        """Final numbers (frozen evaluation, schema counts, stage reached, lift steps):
        one row per job and robot, one column per metric — the student (``arm_0``) by
        default; ``agent=None``: every robot that learnt (at a table of several)."""
        self._check_agent(agent)
        df = self._metric_rows(None, agent)
        df = df[df["step"] == self.experiment.steps]
        wide = df.pivot_table(index=_ID_COLUMNS, columns="metric", values="value", aggfunc="first")
        wide.columns.name = None
        return self._ordered(wide.reset_index())

    def series(self, metric: str, *, agent: str | None = "arm_0") -> pd.DataFrame:
        """A training-time series (``schemas``, ``visual_fields``, ``pointing_rate_far_play``,
        ``touch_rate_play``, ``help_rate_play``): :data:`SERIES_COLUMNS` (condition, teacher,
        seed, agent, policy, stage, step, value)."""
        self._check_metric(metric, "series")
        self._check_agent(agent)
        df = self._metric_rows(metric, agent)
        df = df[df["step"] < self.experiment.steps]
        return df[list(SERIES_COLUMNS)].reset_index(drop=True)

    def events(self, event: str | None = None, *, agent: str | None = None) -> pd.DataFrame:
        """Stage lifts, pointing episodes and helps (``event``: one of
        :data:`~socialpoint.population.jobs.EVENTS`)."""
        if event is not None and event not in EVENTS:
            raise RunError(f"no event {event!r}: a run records {', '.join(EVENTS)}")
        self._check_agent(agent)
        return self._ordered(self._filtered("events", "condition, seed, agent, step",
                                            event=event, agent=agent))

    def answers(self, job: str | None = None, *, agent: str | None = "arm_0") -> pd.DataFrame:
        """What robots did when asked for an object (:mod:`socialpoint.develop.probes`): job,
        agent (``teacher``: a robot teacher), probe, asked, answer."""
        if job is not None:
            self._check_job(job)
        self._check_agent(agent, also=("teacher",))
        return self._filtered("answers", "job, agent, probe", job=job, agent=agent)

    def lineage_table(self) -> pd.DataFrame:
        """Who taught whom, one row per finished job: condition, seed, generation, teacher,
        teacher_kind, teacher_job (empty: a scripted or saved teacher), root_job (the first
        generation of its lineage)."""
        return self._ordered(self._query("SELECT * FROM lineage"))

    def _lineages(self) -> list[Any]:
        from socialpoint.population.lineages import lineages

        rows = self._query("SELECT job, condition, seed, generation, teacher_job FROM lineage")
        return lineages(rows.itertuples(index=False, name=None))

    def by_generation(self, metric: str, *, agent: str = "arm_0") -> pd.DataFrame:
        """A final metric along every lineage: lineage (its conditions, ``" > "``-joined),
        seed, generation, job, condition, value (NaN where the job has no such figure). A job
        that several lineages share (a tree) appears in each."""
        self._check_metric(metric, "final")
        values = _by_job(self.final(agent=agent), metric)
        rows = [(g.name, g.seed, gen, job, job.rsplit("/", 1)[0], values.get(job, float("nan")))
                for g in self._lineages() for job, gen in zip(g.jobs, g.generations, strict=True)]
        return pd.DataFrame(rows, columns=["lineage", "seed", "generation", "job", "condition",
                                           "value"])

    def lineages(self, *, agent: str = "arm_0") -> pd.DataFrame:
        """One row per lineage and seed: lineage, seed, generations, first_job, last_job,
        drift (one minus the agreement of its last generation with its first, on the same
        probes; NaN for a lineage of one generation) and agreement_teacher (the mean over its
        robot-taught generations)."""
        final = self.final(agent=agent)
        drift, agree = _by_job(final, "drift"), _by_job(final, "agreement_teacher")
        rows = []
        for g in self._lineages():
            taught = [agree[j] for j in g.jobs if j in agree]
            rows.append((g.name, g.seed, len(g.jobs), g.jobs[0], g.leaf,
                         drift.get(g.leaf, float("nan")),
                         sum(taught) / len(taught) if taught else float("nan")))
        return pd.DataFrame(rows, columns=["lineage", "seed", "generations", "first_job",
                                           "last_job", "drift", "agreement_teacher"])

    def _filtered(self, table: str, order: str, **equal: str | None) -> pd.DataFrame:
        """Rows of ``table`` whose columns equal the given (non-None) values, ordered."""
        where = [(col, v) for col, v in equal.items() if v is not None]
        sql = f"SELECT * FROM {table}"
        if where:
            sql += " WHERE " + " AND ".join(f"{col} = ?" for col, _ in where)
        return self._query(f"{sql} ORDER BY {order}", tuple(v for _, v in where))

    def timeline(self, job: str, agent: str = "arm_0") -> pd.DataFrame:
        """One robot's per-step record."""
        self._check_job(job)
        self._check_agent(agent)
        return self._query("SELECT * FROM timeline WHERE job = ? AND agent = ? ORDER BY step", (job, agent))

    def summary(self) -> dict[str, Any]:
        """Per condition: jobs done and the mean of every final metric of the student."""
        final = self.final()
        out: dict[str, Any] = {"experiment": self.experiment.name, "conditions": {}}
        for cond in self.conditions:
            sub = final[final["condition"] == cond]
            means = sub.drop(columns=_ID_COLUMNS).mean(numeric_only=True)
            out["conditions"][cond] = {"jobs": int(len(sub)),
                                       **{k: round(float(v), 4) for k, v in means.items() if v == v}}
        return out

    def _ordered(self, df: pd.DataFrame) -> pd.DataFrame:
        if "condition" in df and len(df):
            df = df.copy()
            df["condition"] = pd.Categorical(df["condition"], categories=self.conditions, ordered=True)
            df = df.sort_values([c for c in ("condition", "seed", "agent", "step") if c in df],
                                kind="stable").reset_index(drop=True)
        return df

    def _check_job(self, job: str) -> None:
        done = list(self.jobs()["job"])
        if job not in done:
            shown = ", ".join(done[:12]) + (f", ... ({len(done)} in all)" if len(done) > 12 else "")
            raise RunError(f"no finished job {job!r} in {self.path} (finished: {shown or 'none'})")

    def metric_names(self, kind: str | None = None) -> list[str]:
        """Every metric the run's store holds, sorted: final and training-time, or only the
        training-time series (``kind="series"``, rows at steps before the last) or the
        final numbers (``kind="final"``, at step = steps)."""
        where = {None: "", "series": " WHERE step < ?", "final": " WHERE step = ?"}[kind]
        params = () if kind is None else (self.experiment.steps,)
        return sorted(self._query(f"SELECT DISTINCT metric FROM metrics{where}", params)["metric"])

    def _check_metric(self, metric: str, kind: str | None = None) -> None:
        known = self.metric_names(kind)
        if metric not in known:
            what = {None: "", "series": " training-time", "final": " final"}[kind]
            raise RunError(f"no{what} metric {metric!r} in {self.path} (its{what} metrics: "
                           f"{', '.join(known) or 'none'})")

    def _check_agent(self, agent: str | None, *, also: tuple[str, ...] = ()) -> None:
        """Refuse a robot that no finished job of the run has (``also``: other names the
        table asked for takes, such as ``answers``' ``teacher``, a robot teacher)."""
        if agent is None:
            return
        known = sorted(self._query("SELECT DISTINCT agent FROM agents")["agent"])
        if known and agent not in known and agent not in also:
            raise RunError(f"no robot {agent!r} in {self.path} (its robots: {', '.join(known)})")

    # -- checkpoints ----------------------------------------------------------------------

    def _agent_dir(self, job: str, agent: str) -> Path:
        self._check_job(job)
        robots = self._query("SELECT agent FROM agents WHERE job = ?", (job,))
        if agent not in set(robots["agent"]):
            raise RunError(f"no robot {agent!r} in job {job!r}")
        return self.path / "memories" / job / agent

    def _written(self, job: str, agent: str, pattern: str) -> list[int]:
        """Stage numbers of the files named ``pattern`` that the job recorded for ``agent``
        (what was written, whether or not it is still intact)."""
        self._agent_dir(job, agent)
        prefix = f"memories/{job}/{agent}/"
        rows = self._query("SELECT path FROM files WHERE job = ?", (job,))
        found = (re.fullmatch(pattern, p[len(prefix):]) for p in rows["path"] if p.startswith(prefix))
        return sorted(int(m.group(1)) for m in found if m)

    def stages_saved(self, job: str, agent: str = "arm_0") -> list[int]:
        """Stages whose end-of-stage memory was saved."""
        return self._written(job, agent, r"stage-(\d+)\.json")

    def memory(self, job: str, agent: str = "arm_0", stage: int | None = None) -> Any:
        """A robot's :class:`~socialpoint.agents.memory.SchemaMemory` at the end of ``stage``
        (default: its last stage)."""
        path = self._stage_file(job, agent, stage, self.stages_saved(job, agent), "stage-{}.json",
                                none="keeps no schema memory", what="memory")
        try:
            return memory_from_dict(self._json(path))
        except SchemaFormatError as exc:
            raise RunError(f"{path}: {exc}") from None

    def agents_saved(self, job: str, agent: str = "arm_0") -> list[int]:
        """Stages at whose end the whole robot was saved (an agent file)."""
        return self._written(job, agent, r"agent-stage-(\d+)\.json")

    def agent_path(self, job: str, agent: str = "arm_0", stage: int | None = None) -> Path:
        """The agent file of a robot at the end of ``stage`` (default: its last stage), e.g.
        for ``socialpoint evaluate --agent`` or to seat it as a teacher."""
        return self._stage_file(job, agent, stage, self.agents_saved(job, agent), "agent-stage-{}.json",
                                none="was not saved as an agent (its policy cannot be)",
                                what="agent file")

    def _stage_file(self, job: str, agent: str, stage: int | None, stages: list[int], name: str,
                    *, none: str, what: str) -> Path:
        """The file ``name`` (formatted with the stage) of ``stage`` (default: the last of
        ``stages``), refusing a stage that was not saved."""
        if stage is not None and (isinstance(stage, bool) or not isinstance(stage, numbers.Integral)):
            raise RunError(f"stage must be an integer, got {stage!r}")
        if not stages:
            raise RunError(f"{agent!r} of {job!r} {none}")
        stage = stages[-1] if stage is None else int(stage)
        if stage not in stages:
            raise RunError(f"no {what} of stage {stage} for {agent!r} of {job!r} (saved: {stages})")
        return self._agent_dir(job, agent) / name.format(stage)

    def agent(self, job: str, agent: str = "arm_0", stage: int | None = None) -> Any:
        """The robot itself, brought back from its agent file
        (:class:`~socialpoint.agents.agent_file.SavedAgent`: ``.policy``, ``.meta``, ...)."""
        from socialpoint.agents.agent_file import AgentFileError, restore_agent
        path = self.agent_path(job, agent, stage)
        try:
            return restore_agent(self._json(path), where=str(path))
        except AgentFileError as exc:
            raise RunError(str(exc)) from None

    def lineage(self) -> Any:
        """Who taught whom (a ``networkx.DiGraph`` from the run's ``lineage.graphml``): a node
        per job (``condition``, ``seed``, ``generation``, ``teacher_kind``) and per scripted
        teacher profile (``teacher:NAME``), an edge from each teacher to the job it taught."""
        import networkx as nx

        path = self.path / "lineage.graphml"
        if not path.is_file():
            raise RunError(f"{path}: no lineage graph (a run from before lineages)")
        try:
            return nx.read_graphml(io.BytesIO(path.read_bytes()))
        except (SyntaxError, ValueError, KeyError, TypeError, nx.NetworkXError) as exc:
            # (the XML parser's ParseError is a SyntaxError)
            raise RunError(f"{path}: damaged lineage graph ({type(exc).__name__}: {exc}); "
                           "socialpoint run --resume writes it again") from None

    def policy_info(self, job: str, agent: str = "arm_0") -> dict[str, Any]:
        """The robot's policy, teacher, generation, evaluation and summary."""
        return self._json(self._agent_dir(job, agent) / "policy.json")

    def schema_tables(self, job: str, agent: str = "arm_0") -> str:
        """Representative schemas in the paper's table form (§V), as ``socialpoint develop``
        writes them (developmental robots only)."""
        path = self._agent_dir(job, agent) / "schemas.txt"
        if not path.is_file():
            if self.policy_info(job, agent).get("policy") == "developmental":
                raise RunError(f"{path}: missing (a developmental robot's job writes it)")
            raise RunError(f"{agent!r} of {job!r} has no schema tables (not a developmental robot)")
        try:
            return self._read_checked(path).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RunError(f"{path}: not text ({exc})") from None

    # -- figures --------------------------------------------------------------------------

    def plot_conditions(self, *, agent: str = "arm_0") -> Any:
        """Fig. 3 per condition (schemas, mean and spread over seeds, stage lifts) and the
        pointing rate at far objects over training."""
        from socialpoint.population.plots import conditions_figure
        return conditions_figure(self, agent=agent)

    def plot_final(self, *, agent: str = "arm_0") -> Any:
        """Frozen-evaluation metrics by condition, one dot per seed."""
        from socialpoint.population.plots import final_metrics_figure
        return final_metrics_figure(self, agent=agent)

    def plot_series(self, metric: str, *, agent: str = "arm_0") -> Any:
        """A training-time metric by condition and seed (one line per seed)."""
        from socialpoint.population.plots import series_figure
        return series_figure(self, metric, agent=agent)

    def plot_lineages(self, *, agent: str = "arm_0") -> Any:
        """Final metrics by generation along each lineage (spread over seeds), with
        agreement with the teacher and drift from the first generation."""
        from socialpoint.population.plots import lineages_figure
        return lineages_figure(self, agent=agent)

    def plot_lineage_graph(self) -> Any:
        """Who taught whom, one column per generation."""
        from socialpoint.population.plots import lineage_graph_figure
        return lineage_graph_figure(self)

    def training_record(self, job: str, agent: str = "arm_0") -> Any:
        """A robot's timeline and lifts in the shape ``socialpoint.develop.report`` plots."""
        tl = self.timeline(job, agent)
        lifts = self.events("stage_lift", agent=agent)
        lifts = lifts[lifts["job"] == job]
        rows = tl.drop(columns=["job", "agent"]).to_dict("records")
        for r in rows:
            for k in ("far_present", "only_far_present", "pointing_far", "touched", "fetched"):
                r[k] = bool(r[k])
        pairs = zip(lifts["detail"], lifts["step"], strict=True)
        return SimpleNamespace(timeline=rows, lifts=[(d, int(s)) for d, s in pairs])

    def development_png(self, jobs: dict[str, str], *, agent: str = "arm_0") -> bytes:
        """One robot's Fig. 3 (schema growth with stage lifts, pointing over time) for each
        ``label -> job``, drawn by ``socialpoint develop``'s own plotting."""
        from socialpoint.development_figures import schema_growth_png
        return schema_growth_png({label: self.training_record(job, agent) for label, job in jobs.items()})

    def visual_fields_png(self, job: str, agent: str = "arm_0") -> bytes:
        """One robot's Fig. 4: its visual fields at the end of stage 2 and at the end (mapped
        to motor fields: filled)."""
        from socialpoint.development_figures import fields_panels, visual_fields_png
        info = self.policy_info(job, agent)
        if "motor_vision_map" not in info:
            raise RunError(f"{agent!r} of {job!r} has no motor-vision map (not a developmental robot)")
        shim = SimpleNamespace(memory=self.memory(job, agent),
                               motor_vision_map={int(f): k for f, k in info["motor_vision_map"].items()})
        snapshots = {}
        if 2 in self.stages_saved(job, agent) and 2 in self.agents_saved(job, agent):
            snapshots[2] = SimpleNamespace(
                memory=self._json(self._agent_dir(job, agent) / "stage-2.json"),
                agent=self._json(self.agent_path(job, agent, 2)))
        return visual_fields_png(fields_panels(shim, snapshots), None, self.experiment.camera)


def _by_job(final: pd.DataFrame, metric: str) -> dict[str, float]:
    """Job -> a final metric, for the jobs that have it (none if no job has)."""
    if metric not in final:
        return {}
    col = final[["job", metric]].dropna()
    return dict(zip(col["job"], col[metric].astype(float), strict=True))


def load_run(path: str | Path) -> Run:
    """Open a run directory written by ``socialpoint run``."""
    return Run(path)
