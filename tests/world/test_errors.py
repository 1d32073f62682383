"""Bad input gets a clear error naming the offending value; nothing is clipped."""

from __future__ import annotations

import copy
import gc
import pickle
import weakref

import numpy as np
import pytest

import socialpoint
from socialpoint.world.config import (
    MIN_ARM_SPEED,
    ArmConfig,
    CameraConfig,
    HumanConfig,
    PhysicsConfig,
    Placement,
    WorldConfig,
)
from socialpoint.world.world import NoSpotError


@pytest.fixture
def env(make_env):
    e = make_env(robots=2, humans=1)
    e.reset(seed=0)
    return e


@pytest.mark.parametrize(("action", "error", "needle"), [
    (np.array([10_000, 0, 0]), ValueError, "10000"),
    (np.array([-1, 0, 0]), ValueError, "-1"),
    (np.array([3, 99, 0]), ValueError, "99"),
    (np.array([3, 0]), ValueError, "shape"),
    (np.array([[3, 0, 0]]), ValueError, "shape"),
    (np.array([3.0, 0.0, 0.0]), TypeError, "float"),
    ("left", TypeError, "left"),
    ({"motor": 3, "say": [1, 2, 3]}, ValueError, "[1, 2, 3]"),
    ({"motor": 3, "shout": [1]}, ValueError, "shout"),
    ({"motor": 400}, ValueError, "400"),
    ({"motor": 1, "say": 2}, TypeError, "got 2"),
    (True, TypeError, "True"),
    ([True, 0, 0], TypeError, "True"),            # (numpy alone reads it as 1)
    ((1, True, True), TypeError, "True"),
    ([5, np.False_, 0], TypeError, "False"),
    ([10**30, 0, 0], ValueError, "too large"),
])
def test_malformed_or_out_of_range_actions_raise(env, action, error, needle):
    with pytest.raises(error) as info:
        env.step({"arm_0": action})
    assert needle in str(info.value)


def test_valid_action_forms_are_accepted(env):
    """An array, a dict with an utterance and a bare motor field are each read as meant."""
    stay = env.stay
    before = env.world.arms[0].current_field
    obs, *_ = env.step({"arm_0": np.array([stay, 0, 0]), "arm_1": {"motor": 5, "say": [1]}})
    assert env.world.arms[0].current_field == before and env.world.arms[1].current_field == 5
    assert obs["arm_0"]["heard"][0] == 1 and obs["arm_0"]["heard_from"][0] > 0   # arm_1 said it
    obs, *_ = env.step({"arm_0": 7})
    assert env.world.arms[0].current_field == 7 and env.world.arms[1].current_field == 5
    assert not obs["arm_0"]["heard"].any()


def test_unknown_agent_id_raises(env):
    with pytest.raises(ValueError, match="arm_9"):
        env.step({"arm_9": np.array([0, 0, 0])})
    with pytest.raises(ValueError, match="human_0"):
        env.observation_space("human_0")


def test_actions_must_be_a_dict(env):
    with pytest.raises(TypeError, match="list"):
        env.step([np.array([0, 0, 0])])


@pytest.mark.parametrize(("robots", "humans", "seats"), [(3, 2, 4), (4, 3, 6), (2, 0, 1)])
def test_more_agents_than_seats_raises(robots, humans, seats):
    with pytest.raises(ValueError, match=f"{robots + humans} participants") as info:
        socialpoint.parallel_env(robots=robots, humans=humans, seats=seats)
    assert f"{seats} seats" in str(info.value)


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"vision": "lidar"}, "lidar"),
    ({"robots": 0}, "robots"),
    ({"robots": 5}, "5"),
    ({"humans": -1}, "-1"),
    ({"render_mode": "human"}, "human"),
    ({"max_cycles": 0}, "max_cycles"),
    ({"seating": (0, 0)}, "(0, 0)"),
    ({"seating": (0, 9), "seats": 4}, "9"),
    ({"blocks": -2}, "-2"),
    ({"camera_width": 3}, "3"),
])
def test_bad_construction_raises(kwargs, needle):
    with pytest.raises(ValueError) as info:
        socialpoint.parallel_env(**kwargs)
    assert needle in str(info.value)


def test_bad_component_configs_raise():
    with pytest.raises(ValueError, match="1.5"):
        HumanConfig(p_help=1.5)
    with pytest.raises(ValueError, match="95"):
        CameraConfig(pitch_deg=95)


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="colour"):
        socialpoint.parallel_env(colour="red")


