"""Scripted humans: they fetch what is pointed at, and nothing else."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import socialpoint
from socialpoint.world.config import HumanConfig, ObjectsConfig, WorldConfig
from socialpoint.world.humans import judge_pointing
from socialpoint.world.world import World


def _world(human: HumanConfig, blocks: int = 1, balls: int = 0) -> World:
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal",
                              objects=ObjectsConfig(blocks=blocks, balls=balls)))
    w.reset(np.random.SeedSequence(11))
    return w


def _pointing_field(w: World, yaw_deg: float, lift_deg: float) -> int:
    arm = w.arms[0]
    return next(f.index for f in arm.fields if f.lifted
                and math.isclose(math.degrees(f.joint1), yaw_deg)
                and math.isclose(math.degrees(f.joint3), lift_deg))


def _where_the_ray_lands(w: World, field: int) -> np.ndarray:
    """Table point (object centre height) on the eye-fingertip ray of a pose."""
    cam = w.cameras[0]
    tip = w.arms[0].fingertip_world_fk(field)
    z = w.cfg.objects.size / 2
    t = (cam.eye[2] - z) / (cam.eye[2] - tip[2])
    return (cam.eye + t * (tip - cam.eye))[:2]


HELPFUL = HumanConfig(present=False, fetch=True, p_help=1.0, help_delay=0.1)


def test_human_fetches_the_object_pointed_at():
    w = _world(HELPFUL)
    field = _pointing_field(w, 10.0, 20.0)
    block = w.scene.objects[0]
    w.scene.place(block, _where_the_ray_lands(w, field))
    assert not w.arms[0].in_reach(w.scene.position(block)[:2], margin=w.reach_margin)
    report = w.step([field], [], 0)
    kinds = [e["event"] for e in report.events]
    assert "judged_pointing" in kinds and "fetch" in kinds
    assert w.arms[0].in_reach(w.scene.position(block)[:2])
    w.close()


def test_every_lifted_pose_points_somewhere_a_human_recognises():
    """Each lifted pose's ray lands on a table spot that the human judge accepts."""
    w = _world(HumanConfig(present=False, fetch=False))
    block = w.scene.objects[0]
    judged = 0
    for f in (f for f in w.arms[0].fields if f.lifted):
        spot = _where_the_ray_lands(w, f.index)
        if not w.scene.on_table(spot, margin=0.05):
            continue
        w.scene.place(block, spot)
        w.step([f.index], [], 0)
        assert judge_pointing(w, 0, tolerance_deg=w.cfg.human.pointing_tolerance_deg) is block
        judged += 1
    assert judged >= 20
    w.close()


def test_human_does_not_fetch_an_object_that_is_touched_or_ignored():
    w = _world(HELPFUL, blocks=1, balls=1)
    arm = w.arms[0]
    block, ball = w.scene.objects
    # The block lies in reach and the robot touches it; the ball lies far away, ignored.
    planar = next(f for f in arm.fields if not f.lifted and f.joint1 == 0.0
                  and math.isclose(math.degrees(f.joint2), 60.0))
    w.scene.place(block, arm.fingertip_world_fk(planar.index)[:2]
                  + 0.02 * np.array([math.cos(arm.base_yaw), math.sin(arm.base_yaw)]))
    far = _where_the_ray_lands(w, _pointing_field(w, -30.0, 30.0))
    w.scene.place(ball, far)
    before = w.scene.position(ball).copy()
    report = w.step([planar.index], [], 0)
    assert not any(e["event"] == "fetch" for e in report.events)
    assert np.linalg.norm(w.scene.position(ball) - before) < 1e-3
    # Pointing into empty space (a lifted pose far from the ball) fetches nothing either.
    report = w.step([_pointing_field(w, 40.0, 10.0)], [], 1)
    assert not any(e["event"] in ("fetch", "judged_pointing") for e in report.events)
    assert np.linalg.norm(w.scene.position(ball) - before) < 1e-3
    w.close()


def test_an_unhelpful_human_judges_pointing_but_never_fetches():
    w = _world(HumanConfig(present=False, fetch=True, p_help=0.0, help_delay=0.1))
    field = _pointing_field(w, 0.0, 20.0)
    block = w.scene.objects[0]
    w.scene.place(block, _where_the_ray_lands(w, field))
    before = w.scene.position(block).copy()
    report = w.step([field], [], 0)
    judged = [e for e in report.events if e["event"] == "judged_pointing"]
    assert judged and judged[0]["helps"] is False
    assert np.linalg.norm(w.scene.position(block) - before) < 1e-3
    w.close()


def test_human_presents_objects_in_and_out_of_reach():
    w = _world(HumanConfig(present=True, present_every=1, p_present_in_reach=0.5, fetch=False),
               blocks=2, balls=2)
    outcomes = []
    for step in range(16):
        report = w.step([None], [], step)
        for e in report.events:
            if e["event"] == "present":
                obj = next(o for o in w.scene.objects if o.name == e["object"])
                reach = w.arms[0].in_reach(w.scene.position(obj)[:2], margin=w.reach_margin)
                assert reach == e["in_reach"]
                outcomes.append(reach)
    assert True in outcomes and False in outcomes
    w.close()


