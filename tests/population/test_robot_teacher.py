"""A robot teacher (``kind = "robot"``): a saved robot seated beside the student answers its
pointing only with what it learnt; the human only presents; the student's generation is
the teacher's + 1; bad teacher profiles are refused by name."""

from __future__ import annotations

import json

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


def test_a_job_with_a_robot_teacher_records_only_the_student(teacher_file):
    exp = loads_experiment(_experiment(f'kind = "robot"\nagent_file = "{teacher_file}"'))
    res = run_job(job_specs(exp)[1])
    assert res.agents == [("arm_0", "developmental", "robot", "robot", 3)]
    assert {row[0] for row in res.metrics} == {"arm_0"}
    assert not any(path.startswith("by-a-robot/seed-0/arm_1") for path in res.checkpoints)


@pytest.mark.parametrize("teacher, fragment", [
    ('kind = "robot"', "teachers.robot: a robot teacher needs agent_file"),
    ('kind = "robot"\nagent_file = "AGENT"\np_help = 0.5',
     "teachers.robot.p_help: a robot teacher answers with what it learnt"),
    ('kind = "robot"\nagent_file = "nowhere.json"', "nowhere.json: no such agent file"),
    ('agent_file = "AGENT"', "teachers.robot.agent_file: only a robot teacher has an agent file"),
    ('kind = "dog"', "teachers.robot.kind"),
])
def test_bad_robot_teachers_are_refused_by_name(teacher_file, teacher, fragment):
    with pytest.raises(ExperimentError, match=fragment.replace(".", r"\.")):
        loads_experiment(_experiment(teacher.replace("AGENT", str(teacher_file))))


def test_a_robot_teacher_needs_a_free_seat_beside_the_student(teacher_file):
    text = _experiment(f'kind = "robot"\nagent_file = "{teacher_file}"').replace(
        "[teachers.human]", "[table]\nhumans = 2\nhuman_seats = [1, 7]\n[[table.robots]]\nseat = 0\n"
        "[teachers.human]")
    with pytest.raises(ExperimentError, match="no free seat beside the student"):
        loads_experiment(text)