def test_bad_seed_raises(make_env):
    with pytest.raises(ValueError, match="-3"):
        make_env().reset(seed=-3)


def test_step_after_episode_end_raises(make_env):
    env = make_env(max_cycles=1)
    env.reset(seed=0)
    env.step({})
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_close_twice_is_safe(make_env):
    env = make_env()
    env.reset(seed=0)
    env.close()
    env.close()


def test_rgb_array_render(make_env):
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 5          # a picture of something, not a blank


def test_env_pickles_and_the_copy_runs_identically(make_env):
    env = make_env(robots=2, humans=1)
    clone = pickle.loads(pickle.dumps(env))     # before the first reset: nothing connected yet
    a, _ = env.reset(seed=4)
    b, _ = clone.reset(seed=4)
    for agent in a:
        assert all(np.array_equal(a[agent][k], b[agent][k]) for k in a[agent])
    clone.close()


def test_a_copy_made_mid_episode_is_stepped_only_after_its_own_reset(make_env):
    env = make_env(robots=2, humans=1)
    env.reset(seed=4)
    env.step({"arm_0": 5})
    for clone in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        assert clone.agents == [] and env.agents == ["arm_0", "arm_1"]
        with pytest.raises(RuntimeError, match="reset"):
            clone.step({"arm_0": 5})
        assert clone.world.built is False and env.world.built is True
        a, _ = clone.reset(seed=4)
        b, _ = env.reset(seed=4)
        assert all(np.array_equal(a["arm_1"][k], b["arm_1"][k]) for k in a["arm_1"])
        clone.close()


def test_spaces_are_kept_per_env_and_go_with_it():
    env = socialpoint.parallel_env()
    assert env.observation_space("arm_0") is env.observation_space("arm_0")
    assert env.action_space("arm_0") is env.action_space("arm_0")
    gone = weakref.ref(env)
    env.close()
    del env
    gc.collect()
    assert gone() is None                        # no cache holds a closed env alive


def test_a_camera_and_a_camera_size_are_not_both_given():
    with pytest.raises(ValueError, match="one place"):
        socialpoint.parallel_env(camera=CameraConfig(width=64, height=48), camera_width=100)
    with pytest.raises(ValueError, match="one place"):      # the default size, given, too
        socialpoint.parallel_env(camera=CameraConfig(width=64, height=48), camera_width=780,
                                 camera_height=580)
    env = socialpoint.parallel_env(camera=CameraConfig(width=64, height=48))
    assert env.cfg.camera.width == 64
    env.close()
    env = socialpoint.parallel_env(camera_height=100)
    assert (env.cfg.camera.width, env.cfg.camera.height) == (780, 100)
    env.close()


def test_max_cycles_takes_a_numpy_integer_as_every_integer_argument_does():
    env = socialpoint.parallel_env(max_cycles=np.int64(5))
    assert env.max_cycles == 5 and type(env.max_cycles) is int
    env.close()
    with pytest.raises(ValueError, match="max_cycles"):
        socialpoint.parallel_env(max_cycles=np.int64(0))


def test_reset_options_layout_and_human(make_env):
    env = make_env(blocks=1, balls=1)
    _, infos = env.reset(seed=2, options={"layout": {"block_0": "far", "ball_0": "off"},
                                          "human": HumanConfig(present=False, fetch=False)})
    info = infos["arm_0"]
    assert info["in_reach"]["block_0"] is False and info["object_positions"]["block_0"][2] > 0
    assert info["object_positions"]["ball_0"][2] < -1
    _, infos = env.reset(seed=2, options={"layout": {"block_0": "in_reach"}})
    assert infos["arm_0"]["in_reach"]["block_0"] is True
    with pytest.raises(ValueError, match="cube_9"):
        env.reset(options={"layout": {"cube_9": "far"}})
    with pytest.raises(ValueError, match="moon"):
        env.reset(options={"layout": {"block_0": "moon"}})
    with pytest.raises(TypeError, match="human"):
        env.reset(options={"human": "kind"})


@pytest.mark.parametrize(("make", "needle"), [
    (lambda: Placement("near"), "near"),
    (lambda: Placement("far", robot=-1), "-1"),
    (lambda: Placement("far", robot=1, reachable_by=1), "reachable_by"),
    (lambda: Placement("far", robot=0, reachable_by=True), "True"),
])
def test_bad_placement_raises(make, needle):
    with pytest.raises(ValueError) as info:
        make()
    assert needle in str(info.value)


