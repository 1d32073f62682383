"""Stage 4 pieces: watching others (perceptual schemas, mirror links by goal), the robot's
own success signal for giving, and the giving measure (which can fail and succeed)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from socialpoint.agents.actions import TargetAction
from socialpoint.agents.conditions import effector, hand, obj
from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from socialpoint.agents.staging import StagingConfig
from socialpoint.curriculum import DEFAULT_STAGES, LAST_STAGE, SUCCESS, stage, stage_lifting
from socialpoint.develop import DevelopConfig
from socialpoint.develop.evaluation import (
    EvalSession,
    giving_measure,
    requester_env,
    requester_seating,
    robot_request_measure,
)
from socialpoint.develop.training import make_env
from socialpoint.world.arm import fingertip_local, motor_fields
from tests.agents.test_perception import observation


def _robot_in_stage_4(**config) -> DevelopmentalAgent:
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0),
                               config=DevelopmentalConfig(**config) if config else None)
    agent.staging.lifted = [("vision", 1), ("objects", 2), ("others", 3)]
    return agent


def _watch(agent, scenes):
    """Feed a sequence of observations; the robot's own finger touches nothing."""
    state = agent.initial_state()
    for o in scenes:
        _, state = agent.step(o, 0.0, state)
    return state


BEFORE = observation([("block", "object", 300, 200), ("hand", "human", 420, 120),
                      ("effector", "self", 100, 400)])
MOVED = observation([("block", "object", 360, 160), ("hand", "human", 380, 150),
                     ("effector", "self", 100, 400)])
PANTOMIME = observation([("block", "object", 300, 200), ("hand", "human", 310, 190),
                         ("effector", "self", 100, 400)])


def test_stage_4_lifts_others_and_is_not_the_default_yet():
    assert stage_lifting("others").number == 4 < LAST_STAGE
    assert stage(4).saturates == "plateau"
    assert stage(4).success == "given" and "request" in stage(4).setup.caregiver
    assert DevelopConfig().stages == DEFAULT_STAGES == 3
    assert stage(4).control is not None and stage(4).control.changes == {"held": ("others",)}


def test_stage_4s_control_differs_from_the_run_only_in_never_seeing_others():
    """The control is the same development with "others" held in force: its stage 4 still
    begins (the requests, the demonstrations, the give rewarded), but the robot never
    perceives a hand or another robot's effector — it records no scene it watched. (Before,
    the control stopped at stage 3: it never met a request nor a rewarded give.)"""
    from dataclasses import replace

    cfg = DevelopConfig(stages=4)
    ctl = cfg.control()
    assert ctl.held == ("others",) and replace(ctl, held=()) == cfg
    params = dict(ctl.seat_policies()[0][1])
    assert params["staging"]["held"] == ["others"] and "held" not in cfg.seat_policies()[0][1]["staging"]
    assert "held" not in cfg.to_dict() and DevelopConfig.from_dict(ctl.to_dict()) == ctl
    blind = _robot_in_stage_4(staging=StagingConfig(last_stage=4, held=("others",)))
    seeing = _robot_in_stage_4(staging=StagingConfig(last_stage=4))
    for agent in (blind, seeing):
        _watch(agent, [BEFORE, MOVED])
    assert blind.stage == seeing.stage == 4 and "others" in blind.constrained
    assert blind.memory.perceptual_schemas() == [] and len(seeing.memory.perceptual_schemas()) == 1


@pytest.mark.parametrize("held, stages, fragment", [
    (("others",), 3, "'others' is not lifted by stages 2-3"),
    (("hearing",), 7, "'hearing' is not lifted"),
    ("others", 4, "held must be a list of constraint names"),
    (("objects",), 4, "'objects' cannot be held"),
])
def test_a_held_constraint_its_run_never_lifts_is_refused(held, stages, fragment):
    with pytest.raises(ValueError, match=re.escape(fragment)):
        DevelopConfig(stages=stages, held=held)


