"""A setting that does nothing before its stage is refused by name, not run as if it did
(a "shuffled words" control that never hears a word reads like one that did)."""

from __future__ import annotations

import pytest

from socialpoint.develop import DevelopConfig
from socialpoint.population import ExperimentError, loads_experiment


@pytest.mark.parametrize(("settings", "match"), [
    ({"stages": 4, "shuffle_words": True}, "shuffle_words is stage 5's control .* stages = 4"),
    ({"stages": 5, "heed_asking": False}, "heed_asking = false is stage 6's .* stages = 5"),
    ({"presence_every": 3}, "presence_every = 3 needs presence"),
])
def test_develop_refuses_a_setting_before_its_stage(settings, match):
    with pytest.raises(ValueError, match=match):
        DevelopConfig(**settings)


@pytest.mark.parametrize("settings", [
    {"stages": 5, "shuffle_words": True}, {"stages": 6, "heed_asking": False},
    {"presence": True, "presence_every": 3}])
def test_the_same_settings_at_their_stage_are_taken(settings):
    DevelopConfig(**settings)


WORDS = """
name = "w"
seeds = [0]
steps = 10
stages = 5
[teachers.helpful]
p_help = 1.0
[teachers.shuffled]
p_help = 1.0
shuffle_words = true
[[conditions]]
name = "helpful"
teacher = "helpful"
[[conditions]]
name = "shuffled"
teacher = "shuffled"
"""


def test_an_experiment_refuses_a_control_condition_that_stops_before_its_stage():
    loads_experiment(WORDS)
    with pytest.raises(ExperimentError, match=r"conditions\[1\]\.stages: its teacher "
                                              r"'shuffled' sets shuffle_words, stage 5's "
                                              r"control: it needs stages >= 5, got 4"):
        loads_experiment(WORDS + "stages = 4\n")
