"""The curriculum drives training and evaluation; the developmental robot is an ordinary
policy (a plug-in with its members does exactly what it does); the student is any seat."""

from __future__ import annotations

import ast
import pathlib
from dataclasses import replace

import numpy as np
import pytest

from socialpoint.agents.developmental import Choice, DevelopmentalConfig
from socialpoint.agents.policy import make_policy, register_policy
from socialpoint.curriculum import CURRICULUM, LAST_STAGE, SUCCESS, Control, stage, stage_lifting
from socialpoint.develop import DevelopConfig, develop_one, evaluate, train
from socialpoint.develop.evaluation import MEASURES, TRAINING_MEASURES
from socialpoint.develop.training import make_env
from socialpoint.world.config import Placement

ROOT = pathlib.Path(__file__).resolve().parents[2] / "socialpoint"


def test_every_stage_names_measures_that_exist_and_controls_that_fit():
    fields = set(DevelopConfig.__dataclass_fields__)
    for st in CURRICULUM:
        assert set(st.measures) <= set(MEASURES), st.name
        assert set(st.training_measures) <= set(TRAINING_MEASURES), st.name
        assert st.success in SUCCESS
        for ctl in st.controls:
            assert set(ctl.changes) <= fields
            assert set(ctl.measures) <= set(st.measures) | set(st.training_measures)
    assert stage_lifting("objects").setup.objects and not stage(2).setup.objects
    with pytest.raises(ValueError, match="no stage 9"):
        stage(9)
    with pytest.raises(ValueError, match="stages"):
        DevelopConfig(stages=LAST_STAGE + 1)


def test_a_stage_may_have_more_controls_each_reporting_its_own_measures():
    seven = stage(7)
    assert [c.name for c in seven.controls] == ["words never heeded", "words shuffled"]
    assert seven.controls[0] is seven.control
    cfg = DevelopConfig(stages=7)
    assert cfg.control(0) == cfg.control() and not cfg.control(0).shuffle_words
    assert cfg.control(1).shuffle_words and cfg.control(1).heed_asking
    with pytest.raises(ValueError, match="controls 0-1, got 2"):
        cfg.control(2)
    assert stage(3).controls == (stage(3).control,) and stage(1).controls == ()
    one = Control(name="a", changes={"p_help": 0.0}, measures=("pointing_rate_far",))
    with pytest.raises(ValueError, match="reported for two controls"):
        replace(stage(3), control=one, more_controls=(one,))
    with pytest.raises(ValueError, match="more_controls without a control"):
        replace(stage(3), control=None, more_controls=(one,))


def test_success_is_read_from_the_robots_own_touch_sensors():
    touch = SUCCESS["touch"]
    assert touch(None, {"touch": np.array([0, 0, 1, 0])}) == 1.0
    assert touch(None, {"touch": np.zeros(4, np.int8)}) == 0.0


def test_nothing_asks_a_policy_for_its_type():
    """No module outside the developmental agent's own special-cases it by type."""
    offences = []
    for path in sorted(ROOT.rglob("*.py")):
        if path.name == "developmental.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance":
                if "DevelopmentalAgent" in ast.dump(node):
                    offences.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offences, offences


class Delegating:
    """A plug-in policy that is not a DevelopmentalAgent but implements every member."""

    def __init__(self, inner):
        self._inner = inner

    def __getattr__(self, name):
        return getattr(self._inner, name)


def _make_delegating(*, context, rng, params):
    return Delegating(make_policy("developmental", context=context, rng=rng, params=params))


register_policy("delegating-developmental", _make_delegating, replace=True)


@pytest.mark.slow
def test_a_plugin_with_the_same_members_develops_and_is_evaluated_identically():
    cfg = DevelopConfig(seed=8, steps=1300, eval_trials=3)
    ref = develop_one(cfg)
    plug = develop_one(replace(cfg, policies=(("delegating-developmental", {}),)))
    assert type(plug.agent) is Delegating
    assert plug.training.timeline == ref.training.timeline
    assert plug.training.lifts == ref.training.lifts and len(ref.training.lifts) == 2
    assert plug.metrics == ref.metrics
    assert plug.agent_document["state"] == ref.agent_document["state"]
    assert plug.agent_document["policy"] == "delegating-developmental"