def test_a_held_run_ends_its_stages_as_the_run_does():
    """The control's "others" lift is recorded although the constraint stays in force: the
    training loop ends stage 3 there (its checkpoint, the robot requester made from it),
    and the config reads back from JSON as it was written (what a resume compares)."""
    from socialpoint.develop.run import stage3_requester
    from socialpoint.develop.training import train

    ctl = DevelopConfig(seed=101, steps=1800, stages=4, eval_trials=1).control()
    training = train(ctl)
    assert [c for c, _ in training.lifts] == ["vision", "objects", "others"]
    assert 3 in training.checkpoints[training.student]
    assert stage3_requester(training) is not None
    assert "others" in training.agent.constrained
    doc = ctl.to_dict()
    assert json.loads(json.dumps(doc)) == doc and DevelopConfig.from_dict(doc) == ctl


def test_given_success_is_an_object_near_a_hand_leaving_the_robots_view():
    given = SUCCESS["given"]
    near = observation([("block", "object", 300, 200), ("ball", "object", 600, 500),
                        ("hand", "human", 330, 120)])
    ball_only = observation([("ball", "object", 600, 500), ("hand", "human", 330, 120)])
    block_only = observation([("block", "object", 300, 200), ("hand", "human", 330, 120)])
    assert given(near, ball_only) == 1.0                 # the block, by the hand, is gone
    assert given(near, block_only) == 0.0                # the ball was nowhere near a hand
    assert given(near, near) == 0.0 and given(None, ball_only) == 0.0
    no_hand = observation([("block", "object", 300, 200)])
    assert given(no_hand, observation([])) == 0.0         # nobody there to take it
    touched = dict(ball_only, touch=np.array([1, 0, 0, 0], np.int8))
    assert given(near, touched) == 2.0 and given(ball_only, touched) == 1.0
    # the radius scales with the image: at half the width the hand is twice as far
    far = observation([("block", "object", 150, 100), ("hand", "human", 150, 10)])
    assert given(far, observation([("hand", "human", 150, 10)]), image_width=780) == 1.0
    assert given(far, observation([("hand", "human", 150, 10)]), image_width=390) == 0.0


def test_watching_an_object_moved_records_a_perceptual_schema():
    agent = _robot_in_stage_4()
    _watch(agent, [BEFORE, MOVED])
    (p,) = agent.memory.perceptual_schemas()
    vf = agent.memory.visual_fields
    assert obj("block", vf.field_of(300, 200)) in p.pre
    assert hand(vf.field_of(420, 120)) in p.pre
    assert obj("block", vf.field_of(360, 160)) in p.post_conditions
    assert p.action is None                               # watched, not done


def test_nothing_is_watched_before_others_lift_or_in_a_pantomime():
    agent = _robot_in_stage_4()
    agent.staging.lifted = agent.staging.lifted[:2]
    _watch(agent, [BEFORE, MOVED])
    assert agent.memory.perceptual_schemas() == []
    agent = _robot_in_stage_4()
    _watch(agent, [BEFORE, PANTOMIME, BEFORE])          # the hand moves; no object changes
    assert agent.memory.perceptual_schemas() == []
    assert agent.memory.mirror_links() == frozenset()


def test_an_observed_outcome_links_to_the_robots_own_schema_with_that_outcome():
    agent = _robot_in_stage_4()
    vf = agent.memory.visual_fields
    a, b = vf.observe(300, 200), vf.observe(360, 160)
    # the robot itself once pushed the block from field a to field b
    own = agent.memory.record({obj("block", a)}, TargetAction(frozenset({effector(a)})),
                              {obj("block", b), effector(a)}).schema
    other = agent.memory.record({obj("block", a)}, TargetAction(frozenset({effector(b)})),
                                {effector(b)}).schema
    _watch(agent, [BEFORE, MOVED])
    (p,) = agent.memory.perceptual_schemas()
    linked = {s.id for s in agent.memory.linked_schemas(p.id)}
    assert own.id in linked and other.id not in linked