def test_request_then_take_when_pushed_towards_the_human():
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0, speak=True,
                           request_timeout=3))
    arm = w.arms[0]
    w.scene.place(w.scene.objects[0], arm.to_world(np.array([0.3, 0.1, 0.0]))[:2])
    report = w.step([None], [], 0)
    req = [e for e in report.events if e["event"] == "request"]
    assert req, report.events
    said = [e for e in report.events if e["event"] == "said"]
    assert said and said[0]["words"][0] == "give"
    obj = next(o for o in w.scene.objects if o.name == req[0]["object"])
    # Push the object towards the human by hand (what a giving robot would do).
    human = w.humans[0]
    pos = w.scene.position(obj)
    towards = (human.rest[:2] - pos[:2]) / np.linalg.norm(human.rest[:2] - pos[:2])
    w.scene.place(obj, pos[:2] + 0.08 * towards)
    report = w.step([None], [], 1)
    assert any(e["event"] == "took" for e in report.events)
    # She puts it away in her lap: it leaves the table and every camera's view.
    assert w.scene.position(obj)[2] < -0.2
    assert obj.kind not in {d.kind for d in w.detect(0)}
    w.close()


def test_a_take_happens_in_the_step_of_the_push():
    """The requester watches continuously: an object pushed towards her during a step is
    taken in that step, so the pusher sees the outcome of its own action."""
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=5))
    arm = w.arms[0]
    w.scene.place(w.scene.objects[0], arm.to_world(np.array([0.3, 0.0, 0.0]))[:2])
    report = w.step([None], [], 0)
    assert any(e["event"] == "request" for e in report.events)
    obj = w.scene.objects[0]
    human = w.humans[0]
    towards = human.rest[:2] - w.scene.position(obj)[:2]
    towards /= np.linalg.norm(towards)
    start = w.scene.position(obj)[:2].copy()

    def push(world):
        if world.humans[0].state.request is not None:
            world.scene.place(obj, start + 0.06 * towards)   # as if a finger pushed it mid-step

    w.frame_hook = push
    report = w.step([None], [], 1)
    w.frame_hook = None
    assert [e["event"] for e in report.events].count("took") == 1
    assert w.scene.position(obj)[2] < -0.2
    w.close()


def test_she_gives_up_at_the_end_of_her_last_step_with_her_hand_withdrawn():
    """An unanswered request ends within the last step she waits, her hand home before the
    robot looks again: no step is spent answering a hand that no longer takes anything."""
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=3))
    w.scene.place(w.scene.objects[0], w.arms[0].to_world(np.array([0.3, 0.0, 0.0]))[:2])
    human = w.humans[0]
    assert any(e["event"] == "request" for e in w.step([None], [], 0).events)
    events = [e["event"] for e in w.step([None], [], 1).events]
    assert "request_ended" not in events                 # she waits, her hand held out
    assert np.linalg.norm(human.hand_pos[:2] - human.rest[:2]) > 0.05
    events = [e["event"] for e in w.step([None], [], 2).events]
    assert "request_ended" in events                   # within her last step (the 3rd look)
    assert np.allclose(human.hand_pos, human.rest)       # and home before the next look
    assert human.state.request is None
    w.close()


def test_nearer_counts_from_where_the_object_lay_when_her_hand_arrived():
    """An object moved while her hand is on its way: she holds her hand out to it where it
    is now, and a push of 4 cm towards her from there is a give."""
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=5))
    obj = w.scene.objects[0]
    arm = w.arms[0]
    w.scene.place(obj, arm.to_world(np.array([0.3, 0.0, 0.0]))[:2])
    human = w.humans[0]
    away = arm.to_world(np.array([0.22, 0.0, 0.0]))[:2]      # 8 cm back towards the robot

    knocked = []

    def knock(world):
        if world.humans[0].state.request is not None and not knocked:
            assert np.linalg.norm(world.humans[0].hand_pos - human.rest) < 0.05   # on her way
            world.scene.place(obj, away)                      # moved before her hand is there
            knocked.append(True)

    w.frame_hook = knock
    assert any(e["event"] == "request" for e in w.step([None], [], 0).events)
    w.frame_hook = None
    pos = w.scene.position(obj)[:2]
    assert np.linalg.norm(pos - away) < 0.01
    assert abs(np.linalg.norm(human.hand_pos[:2] - pos) - 0.12) < 0.015   # 12 cm short of it
    towards = (human.rest[:2] - pos) / np.linalg.norm(human.rest[:2] - pos)
    w.scene.place(obj, pos + 0.045 * towards)
    report = w.step([None], [], 1)
    assert [e["event"] for e in report.events].count("took") == 1
    w.close()


def test_a_taken_object_is_presented_again():
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=5))
    obj = w.scene.objects[0]
    w.scene.place(obj, w.arms[0].to_world(np.array([0.3, 0.0, 0.0]))[:2])
    w.step([None], [], 0)
    human = w.humans[0]
    towards = human.rest[:2] - w.scene.position(obj)[:2]
    w.scene.place(obj, w.scene.position(obj)[:2] + 0.08 * towards / np.linalg.norm(towards))
    w.step([None], [], 1)
    assert w.scene.position(obj)[2] < -0.2
    human.cfg = HumanConfig(present=True, present_every=1, fetch=False)
    w.step([None], [], 2)
    assert w.scene.position(obj)[2] > 0.0
    assert obj.kind in {d.kind for d in w.detect(0)}
    w.close()


def test_human_answers_give_x_by_fetching_x():
    w = _world(HumanConfig(present=False, fetch=True, speak=True, p_help=1.0), blocks=1, balls=1)
    block, ball = w.scene.objects
    w.scene.place(ball, _where_the_ray_lands(w, _pointing_field(w, 20.0, 20.0)))
    w.scene.place(block, _where_the_ray_lands(w, _pointing_field(w, -20.0, 20.0)))
    report = w.step([None], [(0, ["give", "ball"])], 0)
    fetched = [e["object"] for e in report.events if e["event"] == "fetch"]
    assert fetched == [ball.name]
    assert w.arms[0].in_reach(w.scene.position(ball)[:2])
    assert not w.arms[0].in_reach(w.scene.position(block)[:2], margin=w.reach_margin)
    w.close()


