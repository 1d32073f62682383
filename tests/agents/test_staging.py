"""LCAS staging: constraints lift one at a time, in the curriculum's order, when a stage
saturates."""

from __future__ import annotations

import pytest

from socialpoint.agents.perception import CONSTRAINTS
from socialpoint.agents.staging import STAGE_OF_CONSTRAINT, Staging, StagingConfig
from socialpoint.curriculum import CURRICULUM, LAST_STAGE, LIFT_ORDER


def test_constraints_lift_in_order_when_novelty_stops():
    st = Staging(cfg=StagingConfig(window=10, max_novel=1, min_steps=15, last_stage=LAST_STAGE))
    assert st.stage == 1 and st.constrained == frozenset(CONSTRAINTS)
    lifted = []
    step = 0
    for phase_novel in (30, 25, 20, 12, 10, 8)[:len(LIFT_ORDER)]:
        for _ in range(phase_novel):                 # a burst of learning: no lift
            assert st.observe(step, True) is None
            step += 1
        while True:                                  # then saturation: a lift comes
            name = st.observe(step, False)
            step += 1
            if name is not None:
                lifted.append((name, step - 1))
                break
    assert [n for n, _ in lifted] == list(LIFT_ORDER)
    assert [s for _, s in lifted] == sorted(s for _, s in lifted)
    assert st.stage == LAST_STAGE
    assert st.constrained == frozenset(CONSTRAINTS) - set(LIFT_ORDER)   # no stage lifts these yet
    assert st.observe(step, False) is None           # nothing left to lift


def test_the_curriculum_orders_the_robots_own_constraints():
    """Every constraint a stage lifts is one of the robot's input constraints, each once, and
    stage k + 1 is the stage its constraint begins."""
    assert LIFT_ORDER and set(LIFT_ORDER) <= set(CONSTRAINTS)
    assert len(set(LIFT_ORDER)) == len(LIFT_ORDER)
    assert [s.number for s in CURRICULUM] == list(range(1, LAST_STAGE + 1))
    assert CURRICULUM[0].lifts is None
    assert STAGE_OF_CONSTRAINT == {s.lifts: s.number for s in CURRICULUM[1:]}


def test_no_lift_before_min_steps_or_with_steady_novelty():
    st = Staging(cfg=StagingConfig(window=5, max_novel=0, min_steps=50))
    for step in range(49):
        assert st.observe(step, False) is None
    assert st.observe(49, False) == "vision"
    st2 = Staging(cfg=StagingConfig(window=5, max_novel=0, min_steps=5))
    for step in range(200):
        assert st2.observe(step, step % 3 == 0) is None   # still learning every third step


def test_last_stage_caps_the_lifts():
    st = Staging(cfg=StagingConfig(window=3, max_novel=0, min_steps=3, last_stage=3))
    names = [st.observe(i, False) for i in range(100)]
    assert [n for n in names if n] == ["vision", "objects"]


def test_round_trip_and_bad_config():
    cfg = StagingConfig(window=4, max_novel=1, min_steps=4)
    st = Staging(cfg=cfg)
    for i in range(9):
        st.observe(i, i == 2)
    back = Staging.from_dict(st.to_dict(), cfg)
    assert back.to_dict() == st.to_dict() and back.stage == st.stage
    with pytest.raises(ValueError, match="window"):
        StagingConfig(window=0)
    with pytest.raises(ValueError, match="max_novel"):
        StagingConfig(window=4, max_novel=4)
    with pytest.raises(ValueError, match="last_stage"):
        StagingConfig(last_stage=9)


def test_presence_lifts_with_objects_only_for_a_robot_made_to_see_it():
    blind = Staging(cfg=StagingConfig(window=3, max_novel=0, min_steps=3, last_stage=3))
    seeing = Staging(cfg=StagingConfig(window=3, max_novel=0, min_steps=3, last_stage=3,
                                       see_presence=True))
    for st in (blind, seeing):
        while st.stage < 2:
            st.observe(len(st._novel) + 100 * st.stage, False)
        assert "presence" in st.constrained               # stage 2: nobody seen yet
    for st in (blind, seeing):
        step = 1000
        while st.stage < 3:
            st.observe(step, False)
            step += 1
    assert "presence" in blind.constrained
    assert "presence" not in seeing.constrained and "others" in seeing.constrained
    assert [n for n, _ in seeing.lifted] == ["vision", "objects"]   # not a stage of its own
    with pytest.raises(TypeError, match="see_presence"):
        StagingConfig(see_presence=1)