class _Scripted:
    """An evaluation-only test policy: it moves to the motor fields the test gives it."""

    def __init__(self, plan):
        self.plan = plan

    def initial_state(self):
        return 0

    def step(self, observation, reward, state, *, learn=True, mode="play"):
        return self.plan(state), state + 1


def _session(policy, trials=6):
    cfg = DevelopConfig(seed=3, eval_trials=trials, world="ideal", blocks=1, balls=1)
    env = make_env(cfg, max_cycles=3)
    env.reset(seed=11)
    return EvalSession(env=env, rng=np.random.default_rng(0), policy=policy, cfg=cfg,
                       agent="arm_0", index=0)


def _pusher(s):
    """A test harness that reads ground truth (never a policy in socialpoint): it pushes the
    asked-for object from behind towards the requester."""
    world = s.env.world
    arm = world.arms[0]
    fields = motor_fields(world.cfg.arm)
    planar = [i for i, f in enumerate(fields) if not f.lifted]
    tips = np.array([arm.to_world(fingertip_local(world.cfg.arm, fields[i].joint1,
                                                  fields[i].joint2, fields[i].joint3))[:2]
                     for i in planar])

    def nearest(xy):
        return planar[int(np.argmin(np.sum((tips - xy) ** 2, axis=1)))]

    def plan(t):
        h = world.humans[0]
        req = h.state.request
        if req is None:
            return s.env.stay
        o = world.scene.position(req.obj)[:2]
        d = (h.rest[:2] - o) / np.linalg.norm(h.rest[:2] - o)
        return nearest(o - 0.06 * d) if t == 0 else nearest(o + 0.10 * d)

    return _Scripted(plan)


def test_the_giving_measure_counts_pushes_to_the_requester_not_stillness():
    """The same requests and random starts (the same session seeds): a robot that pushes
    the asked-for object towards her is given credit, one that keeps still (after the random
    start) less."""
    still = _session(None, trials=8)
    still.policy = _Scripted(lambda _t: still.env.stay)
    kept = giving_measure(still)
    still.env.close()
    pushed_s = _session(None, trials=8)
    pushed_s.policy = _pusher(pushed_s)
    pushed = giving_measure(pushed_s)
    pushed_s.env.close()
    assert kept["giving_trials"] == pushed["giving_trials"] == 8
    assert pushed["giving_success"] > kept["giving_success"]
    assert pushed["giving_success"] + pushed["giving_wrong_object"] <= 1.0


def test_the_requester_sits_on_the_free_seat_nearest_the_robot():
    s = _session(None)
    assert s.env.cfg.seat_assignment() == ((0,), (4,))
    assert requester_seating(s.env, 0) == (0, 1, 4)          # robots first, then the human
    s.env.close()
    crowded = make_env(DevelopConfig(robots=2, humans=2, seating=(0, 2, 1, 7)))
    assert requester_seating(crowded, 0) is None              # both seats beside it taken
    assert requester_seating(crowded, 1) == (0, 2, 3, 1, 7)
    crowded.close()
    full = make_env(DevelopConfig(robots=4, humans=0))
    assert requester_seating(full, 0) is None                 # a fifth robot is one too many
    full.close()


def _planar_fields(world, arm):
    fields = motor_fields(world.cfg.arm)
    planar = [i for i, f in enumerate(fields) if not f.lifted]
    tips = np.array([arm.to_world(fingertip_local(world.cfg.arm, fields[i].joint1,
                                                  fields[i].joint2, fields[i].joint3))[:2]
                     for i in planar])
    return fields, planar, tips