def test_a_gesture_broken_off_and_resumed_is_timed_afresh(make_env, monkeypatch):
    """A robot that points, stops, and points at the same object again within one env step
    (found by PettingZoo's random-action test with 4 robots): the human times the new gesture
    from zero instead of failing."""
    from socialpoint.world import humans

    env = make_env(robots=1, humans=1, human=HumanConfig(present=False, help_delay=0.2))
    env.reset(seed=0)
    world = env.world
    target = world.scene.objects[0]
    seen = iter([target, None, target, target])
    monkeypatch.setattr(humans, "judge_pointing", lambda *a, **k: next(seen))
    human = world.humans[0]
    for _ in range(3):
        human.tick(world, 0.05)
    assert human.state.pointing_time[0] == pytest.approx(0.05)     # timed from the resumption
    human.tick(world, 0.05)
    assert human.state.pointing_time[0] == pytest.approx(0.10)


ASKS = HumanConfig(present=False, fetch=False, request=True, p_request=1.0, request_timeout=6)
SHOWS = HumanConfig(present=False, fetch=False, demonstrate=True, demonstrate_after=1)


def _two_humans(asker: HumanConfig, shower: HumanConfig, *, shower_first: bool = False) -> World:
    """Robot at seat 0, the one who asks across (seat 4), the one who shows beside (2);
    ``shower_first``: she is the first human (she decides first in each step)."""
    seating, humans = ((0, 2, 4), (shower, asker)) if shower_first else ((0, 4, 2), (asker, shower))
    w = World(cfg=WorldConfig(robots=1, humans=2, seating=seating, noise="ideal",
                              objects=ObjectsConfig(blocks=1, balls=0)))
    w.reset(np.random.SeedSequence(11), human=humans)
    w.scene.place(w.scene.objects[0], w.arms[0].to_world(np.array([0.3, 0.0, 0.0]))[:2])
    return w


@pytest.mark.parametrize("shower_first", [False, True], ids=["asker-first", "shower-first"])
def test_a_human_shows_how_a_waiting_request_is_answered(shower_first):
    """Nobody answers her request: the other human's hand goes behind the object (one step),
    slides it towards her (the next), and she takes it at the start of the step after —
    whichever of them decides first."""
    w = _two_humans(ASKS, SHOWS, shower_first=shower_first)
    obj = w.scene.objects[0]
    asker, shower = w.humans[::-1] if shower_first else w.humans
    events = []
    seen = []                                       # (step, object, the shower's hand)
    for step in range(5):
        report = w.step([None], [], step)
        events += [(step, e["event"]) for e in report.events]
        seen.append((step, w.scene.position(obj).copy(), shower.hand_pos.copy()))
    names = [e for _, e in events]
    assert names.index("request") < names.index("demonstrate") < names.index("took"), events
    shown = next(s for s, e in events if e == "demonstrate")
    took = next(s for s, e in events if e == "took")
    assert took == shown + 1                        # seen slid, then taken: two steps
    start = seen[0][1][:2]
    # before the slide her hand waited behind the object, on the far side from the asker
    behind = seen[shown - 1][2][:2]
    to_asker = asker.rest[:2] - start
    assert float(np.dot(behind - start, to_asker)) < 0.0
    # after the slide the object lies on the table, nearer the one who asked
    slid = seen[shown][1]
    assert slid[2] > 0.0
    assert (np.linalg.norm(asker.rest[:2] - slid[:2])
            < np.linalg.norm(asker.rest[:2] - start) - 0.04)
    assert w.scene.position(obj)[2] < -0.2          # taken: in her lap
    w.close()


def test_no_demonstration_without_a_human_who_shows_or_a_request():
    w = _two_humans(ASKS, replace(SHOWS, demonstrate=False))
    events = [e["event"] for step in range(5) for e in w.step([None], [], step).events]
    assert "request" in events and "demonstrate" not in events and "took" not in events
    w.close()
    w = _two_humans(replace(ASKS, request=False), SHOWS)
    events = [e["event"] for step in range(5) for e in w.step([None], [], step).events]
    assert "demonstrate" not in events
    w.close()


def test_a_request_made_anew_is_not_shown_at_once_and_a_stale_showing_goes_home():
    """A request that timed out and was made again is a new request: it waits its own
    ``demonstrate_after`` steps; a hand sent behind an object whose request ended goes back
    to rest instead of hovering there."""
    asks = replace(ASKS, request_timeout=2)
    shows = replace(SHOWS, demonstrate_after=2)
    w = _two_humans(asks, shows)
    shower = w.humans[1]
    made = {}
    for step in range(12):
        for e in w.step([None], [], step).events:
            if e["event"] == "request":
                made[step] = e
            if e["event"] == "demonstrate":
                assert step - max(s for s in made if s <= step) >= 3, (step, made)
    assert len(made) >= 3                                  # requests did end and begin anew
    w.close()
    # behind an object, then the request goes: the hand goes home
    w = _two_humans(ASKS, SHOWS)
    asker, shower = w.humans
    w.step([None], [], 0)                                  # she asks
    w.step([None], [], 1)                                  # his hand goes behind it
    assert shower.state.demonstration is not None
    assert not np.allclose(shower.hand_pos, shower.rest)
    asker.state.request = None                             # she gives up (or was given it)
    for step in range(2, 6):
        w.step([None], [], step)
    assert shower.state.demonstration is None
    assert np.allclose(shower.hand_pos, shower.rest)
    w.close()


def test_with_three_humans_one_shows_each_request():
    w = World(cfg=WorldConfig(robots=1, humans=3, seating=(0, 4, 2, 6), noise="ideal",
                              objects=ObjectsConfig(blocks=1, balls=0)))
    w.reset(np.random.SeedSequence(11), human=(ASKS, SHOWS, SHOWS))
    w.scene.place(w.scene.objects[0], w.arms[0].to_world(np.array([0.3, 0.0, 0.0]))[:2])
    per_step = [[e["event"] for e in w.step([None], [], step).events].count("demonstrate")
                for step in range(6)]
    assert sum(per_step) == 1, per_step
    w.close()


