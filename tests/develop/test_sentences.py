"""Stage 7 pieces: once "sentences" lift, the robot may keep its arm still and say the word
it asks with and its own name for an object ("<request> $x") — both learnt before, the name
from what it heard after reaching for each kind (stage 5), the asking word from what others
answered (stage 6) — and in task mode it does so where sentences brought more than points."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.actions import TargetAction
from socialpoint.agents.conditions import effector, heard
from socialpoint.contract import KINDS
from socialpoint.curriculum import LIFT_ORDER, WORDS_ONLY_SHARE, stage, stage_lifting
from socialpoint.develop import DevelopConfig
from socialpoint.vocabulary import DEFAULT_VOCABULARY
from tests.develop.test_asking import FAR, FINGER, LIFTS, NEAR, _robot, _scene

BLOCK_AT = (560, 330)


def _token(word: str) -> int:
    return DEFAULT_VOCABULARY.token_id(word)


def _speaker(*, sentences: bool = True, speech: float = 0.9, point: float = 0.3):
    """A robot in stage 7 (or 6) that has learnt its words: after reaching for a ball it
    heard "ball", after a block "block" (so those are its names for them); raised reaches
    said with "give" brought more than silent ones, never answered (its asking word); and
    sentences said
    alone brought ``speech`` against ``point`` for raised reaches said with "give"."""
    agent, fields = _robot(lifted=6 if sentences else 5, min_task_value=0.0)
    agent.staging.lifted = [*LIFTS, ("sentences", 6)][:6 if sentences else 5]
    vf = agent.memory.visual_fields
    block = vf.observe(*BLOCK_AT)
    for kind, f, word in (("ball", fields["near"], "ball"), ("block", block, "block")):
        pre = agent.social_context(kind, f, fields["finger"], None)
        act = TargetAction(frozenset({effector(f)}))
        for _ in range(20):
            agent.memory.record(pre, act, {effector(f), heard(word)}, reward=1.0)
        agent._note_approach(pre, act)
    agent.voice.hear(["ball", "block", "give"])
    rng = np.random.default_rng(1)
    for _ in range(60):
        agent.voice.record("raised", (), 0.0)              # a silent point is never answered
        agent.voice.record("raised", ("give",), float(rng.random() < point) * 0.9)
        agent.voice.record("alone raised", ("give", "$x"), float(rng.random() < speech) * 0.9)
    return agent, fields


def test_stage_7_lifts_sentences_after_voice_with_a_caregiver_who_expects_them():
    assert LIFT_ORDER.index("sentences") == LIFT_ORDER.index("voice") + 1
    seven = stage_lifting("sentences")
    assert seven.number == 7 and "expect_sentences" in seven.setup.caregiver
    assert {"speech_requests", "word_production"} <= set(seven.measures)
    assert seven.control.changes == {"heed_asking": False}
    cfg = DevelopConfig(stages=7)
    assert cfg.caregiver(seven.setup).expect_sentences
    assert not cfg.caregiver(stage(6).setup).expect_sentences
    # she also asks in words alone, a share of her requests; never before stage 7, nor
    # where the humans say no words
    assert cfg.caregiver(seven.setup).p_words_only == WORDS_ONLY_SHARE > 0
    assert cfg.caregiver(stage(6).setup).p_words_only == 0.0
    assert DevelopConfig(stages=7, humans_speak=False).caregiver(seven.setup).p_words_only == 0.0


def test_its_names_for_kinds_are_the_words_its_reaches_brought():
    agent, _ = _speaker()
    assert agent.name_of("ball") == "ball" and agent.name_of("block") == "block"
    assert agent.name_of("disc") is None                  # never reached for one


@pytest.mark.parametrize("speech, point, speaks", [(0.9, 0.3, True), (0.3, 0.9, False)])
def test_in_task_mode_it_says_what_it_wants_where_sentences_brought_more(speech, point, speaks):
    agent, fields = _speaker(speech=speech, point=point)
    action, st = agent.step(_scene(FAR), 0.0, agent.initial_state(), learn=False, mode="task")
    if speaks:
        assert st.choice.kind == "speak" and action[0] == agent.stay
        assert list(action[1:]) == [_token("give"), _token("ball")]
    else:
        assert st.choice.kind == "target" and st.choice.motor == agent.resolve(fields["far"])
        assert list(action[1:]) == [_token("give"), 0]     # it points, and asks


def test_no_sentence_before_sentences_lift():
    agent, fields = _speaker(sentences=False)
    action, st = agent.step(_scene(FAR), 0.0, agent.initial_state(), learn=False, mode="task")
    assert st.choice.kind == "target" and action[0] == agent.resolve(fields["far"])


def test_what_a_sentence_brought_is_learnt_from_anywhere():
    """In play it babbles sentences, a word of its lexicon then its name for the object,
    novel until said ``sentence_samples`` times; about the ball beyond reach, "give ball"
    is followed by the ball near (a harness standing in for the caregiver), the others by
    nothing — outcomes pooled under "<word> $x" on the raised plane."""
    agent, _ = _speaker()
    agent.voice._outcomes.pop(("alone raised", ("give", "$x")))
    said = []
    for _ in range(80):
        action, st = agent.step(_scene(FAR), 0.0, agent.initial_state())
        if st.choice.kind == "speak":
            said.append(st.choice.words)
            assert action[0] == agent.stay and action[2] == _token("ball")
        answered = st.choice.kind == "speak" and action[1] == _token("give")
        agent.step(_scene(NEAR if answered else FAR), 0.0, st)
    assert set(said) == {("give", "$x"), ("ball", "$x"), ("block", "$x")}
    for sentence in set(said):
        mean, n = agent.voice.outcome("alone raised", sentence)
        assert n == said.count(sentence)
        assert (mean > 0.5) is (sentence == ("give", "$x"))


class _Asker:
    """A test harness that reads ground truth (never a policy in socialpoint): with
    ``words`` it keeps still and says "give <kind of the object on the table>"; without, it
    points at the object (and says nothing)."""

    def __init__(self, session, *, words: bool, wrong: bool = False):
        self.s, self.words, self.wrong = session, words, wrong

    def initial_state(self):
        return 0

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        from tests.develop.test_words import _Pointer

        world = self.s.env.world
        target = world.available_objects()[0]
        for o in world.available_objects():
            if world.scene.position(o)[2] > 0:
                target = o
        if self.words:
            kind = target.kind
            if self.wrong:                           # another kind on the table
                kind = next(o.kind for o in world.scene.objects if o.kind != target.kind)
            return np.array([self.s.env.stay, _token("give"), _token(kind)]), state
        return _Pointer._point_at(world, world.scene.position(target)[:2]), state


def test_the_speech_measure_tells_sentences_from_points():
    from socialpoint.develop.evaluation import EvalSession, speech_measure
    from socialpoint.develop.training import make_env

    got = {}
    for how in ("right words", "points", "wrong words"):
        cfg = DevelopConfig(seed=3, eval_trials=6, world="ideal")
        env = make_env(cfg, max_cycles=4)
        env.reset(seed=11)
        s = EvalSession(env=env, rng=np.random.default_rng(0), policy=None, cfg=cfg,
                        agent="arm_0", index=0)
        s.policy = _Asker(s, words=how != "points", wrong=how == "wrong words")
        got[how] = speech_measure(s)
        env.close()
    assert got["right words"] == {"speech_requests": 1.0, "word_production": 1.0,
                                  "request_trials": 6}
    assert got["points"]["request_trials"] >= 4
    assert got["points"]["speech_requests"] == 0.0 and got["points"]["word_production"] == 0.0
    # asking for the wrong object in words is asking in words, and names nothing
    assert got["wrong words"] == {"speech_requests": 1.0, "word_production": 0.0,
                                  "request_trials": 6}


class _Echo:
    """A test harness (never a policy in socialpoint): it keeps still and asks in words for
    the kind it heard named (``right``) or for another kind."""

    def __init__(self, *, right: bool):
        self.right = right

    def initial_state(self):
        return 0

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        kinds = ["ball", "block", "cylinder", "disc"]
        heard = [DEFAULT_VOCABULARY.tokens[int(t)] for t in observation["heard"] if int(t)]
        kind = heard[0] if heard else "ball"
        if not self.right:
            kind = kinds[(kinds.index(kind) + 1) % 4]
        return np.array([self.stay, _token("give"), _token(kind)]), state


def test_asking_in_words_for_the_kind_named_counts_as_understanding_it():
    from socialpoint.develop.evaluation import EvalSession, word_measure
    from socialpoint.develop.training import make_env

    got = {}
    for right in (True, False):
        cfg = DevelopConfig(seed=3, eval_trials=8, world="ideal", cylinders=1, discs=1)
        env = make_env(cfg, max_cycles=4)
        env.reset(seed=11)
        echo = _Echo(right=right)
        echo.stay = env.stay
        s = EvalSession(env=env, rng=np.random.default_rng(0), policy=echo, cfg=cfg,
                        agent="arm_0", index=0)
        got[right] = word_measure(s)["word_comprehension"]
        env.close()
    assert got == {True: 1.0, False: 0.0}


class _Seer(_Echo):
    """A test harness: it asks in words for the kind it heard named only when it sees an
    object of that kind (words about what it sees); else it keeps still."""

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        action, state = super().step(observation, reward, state, learn=learn, mode=mode)
        kind = DEFAULT_VOCABULARY.tokens[int(action[2])]
        seen = {KINDS[int(k) - 1] for k, m in zip(observation["det_kind"],
                                                   observation["det_mask"], strict=True)
                if m and int(k) > 0}
        return (action if kind in seen else np.array([self.stay, 0, 0])), state


def test_asking_in_words_for_a_kind_not_on_the_table_is_an_echo_not_understanding():
    """``word_comprehension`` credits asking in words for the kind named; the echo check
    (run last by ``evaluate``) takes that credit back from a robot that asks for the kind
    it heard when none is on the table — a parrot scores 0, words about what it sees keep
    theirs."""
    from socialpoint.develop.evaluation import EvalSession, word_echo_measure, word_measure
    from socialpoint.develop.training import make_env

    got = {}
    for name, harness in (("parrot", _Echo(right=True)), ("seer", _Seer(right=True))):
        cfg = DevelopConfig(seed=3, eval_trials=8, world="ideal", cylinders=1, discs=1)
        env = make_env(cfg, max_cycles=4)
        env.reset(seed=11)
        harness.stay = env.stay
        s = EvalSession(env=env, rng=np.random.default_rng(0), policy=harness, cfg=cfg,
                        agent="arm_0", index=0)
        wc = word_measure(s)["word_comprehension"]
        got[name] = (wc, sum(s.asked_in_words.values()), word_echo_measure(s, wc))
        env.close()
    assert got["parrot"] == (1.0, 8, {"word_echo": 1.0, "word_comprehension": 0.0})
    assert got["seer"] == (1.0, 8, {"word_echo": 0.0, "word_comprehension": 1.0})


def test_evaluate_takes_back_a_parrots_credit_after_every_other_measure(monkeypatch):
    """Through ``evaluate`` (the echo check runs last, on the same session): the parrot's
    ``word_comprehension`` is 0 with ``word_echo`` 1, the harness that asks about what it
    sees keeps 1 with 0 — and every other figure of the two reports is what it is without
    the check (the parrot's other measures run before it)."""
    from socialpoint.develop import evaluation
    from socialpoint.develop.evaluation import evaluate
    from socialpoint.develop.training import make_env

    cfg = DevelopConfig(seed=3, eval_trials=4, world="ideal", cylinders=1, discs=1, stages=5)
    env = make_env(cfg)
    stay = env.stay
    env.close()
    reports = {}
    for name, harness in (("parrot", _Echo(right=True)), ("seer", _Seer(right=True))):
        harness.stay = stay
        reports[name] = evaluate(harness, cfg)
    assert (reports["parrot"]["word_comprehension"], reports["parrot"]["word_echo"]) == (0.0, 1.0)
    assert (reports["seer"]["word_comprehension"], reports["seer"]["word_echo"]) == (1.0, 0.0)
    monkeypatch.setattr(evaluation, "word_echo_measure", lambda s, wc: {})
    parrot = _Echo(right=True)
    parrot.stay = stay
    plain = evaluate(parrot, cfg)
    assert plain["word_comprehension"] == 1.0
    assert {k: v for k, v in plain.items() if k != "word_comprehension"} == {
        k: v for k, v in reports["parrot"].items() if k not in ("word_comprehension", "word_echo")}


def test_give_comprehension_counts_the_named_object_pushed_to_her_in_words_alone():
    """A two-word request with no gesture at the object (her open hand held out to them all,
    tests/world/test_humans.py). A harness pushing the object she named towards her is
    credited; one keeping still is credited less."""
    from socialpoint.develop.evaluation import give_comprehension_measure
    from tests.develop.test_giving import _pusher, _Scripted, _session

    still = _session(None, trials=8)
    still.policy = _Scripted(lambda _t: still.env.stay)
    kept = give_comprehension_measure(still)
    still.env.close()
    pushed_s = _session(None, trials=8)
    pushed_s.policy = _pusher(pushed_s)
    pushed = give_comprehension_measure(pushed_s)
    pushed_s.env.close()
    assert kept["give_comprehension_trials"] == pushed["give_comprehension_trials"] == 8
    assert pushed["give_comprehension"] > kept["give_comprehension"]
    # what it understood, given or not: the first object its finger touched was the named one
    assert kept["give_comprehension_named_first"] == 0.0                 # it touched nothing
    assert pushed["give_comprehension_named_first"] >= pushed["give_comprehension"] > 0


def test_a_sentence_is_worth_what_its_own_object_is_worth_not_the_best_of_its_kind():
    """Two balls, one near (reaching for it has touched) and one far: a sentence about the
    far ball is valued from the far ball's own reach, as with the far ball alone (before, by
    kind: the near ball's touch was added to asking for the far one)."""
    from tests.agents.test_perception import observation

    def far_sentence(dets):
        agent, fields = _speaker()
        obs = observation([*dets, ("effector", "self", *FINGER)])
        agent.step(obs, 0.0, agent.initial_state(), learn=False, mode="task")
        percept = agent.perception.perceive(obs, constrained=agent.staging.constrained,
                                            learn=False)
        far = [c for c in agent._sentences(percept, learn=False, task=True)
               if ("ball", fields["far"]) in {(str(x.args[0]), int(x.args[1]))
                                              for x in c.pre if x.kind == "object"}]
        assert len(far) == 1
        values: dict = {}
        for c in agent._targets(percept, learn=False, current=None, task=True):
            o = next((str(x.args[0]), int(x.args[1])) for x in c.pre if x.kind == "object")
            values[o] = max(c.value, values.get(o, -np.inf))
        return far[0].value, values, fields

    alone, _, _ = far_sentence([("ball", "object", *FAR)])
    both, values, fields = far_sentence([("ball", "object", *FAR), ("ball", "object", *NEAR)])
    assert values[("ball", fields["near"])] > values[("ball", fields["far"])]
    assert both == pytest.approx(alone)