def _scripted_requester(env):
    """A test harness reading ground truth: it lifts its finger towards the one object on
    the table while that lies beyond its reach, and touches it once it is within reach."""
    world = env.world
    arm = world.arms[-1]
    fields, planar, tips = _planar_fields(world, arm)
    lifted = [i for i, f in enumerate(fields) if f.lifted]

    def plan(_t):
        o = next(world.scene.position(x) for x in world.scene.objects
                 if world.scene.position(x)[2] > -0.2)
        if arm.in_reach(np.asarray(o[:2])):
            return planar[int(np.argmin(np.sum((tips - o[:2]) ** 2, axis=1)))]
        cam = world.cameras[-1]                   # the lifted pose whose eye-tip ray meets it
        return min(lifted, key=lambda i: cam.ray_angle_deg(arm.fingertip_world_fk(i), o))

    return _Scripted(plan)


def _scripted_giver(env, towards_requester):
    """A test harness reading ground truth: it pushes the object from behind towards the
    requester's shoulder (or keeps still)."""
    world = env.world
    me, them = world.arms[0], world.arms[-1]
    _, planar, tips = _planar_fields(world, me)

    def nearest(xy):
        return planar[int(np.argmin(np.sum((tips - xy) ** 2, axis=1)))]

    def plan(t):
        if not towards_requester:
            return env.stay
        o = next(np.asarray(world.scene.position(x)[:2]) for x in world.scene.objects
                 if world.scene.position(x)[2] > -0.2)
        d = np.asarray(them.base_xy) - o
        d /= np.linalg.norm(d)
        return nearest(o - 0.06 * d) if t == 0 else nearest(o + 0.10 * d)

    return _Scripted(plan)


def test_the_robot_requester_measure_counts_what_the_requester_is_given():
    """The same requests and random starts: a robot that pushes the object towards the
    pointing robot is credited more often than one that keeps still; without a requester
    there is no measure."""
    out = {}
    for pushes in (False, True):
        s = _session(None, trials=6)
        env = requester_env(s)
        s.requester = _scripted_requester(env)
        s.policy = _scripted_giver(env, pushes)
        out[pushes] = robot_request_measure(s, env=env)
        s.env.close()
    assert out[False]["robot_request_trials"] == out[True]["robot_request_trials"] == 6
    assert out[False]["robot_requests"] == out[True]["robot_requests"] > 0.5
    assert out[True]["giving_success_robot_requester"] > out[False]["giving_success_robot_requester"]
    s = _session(None)
    assert robot_request_measure(s)["giving_success_robot_requester"] is None
    s.env.close()


@pytest.mark.parametrize("bad", [0, LAST_STAGE + 1])
def test_stages_outside_the_curriculum_are_refused(bad):
    with pytest.raises(ValueError, match="stages"):
        DevelopConfig(stages=bad)


def test_a_stage_4_robots_reaches_survive_saving():
    agent = _robot_in_stage_4()
    vf = agent.memory.visual_fields
    a, e, h = vf.observe(300, 200), vf.observe(330, 260), vf.observe(320, 120)
    e2, elsewhere = vf.observe(332, 262), vf.observe(200, 200)
    pre = agent.social_context("block", a, e, hand(h))
    agent.memory.record(pre, TargetAction(frozenset({effector(a)})), {effector(a)}, reward=1.0)
    agent._note_approach(pre, TargetAction(frozenset({effector(a)})))
    state = agent.state_dict()
    clone = _robot_in_stage_4()
    clone.load_state_dict(json.loads(json.dumps(state)))
    assert clone.state_dict() == state
    assert clone.approach_value("block", a, e, hand(h)) == agent.approach_value("block", a, e, hand(h))
    # a similar reach is familiar, an unlike one is not
    assert clone.approach_familiar("block", a, e2, hand(h))
    assert not clone.approach_familiar("block", a, elsewhere, hand(h))