def _at_stage_4(**cfg) -> tuple[Staging, int]:
    """A staging that has just lifted "others" (stage 4 saturates on a plateau), and the
    next step to observe."""
    st = Staging(cfg=StagingConfig(window=3, max_novel=0, min_steps=3, last_stage=5, **cfg))
    step = 0
    while st.stage < 4:
        st.observe(step, False)
        step += 1
    return st, step


def test_stage_4_saturates_when_its_surprises_stop_falling_not_while_they_fall():
    st, step = _at_stage_4(plateau_window=100, plateau_margin=0.02)
    # surprises falling window by window: 50, 30, 10 in 100 steps -> no lift
    for rate in (50, 30, 10):
        for i in range(100):
            assert st.observe(step, i < rate) is None
            step += 1
    # then a plateau: 10 again (no lower than 10 - 2) -> "words" lifts at the window's end
    got = [st.observe(step + i, i < 10) for i in range(100)]
    assert got[:-1] == [None] * 99 and got[-1] == "words"
    assert st.stage == 5 and ("words", step + 99) in st.lifted


def test_a_plateau_is_counted_from_the_stage_start_and_survives_a_save():
    st, step = _at_stage_4(plateau_window=50, plateau_margin=0.0)
    for i in range(50):                                    # window 1: 20 surprises
        st.observe(step, i < 20)
        step += 1
    for i in range(30):                                    # window 2 under way: 5 so far
        st.observe(step, i < 5)
        step += 1
    again = Staging.from_dict(st.to_dict(), st.cfg)
    for _ in range(19):
        assert again.observe(step, False) is None
        step += 1
    assert again.observe(step, True) is None               # 6 against 20: still falling
    step += 1
    for i in range(49):
        assert again.observe(step, i < 5) is None
        step += 1
    assert again.observe(step, True) == "words"            # 6 against 6: a plateau


def test_a_saved_staging_from_before_plateaus_still_loads_and_saves_as_it_was():
    old = {"lifted": [["vision", 3]], "novel": [0, 1], "stage_start": 4}
    st = Staging.from_dict(old, StagingConfig())
    assert st.stage == 2 and st.to_dict() == old


def test_a_window_whose_last_step_was_not_counted_still_closes_on_its_own():
    """The robot counts no step at an episode's first step (no action came before it);
    when that is a window's last step the window closes at the next step counted, and is
    not merged into the next (which would double its rate)."""
    st, step = _at_stage_4(plateau_window=10, plateau_margin=0.0)
    start = step
    lifted = []
    for window, surprises in enumerate((8, 6, 4, 2)):      # falling: never a plateau
        for i in range(10):
            s = start + 10 * window + i
            if i == 9:
                continue                                   # an episode starts here
            lifted.append(st.observe(s, i < surprises))
    assert not any(lifted)
    assert st.to_dict()["windows"] == [8, 6, 4]
    assert st.observe(start + 40, False) is None           # closes the 4th window: 2 < 4


@pytest.mark.parametrize("bad", [{"plateau_window": 0}, {"plateau_margin": -0.1},
                                 {"plateau_margin": 2.0}])
def test_plateau_settings_are_checked(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        StagingConfig(**bad)


@pytest.mark.parametrize(("before", "last"), [(120, 112), (10, 2), (20, 12), (56, 48)])
def test_a_drop_of_exactly_the_margin_is_a_plateau_whatever_the_counts(before, last):
    """0.02 of a 400-step window is 8 surprises: a drop of 8 lifts, of 9 does not (as rates
    in floating point, 112 after 120 lifted and 2 after 10 did not)."""
    for drop, lifts in ((before - last, True), (before - last + 1, False)):
        st, step = _at_stage_4(plateau_window=400, plateau_margin=0.02)
        for i in range(400):
            st.observe(step, i < before)
            step += 1
        got = [st.observe(step + i, i < before - drop) for i in range(400)]
        assert (got[-1] == "words") is lifts, (before, drop)
