"""End to end (slow): with a caregiver who comes and goes, a robot that sees who is there
points when someone attends and not otherwise; with a caregiver always there (the control)
it has no reason to tell the cases apart, and does not (issue 15)."""

from __future__ import annotations

import pytest

from socialpoint.develop import DevelopConfig
from socialpoint.develop.run import always_present, develop_one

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
