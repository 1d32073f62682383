"""A saved robot as a teacher of words (issue 10, "words travel"): in a seat with
``names = true`` a robot whose voice has lifted says, with each target action, its own name
for the kind of object the action is about — the word its own experience ties to that kind,
so that a student beside it hears the teacher's lexicon, not the world's. ``silent = true``
is its control: the same robot saying nothing. At a table whose humans are silent
(``DevelopConfig.humans_speak = False``) the only words are the robots'."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents.agent_file import save_agent
from socialpoint.agents.policy import PolicyContext, make_policy
from socialpoint.develop import DevelopConfig
from socialpoint.develop.training import agent_params
from socialpoint.vocabulary import DEFAULT_VOCABULARY
from tests.develop.test_asking import FAR, NEAR, _robot, _scene
from tests.develop.test_sentences import _speaker

CTX = PolicyContext(n_motor_fields=10, image_width=780, image_height=580, utterance_slots=2)


def _token(word: str) -> int:
    return DEFAULT_VOCABULARY.token_id(word)


def _act(agent, where):
    action, st = agent.step(_scene(where), 0.0, agent.initial_state(), learn=False, mode="task")
    return list(action[1:]), st.choice


def test_a_naming_robot_says_its_own_word_for_what_it_acts_on():
    agent, fields = _speaker(speech=0.3, point=0.9)            # it points, and asks
    said, choice = _act(agent, FAR)
    assert choice.kind == "target" and said == [_token("give"), 0]
    agent.names_objects = True
    said, named = _act(agent, FAR)
    assert named.motor == choice.motor                          # the same act ...
    assert said == [_token("give"), _token("ball")]             # ... now naming the ball
    assert named.words == ("give",)                             # what its voice learns about
    said, touch = _act(agent, NEAR)                             # a touch on the table
    assert touch.kind == "target" and said == [_token("ball"), 0]


def test_what_it_calls_a_kind_is_its_own_not_the_worlds():
    agent, _ = _speaker(speech=0.3, point=0.9)
    agent.names_objects = True
    assert agent.name_of("ball") == "ball"
    # a robot whose reaches for balls were followed by "disc": that is its word for them
    agent.voice.hear(["disc"])
    agent._heard_counts = lambda: {"ball": ({"disc": 20.0}, 20.0),      # type: ignore[method-assign]
                                   "block": ({"block": 20.0}, 20.0)}
    assert agent.name_of("ball") == "disc"
    said, _ = _act(agent, NEAR)
    assert said == [_token("disc"), 0]


def test_a_kind_it_has_no_word_for_is_not_named():
    agent, _ = _speaker(speech=0.3, point=0.9)
    agent.names_objects = True
    agent._heard_counts = lambda: {}                            # type: ignore[method-assign]
    said, choice = _act(agent, NEAR)
    assert choice.kind == "target" and said == [0, 0]


@pytest.fixture(scope="module")
def speaker_file(tmp_path_factory):
    agent, _ = _speaker(speech=0.3, point=0.9)
    path = tmp_path_factory.mktemp("teacher") / "speaker.json"
    save_agent(agent, path, name="developmental", params=agent_params(agent.cfg), context=CTX)
    return path


def _seat(path, **params):
    return make_policy("saved", context=CTX, rng=np.random.default_rng(0),
                       params={"agent_file": str(path), **params})


def test_a_naming_seat_names_and_a_silent_one_says_nothing(speaker_file):
    plain, naming, silent = (_seat(speaker_file), _seat(speaker_file, names=True),
                             _seat(speaker_file, silent=True))
    acts = {}
    for label, seat in (("plain", plain), ("naming", naming), ("silent", silent)):
        action, _ = seat.step(_scene(FAR), 0.0, seat.initial_state(), learn=False, mode="task")
        acts[label] = [int(x) for x in action]
    assert acts["plain"][0] == acts["naming"][0] == acts["silent"][0]     # the same act
    assert acts["plain"][1:] == [_token("give"), 0]
    assert acts["naming"][1:] == [_token("give"), _token("ball")]
    assert acts["silent"][1:] == [0, 0]


def test_naming_seats_are_checked(speaker_file, tmp_path):
    with pytest.raises(ValueError, match="'names' and 'silent'"):
        _seat(speaker_file, names=True, silent=True)
    with pytest.raises(TypeError, match="'names' must be true or false, got 'yes'"):
        _seat(speaker_file, names="yes")
    with pytest.raises(TypeError, match="'silent' must be true or false"):
        _seat(speaker_file, silent=1)
    mute, _ = _robot(lifted=4)                        # stage 5: its voice has not lifted
    path = tmp_path / "mute.json"
    save_agent(mute, path, name="developmental", params=agent_params(mute.cfg), context=CTX)
    with pytest.raises(ValueError, match="is in stage 5; it names objects only once its voice"):
        _seat(path, names=True)
    assert _seat(path, silent=True).silent            # a silent seat needs no voice


def test_silent_humans_say_nothing_and_old_configs_speak():
    five = DevelopConfig(stages=5)
    from socialpoint.curriculum import stage
    assert five.caregiver(stage(5).setup).speak
    quiet = DevelopConfig(stages=5, humans_speak=False)
    assert not quiet.caregiver(stage(5).setup).speak
    assert quiet.caregiver(stage(5).setup).fetch               # she still does the rest
    assert "humans_speak" not in five.to_dict()                # written as before the field
    assert DevelopConfig.from_dict(quiet.to_dict()) == quiet
    assert DevelopConfig.from_dict(json.loads(json.dumps(five.to_dict()))).humans_speak
    with pytest.raises(TypeError, match="humans_speak must be true or false"):
        DevelopConfig(humans_speak="no")
