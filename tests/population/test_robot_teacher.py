"""A robot teacher (``kind = "robot"``): a saved robot seated beside the student answers its
pointing only with what it learnt; the human only presents; the student's generation is
the teacher's + 1; bad teacher profiles are refused by name."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from socialpoint.develop import DevelopConfig, train
from socialpoint.population import loads_experiment
from socialpoint.population.experiment import ExperimentError
from socialpoint.population.jobs import job_specs, run_job


@pytest.fixture(scope="module")
def teacher_file(tmp_path_factory):
    """A robot (a few hundred steps of development) saved as if from generation 2."""
    training = train(DevelopConfig(seed=4, steps=200, eval_trials=1))
    path = tmp_path_factory.mktemp("teacher") / "agent.json"
    path.write_text(json.dumps(training.agent_document(meta={"generation": 2})))
    return path


def _experiment(teacher: str) -> str:
    return f"""
name = "taught"
seeds = [0]
steps = 30
eval_trials = 1
world = "ideal"

[teachers.human]
p_help = 1.0

[teachers.robot]
{teacher}

[[conditions]]
name = "by-a-human"
teacher = "human"
[[conditions]]
name = "by-a-robot"
teacher = "robot"
"""


def test_a_robot_teacher_sits_beside_the_student_and_the_human_only_presents(teacher_file):
    exp = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"'))
    t = exp.teachers["robot"]
    assert (t.kind, t.seat, t.generation, t.p_help) == ("robot", 1, 2, 0.0)
    human, robot = job_specs(exp)
    assert (human.develop.robots, human.generation, human.teacher_kind) == (1, 0, "human")
    assert robot.develop.robots == 2 and robot.develop.seating == (0, 1, 4)
    assert robot.develop.p_help == 0.0                     # nobody but the robot answers
    assert robot.develop.far_reachable_by == 1             # far objects within its reach
    assert human.develop.far_reachable_by is None
    assert robot.policies[-1] == ("saved", {"agent_file": str(teacher_file)})
    assert (robot.generation, robot.teacher_kind) == (3, "robot")


def test_a_robot_teacher_file_is_read_once_when_the_experiment_is_checked(teacher_file,
                                                                         monkeypatch):
    """Its seat's check and its generation come from one reading of the file (an agent
    file can be megabytes)."""
    import socialpoint.agents.agent_file as agent_file

    reads = []
    real = agent_file.read_agent_document
    monkeypatch.setattr(agent_file, "read_agent_document",
                        lambda path: reads.append(str(path)) or real(path))
    exp = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"'))
    assert exp.teachers["robot"].generation == 2
    assert reads == [str(teacher_file)]


def test_a_job_with_a_robot_teacher_records_only_the_student(teacher_file):
    exp = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"'))
    res = run_job(job_specs(exp)[1])
    assert res.agents == [("arm_0", "developmental", "robot", "robot", 3)]
    assert {row[0] for row in res.metrics} == {"arm_0"}
    assert not any(path.startswith("by-a-robot/seed-0/arm_1") for path in res.checkpoints)


@pytest.mark.parametrize("teacher, fragment", [
    ('kind = "robot"', "conditions[1].teacher: the robot profile 'robot' has no agent_file"),
    ('kind = "robot"\nagent_file = "AGENT"\nanswer_p = 1.2', "teachers.robot.answer_p: must be <= 1"),
    ('kind = "robot"\nagent_file = "AGENT"\noverlook = -0.5', "teachers.robot.overlook: must be >= 0"),
    ('kind = "robot"\nagent_file = "AGENT"\np_help = 0.5',
     "teachers.robot.p_help: a robot teacher answers with what it learnt"),
    ('kind = "robot"\nagent_file = "nowhere.json"', "nowhere.json: no such agent file"),
    ('agent_file = "AGENT"', "teachers.robot.agent_file: only a robot teacher has agent_file"),
    ('answer_p = 0.5', "teachers.robot.answer_p: only a robot teacher has answer_p"),
    ('kind = "dog"', "teachers.robot.kind"),
])
def test_bad_robot_teachers_are_refused_by_name(teacher_file, teacher, fragment):
    with pytest.raises(ExperimentError, match=re.escape(fragment)):
        loads_experiment(_experiment(teacher.replace("AGENT", str(teacher_file))))


def test_a_robot_teacher_needs_a_free_seat_beside_the_student(teacher_file):
    text = _experiment(f'kind = "robot"\nagent_file = "{teacher_file}"').replace(
        "[teachers.human]", "[table]\nhumans = 2\nhuman_seats = [1, 7]\n[[table.robots]]\nseat = 0\n"
        "[teachers.human]")
    with pytest.raises(ExperimentError, match="no free seat beside the student"):
        loads_experiment(text)


def test_a_noisy_robot_teacher_gets_its_noises_in_its_seat(teacher_file):
    exp = loads_experiment(_experiment(
        f'kind = "robot"\nagent_file = "{teacher_file}"\nanswer_p = 0.75\noverlook = 0.2'))
    assert job_specs(exp)[1].policies[-1] == ("saved", {"agent_file": str(teacher_file),
                                                        "answer_p": 0.75, "overlook": 0.2})


LINEAGE = """
name = "noisy-lineage"
seeds = [0]
steps = 30
[teachers.human]
[teachers.noisy]
kind = "robot"
answer_p = 0.5
[[conditions]]
name = "g0"
teacher = "human"
[[conditions]]
name = "clean"
taught_by = "g0"
[[conditions]]
name = "noisy"
taught_by = "g0"
teacher = "noisy"
"""


def test_a_condition_taught_by_another_takes_its_noise_from_a_robot_profile():
    from socialpoint.population.jobs import with_teacher_file

    exp = loads_experiment(LINEAGE)
    g0, clean, noisy = job_specs(exp)
    assert (clean.teacher_job, noisy.teacher_job) == ("g0/seed-0", "g0/seed-0")
    assert exp.condition("noisy").noise == "noisy" and exp.condition("clean").noise is None
    assert clean.policies[-1][1] == {"agent_file": "<the teacher job's agent file>"}
    assert noisy.policies[-1][1] == {"agent_file": "<the teacher job's agent file>", "answer_p": 0.5}
    assert with_teacher_file(noisy, "/x/agent.json").policies[-1][1] == {
        "agent_file": "/x/agent.json", "answer_p": 0.5}
    assert with_teacher_file(clean, "/x/agent.json").policies[-1][1] == {"agent_file": "/x/agent.json"}


@pytest.mark.parametrize("change, fragment", [
    (('teacher = "noisy"', 'teacher = "human"'), "conditions[2].teacher: with taught_by the teacher is"),
    (('teacher = "noisy"', 'teacher = "nobody"'), "conditions[2].teacher: with taught_by the teacher is"),
    (('name = "g0"\nteacher = "human"', 'name = "g0"\nteacher = "noisy"'),
     "conditions[0].teacher: the robot profile 'noisy' has no agent_file"),
])
def test_bad_noise_profiles_are_refused_by_name(change, fragment):
    with pytest.raises(ExperimentError, match=fragment.replace(".", r"\.").replace("[", r"\[")):
        loads_experiment(LINEAGE.replace(*change))


def test_a_naming_robot_teacher_names_in_its_seat_and_the_humans_fall_silent(teacher_file):
    named = LINEAGE.replace("answer_p = 0.5", "names = true").replace(
        "steps = 30", "steps = 30\nstages = 6")
    g0, clean, noisy = job_specs(loads_experiment(named))
    assert noisy.policies[-1] == ("saved", {"agent_file": "<the teacher job's agent file>",
                                            "names": True})
    assert g0.develop.humans_speak and not noisy.develop.humans_speak   # words: the robot's
    silent = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"\n'
                                          f'silent = true'))
    robot3 = job_specs(silent)[1]
    assert robot3.policies[-1] == ("saved", {"agent_file": str(teacher_file), "silent": True})
    assert robot3.develop.humans_speak              # stage 3: nobody speaks anyway, as before
    # a teacher saved before its voice lifted has no words to name with: refused on load
    with pytest.raises(ExperimentError, match="teachers.robot.agent_file: saved parameter "
                                              "'names': the robot in .* is in stage [12];"):
        loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"\n'
                                     f'names = true'))
    with pytest.raises(ExperimentError, match=re.escape("teachers.robot.names: a robot teacher "
                                                        "that names cannot be silent too")):
        loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"\n'
                                     f'names = true\nsilent = true'))
    with pytest.raises(ExperimentError, match=re.escape("teachers.robot.names: only a robot "
                                                        "teacher has names")):
        loads_experiment(_experiment("names = true"))
    # a lineage's robot (no agent file) names only from stage 6: refused on load below it,
    # not when its student is seated after its whole development
    with pytest.raises(ExperimentError, match=re.escape("teachers.noisy.names: a robot names "
                                                        "objects once its voice has lifted")):
        loads_experiment(named.replace("stages = 6", "stages = 5"))


def test_a_lineage_teacher_that_cannot_take_its_seat_stops_the_run_with_one_line(tmp_path):
    """A lineage's robot asked to name whose voice never lifted in its own development (30
    steps: it ends in stage 1) is found only when its student's job seats it: the run stops
    with a :class:`JobError` naming the job, the teacher's file and why — one line on the
    command line, no traceback — and the teacher's own job stays stored."""
    from socialpoint.population import JobError, load_run, run_experiment

    named = LINEAGE.replace("answer_p = 0.5", "names = true").replace(
        "steps = 30", "steps = 30\nstages = 6")
    with pytest.raises(JobError, match=re.escape("job noisy/seed-0 (its teacher: memories/g0/"
                                                 "seed-0/arm_0/agent-stage-1.json): seat arm_1 "
                                                 "('saved' policy): saved parameter 'names'")):
        run_experiment(loads_experiment(named), tmp_path / "run", progress=False)
    assert "g0/seed-0" in load_run(tmp_path / "run").jobs()["job"].tolist()
    (tmp_path / "exp.toml").write_text(named)
    proc = subprocess.run([sys.executable, "-m", "socialpoint", "run", str(tmp_path / "exp.toml"),
                           "--out", str(tmp_path / "cli"), "--quiet"],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "job noisy/seed-0" in proc.stderr and "in stage 1" in proc.stderr


def test_a_finished_run_reads_wherever_it_is_once_its_teachers_file_is_gone(
        teacher_file, tmp_path, monkeypatch):
    """A run whose robot teacher was named by a relative path reads from any directory, and
    after the file has moved: the run's store holds what it found, and reading it opens no
    teacher again."""
    from socialpoint.population import load_run, run_experiment

    work = tmp_path / "project"
    work.mkdir()
    (work / "teacher.json").write_bytes(teacher_file.read_bytes())
    monkeypatch.chdir(work)
    exp = loads_experiment(_experiment('kind = "robot"\nagent_file = "teacher.json"'))
    run_experiment(exp, "out", progress=False)
    here = load_run("out").final()
    monkeypatch.chdir(tmp_path)
    (work / "teacher.json").unlink()
    there = load_run(work / "out")
    assert there.final().equals(here) and there.conditions == ["by-a-human", "by-a-robot"]
    with pytest.raises(ExperimentError, match="no such agent file"):   # running it still checks
        loads_experiment(there.experiment.source)


def test_the_lineage_graph_gives_a_saved_teacher_its_generation(teacher_file):
    from socialpoint.population.runner import lineage_graph

    exp = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"'))
    g = lineage_graph(job_specs(exp))
    assert g.nodes["teacher:robot"]["generation"] == 2          # its file's; its student 3
    assert g.nodes["teacher:human"]["generation"] == -1          # a scripted human has none


FRENCH = {"ball": "balle", "block": "bloc", "request": "donne", "cylinder": "cylindre",
          "disc": "disque"}


def test_a_saved_seat_is_checked_against_the_experiments_own_words(tmp_path, teacher_file):
    """On load a saved seat or robot teacher is built as its job builds it: hearing the
    experiment's vocabulary, at its own seat (before, with the default words at arm_0: a
    robot trained with the experiment's words was refused, one trained with the default
    words accepted and every job then crashed)."""
    from socialpoint.vocabulary import Vocabulary

    french = Vocabulary(entries=tuple(FRENCH.items()))
    doc = train(DevelopConfig(seed=4, steps=20, eval_trials=1, vocabulary=french)).agent_document()
    french_file = tmp_path / "french.json"
    french_file.write_text(json.dumps(doc))
    words = "[vocabulary]\n" + "".join(f'{k} = "{v}"\n' for k, v in FRENCH.items())

    def seat(path) -> str:
        return (f'name = "v"\nseeds = [0]\nsteps = 30\n{words}[table]\n[[table.robots]]\n'
                f'[[table.robots]]\npolicy = "saved"\nparams = {{ agent_file = "{path}" }}\n'
                f'[teachers.helpful]\np_help = 1.0\n[[conditions]]\nname = "c"\n'
                f'teacher = "helpful"\n')

    loads_experiment(seat(french_file))
    with pytest.raises(ExperimentError, match=re.escape("table.robots[1].params: ") + ".*"
                       + re.escape("the seat arm_1 hears ['balle'")):
        loads_experiment(seat(teacher_file))
    teacher = (f'kind = "robot"\nagent_file = "{french_file}"')
    loads_experiment(_experiment(teacher) + words)
