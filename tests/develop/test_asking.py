"""Stage 6 pieces: the robot's voice lifts after words; it says nothing before, babbles the
words it heard in play, and in task mode says the word that others answered better — its
own experience, with a control in which nobody heeds its words."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.actions import TargetAction
from socialpoint.agents.conditions import effector
from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from socialpoint.curriculum import LIFT_ORDER, stage, stage_lifting
from socialpoint.develop import DevelopConfig
from socialpoint.vocabulary import DEFAULT_VOCABULARY
from tests.agents.test_perception import observation

FAR, NEAR, FINGER = (300, 120), (420, 330), (100, 400)
LIFTS = [("vision", 1), ("objects", 2), ("others", 3), ("words", 4), ("voice", 5)]


def _robot(lifted: int = 5, **config) -> tuple[DevelopmentalAgent, dict[str, int]]:
    """A robot with ``lifted`` constraints lifted and three mapped fields: the far one and
    the finger's reached on the raised plane, the near one on the table plane; reaching for
    the ball near it has brought touches."""
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0),
                               config=DevelopmentalConfig(**config) if config else None)
    agent.staging.lifted = LIFTS[:lifted]
    vf = agent.memory.visual_fields
    fields = {}
    for motor, (name, uv, lift) in enumerate((("near", NEAR, 0.0), ("far", FAR, 0.4),
                                              ("finger", FINGER, 0.4))):
        g = vf.observe(*uv)
        agent._eff_map[g] = (motor, 1.0)
        agent.joints[motor] = (0.0, 0.0, lift)
        agent._eff_fields = np.append(agent._eff_fields, g)
        agent._eff_centres = np.vstack([agent._eff_centres, vf.centre(g)])
        fields[name] = g
    agent._map_version += 1
    agent._near_fields.clear()
    pre = agent.social_context("ball", fields["near"], fields["finger"], None)
    act = TargetAction(frozenset({effector(fields["near"])}))
    for _ in range(5):
        agent.memory.record(pre, act, {effector(fields["near"])}, reward=1.0)
    agent._note_approach(pre, act)
    return agent, fields


def _scene(ball: tuple[int, int], words: tuple[str, ...] = ()) -> dict:
    return observation([("ball", "object", *ball), ("effector", "self", *FINGER)], words=words)


def _give_id() -> int:
    return DEFAULT_VOCABULARY.token_id(DEFAULT_VOCABULARY.word("request"))


def _develop(agent: DevelopmentalAgent, *, heeded: bool, episodes: int = 150) -> list[tuple]:
    """Two-step episodes in play: the ball beyond reach; a test harness (standing in for the
    caregiver) brings it near after a reach said with the request word when ``heeded``, and
    otherwise one time in three whatever is said; everyone around says "give" and "ball"
    now and then, so the robot hears them. Returns what the robot said with each target
    action."""
    said = []
    chance = np.random.default_rng(5)
    for i in range(episodes):
        words = ("give", "ball") if i % 5 == 0 else ()
        _, st = agent.step(_scene(FAR, words), 0.0, agent.initial_state())
        c = st.choice
        if c.kind == "target":
            said.append(c.words)
        asked = c.kind == "target" and _give_id() in c.say
        answered = asked if heeded else bool(chance.random() < 1 / 3)
        agent.step(_scene(NEAR if answered else FAR), 0.0, st)
    return said


def test_stage_6_lifts_voice_after_words_with_a_caregiver_who_expects_asking():
    assert LIFT_ORDER.index("voice") == LIFT_ORDER.index("words") + 1
    six = stage_lifting("voice")
    assert six.number == 6 and "expect_asking" in six.setup.caregiver
    assert "asks_when_pointing" in six.measures
    assert six.control.changes == {"heed_asking": False}
    cfg = DevelopConfig(stages=6)
    carer = cfg.caregiver(six.setup)
    assert carer.expect_asking and carer.heed_asking and carer.p_help_silent == cfg.p_help_silent
    assert not cfg.caregiver(stage(5).setup).expect_asking
    assert not cfg.control().caregiver(six.setup).heed_asking


def test_nothing_is_said_before_the_voice_lifts():
    agent, _ = _robot(lifted=4)
    said = _develop(agent, heeded=True, episodes=40)
    assert said and all(w is None for w in said)
    assert agent.voice.empty and "voice" not in agent.state_dict()


def test_in_play_it_babbles_the_words_it_heard():
    agent, _ = _robot()
    said = _develop(agent, heeded=False, episodes=80)
    assert set(said) == {(), ("give",), ("ball",)}
    assert sorted(agent.voice.lexicon) == ["ball", "give"]


@pytest.mark.parametrize("heeded", [True, False])
def test_it_asks_when_asking_is_answered_and_not_otherwise(heeded):
    agent, fields = _robot(min_task_value=0.0)      # (it acts on the far ball, worth little)
    _develop(agent, heeded=heeded)
    raised = "raised"                               # the far ball is reached on the raised plane
    z = agent.voice.reliability(raised, ("give",))
    assert (z >= 3.0) is heeded
    said, n = agent.voice.outcome(raised, ("give",))
    quiet, m = agent.voice.outcome(raised, ())
    assert n >= 10 and m >= 10 and (said > quiet + 0.3) is heeded   # (answered either way)
    if not heeded:                                  # a z tested on outcomes that vary
        assert agent.voice._outcomes[(raised, ())].variance > 0
        assert agent.voice._outcomes[(raised, ("give",))].variance > 0
    _, st = agent.step(_scene(FAR), 0.0, agent.initial_state(), learn=False, mode="task")
    assert st.choice.kind == "target" and st.choice.motor == agent.resolve(fields["far"])
    assert (st.choice.words == ("give",)) is heeded
    assert (_give_id() in st.choice.say) is heeded
    if not heeded:
        assert st.choice.words == () and st.choice.say == ()


def test_what_its_words_brought_survives_saving():
    agent, _ = _robot(min_task_value=0.0)
    _develop(agent, heeded=True)
    clone, _ = _robot(min_task_value=0.0)
    clone.load_state_dict(json.loads(json.dumps(agent.state_dict())))
    assert clone.voice.to_dict() == agent.voice.to_dict()
    a = agent.step(_scene(FAR), 0.0, agent.initial_state(), learn=False, mode="task")[0]
    b = clone.step(_scene(FAR), 0.0, clone.initial_state(), learn=False, mode="task")[0]
    assert np.array_equal(a, b) and _give_id() in b[1:]


def test_a_lexicon_with_words_this_table_does_not_speak_is_refused():
    agent, _ = _robot()
    _develop(agent, heeded=True, episodes=20)
    state = json.loads(json.dumps(agent.state_dict()))
    state["voice"]["lexicon"].append("dax")
    clone, _ = _robot()
    with pytest.raises(ValueError, match="'dax'"):
        clone.load_state_dict(state)


@pytest.mark.parametrize("asks", [True, False])
def test_the_asking_measure_counts_points_said_with_the_request_word(asks):
    """A harness that points at the lone far object (ground truth, never a policy in
    socialpoint), saying the request word or nothing."""
    from socialpoint.develop.evaluation import EvalSession, asking_measure
    from socialpoint.develop.training import make_env
    from tests.develop.test_words import _Pointer

    cfg = DevelopConfig(seed=3, eval_trials=6, world="ideal")
    env = make_env(cfg, max_cycles=4)
    env.reset(seed=11)
    s = EvalSession(env=env, rng=np.random.default_rng(0), policy=None, cfg=cfg,
                    agent="arm_0", index=0)

    class _Asking(_Pointer):
        def step(self, observation, reward, state, *, learn=True, mode="play"):
            world = self.s.env.world
            target = next(o for o in world.available_objects()
                          if world.scene.position(o)[2] > 0)
            action = self._point_at(world, world.scene.position(target)[:2])
            action[1] = _give_id() if asks else 0
            return action, state

    s.policy = _Asking(s, listens=False)
    got = asking_measure(s)
    env.close()
    assert got["asking_trials"] >= 4
    assert got["asks_when_pointing"] == (1.0 if asks else 0.0)
