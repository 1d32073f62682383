"""Chains and trees of generations: a condition ``taught_by`` an earlier one has the earlier
condition's student of the same seed, as it ended training, as its robot teacher; jobs run
after the jobs that teach them, on every backend; the lineage graph says who taught whom;
resuming after a lost job redoes only that job."""

from __future__ import annotations

import json
import re

import cv2
import numpy as np
import pytest

from socialpoint.population import load_run, loads_experiment, run_experiment
from socialpoint.population.experiment import ExperimentError
from socialpoint.population.jobs import job_specs
from socialpoint.population.store import FILENAME, RESULT_TABLES, Store

LINEAGE = """
name = "lineage"
seeds = [0, 1]
steps = 30
eval_trials = 1
world = "ideal"

[teachers.human]
p_help = 1.0

[[conditions]]
name = "gen-0"
teacher = "human"
[[conditions]]
name = "gen-1"
taught_by = "gen-0"
[[conditions]]
name = "gen-2"
taught_by = "gen-1"
[[conditions]]
name = "sibling"
taught_by = "gen-0"
"""


def test_a_taught_condition_is_a_generation_of_robot_teachers():
    specs = {s.job_id: s for s in job_specs(loads_experiment(LINEAGE))}
    g0, g1, g2, sib = (specs[f"{c}/seed-1"] for c in ("gen-0", "gen-1", "gen-2", "sibling"))
    assert [s.generation for s in (g0, g1, g2, sib)] == [0, 1, 2, 1]
    assert (g0.teacher_job, g1.teacher_job, g2.teacher_job) == (None, "gen-0/seed-1", "gen-1/seed-1")
    assert (g1.teacher, g1.teacher_kind, g1.develop.robots, g1.develop.p_help) == ("gen-0", "robot", 2, 0.0)
    assert (sib.teacher_job, sib.root_job, g2.root_job) == ("gen-0/seed-1", "gen-0/seed-1",
                                                           "gen-0/seed-1")


@pytest.mark.parametrize("change, fragment", [
    (('name = "gen-2"\ntaught_by = "gen-1"', 'name = "gen-2"\ntaught_by = "gen-9"'),
     "conditions[2].taught_by: 'gen-9' is not an earlier condition"),
    (('name = "gen-1"\ntaught_by = "gen-0"', 'name = "gen-1"\ntaught_by = "gen-2"'),
     "conditions[1].taught_by: 'gen-2' is not an earlier condition (earlier: gen-0)"),
    (('name = "gen-1"\ntaught_by', 'name = "gen-1"\nteacher = "human"\ntaught_by'),
     "conditions[1].teacher: with taught_by the teacher is the earlier condition's robot"),
    (('name = "gen-0"\nteacher = "human"', 'name = "gen-0"'),
     "conditions[0]: needs a teacher (a profile) or taught_by"),
])
def test_bad_lineages_are_refused_by_name(change, fragment):
    with pytest.raises(ExperimentError, match=re.escape(fragment)):
        loads_experiment(LINEAGE.replace(*change))


def _teacher_file_of(run, job):
    meta = json.loads(run.agent_path(job).read_text())["meta"]["develop"]
    return meta["policies"][-1][1]["agent_file"]