@pytest.mark.parametrize("anywhere", [True, False])
def test_a_push_learnt_at_one_place_is_known_at_another_with_the_same_geometry(anywhere):
    """With ``approach_anywhere`` a reach alike in the finger's and the hand's places
    relative to the object counts wherever the object lay; without it only near there."""
    from dataclasses import replace as dc_replace

    agent = _robot_in_stage_4()
    agent.cfg = dc_replace(agent.cfg, approach_anywhere=anywhere)
    vf = agent.memory.visual_fields
    here = [vf.observe(u, v) for u, v in ((300, 200), (330, 260), (320, 120))]
    there = [vf.observe(u, v) for u, v in ((560, 330), (590, 390), (580, 250))]  # 290 px away
    a, e, h = here
    pre = agent.social_context("block", a, e, hand(h))
    act = TargetAction(frozenset({effector(a)}))
    for _ in range(3):
        agent.memory.record(pre, act, {effector(a)}, reward=2.0)
    agent._note_approach(pre, act)
    b, e2, h2 = there
    assert agent.approach_familiar("block", b, e2, hand(h2)) == anywhere
    # and one unlike it in where the finger starts is not alike anywhere
    assert not agent.approach_familiar("block", b, vf.observe(560, 250), hand(h2))


def test_a_robot_watches_a_demonstrated_give_in_its_own_frame():
    """At a table with a human who shows gives (stage 4's experimenter), the robot records
    the slide it saw — the object, the hand behind it and the requester's hand before; the
    object nearer her after — as a perceptual schema from its own detections, and the take
    that follows (an object leaving the table) as another."""
    from socialpoint.env import parallel_env
    from socialpoint.world.config import HumanConfig

    asks = HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                       request_timeout=6)
    shows = HumanConfig(present=False, fetch=False, demonstrate=True, demonstrate_after=1)
    env = parallel_env(robots=1, humans=2, seating=(0, 4, 2), noise="ideal", blocks=1, balls=0,
                       max_cycles=8)
    obs, _ = env.reset(seed=5, options={"human": (asks, shows), "layout": {"block_0": "in_reach"}})
    agent = _robot_in_stage_4()
    state = agent.initial_state()
    rest = 0                                   # the finger stays at one motor field, away
    events = []
    for _ in range(6):
        _, state = agent.step(obs["arm_0"], 0.0, state)
        obs, _, _, _, infos = env.step({"arm_0": rest})
        events += [e["event"] for e in infos["arm_0"]["events"]]
    _, state = agent.step(obs["arm_0"], 0.0, state)
    env.close()
    assert "demonstrate" in events and "took" in events, events
    watched = agent.memory.perceptual_schemas()
    slides = [p for p in watched
              if sum(c.kind == "hand" for c in p.pre) == 2
              and any(c.kind == "object" for c in p.pre)
              and any(c.kind == "object" for c in p.post_conditions)]
    assert slides, [str(p) for p in watched]
    taken = [p for p in watched if any(c.kind == "object" for c in p.pre)
             and not any(c.kind == "object" for c in p.post_conditions)]
    assert taken, [str(p) for p in watched]


# a demonstration as the robot sees it: the block with a hand just behind it and the
# requester's hand beyond; the block slid towards her; then gone (she took it)
SHOWN = observation([("block", "object", 300, 300), ("hand", "human", 250, 340),
                     ("hand", "human", 420, 200), ("effector", "self", 100, 500)])
SLID = observation([("block", "object", 360, 250), ("hand", "human", 330, 260),
                    ("hand", "human", 420, 200), ("effector", "self", 100, 500)])
TAKEN = observation([("hand", "human", 420, 200), ("hand", "human", 200, 500),
                     ("effector", "self", 100, 500)])
KEPT = observation([("block", "object", 360, 250), ("hand", "human", 420, 200),
                    ("hand", "human", 200, 500), ("effector", "self", 100, 500)])