def test_placement_for_a_robot_not_at_the_table_raises(make_env):
    env = make_env(robots=2, humans=1, blocks=1, balls=0)
    with pytest.raises(ValueError, match="reachable_by=3"):
        env.reset(seed=0, options={"layout": {"block_0": Placement("far", reachable_by=3)}})
    with pytest.raises(ValueError, match="robot=2"):
        env.reset(seed=0, options={"layout": {"block_0": Placement("in_reach", robot=2)}})


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"help_delay": float("nan")}, "help_delay"),
    ({"help_delay": -1.0}, "help_delay"),
    ({"present_every": True}, "present_every"),
    ({"hand_speed": float("inf")}, "hand_speed"),
    ({"placement_noise": float("nan")}, "placement_noise"),
    ({"fetch": "yes"}, "fetch"),
    ({"p_help": float("nan")}, "p_help"),
    ({"drop_at": (float("nan"), 0.0)}, "drop_at"),
])
def test_caregiver_profiles_refuse_nan_wrong_types_and_out_of_range(kwargs, needle):
    with pytest.raises((ValueError, TypeError)) as info:
        HumanConfig(**kwargs)
    value = next(iter(kwargs.values()))
    shown = "nan" if "nan" in repr(value) else repr(value)
    assert needle in str(info.value) and shown in str(info.value), str(info.value)


def test_step_after_close_says_so(make_env):
    env = make_env()
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="after close"):
        env.step({"arm_0": 3})
    env.reset(seed=0)                                 # a new episode rebuilds the world
    env.step({"arm_0": 3})


def test_reset_options_must_be_a_dict(make_env):
    env = make_env()
    with pytest.raises(TypeError, match=r"options must be a dict.*\[1\]"):
        env.reset(seed=0, options=[1])


def test_a_reset_that_fails_leaves_no_episode_to_step(make_env):
    env = make_env(robots=2, humans=1)
    env.reset(seed=1)
    env.step({"arm_0": 5})
    with pytest.raises(NoSpotError):                         # the two arms share no such spot
        env.reset(seed=1, options={"layout": {"ball_1": Placement("in_reach", robot=0,
                                                                  reachable_by=1)}})
    assert env.agents == [] and not env.world.built
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"arm_0": 5})
    env.reset(seed=1)
    env.step({"arm_0": 5})


@pytest.mark.parametrize("seeded", [False, True])
def test_a_reset_with_no_spot_does_not_move_the_seed_tree(make_env, seeded):
    """The next unseeded reset after a refused one is the episode it would have been."""
    shared = {"ball_1": Placement("in_reach", robot=0, reachable_by=1)}   # no such spot
    episodes = []
    for refuse in (False, True):
        env = make_env(robots=2, humans=1)
        env.reset(seed=0)
        if refuse:
            with pytest.raises(NoSpotError):
                env.reset(seed=7 if seeded else None, options={"layout": shared})
        _, infos = env.reset()
        episodes.append(infos["arm_0"]["object_positions"])
    assert episodes[0] == episodes[1]


def test_a_spoken_probe_must_say_meanings_the_vocabulary_has():
    """Checked when the profile is made, not at the first step (a KeyError from inside
    the human)."""
    with pytest.raises(ValueError, match="say_first meaning 'balls' is not an object kind"):
        HumanConfig(present=False, fetch=False, speak=True, say_first=("balls",))
    HumanConfig(present=False, fetch=False, speak=True, say_first=("request", "ball"))


def test_a_spoken_probe_says_at_most_two_words():
    """The env keeps two heard slots per human: a third word was dropped silently."""
    with pytest.raises(ValueError, match="say_first says at most two words"):
        HumanConfig(present=False, fetch=False, speak=True, say_first=("request", "ball", "block"))


def test_a_fetch_may_not_be_put_down_where_the_arm_cannot_reach():
    """drop_at's fraction was checked from 0.1, but below min_reach / reach the object lands
    in the folded arm's hole, out of reach: a "fetch into that robot's reach" that is not."""
    env = socialpoint.parallel_env(robots=1, humans=1, noise="ideal")
    with pytest.raises(ValueError, match=r"drop_at \(0.3, 0.0\) puts a fetched object 0.135 m"):
        env.reset(seed=0, options={"human": HumanConfig(drop_at=(0.3, 0.0))})
    env.reset(seed=0, options={"human": HumanConfig(drop_at=(0.6, 0.0))})
    env.close()


TWELVE = [f"{k}_{i}" for k in ("block", "ball", "cylinder", "disc") for i in range(3)]