def test_a_lineage_runs_each_generation_after_its_teacher_and_records_who_taught_whom(tmp_path):
    out = tmp_path / "run"
    summary = run_experiment(loads_experiment(LINEAGE), out, progress=False)
    assert summary.ran == 8
    run = load_run(out)
    # gen-1's teacher is gen-0's student of the same seed, as it ended training
    # (named relative to the run directory, so the files' bytes do not depend on where it is)
    assert _teacher_file_of(run, "gen-1/seed-1") == str(run.agent_path("gen-0/seed-1").relative_to(out))
    assert _teacher_file_of(run, "gen-2/seed-0") == str(run.agent_path("gen-1/seed-0").relative_to(out))
    agents = run.agents()
    assert dict(zip(agents.job, agents.generation, strict=True)) == {
        f"{c}/seed-{k}": g for c, g in (("gen-0", 0), ("gen-1", 1), ("gen-2", 2), ("sibling", 1))
        for k in (0, 1)}
    assert dict(zip(agents.job, agents.teacher, strict=True))["gen-2/seed-0"] == "gen-1"
    g = run.lineage()
    assert set(g.successors("gen-0/seed-0")) == {"gen-1/seed-0", "sibling/seed-0"}
    assert list(g.successors("gen-1/seed-1")) == ["gen-2/seed-1"]
    assert list(g.predecessors("gen-0/seed-1")) == ["teacher:human"]
    assert g.nodes["gen-2/seed-1"]["generation"] == 2
    # who taught whom, as a table; what each robot did when asked; agreement and drift
    table = run.lineage_table().set_index("job")
    assert table.loc["gen-2/seed-1", "root_job"] == "gen-0/seed-1"
    assert table.loc["gen-2/seed-1", "teacher_job"] == "gen-1/seed-1"
    assert table.loc["gen-0/seed-1", "teacher_job"] == ""
    answers = run.answers(agent=None)

    def said(job, agent):
        rows = answers[(answers.job == job) & (answers.agent == agent)]
        return list(zip(rows.probe, rows.asked, rows.answer, strict=True))

    assert said("gen-1/seed-1", "teacher") == said("gen-0/seed-1", "arm_0") != []
    assert said("gen-0/seed-1", "teacher") == []              # taught by a human
    final = run.final().set_index("job")
    assert final.loc["gen-0/seed-0", ["agreement_teacher", "agreement_gen0"]].isna().all()
    assert final.loc[["gen-1/seed-0", "gen-2/seed-1"], "drift"].between(0, 1).all()
    lin = run.lineages()
    assert sorted(zip(lin.lineage, lin.seed, lin.generations, strict=True)) == [
        ("gen-0 > gen-1 > gen-2", 0, 3), ("gen-0 > gen-1 > gen-2", 1, 3),
        ("gen-0 > sibling", 0, 2), ("gen-0 > sibling", 1, 2)]
    assert list(run.by_generation("drift").query("seed == 1 and lineage == 'gen-0 > sibling'").job) == [
        "gen-0/seed-1", "sibling/seed-1"]
    # the metrics by generation, drawn
    from socialpoint.population.plots import has_lineage

    assert has_lineage(run)
    png = (out / "plots" / "lineages.png").read_bytes()
    assert cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR).shape[0] > 100


def test_a_run_without_generations_draws_no_lineage(tmp_path):
    text = LINEAGE.split("[[conditions]]\nname = \"gen-1\"")[0]
    out = tmp_path / "run"
    run_experiment(loads_experiment(text), out, progress=False)
    assert (out / "lineage.graphml").is_file() and (out / "plots" / "conditions.png").is_file()
    assert not (out / "plots" / "lineages.png").exists()


def test_resuming_a_lineage_redoes_only_the_lost_generation(tmp_path):
    out = tmp_path / "run"
    exp = loads_experiment(LINEAGE)
    run_experiment(exp, out, progress=False)
    before = load_run(out).final().sort_values("job").reset_index(drop=True)
    with Store(out / FILENAME) as store:               # as if killed before gen-2 finished
        store.forget_job("gen-2/seed-0")
    again = run_experiment(exp, out, resume=True, progress=False)
    assert (again.ran, again.skipped) == (1, 7)
    after = load_run(out).final().sort_values("job").reset_index(drop=True)
    assert after.equals(before)


def test_a_resumed_later_generation_waits_for_its_lineages_first_job(tmp_path, monkeypatch):
    """Resumed with the first generation to run again (its files damaged) and its teacher
    stored, a later generation starts only once the first is stored again — whatever order
    the backend takes the ready jobs in (here: the last first) — so its drift is measured."""
    from socialpoint.population import runner

    out = tmp_path / "run"
    exp = loads_experiment(LINEAGE)
    run_experiment(exp, out, progress=False)
    before = load_run(out).final().sort_values("job").reset_index(drop=True)
    with Store(out / FILENAME) as store:
        store.forget_job("gen-2/seed-0")
    policy = out / "memories" / "gen-0" / "seed-0" / "arm_0" / "policy.json"
    policy.write_text(policy.read_text() + " ")          # gen-0/seed-0 is run again
    execute = runner.execute
    first = []

    def last_first(ready, **kw):
        first.extend(s.job_id for s in ready)
        return execute(list(reversed(ready)), **kw)

    monkeypatch.setattr(runner, "execute", last_first)
    run_experiment(exp, out, resume=True, progress=False)
    assert first == ["gen-0/seed-0"]                       # gen-2 waited for it
    after = load_run(out).final().sort_values("job").reset_index(drop=True)
    assert after.equals(before)
    assert after.set_index("job").loc["gen-2/seed-0", "drift"] >= 0


