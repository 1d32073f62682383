"""End to end (slow): with a caregiver who comes and goes, a robot that sees who is there
points when someone attends and not otherwise; with a caregiver always there (the control)
it has no reason to tell the cases apart, and does not (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.agent_file import restore_agent
from socialpoint.agents.developmental import DevelopmentalConfig
from socialpoint.develop import DevelopConfig
from socialpoint.develop.run import always_present, develop_one
from socialpoint.develop.training import HumanProfile, train

SOMETIMES_AWAY = DevelopConfig(seed=1602, steps=2500, eval_trials=20, presence=True,
                               p_present=0.6, p_attending=0.7)


@pytest.mark.slow
def test_it_learns_when_to_point_and_the_always_present_control_does_not():
    away = develop_one(SOMETIMES_AWAY).metrics
    there = develop_one(always_present(SOMETIMES_AWAY)).metrics
    # the targets
    assert away["pointing_rate_far_attended"] >= 0.80
    assert away["pointing_rate_far_absent"] <= 0.25 * away["pointing_rate_far_attended"]
    assert there["pointing_rate_far_absent"] >= 0.6 * there["pointing_rate_far_attended"]
    # the stage 1-3 targets with a caregiver always there
    assert there["reach_accuracy"] >= 0.95 and there["touch_success_in_reach"] >= 0.90
    assert there["pointing_rate_far"] >= 0.80


def test_the_comparison_is_the_same_run_with_her_always_there():
    ctl = always_present(SOMETIMES_AWAY)
    assert ctl is not None and (ctl.p_present, ctl.p_attending) == (1.0, 1.0)
    assert ctl.seed == SOMETIMES_AWAY.seed and ctl.presence
    assert always_present(ctl) is None                     # nothing to compare it with
    assert always_present(DevelopConfig()) is None         # presence not shown
    # configs round-trip; a run without presence writes no presence keys (as before)
    assert DevelopConfig.from_dict(SOMETIMES_AWAY.to_dict()) == SOMETIMES_AWAY
    assert not {"presence", "p_present", "p_attending", "presence_every"} & set(
        DevelopConfig().to_dict())


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"p_present": 0.6}, "p_present = 0.6 needs presence"),
    ({"p_attending": 0.5}, "p_attending = 0.5 needs presence"),
    ({"humans": 2, "other_humans": (HumanProfile(p_present=0.4),)},
     "other_humans[0].p_present = 0.4 needs presence"),
    ({"presence": True, "stages": 4}, "presence is built through stage 3"),
    ({"presence": True, "p_present": 1.5}, "1.5"),
    ({"presence": True, "humans": 0}, "presence needs a caregiver at the table"),
])
def test_presence_the_robot_could_not_see_is_refused_by_name(kwargs, needle):
    with pytest.raises(ValueError) as err:
        DevelopConfig(**kwargs)
    assert needle in str(err.value)


def test_a_caregiver_beside_the_student_is_refused():
    with pytest.raises(ValueError, match="caregiver at seat 2 is out of the view of arm_0"):
        train(DevelopConfig(steps=3, presence=True, seating=(0, 2)))
    assert len(train(DevelopConfig(steps=3, presence=True, seating=(0, 3))).timeline) == 3


def test_the_seats_geometry_puts_her_body_where_the_world_builds_it():
    """What an experiment file is checked with on load (no simulator) is where the world
    puts every seat's human, and what the student's camera sees of her."""
    from socialpoint.env import parallel_env
    from socialpoint.seating import body_centre, sees_body_at

    seen = []
    for seating in ((0, 1, 2, 3), (0, 4, 5, 6), (0, 7, 1, 2)):
        env = parallel_env(robots=1, humans=3, seats=8, seating=seating, presence_cues=True,
                           noise="ideal")
        env.reset(seed=0)
        world = env.world
        for h, seat in zip(world.humans, world.human_seats, strict=True):
            np.testing.assert_allclose(body_centre(world.cfg.table, seat), h.body_position())
            _, visible = world.cameras[0].project(h.body_position()[None, :])
            assert sees_body_at(world.cfg.table, world.cfg.camera, world.robot_seats[0],
                                seat) == bool(visible[0])
            seen.append(bool(visible[0]))
        env.close()
    assert any(seen) and not all(seen)


def test_presence_fields_stay_out_of_configs_that_keep_their_defaults():
    plain = DevelopConfig()
    text = repr(plain.to_dict()) + repr(plain.seat_policies())
    assert "presence_z" not in text and "see_presence" not in text
    tuned = DevelopConfig(presence=True, agent=DevelopmentalConfig(presence_z=3.0))
    assert DevelopConfig.from_dict(tuned.to_dict()) == tuned
    (_, params), = tuned.seat_policies()
    assert params["presence_z"] == 3.0 and params["staging"]["see_presence"] is True


def test_a_saved_robot_that_sees_who_is_there_comes_back_seeing_it():
    result = train(DevelopConfig(steps=3, presence=True))
    robot = restore_agent(result.agent_document()).policy
    assert robot.staging.cfg.see_presence is True
    plain = restore_agent(train(DevelopConfig(steps=3)).agent_document()).policy
    assert plain.staging.cfg.see_presence is False
