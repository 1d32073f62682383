"""The run directory: tidy store, events, per-stage memories, plots; it agrees with develop_one."""

from __future__ import annotations

import json
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from socialpoint.agents.developmental import DevelopmentalConfig
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.cli import main
from socialpoint.develop import DevelopConfig, develop_one
from socialpoint.population import Store, StoreError, job_specs, loads_experiment, run_experiment, run_job
from socialpoint.population.store import FILENAME

from .conftest import SMALL, tiny


def test_tidy_tables(small):
    jobs = small.jobs()
    assert sorted(jobs["job"]) == ["helpful/seed-0", "helpful/seed-1", "never-fetches/seed-0",
                                   "never-fetches/seed-1"]
    m = small.metrics()
    assert list(m.columns) == ["run", "job", "condition", "teacher", "generation", "agent", "policy",
                               "seed", "stage", "step", "metric", "value"]
    assert set(m["run"]) == {"small"} and set(m["generation"]) == {0}
    assert set(m["teacher"]) == {"helpful", "never-fetches"}
    assert not m.duplicated(["job", "agent", "step", "metric"]).any()
    final = small.final()
    assert len(final) == 4
    for col in ("reach_accuracy", "touch_success_in_reach", "pointing_rate_far", "schemas",
                "stage_reached", "stage_2_step"):
        assert final[col].notna().all(), col
    schemas = small.series("schemas")
    per_job = schemas.groupby(["condition", "seed"], observed=True)["step"].agg(["min", "max", "count"])
    assert (per_job["min"] == 0).all() and (per_job["max"] == 949).all()
    assert (per_job["count"] == 96).all()                       # every 10th step and the last
    assert (schemas.groupby(["condition", "seed"], observed=True)["value"]
            .apply(lambda v: bool(np.all(np.diff(v.to_numpy()) >= 0))).all())    # schemas only grow
    agents = small.agents()
    assert set(agents["policy"]) == {"developmental"} and set(agents["teacher_kind"]) == {"human"}


def test_events_match_the_timeline(small):
    for job in small.jobs()["job"]:
        tl = small.timeline(job)
        ev = small.events()
        ev = ev[ev["job"] == job]
        helps = ev[ev["event"] == "help"]
        assert len(helps) == int(tl["fetched"].sum())
        pointing = ev[ev["event"] == "pointing"]
        runs = int(((tl["pointing_far"] == 1) & (tl["pointing_far"].shift(fill_value=0) == 0)).sum())
        assert len(pointing) == runs
        assert pointing["detail"].astype(int).sum() == int(tl["pointing_far"].sum())
        lifts = ev[ev["event"] == "stage_lift"]
        final = small.final()
        row = final[final["job"] == job].iloc[0]
        assert len(lifts) == int(row["stage_reached"]) - 1
        for _, lift in lifts.iterrows():
            assert row[f"stage_{lift['stage']}_step"] == lift["step"]
            assert tl.loc[tl["step"] == lift["step"] + 1, "stage"].tolist() in ([lift["stage"]], [])
    if small.conditions == ["helpful", "never-fetches"]:
        ev = small.events("help")
        assert set(ev["condition"]) <= {"helpful"}                  # the control never fetches


def test_memories_at_the_end_of_each_stage(small, small_run):
    for job in small.jobs()["job"]:
        reached = int(small.final().set_index("job").loc[job, "stage_reached"])
        assert small.stages_saved(job) == list(range(1, reached + 1))
        for stage in range(1, reached + 1):
            assert len(small.memory(job, stage=stage)) > 0
        sizes = [len(small.memory(job, stage=s)) for s in range(1, reached + 1)]
        assert sizes == sorted(sizes)
        assert small.agents_saved(job) == list(range(1, reached + 1))
        saved = small.agent(job)
        assert saved.policy.stage == reached and saved.meta["job"] == job
        assert memory_to_dict(saved.policy.memory) == memory_to_dict(small.memory(job))
        info = small.policy_info(job)
        assert info["teacher"] == job.split("/")[0] and info["generation"] == 0
        assert "## A. Motor babbling" in small.schema_tables(job)
    assert (small_run / "plots" / "conditions.png").read_bytes()[:4] == b"\x89PNG"
    assert (small_run / "plots" / "final_metrics.png").read_bytes()[:4] == b"\x89PNG"
    summary = json.loads((small_run / "summary.json").read_text())
    assert set(summary["conditions"]) == {"helpful", "never-fetches"}


