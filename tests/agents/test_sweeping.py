"""The body's reckoning of a move's way (``DevelopmentalConfig.sweep_radius``): from the
joint angles of the motor fields it ran and where each put its effector in its image, a
robot tells which of its moves beside an object would pass through the object on the way
(every joint at one speed, lowered first when leaving the raised plane), and does not
offer those as moves beside it."""

from __future__ import annotations

import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from tests.develop.test_asking import LIFTS

#: motor field -> (joint angles in the paper's order (yaw, elbow, lift), effector in the image)
BODY = {0: ((0.0, 0.0, 0.0), (100, 400)), 1: ((0.5, 0.0, 0.0), (300, 400)),
        2: ((1.0, 0.0, 0.0), (500, 400)), 3: ((0.0, 0.8, 0.0), (100, 200)),
        4: ((1.0, 0.0, 0.6), (500, 100))}
OBJECT_AT = (300, 400)          # where motor field 1 puts the finger


def _robot(radius: float, *, straight: bool = False) -> tuple[DevelopmentalAgent, int]:
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0),
                               config=DevelopmentalConfig(sweep_radius=radius,
                                                          straight_ways=straight))
    agent.staging.lifted = LIFTS[:3]
    for k, (q, uv) in BODY.items():
        agent.joints[k] = q
        agent._uv_sum[k] = uv
        agent._uv_n[k] = 1
    return agent, agent.memory.visual_fields.observe(*OBJECT_AT)


def test_a_move_whose_way_crosses_the_object_is_told_from_one_that_does_not():
    agent, f = _robot(25.0)
    got = agent._sweeping(0, [2, 3, 1, None], f)
    # 0 -> 2 swings through motor field 1's pose; 0 -> 3 bends the elbow away from it;
    # 0 -> 1 ends on it; an unknown goal cannot be told
    assert got.tolist() == [True, False, True, False]
    assert agent._sweeping(2, [0], f).tolist() == [True]           # either way
    assert agent._sweeping(None, [2], f).tolist() == [False]        # no known start


def test_leaving_the_raised_plane_it_lowers_first():
    agent, f = _robot(25.0)
    # from the raised pose 4 to 3: down to the straight pose at its yaw (motor 2), then
    # back along the table through motor 1's pose
    assert agent._sweeping(4, [3], f).tolist() == [True]
    far, _ = _robot(25.0)
    g_far = far.memory.visual_fields.observe(100, 100)
    assert far._sweeping(4, [3], g_far).tolist() == [False]


def test_the_radius_is_in_pixels_of_its_own_image():
    near, f = _robot(25.0)
    off = near.memory.visual_fields.observe(300, 440)              # 40 px below the way
    assert near._sweeping(0, [2], off).tolist() == [False]
    wide, _ = _robot(50.0)
    off_wide = wide.memory.visual_fields.observe(300, 440)
    assert wide._sweeping(0, [2], off_wide).tolist() == [True]


def test_configs_and_agent_files_from_before_offer_every_move():
    from socialpoint.develop import DevelopConfig

    cfg = DevelopConfig()
    assert cfg.agent.sweep_radius == 25.0 and cfg.to_dict()["agent"]["sweep_radius"] == 25.0
    old = cfg.to_dict()
    del old["agent"]["sweep_radius"]
    assert DevelopConfig.from_dict(old).agent.sweep_radius == 0.0     # written before it
    assert DevelopConfig.from_dict(cfg.to_dict()) == cfg
    assert DevelopmentalConfig.noise_free().sweep_radius == 0.0


def test_configs_from_before_value_task_reaches_as_in_play():
    """``approach_task_prior``: "per_object" by default, "pooled" for a config written before
    it and for the noise-free controller; one a config names is kept; anything else is
    refused by name."""
    import pytest

    from socialpoint.develop import DevelopConfig

    assert DevelopConfig().agent.approach_task_prior == "per_object"
    cfg = DevelopConfig(agent=DevelopmentalConfig(approach_task_prior="before_others"))
    assert DevelopConfig.from_dict(cfg.to_dict()) == cfg
    old = cfg.to_dict()
    del old["agent"]["approach_task_prior"]
    assert DevelopConfig.from_dict(old).agent.approach_task_prior == "pooled"
    assert DevelopmentalConfig.noise_free().approach_task_prior == "pooled"
    with pytest.raises(ValueError, match="approach_task_prior"):
        DevelopmentalConfig(approach_task_prior="baseline")


