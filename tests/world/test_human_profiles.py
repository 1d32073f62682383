"""Each scripted human may have a profile of its own: the env takes one HumanConfig per
human, a development gives the humans after the caregiver their own profiles, and an
experiment file names them; a wrong count or a bad profile is refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import socialpoint
from socialpoint.curriculum import stage
from socialpoint.develop.training import DevelopConfig, HumanProfile, episode_options
from socialpoint.world.config import HumanConfig


def _presents(env, humans_cfg, steps=12):
    env.reset(seed=3, options={"human": humans_cfg})
    counts = np.zeros(2, dtype=int)
    for _ in range(steps):
        _, _, _, _, infos = env.step({})
        for e in infos["arm_0"]["events"]:
            if e["event"] == "present":
                counts[e["human"]] += 1
    return counts


def test_each_human_follows_its_own_profile():
    env = socialpoint.parallel_env(robots=1, humans=2, noise="ideal", max_cycles=40)
    eager = HumanConfig(present=True, present_every=1, fetch=False)
    idle = HumanConfig(present=False, fetch=False)
    both = _presents(env, eager)
    one = _presents(env, (eager, idle))
    other = _presents(env, (idle, eager))
    env.close()
    assert both[0] > 0 and both[1] > 0
    assert one[0] > 0 and one[1] == 0
    assert other[0] == 0 and other[1] > 0


def test_a_wrong_number_of_profiles_is_refused():
    env = socialpoint.parallel_env(robots=1, humans=2, noise="ideal")
    with pytest.raises(TypeError, match=r"one per human \(2\)"):
        env.reset(seed=0, options={"human": (HumanConfig(),)})
    with pytest.raises(TypeError, match=r"one per human \(2\)"):
        env.reset(seed=0, options={"human": (HumanConfig(), "helpful")})
    env.close()


def test_a_development_gives_the_other_humans_their_profiles():
    cfg = DevelopConfig(humans=2, p_help=1.0, present_every=6,
                        other_humans=(HumanProfile(p_help=0.0, present_every=20),))
    caregiver, other = episode_options(cfg, stage(3).setup)["human"]
    assert (caregiver.p_help, caregiver.present_every, caregiver.fetch) == (1.0, 6, True)
    assert (other.p_help, other.present_every, other.fetch, other.present) == (0.0, 20, True, True)
    assert DevelopConfig.from_dict(cfg.to_dict()) == cfg
    assert episode_options(DevelopConfig(humans=2), stage(3).setup)["human"] == DevelopConfig(
        humans=2).caregiver(stage(3).setup)                     # no profiles: one for all
    with pytest.raises(ValueError, match="each of the 1 humans after the caregiver, got 2"):
        DevelopConfig(humans=2, other_humans=(HumanProfile(), HumanProfile()))
    with pytest.raises(ValueError, match="p_help"):
        HumanProfile(p_help=1.5)


def test_an_experiment_names_the_other_humans_profiles():
    from socialpoint.population import loads_experiment
    from socialpoint.population.experiment import ExperimentError
    from socialpoint.population.jobs import job_specs

    text = """
name = "x"
seeds = [0]
steps = 10
[table]
humans = 2
human_profiles = ["presenter"]
[teachers.helpful]
p_help = 1.0
[teachers.presenter]
p_help = 0.0
present_every = 9
[[conditions]]
name = "c"
teacher = "helpful"
"""
    (spec,) = job_specs(loads_experiment(text))
    assert spec.develop.other_humans == (HumanProfile(p_help=0.0, present_every=9),)
    assert spec.develop.p_help == 1.0
    with pytest.raises(ExperimentError, match=r"table\.human_profiles\[0\]: 'nobody' is not a "
                                              r"scripted human's profile"):
        loads_experiment(text.replace('["presenter"]', '["nobody"]'))
    with pytest.raises(ExperimentError, match=r"table\.human_profiles: names 2 profiles for the 1"):
        loads_experiment(text.replace('["presenter"]', '["presenter", "helpful"]'))