def _teacher_table(human: HumanConfig) -> World:
    """Robot 0 (a student) and robot 1 (a teacher) side by side, one human across."""
    w = World(cfg=WorldConfig(robots=2, humans=1, human=human, noise="ideal", seating=(0, 1, 4),
                              objects=ObjectsConfig(blocks=1, balls=0)))
    w.reset(np.random.SeedSequence(5))
    return w


def _asked(w: World, first_step: int = 0) -> tuple[int, dict]:
    for step in range(first_step, first_step + 40):
        events = w.step([None, None], [], step).events
        asked = [e for e in events if e["event"] == "ask_to_present"]
        if asked:
            return step, asked[0]
        assert not [e for e in events if e["event"] == "presented"]
    raise AssertionError("she never asked the teacher to present")


def test_an_experimenter_asks_a_robot_to_present_and_leaves_what_it_pushed_in_reach():
    w = _teacher_table(HumanConfig(present=True, present_every=1, fetch=False, speak=True,
                                   present_through=1, request_timeout=4))
    step, asked = _asked(w)
    assert asked["robot"] == 1 and asked["to"] == 0
    obj = next(o for o in w.scene.objects if o.name == asked["object"])
    human, student = w.humans[0], w.arms[0]
    # within the step of the ask she has put it down and holds her hand out
    pos = w.scene.position(obj)[:2].copy()
    assert not student.in_reach(pos) and w.arms[1].in_reach(pos)
    req = human.state.request
    wait = req.towards.copy()
    assert np.hypot(*(human.hand_pos[:2] - wait)) < 1e-6
    assert abs(np.hypot(*(wait - pos)) - 0.12) < 1e-3          # (the object settles a little)
    front = student.to_world(np.array([0.3, 0.0, 0.0]))[:2]
    assert np.hypot(*(wait - front)) < np.hypot(*(pos - front))   # her hand on the student's side
    u = (wait - pos) / np.linalg.norm(wait - pos)
    # a push of 2 cm her way is not enough: nothing changes
    w.scene.place(obj, pos + 0.02 * u)
    events = w.step([None, None], [], step + 1).events
    assert not [e for e in events if e["event"] in ("pushed_nearer", "presented", "took")]
    assert np.array_equal(human.state.request.towards, wait)
    # 5 cm her way, still beyond the student's reach: she holds her hand out beyond it again
    nearer = pos + 0.05 * u
    assert not student.in_reach(nearer)
    w.scene.place(obj, nearer)
    events = w.step([None, None], [], step + 2).events
    assert [e["event"] for e in events].count("pushed_nearer") == 1
    req = human.state.request
    assert req is not None and req.steps_left == 4
    assert abs(np.hypot(*(req.towards - w.scene.position(obj)[:2])) - 0.12) < 1e-3
    assert np.hypot(*(human.hand_pos[:2] - req.towards)) < 1e-6
    # pushed on into the student's reach: she leaves it there for the student
    inside = student.to_world(np.array([0.5 * student.cfg.reach, 0.0, 0.0]))[:2]
    w.scene.place(obj, inside)
    human.cfg = replace(human.cfg, present_every=1000)   # (no new presentation this step)
    events = w.step([None, None], [], step + 3).events
    done = [e for e in events if e["event"] == "presented"]
    assert done and done[0]["to"] == 0 and done[0]["robot"] == 1
    assert not [e for e in events if e["event"] == "took"]
    assert w.scene.position(obj)[2] > 0 and student.in_reach(w.scene.position(obj)[:2])
    w.close()


def test_a_robot_that_does_not_push_leaves_the_presentation_undone():
    w = _teacher_table(HumanConfig(present=True, present_every=1, fetch=False,
                                   present_through=1, request_timeout=3))
    step, asked = _asked(w)
    obj = next(o for o in w.scene.objects if o.name == asked["object"])
    events = []
    for s in range(step + 1, step + 4):        # she waits 3 steps, giving up at the last's end
        events += w.step([None, None], [], s).events
    assert [e.get("to") for e in events if e["event"] == "request_ended"] == [0]
    assert not [e for e in events if e["event"] in ("presented", "took")]
    assert not w.arms[0].in_reach(w.scene.position(obj)[:2])
    w.close()


def test_presenting_through_a_robot_that_is_not_there_is_refused():
    with pytest.raises(ValueError, match="present_through.*got 2"):
        WorldConfig(robots=2, humans=1, human=HumanConfig(present_through=2))
    w = _world(HumanConfig())
    with pytest.raises(ValueError, match="present_through.*got 1"):
        w.reset(np.random.SeedSequence(1), human=HumanConfig(present_through=1))
    w.close()


def test_nobody_shows_how_an_ask_to_present_is_answered():
    asker = HumanConfig(present=True, present_every=1, fetch=False, present_through=1)
    shower = HumanConfig(present=False, fetch=False, demonstrate=True, demonstrate_after=0)
    w = World(cfg=WorldConfig(robots=2, humans=2, noise="ideal", seating=(0, 1, 4, 6),
                              objects=ObjectsConfig(blocks=1, balls=0)))
    w.reset(np.random.SeedSequence(5), human=(asker, shower))
    events = []
    for step in range(30):
        events += [e["event"] for e in w.step([None, None], [], step).events]
    assert "ask_to_present" in events and "demonstrate" not in events
    w.close()