def test_the_store_holds_what_develop_one_computes(small):
    """The population job is the develop runner's development: same numbers, same memories."""
    out = develop_one(DevelopConfig(seed=1, steps=950, eval_trials=3, p_help=0.0, world="ideal",
                                    agent=DevelopmentalConfig(min_motor_samples=1,
                                                              max_motor_samples=1)))
    row = small.final().set_index("job").loc["never-fetches/seed-1"]
    for k in ("reach_accuracy", "touch_success_in_reach", "pointing_rate_far", "far_reach_value",
              "pointing_rate_play"):
        assert row[k] == pytest.approx(out.metrics[k], abs=0), k
    assert row["schemas"] == len(out.agent.memory)
    stage = out.agent.staging.stage
    stored = small.memory("never-fetches/seed-1", stage=stage)
    assert memory_to_dict(stored) == memory_to_dict(out.agent.memory)
    assert 2 in out.training.snapshots                 # stage 3 was reached
    assert memory_to_dict(small.memory("never-fetches/seed-1", stage=2)) == \
        out.training.snapshots[2].memory
    tl = small.timeline("never-fetches/seed-1")
    assert tl["schemas"].tolist() == [t["schemas"] for t in out.training.timeline]
    assert tl["pointing_far"].astype(bool).tolist() == [t["pointing_far"] for t in out.training.timeline]


def test_a_crash_inside_the_write_leaves_no_rows(tmp_path):
    exp = loads_experiment(tiny(40))
    spec = job_specs(exp)[0]
    res = run_job(spec)
    res.timeline.append(("arm_0", 0, 1, 0, 0, 0, 0, 0, 0, 0, "stay"))    # a duplicate key: fails late
    with Store(tmp_path / FILENAME) as store:
        with pytest.raises(sqlite3.IntegrityError):
            store.write_job(res, backend="serial")
        for table in ("agents", "metrics", "events", "timeline"):
            assert store.rows(f"SELECT COUNT(*) FROM {table}") == [(0,)], table
        assert store.done_jobs() == set()
        res.timeline.pop()
        store.write_job(res, backend="serial")
        store.write_job(res, backend="serial")                 # a second write adds nothing
        assert store.done_jobs() == {spec.job_id}
        assert store.rows("SELECT COUNT(*) FROM timeline") == [(40,)]


def test_a_run_directory_belongs_to_one_experiment(tmp_path, capsys):
    run_experiment(loads_experiment(tiny(30)), tmp_path, progress=False)
    other = loads_experiment(tiny(31))
    with pytest.raises(StoreError, match="another experiment"):
        run_experiment(other, tmp_path, progress=False, resume=True)
    path = tmp_path / "other.toml"
    path.write_text(other.source)
    assert main(["run", str(path), "--out", str(tmp_path), "--resume", "--quiet"]) == 2
    assert "another experiment" in capsys.readouterr().err
    path.write_text(tiny(30))
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 2    # done, no --resume
    assert "--resume" in capsys.readouterr().err


def test_small_experiment_text_is_valid():
    assert loads_experiment(SMALL).steps == 950