@pytest.mark.parametrize("seed", range(5))
def test_objects_a_layout_places_in_reach_are_never_put_beyond_it(make_env, seed):
    """Twelve objects all named in reach: every one lies in reach (before, when 60 draws
    found no room for the last, it was put beyond the reach without a word: 3 seeds of 5)."""
    env = make_env(blocks=3, balls=3, cylinders=3, discs=3, noise="ideal")
    _, infos = env.reset(seed=seed, options={"layout": dict.fromkeys(TWELVE, "in_reach")})
    assert all(infos["arm_0"]["in_reach"].values())


def test_a_layout_place_with_no_room_is_refused_by_name(make_env, monkeypatch):
    """Where a named region has no room left the reset is refused, naming the object and the
    region; an object placed at random still goes to the other region."""
    from socialpoint.world.world import World

    env = make_env(blocks=3, balls=3, cylinders=3, discs=3, noise="ideal")
    real = World.random_spot

    def no_room_in_reach(self, rng, robot, *, in_reach, **kw):
        return None if in_reach else real(self, rng, robot, in_reach=in_reach, **kw)

    monkeypatch.setattr(World, "random_spot", no_room_in_reach)
    with pytest.raises(NoSpotError, match=r"no free spot for block_0 in robot 0's reach "
                                          r"\(layout 'in_reach'\)"):
        env.reset(seed=0, options={"layout": {"block_0": "in_reach"}})
    _, infos = env.reset(seed=0)                 # at random: beyond the reach instead
    assert not any(infos["arm_0"]["in_reach"].values())


def test_close_mid_episode_ends_it(make_env):
    """close() mid-episode left env.agents populated, so a ``while env.agents:`` loop went
    on stepping a released world."""
    env = make_env()
    env.reset(seed=0)
    env.step({"arm_0": 3})
    assert env.agents                                   # mid-episode
    env.close()
    assert env.agents == []
    steps = 0
    while env.agents:                                   # stops at once
        steps += 1
        env.step({a: env.stay for a in env.agents})
    assert steps == 0
    with pytest.raises(RuntimeError, match="after close"):
        env.step({"arm_0": 3})
    env.reset(seed=0)
    assert env.agents == env.possible_agents            # a new episode has them again


def test_equal_detections_beyond_the_slots_are_dropped_not_overflowed(make_env):
    """More detections than slots, two of them equal at the cut: the observation keeps
    exactly ``detection_slots`` (before, both equal ones passed for the kept one and the
    encoding wrote past the last slot: IndexError)."""
    from socialpoint.world.vision import Detection

    env = make_env()
    env.reset(seed=0)
    d = env.detection_slots
    dets = [Detection("ball", "object", float(i), 10.0, 0) for i in range(d - 1)]
    dets += [Detection("block", "object", 50.0, 50.0, 0)] * 2
    obs, dropped = env._encode(np.zeros(3), np.zeros(4, np.int8), dets, [], None)
    assert dropped == 1 and int(obs["det_mask"].sum()) == d
    assert list(obs["det_uv"][:, 0][-2:]) == [float(d - 2), 50.0]


def test_tokens_heard_beyond_the_slots_are_counted_in_infos(make_env, monkeypatch):
    """Nothing is cut without a word: tokens heard beyond the ``heard`` slots are left out
    of the observation and counted in ``infos["heard_dropped"]`` (0 when they fit)."""
    env = make_env()
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"arm_0": env.stay})
    assert infos["arm_0"]["heard_dropped"] == 0
    k = env.heard_slots
    monkeypatch.setattr(env, "_heard_by", lambda i: [(1, 1)] * (k + 2))
    obs, _, _, _, infos = env.step({"arm_0": env.stay})
    assert infos["arm_0"]["heard_dropped"] == 2 and len(obs["arm_0"]["heard"]) == k


def test_a_help_delay_no_env_step_lasts_is_refused(make_env):
    """She times a gesture within one env step: a help_delay of max_step_time (4 s) or more
    was accepted, and she never answered a held point (every step timing out at 4 s)."""
    slow = HumanConfig(present=False, help_delay=4.5)
    with pytest.raises(ValueError, match=r"help_delay 4\.5 .*max_step_time \(4\.0"):
        socialpoint.parallel_env(human=slow)
    with pytest.raises(ValueError, match=r"help_delay 5\.0 .*max_step_time \(4\.0"):
        WorldConfig(human=HumanConfig(help_delay=5.0))
    # a longer step holds it; below the step's length it is taken as before
    WorldConfig(human=slow, physics=PhysicsConfig(max_step_time=5.0))
    env = make_env()
    with pytest.raises(ValueError, match=r"help_delay 4\.5"):     # an episode's profile too
        env.reset(seed=0, options={"human": slow})
    env.reset(seed=0, options={"human": HumanConfig(present=False, help_delay=3.9)})