def _named_when_fetching(human: HumanConfig, seed: int) -> list[tuple[str, str]]:
    """(kind fetched, word said) over fetches of a ball and a block pointed at in turn."""
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal",
                              objects=ObjectsConfig(blocks=1, balls=1)))
    w.reset(np.random.SeedSequence(seed))
    out = []
    for i in range(12):
        block, ball = w.scene.objects
        obj = (block, ball)[i % 2]
        field = _pointing_field(w, 10.0, 20.0)
        w.scene.place(obj, _where_the_ray_lands(w, field))
        other = ball if obj is block else block
        w.scene.place(other, _where_the_ray_lands(w, _pointing_field(w, -30.0, 20.0)))
        report = w.step([field], [], 1 + 2 * i)
        said = [e["words"] for e in report.events if e["event"] == "said"]
        if any(e["event"] == "fetch" for e in report.events):
            out.append((obj.kind, said[0][0]))
        for _ in range(3):                                # her hand goes home
            w.step([None], [], 2 + 2 * i)
    w.close()
    return out


def test_a_caregiver_names_what_she_fetches_and_the_shuffled_one_names_at_random():
    named = _named_when_fetching(replace(HELPFUL, speak=True), seed=3)
    assert len(named) >= 8 and all(kind == word for kind, word in named)
    shuffled = _named_when_fetching(replace(HELPFUL, speak=True, shuffle_words=True), seed=3)
    assert len(shuffled) >= 8
    assert {w for _, w in shuffled} == {"ball", "block"}          # every word, for both kinds
    assert any(kind != word for kind, word in shuffled)


def test_a_spoken_probe_is_said_in_the_first_step_only():
    w = _world(HumanConfig(present=True, present_every=1, fetch=False, speak=True,
                           say_first=("ball", "request")), blocks=1, balls=1)
    first = w.step([None], [], 0)
    assert [e["words"] for e in first.events if e["event"] == "said"] == [["ball", "give"]]
    assert not any(e["event"] == "present" for e in first.events)     # nothing else then
    later = w.step([None], [], 1)
    assert not any(e["event"] == "said" for e in later.events)
    w.close()
    with pytest.raises(ValueError, match="say_first"):
        HumanConfig(say_first=("ball",))                  # needs speak


EXPECTS_ASKING = HumanConfig(present=False, fetch=True, speak=True, p_help=1.0, help_delay=0.1,
                             expect_asking=True, p_help_silent=0.0)


@pytest.mark.parametrize("heard, fetched", [([], False), (["ball"], False), (["give"], True)])
def test_a_caregiver_who_expects_asking_answers_only_a_gesture_that_asks(heard, fetched):
    """Stage 6's caregiver: a point said with the request word is answered (p_help); a silent
    one, or one with another word, only with p_help_silent (0 here)."""
    w = _world(EXPECTS_ASKING)
    field = _pointing_field(w, 10.0, 20.0)
    block = w.scene.objects[0]
    w.scene.place(block, _where_the_ray_lands(w, field))
    report = w.step([field], [(0, heard)] if heard else [], 0)
    judged = [e for e in report.events if e["event"] == "judged_pointing"]
    assert len(judged) == 1 and judged[0]["helps"] is fetched
    assert bool(w.arms[0].in_reach(w.scene.position(block)[:2])) is fetched
    w.close()


def test_a_caregiver_who_heeds_no_asking_answers_every_gesture_alike():
    """Stage 6's control: she hears no robot's words, so the request word brings nothing —
    neither the pointed object nor the one a "give X" names."""
    w = _world(replace(EXPECTS_ASKING, heed_asking=False), blocks=1, balls=1)
    block, ball = w.scene.objects
    field = _pointing_field(w, -20.0, 20.0)
    w.scene.place(block, _where_the_ray_lands(w, field))
    w.scene.place(ball, _where_the_ray_lands(w, _pointing_field(w, 20.0, 20.0)))
    report = w.step([field], [(0, ["give", "ball"])], 0)
    events = [e["event"] for e in report.events]
    assert "judged_pointing" in events and "fetch" not in events
    assert not w.arms[0].in_reach(w.scene.position(ball)[:2], margin=w.reach_margin)
    w.close()


def test_a_caregiver_who_expects_sentences_answers_words_not_points():
    """Stage 7's caregiver: "give ball" brings the ball (p_help); a point, even said with the
    request word, only p_help_silent (0 here)."""
    expects = replace(EXPECTS_ASKING, expect_sentences=True)
    w = _world(expects, blocks=1, balls=1)
    block, ball = w.scene.objects
    field = _pointing_field(w, -20.0, 20.0)
    w.scene.place(block, _where_the_ray_lands(w, field))
    w.scene.place(ball, _where_the_ray_lands(w, _pointing_field(w, 20.0, 20.0)))
    report = w.step([field], [(0, ["give"])], 0)
    judged = [e for e in report.events if e["event"] == "judged_pointing"]
    assert judged and not judged[0]["helps"]
    assert not w.arms[0].in_reach(w.scene.position(block)[:2], margin=w.reach_margin)
    report = w.step([None], [(0, ["give", "ball"])], 1)
    assert [e["object"] for e in report.events if e["event"] == "fetch"] == [ball.name]
    assert bool(w.arms[0].in_reach(w.scene.position(ball)[:2]))
    w.close()