def test_a_stored_robots_figures_are_drawn_without_the_simulator(small_run):
    """``Run.development_png`` and ``Run.visual_fields_png`` (Figs. 3 and 4 of a stored
    robot) in a fresh interpreter: PNGs, and pybullet never loaded."""
    code = (
        "import sys; from socialpoint.population import load_run\n"
        f"run = load_run({str(small_run)!r})\n"
        "jobs = {j.split('/')[0]: j for j in run.jobs()['job'] if j.endswith('seed-0')}\n"
        "a = run.development_png(jobs); b = run.visual_fields_png(jobs['helpful'])\n"
        "print(len(jobs), a[:4] == b'\\x89PNG', b[:4] == b'\\x89PNG', 'pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["2", "True", "True", "False"]


def test_a_saved_control_evaluates_as_its_run_measured_it(tmp_path):
    """A condition whose robots stop at an earlier stage (a control) is measured on the
    experiment's stages; its agent file says so, so that `socialpoint evaluate` of it with
    its seed gives the run's figures — before, the stage-3 measures came back None."""
    from socialpoint.agents.agent_file import load_agent
    from socialpoint.develop.run import evaluate_saved
    from socialpoint.population import load_run

    text = SMALL.replace("seeds = [0, 1]", "seeds = [0]").replace("steps = 950", "steps = 40") \
        .replace('teacher = "never-fetches"', 'teacher = "never-fetches"\nstages = 2')
    run_experiment(loads_experiment(text), out=tmp_path / "r", progress=False)
    run = load_run(tmp_path / "r")
    final = run.final().set_index("job")
    for job, meta_stages in (("helpful/seed-0", None), ("never-fetches/seed-0", 3)):
        saved = load_agent(run.agent_path(job))
        assert saved.meta.get("measure_stages") == meta_stages
        report = evaluate_saved(saved, seed=0)
        for key in ("touch_success_in_reach", "pointing_rate_far", "reach_accuracy"):
            assert report[key] is not None, (job, key)
            assert report[key] == pytest.approx(final.loc[job, key]), (job, key)


def test_a_misspelt_job_or_metric_is_refused_with_what_there_is(small):
    """``series``, ``by_generation`` (and the plots on them) refuse a metric the store does
    not hold, listing those it does, instead of an empty table or a plot of nothing; a job
    that did not finish is refused listing the finished ones."""
    from socialpoint.population import RunError

    with pytest.raises(RunError, match=r"no training-time metric 'pointing_rate' in .* \(its "
                                       r"training-time metrics: .*pointing_rate_far_play"):
        small.series("pointing_rate")
    with pytest.raises(RunError, match="no final metric 'nonmetric'"):
        small.by_generation("nonmetric")
    assert not small.series("schemas").empty
    first = small.jobs()["job"].iloc[0]
    with pytest.raises(RunError, match=rf"no finished job 'nobody/seed-0' in .* \(finished: "
                                       rf"{re.escape(first)}"):
        small.timeline("nobody/seed-0")


def test_a_metric_robot_or_event_the_run_lacks_is_refused_not_an_empty_table(small):
    """A final-only metric asked as a series (``reach_accuracy``), a series-only one along
    the lineages (``help_rate_play``), a misspelt metric or event, a robot no job has and a
    job that did not finish gave empty tables (or NaN values) without a word; each is now
    refused naming it and what the run has."""
    from socialpoint.population import RunError

    job = small.jobs()["job"].iloc[0]
    refused = {
        "no training-time metric 'reach_accuracy'.*training-time metrics: .*schemas":
            lambda: small.series("reach_accuracy"),
        "no final metric 'help_rate_play'.*final metrics: .*reach_accuracy":
            lambda: small.by_generation("help_rate_play"),
        "no metric 'pointing_rate'": lambda: small.metrics("pointing_rate"),
        "no event 'stage_lfit': a run records stage_lift, pointing, help":
            lambda: small.events("stage_lfit"),
        r"no robot 'arm_1' in .* \(its robots: arm_0\)": lambda: small.final(agent="arm_1"),
        "no robot 'arm_2'": lambda: small.timeline(job, agent="arm_2"),
        "no robot 'arm_3'": lambda: small.series("schemas", agent="arm_3"),
        "no robot 'arm_4'": lambda: small.events(agent="arm_4"),
        "no robot 'arm_5'": lambda: small.metrics(agent="arm_5"),
        "no robot 'arm_6'": lambda: small.answers(agent="arm_6"),
        "no finished job 'nobody/seed-0'": lambda: small.answers("nobody/seed-0"),
    }
    for message, call in refused.items():
        with pytest.raises(RunError, match=message):
            call()
    # what the run has still reads
    assert set(small.events()["event"]) <= {"stage_lift", "pointing", "help"}
    assert not small.events("stage_lift").empty
    assert len(small.final(agent=None)) == len(small.final()) == 4
    assert not small.series("schemas", agent="arm_0").empty
    assert small.answers(agent="teacher").empty        # (no robot teacher in this run)
    assert not small.answers(job).empty and not small.metrics("reach_accuracy").empty


def test_a_stage_that_is_not_an_integer_is_refused(small):
    """agent_path(job, stage=True) gave memories/.../agent-stage-True.json, a file no job
    wrote, and stage '2' or 2.0 was 'no memory of stage 2 (saved: [1, 2, 3])'; a stage is
    now an integer (a numpy one too), else refused naming it."""
    from socialpoint.population import RunError

    job = small.jobs()["job"].iloc[0]
    for bad in (True, "2", 2.0):
        for read in (small.agent_path, small.memory, small.agent):
            with pytest.raises(RunError, match=re.escape(f"stage must be an integer, got {bad!r}")):
                read(job, stage=bad)
    assert small.agent_path(job, stage=np.int64(2)) == small.agent_path(job, stage=2)
    assert small.agent_path(job, stage=2).name == "agent-stage-2.json"
    assert len(small.memory(job, stage=np.int64(2))) == len(small.memory(job, stage=2))


def test_figure_3_has_a_colour_for_every_condition():
    """Five or more conditions (the default experiment has five) drew Fig. 3 with a palette of
    four and raised StopIteration in the development notebook."""
    from types import SimpleNamespace

    from socialpoint.development_figures import schema_growth_png

    runs = {f"c{i}": SimpleNamespace(timeline=[{"step": s, "schemas": s, "pointing_far": False,
                                                "only_far_present": False} for s in range(5)],
                                     lifts=[]) for i in range(6)}
    assert schema_growth_png(runs)[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_python_api_example_of_docs_populations_runs(small_run, monkeypatch):
    """docs/populations.md, "Python API and notebooks": its block runs as written on the
    small run, with that run's directory and conditions in place of the default lineage's
    (gen-0 and clean-1 there, helpful and never-fetches here)."""
    import matplotlib
    import matplotlib.pyplot as plt

    from socialpoint.agents import SchemaMemory

    matplotlib.use("Agg")
    doc = Path(__file__).resolve().parents[2] / "docs" / "populations.md"
    section = doc.read_text().split("## Python API and notebooks", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert 'load_run("runs/default")' in code and '"gen-0/seed-0"' in code
    code = (code.replace('"runs/default"', repr(str(small_run)))
            .replace("gen-0", "helpful").replace("clean-1", "never-fetches"))
    ns: dict[str, object] = {}
    monkeypatch.setattr("builtins.print", lambda *a, **k: ns.setdefault("printed", a))
    exec(compile(code, str(doc), "exec"), ns)
    plt.close("all")
    run = ns["run"]
    assert isinstance(run.memory("helpful/seed-0", stage=2), SchemaMemory)
    assert run.agent_path("helpful/seed-0", stage=3).name == "agent-stage-3.json"
    assert list(run.series("pointing_rate_far_play").columns) == [
        "condition", "teacher", "seed", "agent", "policy", "stage", "step", "value"]
    assert "## A. Motor babbling" in ns["printed"][0]


class _FailingConnection:
    """A store connection whose writes fail as a full disk's do."""

    def __init__(self, conn):
        self._conn = conn

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def execute(self, *args):
        raise sqlite3.OperationalError("database or disk is full")

    executemany = execute


def test_a_job_the_store_cannot_take_is_a_store_error_naming_it(tmp_path):
    """A full disk while a job was stored raised sqlite3.OperationalError, which the
    command line does not catch (a traceback); now a StoreError naming the store and the
    job, which it prints in one line."""
    from types import SimpleNamespace

    from socialpoint.population import StoreError
    from socialpoint.population.store import Store

    spec = SimpleNamespace(run="r", job_id="c/seed-0", condition="c", teacher="t", generation=0,
                           seed=0)
    res = SimpleNamespace(spec=spec, agents=[("arm_0", "developmental", {}, "robot", 0)])
    with Store(tmp_path / "results.sqlite") as store:
        store.conn, real = _FailingConnection(store.conn), store.conn
        try:
            with pytest.raises(StoreError, match=r"results\.sqlite: cannot store job c/seed-0 "
                                                 r"\(database or disk is full\).*--resume"):
                store.write_job(res, backend="serial")
        finally:
            store.conn = real


def test_a_checkpoint_json_cannot_hold_is_a_job_error_naming_the_job_and_file(tmp_path):
    """A plug-in policy whose state JSON cannot hold raised a TypeError, which the command
    line does not catch (a traceback); now a JobError naming the job and the file."""
    from types import SimpleNamespace

    from socialpoint.population.jobs import JobError
    from socialpoint.population.runner import write_checkpoints

    res = SimpleNamespace(spec=SimpleNamespace(job_id="c/seed-0"),
                          checkpoints={"c/seed-0/arm_1/policy.json": {"state": object()}})
    with pytest.raises(JobError, match=r"job c/seed-0: memories/c/seed-0/arm_1/policy\.json "
                                       r"cannot be written as JSON"):
        write_checkpoints(tmp_path, res)
    assert not (tmp_path / "memories" / "c" / "seed-0" / "arm_1" / "policy.json").exists()