def test_a_lineage_gives_the_same_results_on_the_process_backend(tmp_path):
    exp = loads_experiment(LINEAGE)
    run_experiment(exp, tmp_path / "serial", progress=False)
    run_experiment(exp, tmp_path / "process", backend="process", workers=2, progress=False)
    a = load_run(tmp_path / "serial").final().sort_values("job").reset_index(drop=True)
    b = load_run(tmp_path / "process").final().sort_values("job").reset_index(drop=True)
    assert a.equals(b)
    with Store(tmp_path / "serial" / FILENAME) as x, Store(tmp_path / "process" / FILENAME) as y:
        for table in RESULT_TABLES:                  # every row, the files' bytes included
            assert x.dump(table) == y.dump(table), table
    assert (tmp_path / "serial" / "lineage.graphml").read_bytes() == (
        tmp_path / "process" / "lineage.graphml").read_bytes()


def test_drift_is_measured_against_the_first_generation_of_the_lineage(tmp_path):
    """A student's agreement_gen0 and drift come from its answers and the stored answers of
    its lineage's first job (not its teacher's)."""
    from socialpoint.population.jobs import JobResult
    from socialpoint.population.runner import drift_metrics

    specs = {s.job_id: s for s in job_specs(loads_experiment(LINEAGE))}
    with Store(tmp_path / FILENAME) as store:
        for job, said in (("gen-0/seed-0", ["gave:ball_0", "none", "touched:ball_0", "none"]),
                          ("gen-1/seed-0", ["none", "none", "none", "none"])):
            res = JobResult(spec=specs[job], agents=[("arm_0", "developmental", "x", "human", 0)],
                            answers=[("arm_0", i, "ball_0", a) for i, a in enumerate(said)])
            store.write_job(res, backend="serial")
        student = JobResult(spec=specs["gen-2/seed-0"],
                            agents=[("arm_0", "developmental", "gen-1", "robot", 2)],
                            metrics=[("arm_0", 4, 30, "stage_reached", 4.0)],
                            answers=[("arm_0", i, "ball_0", a) for i, a in
                                     enumerate(["gave:ball_0", "none", "none", "none"])])
        got = drift_metrics(student, store)
        assert got == [("arm_0", 4, 30, "agreement_gen0", 0.75), ("arm_0", 4, 30, "drift", 0.25)]
        assert drift_metrics(JobResult(spec=specs["gen-0/seed-0"]), store) == []


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_a_backend_starts_a_released_job_once_the_caller_has_taken_its_teachers(backend):
    """The backends run the dependency graph: ``more(result)`` is asked only after the
    caller has taken that result (stored it), and what it returns runs in the same call."""
    from dataclasses import replace

    from socialpoint.population.backends import execute

    specs = {s.job_id: s for s in job_specs(loads_experiment(LINEAGE.replace("steps = 30", "steps = 3")))}
    first = [specs["gen-0/seed-0"], specs["gen-0/seed-1"]]
    later = {"gen-0/seed-0": [replace(specs["sibling/seed-0"], teacher_job=None, teacher_kind="human",
                                      develop=replace(specs["gen-0/seed-0"].develop))]}
    log = []

    def more(res):
        log.append(("more", res.spec.job_id))
        return later.get(res.spec.job_id, [])

    for res in execute(first, backend=backend, workers=2, more=more):
        log.append(("took", res.spec.job_id))
    took = [j for what, j in log if what == "took"]
    assert sorted(took) == ["gen-0/seed-0", "gen-0/seed-1", "sibling/seed-0"]
    for job in took:
        assert log.index(("took", job)) < log.index(("more", job))
    assert took.index("sibling/seed-0") > took.index("gen-0/seed-0")