@pytest.mark.parametrize("then, value", [(TAKEN, 2.0), (KEPT, 1.0)], ids=["given", "kept"])
def test_a_watched_slide_is_valued_as_a_reach_from_where_the_hand_was(then, value):
    """Mirror valuing: the slide joins the robot's pool of reaches as if its finger had
    started where the moving hand was, with the requester's hand as the other, valued by
    what its own success signal says of the outcome at the next look."""
    agent = _robot_in_stage_4(watch_weight=1.0)
    _watch(agent, [SHOWN, SLID, then])
    vf = agent.memory.visual_fields
    row = (vf.field_of(300, 300), vf.field_of(250, 340), hand(vf.field_of(420, 200)))
    rows = agent._approaches["block"]
    assert row in rows
    assert agent._row_stats("block", rows.index(row)) == (value, 1.0)
    # it travels with the robot
    other = _robot_in_stage_4(watch_weight=1.0)
    other.load_state_dict(json.loads(json.dumps(agent.state_dict())))
    assert other._row_stats("block", rows.index(row)) == (value, 1.0)


@pytest.mark.parametrize("then, value", [(TAKEN, 2.0), (KEPT, 1.0)], ids=["given", "kept"])
def test_a_reach_valued_before_its_watched_outcome_is_valued_again_after_it(then, value):
    """A reach's value is kept until what it is made of changes: one valued while the
    watched slide's outcome was still to come is valued again once it is seen."""
    agent = _robot_in_stage_4(watch_weight=1.0)
    _watch(agent, [SHOWN, SLID])
    vf = agent.memory.visual_fields
    row = (vf.field_of(300, 300), vf.field_of(250, 340), hand(vf.field_of(420, 200)))
    i = agent._approaches["block"].index(row)
    before = agent._row_stats("block", i)

    def seen(o):
        return agent.perception.perceive(o, constrained=agent.staging.constrained, learn=False)

    agent.watch_outcome(seen(SLID), seen(then))      # the outcome, and nothing else new
    assert before != (value, 1.0)
    assert agent._row_stats("block", i) == (value, 1.0)


def test_nothing_is_valued_from_watching_when_off_or_with_one_hand():
    off = _robot_in_stage_4()                        # watch_weight 0, the default
    _watch(off, [SHOWN, SLID, TAKEN])
    assert off._approaches == {} and "watched" not in off.state_dict()
    alone = _robot_in_stage_4(watch_weight=1.0)      # a hand moving it, nobody to give to
    _watch(alone, [BEFORE, MOVED, observation([("effector", "self", 100, 400)])])
    assert alone._approaches == {}


def test_an_experimenter_takes_part_only_in_her_behaviours():
    from socialpoint.develop.training import HumanProfile

    shows_only = HumanProfile(behaviours=("demonstrate",))
    cfg = DevelopConfig(humans=2, other_humans=(shows_only,), stages=4)
    caregiver, experimenter = cfg.human_configs(stage(4).setup)
    assert caregiver.request and caregiver.present and caregiver.demonstrate
    assert experimenter.demonstrate
    assert not (experimenter.request or experimenter.present or experimenter.fetch)
    _, quiet = cfg.human_configs(stage(3).setup)            # stage 3 shows no gives
    assert not (quiet.demonstrate or quiet.present or quiet.fetch)
    # the profile travels with the config, and a profile of all behaviours says nothing
    back = DevelopConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back.other_humans == (shows_only,)
    assert "behaviours" not in HumanProfile().to_dict()
    with pytest.raises(ValueError, match="unknown behaviour 'juggle'"):
        HumanProfile(behaviours=("juggle",))


