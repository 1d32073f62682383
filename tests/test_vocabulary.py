"""Vocabularies are data: the humans speak and understand whatever words a vocabulary
file gives the meanings, the env codes them as token ids in its order, a robot is given
the words without their meanings, and a bad file is refused naming the entry."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from socialpoint.agents.agent_file import agent_document, restore_agent
from socialpoint.agents.perception import Perception
from socialpoint.agents.policy import PolicyContext, make_policy
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.cli import main
from socialpoint.contract import DEFAULT_WORDS, OBJECT_KINDS
from socialpoint.develop import DevelopConfig
from socialpoint.develop.training import make_env
from socialpoint.population.experiment import ExperimentError, loads_experiment
from socialpoint.population.jobs import job_specs
from socialpoint.vocabulary import (
    DEFAULT_VOCABULARY,
    REQUEST,
    Vocabulary,
    VocabularyError,
    load_vocabulary,
)
from socialpoint.world.config import HumanConfig, ObjectsConfig, WorldConfig
from socialpoint.world.world import World

NONSENSE = Vocabulary(entries=(("block", "wug"), ("request", "toma"), ("ball", "dax"),
                                ("cylinder", "blick"), ("disc", "fep")))


def test_the_default_file_keeps_every_token_id_of_before():
    """Token ids are the order of the default file: silence, then ball, block, give — the
    ids the env used before vocabularies were data (so earlier runs keep their bytes) — and
    the words of the kinds that came later after them."""
    assert DEFAULT_VOCABULARY.tokens == DEFAULT_WORDS
    assert [DEFAULT_VOCABULARY.meaning(w) for w in DEFAULT_WORDS[1:4]] == ["ball", "block", REQUEST]
    assert set(DEFAULT_VOCABULARY.meanings) == {*OBJECT_KINDS, REQUEST}


def test_a_vocabulary_file_is_read_in_its_order(tmp_path):
    path = tmp_path / "v.toml"
    path.write_text('[words]\nblock = "wug"\nrequest = "toma"\nball = "dax"\ncylinder = "blick"\n'
                    'disc = "fep"\n')
    v = load_vocabulary(path)
    assert v == NONSENSE
    assert v.tokens == ("<pad>", "wug", "toma", "dax", "blick", "fep")
    assert v.word("ball") == "dax" and v.meaning("toma") == REQUEST and v.meaning("ball") is None
    assert v.words_of([3, 0, 2]) == ["dax", "toma"]
    assert Vocabulary.from_dict(json.loads(json.dumps(v.to_dict(), sort_keys=True))) == v
    # the token order survives a config written with sorted keys (reports, run stores)
    cfg = DevelopConfig(vocabulary=v)
    assert DevelopConfig.from_dict(json.loads(json.dumps(cfg.to_dict(), sort_keys=True))) == cfg
    with pytest.raises(ValueError, match="unknown word 'ball'"):
        v.token_id("ball")


#: The kinds that came after ball and block, with their words (a file needs them all).
LATER = 'cylinder = "blick"\ndisc = "fep"\n'


@pytest.mark.parametrize(("text", "named"), [
    ('[words]\nball = "dax"\nblock = "wug"\n' + LATER, "words.request: missing"),
    ('[words]\nball = "dax"\nblock = "dax"\nrequest = "toma"\n' + LATER,
     "words.block: 'dax' already means 'ball'"),
    ('[words]\nball = "dax"\nblock = "wug"\nrequest = "to ma"\n' + LATER,
     "words.request: a word must be one token"),
    ('[words]\nball = "dax"\nblock = "wug"\nrequest = "toma"\ncup = "kiki"\n' + LATER,
     "words.cup: unknown meaning"),
    ('[words]\nball = 3\nblock = "wug"\nrequest = "toma"\n' + LATER, "words.ball: a word must be"),
    ('[words]\nball = "<pad>"\nblock = "wug"\nrequest = "toma"\n' + LATER, "words.ball: a word must be"),
    ('[words]\nball = "dax"\nblock = "wug"\nrequest = "toma"\n', "words.cylinder: missing"),
    ('ball = "dax"\n', "needs exactly one table, [words]"),
    ('[words\n', "not a TOML file"),
    ("x = " + "[" * 200_000, "nested too deeply"),
])
def test_a_bad_vocabulary_file_is_refused_naming_the_entry(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(VocabularyError, match=named.replace("[", r"\[")) as info:
        load_vocabulary(path)
    assert str(path) in str(info.value)


def test_a_missing_vocabulary_file_is_named(tmp_path):
    with pytest.raises(VocabularyError, match="cannot read the vocabulary"):
        load_vocabulary(tmp_path / "none.toml")


def _world(vocabulary: Vocabulary, human: HumanConfig) -> World:
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal",
                              objects=ObjectsConfig(blocks=1, balls=1), vocabulary=vocabulary))
    w.reset(np.random.SeedSequence(11))
    return w


def test_a_requesting_human_says_the_vocabularys_words():
    for vocabulary in (DEFAULT_VOCABULARY, NONSENSE):
        w = _world(vocabulary, HumanConfig(present=False, fetch=False, request=True,
                                           p_request=1.0, speak=True, request_timeout=3))
        arm = w.arms[0]
        for i, obj in enumerate(w.scene.objects):
            w.scene.place(obj, arm.to_world(np.array([0.3, 0.1 - 0.2 * i, 0.0]))[:2])
        report = w.step([None], [], 0)
        asked = next(e for e in report.events if e["event"] == "request")
        kind = next(o.kind for o in w.scene.objects if o.name == asked["object"])
        said = next(e for e in report.events if e["event"] == "said")
        assert said["words"] == [vocabulary.word(REQUEST), vocabulary.word(kind)]
        w.close()


def test_a_human_fetches_what_is_asked_for_in_the_vocabularys_words():
    """"toma dax" is a request for the ball in the nonsense vocabulary, and the default
    words mean nothing there."""
    def fetched(vocabulary: Vocabulary, words: list[str]) -> list[str]:
        w = _world(vocabulary, HumanConfig(present=False, fetch=True, speak=True, p_help=1.0))
        arm = w.arms[0]
        lifted = [f for f in arm.fields if f.lifted and math.isclose(math.degrees(f.joint3), 20.0)]
        cam = w.cameras[0]
        for obj, yaw in zip(w.scene.objects, (-20.0, 20.0), strict=True):   # block, ball
            f = next(f for f in lifted if math.isclose(math.degrees(f.joint1), yaw))
            tip = arm.fingertip_world_fk(f.index)
            t = (cam.eye[2] - w.cfg.objects.size / 2) / (cam.eye[2] - tip[2])
            w.scene.place(obj, (cam.eye + t * (tip - cam.eye))[:2])
        report = w.step([None], [(0, words)], 0)
        w.close()
        return [e["object"] for e in report.events if e["event"] == "fetch"]

    assert fetched(NONSENSE, ["toma", "dax"]) == ["ball_0"]
    assert fetched(NONSENSE, ["toma", "wug"]) == ["block_0"]
    assert fetched(NONSENSE, ["give", "ball"]) == []
    assert fetched(DEFAULT_VOCABULARY, ["give", "ball"]) == ["ball_0"]


def test_the_env_codes_the_vocabulary_and_a_robot_is_given_its_words_only():
    cfg = DevelopConfig(seed=3, vocabulary=NONSENSE)
    env = make_env(cfg, max_cycles=2)
    assert env.observation_space("arm_0")["heard"].nvec[0] == 6
    ctx = PolicyContext.from_env(env, "arm_0")
    assert ctx.words == NONSENSE.tokens
    assert PolicyContext.from_env(make_env(DevelopConfig(seed=3), max_cycles=2), "arm_0").words is None
    heard = np.zeros(8, np.int64)
    heard[:2] = [NONSENSE.token_id("toma"), NONSENSE.token_id("dax")]
    obs = {"touch": np.zeros(4), "det_mask": np.zeros(4), "det_kind": np.zeros(4),
           "det_owner": np.zeros(4), "det_uv": np.zeros((4, 2)), "heard": heard}
    percept = Perception(fields=VisualFields(10.0), words=ctx.words).perceive(
        obs, constrained=frozenset())
    assert {str(c) for c in percept.conditions} == {'Heard "toma"', 'Heard "dax"'}
    # the agent file keeps the words; a file of the default table names none
    robot = make_policy("developmental", context=ctx, rng=np.random.default_rng(0), params={})
    doc = agent_document(robot, name="developmental", params={}, context=ctx)
    assert doc["context"]["words"] == list(NONSENSE.tokens)
    assert restore_agent(json.loads(json.dumps(doc))).policy.perception.words == NONSENSE.tokens
    default_ctx = PolicyContext.from_env(make_env(DevelopConfig(seed=3), max_cycles=2), "arm_0")
    assert "words" not in agent_document(robot, name="developmental", params={},
                                         context=default_ctx)["context"]
    # a robot that learnt other words is refused a seat that speaks these
    from socialpoint.agents.saved import check_seat
    check_seat(ctx, ctx, where="here")
    with pytest.raises(ValueError, match=r"trained hearing the words \['wug'"):
        check_seat(ctx, default_ctx, where="here")
    for bad in ("abc", ("ball", "block"), ("<pad>", "dax", "dax"), ("<pad>", "")):
        with pytest.raises(ValueError, match="words must be"):
            PolicyContext(n_motor_fields=3, image_width=8, image_height=8, utterance_slots=1,
                          words=bad)
    env.close()


def test_the_develop_command_refuses_a_bad_vocabulary_on_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[words]\nball = "dax"\n')
    assert main(["develop", "--vocabulary", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--vocabulary" in err and "words.block: missing" in err
    assert not (tmp_path / "out").exists()


EXPERIMENT = """
name = "words"
seeds = [1]
steps = 100
{vocabulary}
[teachers.helpful]
kind = "human"
[[conditions]]
name = "helpful"
teacher = "helpful"
"""


def test_an_experiment_file_names_its_vocabulary():
    exp = loads_experiment(EXPERIMENT.format(
        vocabulary='[vocabulary]\nblock = "wug"\nrequest = "toma"\nball = "dax"\n'
                   'cylinder = "blick"\ndisc = "fep"\n'))
    assert exp.vocabulary == NONSENSE
    (job,) = job_specs(exp)
    assert job.develop.vocabulary == NONSENSE
    assert DevelopConfig.from_dict(job.develop.to_dict()) == job.develop
    assert loads_experiment(EXPERIMENT.format(vocabulary="")).vocabulary is None
    with pytest.raises(ExperimentError, match=r"vocabulary\.ball: 'wug' already means 'block'"):
        loads_experiment(EXPERIMENT.format(
            vocabulary='[vocabulary]\nblock = "wug"\nrequest = "toma"\nball = "wug"\n' + LATER))