def test_an_arm_too_slow_for_its_longest_move_within_a_step_is_refused():
    """An env step ends at max_step_time wherever the arm is: at 0.5 rad/s a yaw across its
    180 degrees takes 6.3 s, and 47 of 150 steps to random motor fields timed out, every
    long move unfinished, without a word but an event."""
    with pytest.raises(ValueError, match=r"max_joint_speed 0\.5 rad/s is too slow: .*3\.14 rad"
                                         r".*6\.28 s.*max_step_time \(4\.0 s\).*0\.79 rad/s"):
        socialpoint.parallel_env(arm=ArmConfig(max_joint_speed=0.5))
    with pytest.raises(ValueError, match="too slow"):
        WorldConfig(arm=ArmConfig(max_joint_speed=0.78))
    WorldConfig(arm=ArmConfig(max_joint_speed=MIN_ARM_SPEED))        # 3.93 s: it fits
    with pytest.raises(ValueError, match=r"\(2\.27 rad\)"):      # the elbow's 130 degrees
        WorldConfig(arm=ArmConfig(max_joint_speed=0.5, yaw_range_deg=(-45.0, 45.0)))
    WorldConfig(arm=ArmConfig(max_joint_speed=0.5, yaw_range_deg=(-45.0, 45.0),
                              elbow_range_deg=(0.0, 100.0)))           # 3.49 s
    WorldConfig(arm=ArmConfig(max_joint_speed=0.5), physics=PhysicsConfig(max_step_time=7.0))


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"human": {"p_help": 0.5}}, "human must be a HumanConfig, got {'p_help': 0.5}"),
    ({"human": False}, "human must be a HumanConfig, got False"),
    ({"arm": {"step_deg": 5}}, "arm must be an ArmConfig, got {'step_deg': 5}"),
    ({"physics": {"timestep": 0.01}}, "physics must be a PhysicsConfig, got {'timestep': 0.01}"),
    ({"camera": (64, 48)}, "camera must be a CameraConfig, got (64, 48)"),
])
def test_a_component_config_of_another_type_is_a_type_error_naming_it(kwargs, needle):
    """A dict (as read from a file) for a component config failed deep in the world with an
    AttributeError ("'dict' object has no attribute 'present_through'"); a false value
    (human=False) was silently the default profile."""
    with pytest.raises(TypeError) as info:
        socialpoint.parallel_env(**kwargs)
    assert needle in str(info.value)
    with pytest.raises(TypeError, match="objects must be an ObjectsConfig, got None"):
        WorldConfig(objects=None)


def test_seating_takes_integers_only_and_says_what_a_seat_is():
    """A boolean seat was taken for a number (seating=(True, 4) put the robot at seat 1),
    a numpy integer was refused as "not a seat" (np.int64(0) is a seat), and a bare
    integer failed with "'int' object is not iterable"."""
    with pytest.raises(ValueError, match=r"seat True is not a seat of a 8-seat table"):
        socialpoint.parallel_env(seating=(True, 4))
    with pytest.raises(TypeError, match="seating must list the seat indices .*got 4"):
        socialpoint.parallel_env(seating=4)
    with pytest.raises(TypeError, match="seating must list the seat indices .*got '04'"):
        WorldConfig(seating="04")
    cfg = WorldConfig(seating=np.array([2, 6]))
    assert cfg.seating == (2, 6) and all(type(s) is int for s in cfg.seating)
    assert cfg.seat_assignment() == ((2,), (6,))
    assert WorldConfig(seating=[0, 4]) == WorldConfig(seating=(0, 4))


def test_a_config_given_lists_equals_and_hashes_as_one_given_tuples():
    """A list (as read from JSON or TOML) was kept as given: HumanConfig(drop_at=[0.6, 0.0])
    was unequal to HumanConfig() and, like ArmConfig(lift_deg=[...]), unhashable."""
    from socialpoint.world.config import ArmConfig
    assert HumanConfig(drop_at=[0.6, 0.0]) == HumanConfig()
    arm = ArmConfig(lift_deg=[10.0, 20.0, 30.0, 40.0], yaw_range_deg=[-90.0, 90.0],
                    elbow_range_deg=[0.0, 130.0])
    assert arm == ArmConfig() and hash(arm) == hash(ArmConfig())
    assert hash(WorldConfig(arm=arm, human=HumanConfig(drop_at=[0.6, 0.0]))) == hash(WorldConfig())