def test_a_request_in_words_holds_an_open_hand_to_no_object_and_takes_what_comes_nearer():
    """An evaluation's two-word request: she says "give <kind>" and holds her hand out open
    to the objects in the robot's reach, short of their centre — as far from either object
    as from the other, so the hand says not which — and takes the one she asked for once it
    has come 4 cm nearer her open hand."""
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=5, speak=True, p_words_only=1.0),
               blocks=1, balls=1)
    block, ball = w.scene.objects
    w.scene.place(block, w.arms[0].to_world(np.array([0.3, 0.08, 0.0]))[:2])
    w.scene.place(ball, w.arms[0].to_world(np.array([0.3, -0.08, 0.0]))[:2])
    human = w.humans[0]
    report = w.step([None], [], 0)
    (req,) = [e for e in report.events if e["event"] == "request"]
    asked = block if req["object"] == block.name else ball
    other = ball if asked is block else block
    assert human.said == ["give", asked.kind]
    hand = human.hand_pos[:2]
    centre = (w.scene.position(block)[:2] + w.scene.position(ball)[:2]) / 2
    assert np.linalg.norm(hand - human.rest[:2]) > 0.1                # held out, not at home
    assert np.linalg.norm(centre - hand) == pytest.approx(0.12, abs=0.01)
    d_asked = np.linalg.norm(w.scene.position(asked)[:2] - hand)
    d_other = np.linalg.norm(w.scene.position(other)[:2] - hand)
    assert d_asked == pytest.approx(d_other, abs=0.01)                # pointing at neither
    def towards(obj):
        pos = w.scene.position(obj)[:2]
        return pos, (hand - pos) / np.linalg.norm(hand - pos)

    start = w.scene.position(asked)[:2].copy()
    for obj in (other, asked):
        pos, d = towards(obj)
        w.scene.place(obj, pos + 0.02 * d)                            # not near enough
    assert "took" not in [e["event"] for e in w.step([None], [], 1).events]
    assert np.linalg.norm(human.hand_pos[:2] - hand) < 1e-6           # nor held out anew
    assert human.said == ["give", asked.kind]                         # said again, waiting
    pos, d = towards(other)
    w.scene.place(other, pos + 0.03 * d)                              # the other: not taken
    assert "took" not in [e["event"] for e in w.step([None], [], 2).events]
    pos, d = towards(asked)
    w.scene.place(asked, pos + 0.025 * d)          # 4.5 cm nearer her hand in all ...
    seat = human.rest[:2]
    came = np.linalg.norm(start - seat) - np.linalg.norm(w.scene.position(asked)[:2] - seat)
    assert came < 0.04                             # ... but less than 4 cm nearer her seat
    took = [e for e in w.step([None], [], 3).events if e["event"] == "took"]
    assert [e["object"] for e in took] == [asked.name]
    with pytest.raises(ValueError, match="p_words_only 1.0 needs speak"):
        HumanConfig(p_words_only=1.0)
    w.close()


def test_stage_7s_caregiver_asks_in_words_alone_as_often_as_she_is_told_to():
    """``p_words_only``: the share of her requests made with an open hand (words alone);
    0 and 1 are all gestures and all words, and it needs her to speak."""
    def hands(p: float) -> list[bool]:
        w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                               request_timeout=1, speak=True, p_words_only=p))
        obj = w.scene.objects[0]
        out = []
        for step in range(40):
            w.scene.place(obj, w.arms[0].to_world(np.array([0.3, 0.0, 0.0]))[:2])
            report = w.step([None], [], step)
            out += [e.get("in_words", False) for e in report.events if e["event"] == "request"]
        w.close()
        return out
    for p, lo, hi in ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.5, 0.2, 0.8)):
        got = hands(p)
        assert len(got) >= 10
        assert lo <= np.mean(got) <= hi
    with pytest.raises(ValueError, match="p_words_only 0.5 needs speak"):
        HumanConfig(p_words_only=0.5)
    with pytest.raises(ValueError, match="p_words_only"):
        HumanConfig(speak=True, p_words_only=1.5)


def test_two_humans_never_present_the_same_object_at_once():
    env = socialpoint.parallel_env(robots=1, humans=2, noise="ideal", max_cycles=1000)
    shared = 0
    for seed in range(4):
        env.reset(seed=seed)
        for _ in range(33):
            _, _, _, _, infos = env.step({"arm_0": env.stay})
            presented = [e["object"] for e in infos["arm_0"]["events"] if e["event"] == "present"]
            shared += len(presented) - len(set(presented))
    env.close()
    assert shared == 0


def test_a_point_is_fetched_by_one_human_only():
    env = socialpoint.parallel_env(robots=1, humans=2, noise="ideal", p_in_reach=0.0,
                                   human=HumanConfig(present=False))
    for seed in range(3):
        _, infos = env.reset(seed=seed)
        arm, cam, w = env.world.arms[0], env.world.cameras[0], env.world
        far = next(o for o in w.scene.objects if not infos["arm_0"]["in_reach"][o.name])
        pos = w.scene.position(far)
        lifted = min((f for f in arm.fields if f.lifted),
                     key=lambda f: cam.ray_angle_deg(arm.fingertip_world_fk(f.index), pos))
        _, _, _, _, infos = env.step({"arm_0": lifted.index})
        fetches = [e for e in infos["arm_0"]["events"] if e["event"] == "fetch"]
        assert [e["object"] for e in fetches] == [far.name]
    env.close()