def test_a_move_beside_an_object_is_never_the_reach_itself():
    """The nearest mapped field beside an object is often where a reach for it goes (the
    motor-vision map resolves the object's field there): that motor command is offered once,
    as the reach, not again as a move beside valued by a reach that would never follow."""
    agent = _robot_in_stage_4()
    vf = agent.memory.visual_fields
    obs = observation([("block", "object", 300, 200), ("hand", "human", 420, 120),
                       ("effector", "self", 100, 400)])
    f = vf.observe(300, 200)
    motor = 0
    for du, dv in ((-40, -35), (0, -35), (40, -35), (-40, 5), (40, 5), (-40, 45), (0, 45)):
        g = vf.observe(300 + du, 200 + dv)            # mapped table-plane fields around it
        agent._eff_map[g] = (motor, 1.0)
        agent.joints[motor] = (0.0, 0.0, 0.0)
        agent._eff_fields = np.append(agent._eff_fields, g)
        agent._eff_centres = np.vstack([agent._eff_centres, vf.centre(g)])
        motor += 1
    agent._map_version += 1
    agent._near_fields.clear()
    reach = agent.resolve(f)
    assert reach in {agent.resolve(g) for g in agent._beside(f)}       # the case at issue
    percept = agent.perception.perceive(obs, constrained=agent.staging.constrained)
    motors = [c.motor for c in agent._social_targets(percept, learn=False, current=None)]
    assert motors.count(reach) == 1 and len(motors) == len(set(motors)) == len(agent._beside(f))


def test_a_request_the_random_start_answered_is_not_judged():
    """Each giving trial starts with the robot's finger sent to a random field while she
    asks; if that move itself gives her the object, there is nothing left to answer."""
    from types import SimpleNamespace

    from socialpoint.develop.evaluation import request_trial

    class _StartGives:
        n_motor_fields = 4
        cfg = SimpleNamespace(humans=1)
        world = SimpleNamespace(humans=[SimpleNamespace(rest=np.zeros(3))])
        agents: list[str] = []                      # the episode ends after the start

        def __init__(self, took: bool):
            self.took = took

        def reset(self, **_):
            return {}, {}

        def step(self, _):
            events = [{"event": "request", "robot": 0, "human": 0, "object": "block_0"}]
            if self.took:
                events.append({"event": "took", "robot": 0, "human": 0, "object": "block_0"})
            return {}, {}, {}, {}, {"arm_0": {"events": events,
                                              "object_positions": {"block_0": (0.3, 0.0, 0.02)}}}

    class _Untouched:
        def initial_state(self):
            return None

        def step(self, *_, **__):
            raise AssertionError("the episode is over: nothing to answer")

    rng = np.random.default_rng(0)
    trial = request_trial(_StartGives(True), _Untouched(), "arm_0", 0, {}, rng)
    assert trial.asked is None and not trial.given
    live = request_trial(_StartGives(False), _Untouched(), "arm_0", 0, {}, rng)
    assert live.asked == "block_0" and not live.given          # a request left to answer


def test_the_wrong_object_counts_only_where_the_asked_one_was_not_given(monkeypatch):
    """``giving_wrong_object``: another object came 4 cm nearer her and the asked-for one was
    not given. A trial that gave the right object and also moved the other is a give, not a
    wrong object (scripted trials through the measure's own counting)."""
    from socialpoint.develop import evaluation
    from socialpoint.develop.evaluation import RequestTrial

    rest = np.zeros(2)
    start = {"block_0": 0.30, "ball_0": 0.30}
    moved = {"infos": {"object_positions": {"block_0": (0.10, 0.0, 0.02),
                                            "ball_0": (0.20, 0.0, 0.02)}}}
    script = iter([
        RequestTrial("block_0", True, start, rest, **moved),     # given, the ball moved too
        RequestTrial("block_0", False, start, rest, **moved),    # not given, the ball moved
        RequestTrial("block_0", False, start, rest,
                     {"object_positions": {"block_0": (0.30, 0.0, 0.02),
                                           "ball_0": (0.30, 0.0, 0.02)}}),   # nothing moved
        RequestTrial("block_0", True, start, rest, **moved),
    ])
    monkeypatch.setattr(evaluation, "request_trial", lambda *a, **k: next(script))
    s = _session(None, trials=4)
    got = giving_measure(s)
    s.env.close()
    assert got == {"giving_success": 0.5, "giving_wrong_object": 0.25, "giving_trials": 4}