def test_a_caregiver_takes_numpy_booleans_as_the_shared_flag_check_does():
    """HumanConfig refused np.bool_ for its flags (its own isinstance(..., bool)) while the
    shared validation.flag, which every other config uses, takes numpy booleans."""
    flags = ("present", "fetch", "request", "speak", "shuffle_words", "demonstrate",
             "expect_asking", "heed_asking", "expect_sentences")
    given = HumanConfig(**{name: np.bool_(getattr(HumanConfig(), name)) for name in flags})
    assert given == HumanConfig() and hash(given) == hash(HumanConfig())
    assert all(type(getattr(given, name)) is bool for name in flags)
    assert HumanConfig(speak=np.True_).speak is True
    with pytest.raises(TypeError, match=r"^fetch must be true or false, got 1$"):
        HumanConfig(fetch=1)


@pytest.mark.parametrize(("action", "error", "needle"), [
    ([3, [0], 0], TypeError, "got [0] in [3, [0], 0]"),      # numpy: "inhomogeneous shape"
    ([3, None, 0], TypeError, "got None in"),
    ([3, 0, 1.5], TypeError, "got 1.5 in"),
    ([np.uint64(5), -1, 0], ValueError, "token id -1"),        # numpy read it as floats
    ([2**63, 0, 0], ValueError, "too large"),                  # (as floats too)
    (np.array([3, None, 0], dtype=object), TypeError, "got None in"),
])
def test_an_action_list_is_read_value_by_value_and_the_bad_one_named(env, action, error,
                                                                     needle):
    """A nested list in an action failed with numpy's own words ("setting an array element
    with a sequence"), naming neither the agent nor the value; integers numpy reads as
    floats were called not integers; an object array of small integers was "too large"."""
    with pytest.raises(error) as info:
        env.step({"arm_0": action})
    assert needle in str(info.value) and "arm_0" in str(info.value)


def test_an_object_array_or_a_list_of_numpy_scalars_is_an_action(env):
    env.step({"arm_0": np.array([5, 0, 0], dtype=object),
              "arm_1": (np.int64(6), np.array(0), np.uint8(1))})
    assert env.world.arms[0].current_field == 5 and env.world.arms[1].current_field == 6


@pytest.mark.parametrize("agent", [["arm_0"], {"arm_0": 1}])
def test_a_space_asked_for_an_unhashable_agent_id_names_it(make_env, agent):
    """``observation_space(["arm_0"])`` failed with Python's "unhashable type: 'list'"."""
    env = make_env()
    for space in (env.observation_space, env.action_space):
        with pytest.raises(ValueError, match=r"unknown agent id .*arm_0.*; agents are"):
            space(agent)


@pytest.mark.parametrize("say", [{4, 1}, frozenset({2})])
def test_an_utterance_given_as_a_set_is_refused(env, say):
    """A set has no order: ``{"say": {4, 1}}`` was said as ``[1, 4]``, silently reordered."""
    with pytest.raises(TypeError, match=r"utterance \('say'\) for arm_0 must be a list"):
        env.step({"arm_0": {"motor": 3, "say": say}})


def test_an_action_dict_with_a_key_that_is_no_string_names_it(env):
    """``{"motor": 3, 0: 1}`` failed sorting its keys ("'<' not supported between instances
    of 'int' and 'str'")."""
    with pytest.raises(ValueError, match=r"optionally 'say', got keys 'motor', 0$"):
        env.step({"arm_0": {"motor": 3, 0: 1}})


def test_an_empty_action_dict_is_said_to_have_no_keys(env):
    # (the keys joined for the message were nothing: "... optionally 'say', got keys ")
    with pytest.raises(ValueError, match=r"optionally 'say', got no keys$"):
        env.step({"arm_0": {}})


def test_unknown_reset_options_are_named_whatever_their_keys(make_env):
    """Options with keys of two types ({0: 1, "x": 2}) failed sorting them for the warning
    ("'<' not supported between instances of 'str' and 'int'") instead of warning."""
    env = make_env()
    with pytest.warns(UserWarning, match=r"reset\(\) ignores unknown options 'x', 0"):
        env.reset(seed=0, options={0: 1, "x": 2})
    assert env.agents == ["arm_0"]