def test_a_human_does_not_present_what_another_keeps_in_her_lap():
    """One human asks and takes, the other presents every other step: what the first took
    stays with her (she alone presents it again)."""
    asks = HumanConfig(present=False, request=True, p_request=0.7, fetch=False)
    shows = HumanConfig(present=True, present_every=2, fetch=False)
    env = socialpoint.parallel_env(robots=1, humans=2, seating=(0, 3, 5), noise="ideal",
                                   p_in_reach=1.0, max_cycles=1000)
    arm = env.world.arms[0]
    tips = np.array([arm.fingertip_world_fk(f.index)[:2] for f in arm.fields])
    tips[[f.lifted for f in arm.fields]] = 9.0
    took = wrong = 0
    for seed in range(12):
        _, infos = env.reset(seed=seed, options={"human": (asks, shows)})
        rng = np.random.default_rng(seed)
        lap: dict[str, int] = {}
        for _ in range(40):
            near = [np.asarray(p[:2]) for k, p in infos["arm_0"]["object_positions"].items()
                    if infos["arm_0"]["in_reach"][k]]
            target = near[int(rng.integers(len(near)))] + rng.normal(0, 0.04, 2) if near else None
            action = (int(np.argmin(np.hypot(*(tips - target).T))) if target is not None
                      else int(rng.integers(env.n_motor_fields)))
            _, _, _, _, infos = env.step({"arm_0": action})
            for e in infos["arm_0"]["events"]:
                if e["event"] == "took":
                    lap[e["object"]] = e["human"]
                    took += 1
                elif e["event"] == "present" and e["object"] in lap:
                    wrong += lap.pop(e["object"]) != e["human"]
    env.close()
    assert took > 0 and wrong == 0


def test_humans_presenting_in_one_step_never_put_objects_on_one_another():
    """Three humans at a two-robot table, presenting every six steps: a spot another human
    is about to put an object down on is not free (before, two of them could pick one spot
    in the same step — seed 8 put block_1 on top of block_0 at step 96 — and 20 pairs of
    objects came within 5 cm in 40 such episodes)."""
    env = socialpoint.parallel_env(robots=2, humans=3, human=HumanConfig(present_every=6),
                                   max_cycles=200, camera_width=156, camera_height=116)
    env.reset(seed=8)
    rng = np.random.default_rng(8)
    size = env.cfg.objects.size
    presented = 0
    for _ in range(100):
        _, _, _, _, infos = env.step({a: int(rng.integers(env.n_motor_fields + 1))
                                      for a in env.agents})
        presented += sum(e["event"] == "present" for e in infos["arm_0"]["events"])
        on_table = [p for p in infos["arm_0"]["object_positions"].values() if p[2] > 0]
        for p in on_table:
            assert p[2] < 1.5 * size, f"an object rests on another at {p}"
    env.close()
    assert presented >= 10


def test_an_object_in_reach_is_never_judged_pointed_at_even_near_the_ray():
    """The judge skips objects in the robot's reach: a block in reach 6.8° from the ray of
    a lifted pose (within the 8° tolerance) is not pointed at; moved to where the ray lands
    it is."""
    w = _world(HumanConfig(present=False, fetch=False))
    arm, block = w.arms[0], w.scene.objects[0]
    tol = w.cfg.human.pointing_tolerance_deg
    pose = next(f for f in arm.fields if f.lifted and f.index == 271)
    land = _where_the_ray_lands(w, pose.index)
    base = arm.to_world(np.zeros(3))[:2]
    near = base + 0.75 * (land - base)
    w.scene.place(block, near)
    w.step([pose.index], [], 0)
    assert arm.in_reach(near, margin=w.reach_margin)
    assert w.cameras[0].ray_angle_deg(arm.fingertip_world(), w.scene.position(block)) <= tol
    assert judge_pointing(w, 0, tolerance_deg=tol) is None
    w.scene.place(block, land)
    w.step([pose.index], [], 0)
    assert judge_pointing(w, 0, tolerance_deg=tol) is block
    w.close()


def test_a_bent_elbow_is_no_point(monkeypatch):
    """Pointing is a lifted finger with the elbow straight: the same fingertip, with the
    elbow read 5° bent, points at nothing."""
    w = _world(HumanConfig(present=False, fetch=False))
    arm, block = w.arms[0], w.scene.objects[0]
    field = _pointing_field(w, 10.0, 20.0)
    w.scene.place(block, _where_the_ray_lands(w, field))
    w.step([field], [], 0)
    tol = w.cfg.human.pointing_tolerance_deg
    assert judge_pointing(w, 0, tolerance_deg=tol) is block
    straight = arm.joint_angles()
    monkeypatch.setattr(arm, "joint_angles",
                        lambda: straight + np.array([0.0, math.radians(5.0), 0.0]))
    assert judge_pointing(w, 0, tolerance_deg=tol) is None
    w.close()


def _lowest_pass_over(w: World, carried, other) -> list[float]:
    """A frame hook recording, whenever ``carried`` is carried over ``other`` (their centres
    within an object's width in the table plane), how far the carried object's bottom is
    above ``other``'s top (m; negative: they overlap)."""
    gaps: list[float] = []
    size = w.cfg.objects.size

    def hook(world: World) -> None:
        if not world.is_carried(carried):
            return
        pc, po = world.scene.position(carried), world.scene.position(other)
        if float(np.hypot(*(pc[:2] - po[:2]))) < size:
            gaps.append(float(pc[2] - size / 2 - (po[2] + size / 2)))

    w.frame_hook = hook
    w.hook_every = 1
    return gaps


def _settle(w: World, step: int = 0) -> None:
    for t in range(step, step + 6):
        w.step([None], [], t)
        if not any(h.busy for h in w.humans):
            break


@pytest.mark.parametrize("asleep", [True, False])
def test_an_object_carried_across_the_table_passes_over_the_others(asleep):
    """A human carries an object above the others, not through them: before, its centre
    travelled 3 cm above theirs, so an object asleep on its way was passed through (they
    overlapped by about 2 cm) and an awake one was shoved, up to 26 cm."""
    w = World(cfg=WorldConfig(robots=1, humans=1, noise="ideal",
                              human=HumanConfig(present=False, fetch=False, placement_noise=0.0),
                              objects=ObjectsConfig(blocks=2, balls=0),
                              physics=replace(WorldConfig().physics, sleep_at_rest=asleep)))
    w.reset(np.random.SeedSequence(11))
    arm = w.arms[0]
    carried, other = w.scene.objects
    a, c = arm.to_world(np.array([0.40, -0.12, 0.0]))[:2], arm.to_world(np.array([0.40, 0.16, 0.0]))[:2]
    w.scene.place(carried, a)
    w.scene.place(other, (a + c) / 2)
    _settle(w)                                    # (asleep: they fall asleep where they lie)
    lay = w.scene.position(other).copy()
    gaps = _lowest_pass_over(w, carried, other)
    w.humans[0]._pick_and_place(w, carried, c)
    _settle(w, 6)
    assert gaps, "the carried object never passed over the other"
    assert min(gaps) > 0.005, f"the carried object passed {-min(gaps):.3f} m into the other"
    assert np.linalg.norm(w.scene.position(other) - lay) < 0.002
    assert np.linalg.norm(w.scene.position(carried)[:2] - c) < 0.01
    w.close()


