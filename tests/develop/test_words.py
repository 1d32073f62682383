"""Stage 5 pieces: words heard become part of what the robot's reaches bring, and a word
heard is a goal in task mode — which kind it goes with is the robot's own experience, and
words that follow every kind alike say nothing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.actions import TargetAction
from socialpoint.agents.conditions import effector, heard
from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from socialpoint.curriculum import LIFT_ORDER, stage, stage_lifting
from socialpoint.develop import DevelopConfig
from tests.agents.test_perception import observation

BALL, BLOCK, FINGER = (300, 200), (520, 210), (100, 400)


def _robot_in_stage_5(**config) -> DevelopmentalAgent:
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0),
                               config=DevelopmentalConfig(**config) if config else None)
    agent.staging.lifted = [("vision", 1), ("objects", 2), ("others", 3), ("words", 4)]
    return agent


def _map(agent: DevelopmentalAgent, *uvs: tuple[float, float]) -> list[int]:
    """Visual fields at ``uvs``, each one a motor command reliably puts the finger in."""
    vf = agent.memory.visual_fields
    out = []
    for motor, (u, v) in enumerate(uvs):
        g = vf.observe(u, v)
        agent._eff_map[g] = (motor, 1.0)
        agent.joints[motor] = (0.0, 0.0, float(motor))
        agent._eff_fields = np.append(agent._eff_fields, g)
        agent._eff_centres = np.vstack([agent._eff_centres, vf.centre(g)])
        out.append(g)
    agent._map_version += 1
    agent._near_fields.clear()
    return out


def _reached(agent, kind: str, f: int, e: int, words: tuple[str, ...], times: int = 3) -> None:
    """The robot reached for ``kind`` in field ``f`` from ``e`` ``times`` times and heard
    ``words`` after each."""
    pre = agent.social_context(kind, f, e, None)
    act = TargetAction(frozenset({effector(f)}))
    for _ in range(times):
        agent.memory.record(pre, act, {effector(f), *(heard(w) for w in words)}, reward=1.0)
    agent._note_approach(pre, act)


def test_stage_5_lifts_words_after_others_with_a_shuffled_control():
    assert LIFT_ORDER.index("words") == LIFT_ORDER.index("others") + 1
    five = stage_lifting("words")
    assert five.number == 5 and "speak" in five.setup.caregiver
    assert {"word_comprehension", "chance_level"} <= set(five.measures)
    assert five.control.changes == {"shuffle_words": True}
    cfg = DevelopConfig(stages=5)
    assert cfg.control().shuffle_words and not cfg.shuffle_words
    assert cfg.caregiver(five.setup).speak and not cfg.caregiver(stage(4).setup).speak
    assert cfg.control().caregiver(five.setup).shuffle_words


def test_words_heard_after_a_reach_become_its_post_conditions():
    before = observation([("ball", "object", *BALL), ("effector", "self", *FINGER)])
    after = observation([("ball", "object", *BALL), ("effector", "self", *BALL)],
                        words=("ball",))
    for lifted, expected in ((4, 1.0), (3, 0.0)):      # with "words" constrained: nothing heard
        agent = _robot_in_stage_5()
        agent.staging.lifted = agent.staging.lifted[:lifted]
        ball, finger, elsewhere = _map(agent, BALL, FINGER, (600, 450))
        _reached(agent, "ball", ball, elsewhere, ())      # a touch it knows from elsewhere
        # and from before others were seen (stage 3), what task mode values a reach from
        # an unfamiliar start by
        agent.memory.record(*agent.reach_context("ball", ball), {effector(ball)}, reward=1.0)
        _, state = agent.step(before, 0.0, agent.initial_state(), mode="task")
        assert state.choice.kind == "target" and state.choice.motor == agent.resolve(ball)
        agent.step(after, 1.0, state)
        s = agent.memory.find(agent.social_context("ball", ball, finger, None),
                              TargetAction(frozenset({effector(ball)})))
        assert s is not None and s.probability(heard("ball")) == expected


def test_a_word_goes_with_the_kind_whose_reaches_brought_it_from_anywhere():
    agent = _robot_in_stage_5()
    a, b, e, a2 = _map(agent, BALL, BLOCK, FINGER, (420, 330))
    _reached(agent, "ball", a, e, ("ball",), times=20)
    _reached(agent, "ball", a2, e, (), times=20)                # no word this time
    _reached(agent, "block", b, e, ("block",), times=20)
    ball_word = frozenset({heard("ball")})
    assert agent.word_goal("ball", ball_word) == pytest.approx(1.0)
    assert agent.word_goal("block", ball_word) == 0.0
    assert agent.word_goal("block", frozenset({heard("block")})) == pytest.approx(1.0)
    assert agent.word_goal("ball", frozenset({heard("give")})) == 0.0      # never heard
    # words that followed every kind alike say nothing of either, nor does a difference
    # within the noise of a few reaches
    for ball_times, block_times in ((10, 10), (6, 4)):
        shuffled = _robot_in_stage_5()
        a, b, e, a2, b2 = _map(shuffled, BALL, BLOCK, FINGER, (420, 330), (600, 330))
        _reached(shuffled, "ball", a, e, ("ball",), times=ball_times)
        _reached(shuffled, "ball", a2, e, (), times=10 - ball_times)
        _reached(shuffled, "block", b, e, ("ball",), times=block_times)
        _reached(shuffled, "block", b2, e, (), times=10 - block_times)
        assert shuffled.word_goal("ball", ball_word) == 0.0
        assert shuffled.word_goal("block", ball_word) == 0.0
    # (and without the reliability test the noise would be acted on)
    shuffled.cfg = DevelopmentalConfig(word_reliability=0.0)
    assert shuffled.word_goal("ball", ball_word) == pytest.approx(0.6)


def test_a_word_that_follows_every_kind_does_not_drown_the_one_that_names_a_kind():
    """She says "give ball": the request word followed reaches for every kind alike (it
    says nothing), the object word only the ball's — together they say what the object
    word says alone, where pooling their counts would have thinned it below reliance."""
    agent = _robot_in_stage_5()
    a, b, e, a2, b2 = _map(agent, BALL, BLOCK, FINGER, (420, 330), (600, 330))
    _reached(agent, "ball", a, e, ("give", "ball"), times=10)
    _reached(agent, "ball", a2, e, ("give",), times=10)
    _reached(agent, "block", b, e, ("give", "block"), times=10)
    _reached(agent, "block", b2, e, ("give",), times=10)
    ball_word, give = frozenset({heard("ball")}), frozenset({heard("give")})
    both = frozenset({heard("give"), heard("ball")})
    assert agent.word_goal("ball", give) == 0.0 and agent.word_goal("block", give) == 0.0
    assert agent.word_goal("ball", ball_word) == pytest.approx(1.0)
    assert agent.word_goal("ball", both) == pytest.approx(agent.word_goal("ball", ball_word))
    assert agent.word_goal("block", both) == 0.0
    # two words that each name a kind each say theirs
    two = frozenset({heard("ball"), heard("block")})
    assert agent.word_goal("ball", two) == agent.word_goal("block", two) == pytest.approx(1.0)


@pytest.mark.parametrize("word", ["ball", "block"])
def test_in_task_mode_a_heard_word_turns_the_robot_to_its_kind(word):
    """The other kind is worth more, so unasked the robot goes there; hearing the word of
    the one worth less turns it to that one."""
    agent = _robot_in_stage_5()
    a, b, e = _map(agent, BALL, BLOCK, FINGER)
    field = {"ball": a, "block": b}
    other = "block" if word == "ball" else "ball"
    for kind in ("ball", "block"):
        _reached(agent, kind, field[kind], e, (kind,), times=6)
    agent.memory.record(agent.social_context(other, field[other], e, None),     # worth more
                        TargetAction(frozenset({effector(field[other])})),
                        {effector(field[other])}, reward=2.0)
    scene = [("ball", "object", *BALL), ("block", "object", *BLOCK), ("effector", "self", *FINGER)]
    silent = agent.step(observation(scene), 0.0, agent.initial_state(), learn=False,
                        mode="task")[1]
    assert silent.choice.motor == agent.resolve(field[other])
    _, st = agent.step(observation(scene, words=(word,)), 0.0, agent.initial_state(),
                       learn=False, mode="task")
    assert st.choice.motor == agent.resolve(field[word])
    # off, the word changes nothing
    agent.cfg = DevelopmentalConfig(word_goal=0.0)
    _, st = agent.step(observation(scene, words=(word,)), 0.0, agent.initial_state(),
                       learn=False, mode="task")
    assert st.choice.motor == agent.resolve(field[other])


def test_what_words_brought_survives_saving():
    agent = _robot_in_stage_5()
    a, b, e = _map(agent, BALL, BLOCK, FINGER)
    _reached(agent, "ball", a, e, ("ball",), times=20)
    _reached(agent, "block", b, e, ("block",), times=20)
    assert agent.word_goal("ball", frozenset({heard("ball")})) == pytest.approx(1.0)
    clone = _robot_in_stage_5()
    clone.load_state_dict(json.loads(json.dumps(agent.state_dict())))
    for kind in ("ball", "block"):
        assert clone.word_goal(kind, frozenset({heard("ball")})) == agent.word_goal(
            kind, frozenset({heard("ball")}))


class _Pointer:
    """A test harness that reads ground truth (never a policy in socialpoint): told a word
    (or not listening), it points at an object of the kind the word names (else at the
    first object); its env action is the raised motor field whose eye-fingertip ray lands
    nearest the object."""

    def __init__(self, session, *, listens: bool):
        self.s, self.listens = session, listens

    def initial_state(self):
        return 0

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        world = self.s.env.world
        vocabulary = world.cfg.vocabulary
        words = [vocabulary.tokens[int(t)] for t in observation["heard"] if int(t)]
        kinds = [vocabulary.meaning(w) for w in words] if self.listens else []
        objs = world.available_objects()
        target = next((o for o in objs if o.kind in kinds), objs[0])
        return self._point_at(world, world.scene.position(target)[:2]), state + 1

    @staticmethod
    def _point_at(world, xy):
        arm, cam = world.arms[0], world.cameras[0]
        z = world.cfg.objects.size / 2
        best, best_d = None, np.inf
        for f in arm.fields:
            if not f.lifted:
                continue
            tip = arm.fingertip_world_fk(f.index)
            t = (cam.eye[2] - z) / (cam.eye[2] - tip[2])
            d = float(np.linalg.norm((cam.eye + t * (tip - cam.eye))[:2] - xy))
            if d < best_d:
                best, best_d = f.index, d
        return np.array([best, 0, 0])


def test_the_word_measure_credits_pointing_at_the_named_kind_not_pointing_alone():
    from socialpoint.develop.evaluation import EvalSession, chance_level, word_measure
    from socialpoint.develop.training import make_env

    got = {}
    for listens in (True, False):
        cfg = DevelopConfig(seed=3, eval_trials=8, world="ideal", blocks=1, balls=1,
                            cylinders=1, discs=1)
        env = make_env(cfg, max_cycles=4)
        env.reset(seed=11)
        s = EvalSession(env=env, rng=np.random.default_rng(0), policy=None, cfg=cfg,
                        agent="arm_0", index=0)
        s.policy = _Pointer(s, listens=listens)
        got[listens] = word_measure(s)["word_comprehension"]
        assert chance_level(s) == {"chance_level": 0.25}
        env.close()
    assert got[True] >= 0.75                      # it points where it is told
    assert got[False] <= 0.5                      # one kind in four, named in turn
    assert got[True] > got[False]