def test_configs_from_before_discount_a_heard_word_on_a_move_beside():
    """``word_goal_discounted``: off by default, on for a config written before it; one a
    config names is kept; anything but true or false is refused by name."""
    import pytest

    from socialpoint.develop import DevelopConfig

    assert DevelopConfig().agent.word_goal_discounted is False
    cfg = DevelopConfig(agent=DevelopmentalConfig(word_goal_discounted=True))
    assert DevelopConfig.from_dict(cfg.to_dict()) == cfg
    old = DevelopConfig().to_dict()
    del old["agent"]["word_goal_discounted"]
    assert DevelopConfig.from_dict(old).agent.word_goal_discounted is True
    with pytest.raises(TypeError, match="word_goal_discounted"):
        DevelopmentalConfig(word_goal_discounted="yes")


def test_a_bad_radius_is_refused_by_name():
    import pytest

    with pytest.raises(ValueError, match="sweep_radius"):
        DevelopmentalConfig(sweep_radius=-1.0)


def test_a_move_that_would_knock_the_object_is_not_offered_as_a_move_beside_it():
    from tests.agents.test_perception import observation

    offered = {}
    for radius in (0.0, 25.0):
        agent, f = _robot(radius)
        vf = agent.memory.visual_fields
        fields = {k: vf.observe(*uv) for k, (_, uv) in BODY.items()}
        by_field = {g: k for k, g in fields.items()}
        agent.resolve = by_field.get                           # the motor-vision map
        agent._beside = lambda _f, fs=fields: (fs[2], fs[3])   # type: ignore[method-assign]
        percept = agent.perception.perceive(
            observation([("ball", "object", *OBJECT_AT), ("effector", "self", *BODY[0][1])]),
            constrained=agent.staging.constrained)
        targets = agent._social_targets(percept, learn=False, current=0)
        offered[radius] = sorted(c.motor for c in targets)
    assert offered[0.0] == [1, 2, 3]              # the reach, and both moves beside
    assert offered[25.0] == [1, 3]                # not the one whose way crosses the ball


def test_a_body_whose_moves_keep_to_a_line_reckons_the_way_as_that_line():
    """``straight_ways`` (a Cartesian arm, ``ArmConfig.straight_moves``): the way from motor
    field 3's effector (100, 200) to motor field 2's (500, 400) is the segment between them
    in its image, which passes (300, 300); in joint space it passes no pose it ran near
    there."""
    joints, _ = _robot(25.0)
    straight, _ = _robot(25.0, straight=True)
    mid = straight.memory.visual_fields.observe(300, 300)
    assert joints.memory.visual_fields.observe(300, 300) == mid
    assert joints._sweeping(3, [2], mid).tolist() == [False]
    assert straight._sweeping(3, [2, 0, None], mid).tolist() == [True, False, False]
    beside = straight.memory.visual_fields.observe(300, 360)       # ~54 px off the line
    assert straight._sweeping(3, [2], beside).tolist() == [False]
    # from the raised plane the arm lowers first: the joints' reckoning, as without
    raised, f = _robot(25.0, straight=True)
    assert raised._sweeping(4, [3], f).tolist() == [True]


def test_ways_kept_from_one_object_answer_for_another_as_a_fresh_reckoning_does():
    """The image points of each way are kept per start and goal, and only the field they
    must keep clear of changes: after the ways from a start were reckoned against one
    object, asking about another gives what a robot that never reckoned them gives."""
    agent, f = _robot(25.0)
    assert agent._sweeping(0, [2, 3, 1], f).tolist() == [True, False, True]
    for uv in [(100, 200), (300, 440), (500, 400), (200, 300)]:
        g = agent.memory.visual_fields.observe(*uv)
        fresh, _ = _robot(25.0)
        g_fresh = fresh.memory.visual_fields.observe(*uv)
        assert fresh.memory.visual_fields.centre(g_fresh) == agent.memory.visual_fields.centre(g)
        assert agent._sweeping(0, [1, 3, 2], g).tolist() == fresh._sweeping(0, [1, 3, 2],
                                                                            g_fresh).tolist()
    # and the kept answer is read-only (kept: a caller must not change it)
    assert not agent._sweeping(0, [2, 3, 1], f).flags.writeable