def test_a_taken_object_goes_to_her_lap_over_the_others():
    """What she takes goes to her lap above the objects between it and her."""
    w = _world(HumanConfig(present=False, fetch=False, request=True, p_request=1.0,
                           request_timeout=3), blocks=2)
    arm = w.arms[0]
    w.scene.place(w.scene.objects[0], arm.to_world(np.array([0.3, 0.1, 0.0]))[:2])
    w.scene.place(w.scene.objects[1], arm.to_world(np.array([0.6, 0.6, 0.0]))[:2])
    report = w.step([None], [], 0)
    req = next(e for e in report.events if e["event"] == "request")
    obj = next(o for o in w.scene.objects if o.name == req["object"])
    other = next(o for o in w.scene.objects if o is not obj)
    human = w.humans[0]
    pos = w.scene.position(obj)
    towards = (human.rest[:2] - pos[:2]) / np.linalg.norm(human.rest[:2] - pos[:2])
    w.scene.place(obj, pos[:2] + 0.08 * towards)
    w.scene.place(other, pos[:2] + 0.20 * towards)         # on the way to her lap
    lay = w.scene.position(other).copy()
    gaps = _lowest_pass_over(w, obj, other)
    report = w.step([None], [], 1)
    assert any(e["event"] == "took" for e in report.events)
    _settle(w, 2)
    assert gaps and min(gaps) > 0.005, gaps
    assert np.linalg.norm(w.scene.position(other) - lay) < 0.002
    w.close()


def test_an_object_asleep_on_one_she_lifts_away_falls_to_the_table():
    """Objects asleep on the one she picks up are woken (pybullet does not wake a sleeping
    body whose support is teleported away: it hung in the air where it lay)."""
    w = World(cfg=WorldConfig(robots=1, humans=1, noise="ideal",
                              human=HumanConfig(present=False, fetch=False, placement_noise=0.0),
                              objects=ObjectsConfig(blocks=2, balls=0)))
    w.reset(np.random.SeedSequence(11))
    arm = w.arms[0]
    below, top = w.scene.objects
    a = arm.to_world(np.array([0.40, -0.12, 0.0]))[:2]
    size = w.cfg.objects.size
    w.scene.place(below, a)
    w.sim.move_body(top.body, (float(a[0]), float(a[1]), 1.5 * size + 0.001))
    _settle(w)
    for t in range(1, 40):                          # 2 s still: both fall asleep
        w.step([None], [], t)
    assert w.scene.position(top)[2] > size          # it lies on the other
    w.humans[0]._pick_and_place(w, below, arm.to_world(np.array([0.40, 0.16, 0.0]))[:2])
    _settle(w, 40)
    assert w.scene.position(top)[2] < 0.6 * size, w.scene.position(top)
    w.close()


def test_placement_noise_never_moves_a_presentation_across_the_reach():
    """The noise on where she puts an object down is drawn again while the spot no longer
    fits what it was chosen for: a presentation beyond the reach never lands in it, one in
    reach never beyond it (before, the noise was added after the spot was chosen: with
    5 cm of noise 4 of 60 presentations crossed)."""
    w = _world(HumanConfig(present=True, present_every=1, p_present_in_reach=0.5, fetch=False,
                           placement_noise=0.05), blocks=4)
    arm = w.arms[0]
    crossed = presented = 0
    for step in range(60):
        report = w.step([None], [], step)          # (a step ends once she has put it down)
        for e in report.events:
            if e["event"] == "present":
                obj = next(o for o in w.scene.objects if o.name == e["object"])
                p = w.scene.position(obj)[:2]
                presented += 1
                crossed += arm.in_reach(p, margin=w.reach_margin) != e["in_reach"]
    w.close()
    assert presented >= 20 and crossed == 0, (crossed, presented)


def test_a_carried_object_passes_a_robots_finger_without_a_touch():
    """What a human carries collides with nothing, as her hand does (she carries it round
    the robots' fingers): a fetched object carried past a pointing finger used to bump it,
    and the robot felt a touch in the step of the fetch (11 of seed 3301's ~150 fetches in
    stage 4; 23 once she carried objects above the others)."""
    w = _world(HumanConfig(present=False, fetch=False), blocks=1)
    arm = w.arms[0]
    field = _pointing_field(w, 10.0, 20.0)
    w.step([field], [], 0)
    tip = arm.fingertip_world().copy()
    joints = arm.joint_angles().copy()
    block = w.scene.objects[0]
    w.set_carried(block, True)
    w.sim.move_body(block.body, tip)                  # right through the finger
    w.sim.step(24)
    bits, bodies = arm.touch()
    assert not bits.any() and not bodies
    assert np.abs(arm.joint_angles() - joints).max() < 1e-3
    w.set_carried(block, False)
    w.scene.place(block, arm.to_world(np.array([0.3, 0.0, 0.0]))[:2])
    w.sim.step(24)                                     # put down, it is solid again
    assert w.scene.position(block)[2] > 0.0
    w.close()