def test_the_action_carries_the_chosen_utterance():
    agent = make_policy("developmental", context=_ctx(), rng=np.random.Generator(np.random.PCG64(0)),
                        params={})
    action = agent._encode(Choice("motor", 7, say=(3, 1)))
    assert action.tolist() == [7, 3, 1]
    assert agent._encode(Choice("stay", None)).tolist() == [agent.stay, 0, 0]
    with pytest.raises(ValueError, match="slots"):
        agent._encode(Choice("motor", 7, say=(1, 2, 3)))


def _ctx():
    from socialpoint.agents.policy import PolicyContext
    return PolicyContext(n_motor_fields=342, image_width=780, image_height=580, utterance_slots=2)


@pytest.mark.slow
def test_the_student_is_any_seat():
    """With two robots the experimenter follows arm_1: the table is empty until arm_1's own
    'objects' constraint lifts, then objects come; it is evaluated in its own seat."""
    cfg = DevelopConfig(seed=4, steps=820, eval_trials=2, robots=2, humans=1, student=1,
                        world="ideal", agent=DevelopmentalConfig.noise_free())
    res = train(cfg)
    assert res.student == "arm_1" and res.agent is res.policies["arm_1"]
    lift = dict(res.lifts)["objects"]
    tl = res.timelines["arm_1"]
    before = tl[:lift]
    assert not any(t["far_present"] for t in before)
    assert any(t["far_present"] for t in tl[lift + 1:])
    assert res.lifts == res.policies["arm_1"].lifts
    assert 2 in res.snapshots and res.snapshots[2].agent is not None
    metrics = evaluate(res.agent, cfg)
    assert set(metrics) >= {"reach_accuracy", "touch_success_in_reach", "pointing_rate_far"}


def test_layouts_are_relative_to_the_named_robot():
    cfg = DevelopConfig(seed=0, steps=1, robots=2, humans=1)
    env = make_env(cfg, max_cycles=1)
    for robot in (0, 1):
        for where in ("in_reach", "far"):
            _, infos = env.reset(seed=robot, options={"layout": {
                "block_0": Placement(where, robot=robot), "ball_0": "off"}})
            assert infos[f"arm_{robot}"]["in_reach"]["block_0"] == (where == "in_reach")
    env.close()


def test_a_placement_for_robot_0_is_the_string_layout():
    """The evaluation places objects by Placement for every seat; for robot 0 that is the
    same draw as the string layout (so stage 1-3 figures stay what they were)."""
    env = make_env(DevelopConfig(seed=0, steps=1), max_cycles=1)
    for where in ("in_reach", "far"):
        _, a = env.reset(seed=9, options={"layout": {"block_0": where, "ball_0": "off"}})
        _, b = env.reset(seed=9, options={"layout": {"block_0": Placement(where), "ball_0": "off"}})
        assert a["arm_0"]["object_positions"] == b["arm_0"]["object_positions"]
    env.close()


def test_a_control_takes_its_ingredient_from_every_human_at_the_table():
    """The stage-3 control's caregiver never fetches, and neither does anyone else at the
    table (before, another human's profile kept fetching: 72 fetches of the student's
    points in the control's stage 3 against 84 in the run)."""
    from socialpoint.develop.training import HumanProfile

    cfg = DevelopConfig(humans=2, other_humans=(HumanProfile(p_help=1.0),))
    ctl = cfg.control()
    assert ctl.p_help == 0.0 and [h.p_help for h in ctl.other_humans] == [0.0]
    assert [h.p_help for h in cfg.other_humans] == [1.0]          # the run keeps hers
    four = DevelopConfig(stages=4, humans=2, other_humans=(HumanProfile(p_help=1.0),))
    assert four.control().other_humans == four.other_humans      # the robot's, not hers


def test_a_stage_end_checkpoint_is_the_robot_of_that_stage():
    """A lift comes inside the robot's step, before its choice, and the checkpoint after
    the step's action: the stage-1 checkpoint is held at stage 1 (before, it was already a
    stage-2 robot, 'vision' lifted), its memory as the stage ended."""
    from socialpoint.agents.agent_file import restore_agent

    t = train(DevelopConfig(seed=7, steps=420, world="ideal"))
    assert [n for n, _ in t.lifts] == ["vision"]
    ck = t.checkpoints[t.student][1]
    robot = restore_agent(ck.agent).policy
    assert robot.staging.stage == 1 and "vision" in robot.staging.constrained
    assert robot.staging.cfg.last_stage == t.agent.staging.cfg.last_stage   # params as they were
    assert t.agent.staging.stage == 2
