"""Humans who come and go and look at the table or away: seeded, seen, and acting only when
they attend (issue 15)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import socialpoint
from socialpoint.contract import KINDS
from socialpoint.world.config import HumanConfig, ObjectsConfig, WorldConfig
from socialpoint.world.world import World

STATES = {"attending": (1.0, 1.0), "turned away": (1.0, 0.0), "away": (0.0, 0.0)}
#: What a robot's camera shows of the caregiver in each state.
SEEN = {"attending": {"hand", "body", "face"}, "turned away": {"hand", "body"}, "away": set()}
QUIET = HumanConfig(present=False, fetch=False)


def _kinds_seen(obs: dict) -> set[str]:
    return {KINDS[int(k) - 1] for m, k in zip(obs["det_mask"], obs["det_kind"], strict=True) if m}


@pytest.mark.parametrize("vision", ["project", "render"])
@pytest.mark.parametrize("state", list(STATES))
def test_each_state_is_seen_the_same_by_both_backends(vision, state):
    p_present, p_attending = STATES[state]
    env = socialpoint.parallel_env(robots=1, humans=1, vision=vision, presence_cues=True,
                                   noise="ideal", blocks=0, balls=0, camera_width=390,
                                   camera_height=290,
                                   human=replace(QUIET, p_present=p_present,
                                                 p_attending=p_attending))
    obs, infos = env.reset(seed=4)
    people = _kinds_seen(obs["arm_0"]) & {"hand", "body", "face"}
    assert people == SEEN[state]
    assert infos["arm_0"]["humans_present"] == [p_present == 1.0]
    assert infos["arm_0"]["humans_attending"] == [p_attending == 1.0]
    env.close()


def _people_seen(vision: str, seat: int, p_attending: float,
                 camera: tuple[int, int] = (390, 290)) -> set[str]:
    env = socialpoint.parallel_env(robots=1, humans=1, vision=vision, presence_cues=True,
                                   noise="ideal", blocks=0, balls=0, camera_width=camera[0],
                                   camera_height=camera[1], seating=(0, seat),
                                   human=replace(QUIET, p_present=1.0, p_attending=p_attending))
    obs, _ = env.reset(seed=4)
    env.close()
    return _kinds_seen(obs["arm_0"]) & {"body", "face"}


@pytest.mark.parametrize("seat", range(1, 8))
def test_both_backends_see_the_same_of_a_human_at_every_seat(seat):
    """A body or face cut by the frame (a human beside the robot) is seen by neither; the
    humans across the table are seen whole by both."""
    for p_attending in (1.0, 0.0):
        project = _people_seen("project", seat, p_attending)
        assert _people_seen("render", seat, p_attending) == project
        if seat in (3, 4, 5):
            assert project == ({"body", "face"} if p_attending else {"body"})


def test_a_table_without_presence_cues_shows_no_bodies_or_faces():
    env = socialpoint.parallel_env(robots=1, humans=1, vision="render", noise="ideal",
                                   camera_width=390, camera_height=290, human=QUIET)
    obs, _ = env.reset(seed=4)
    assert _kinds_seen(obs["arm_0"]) & {"body", "face"} == set()
    env.close()


def _schedule(seed: int, human: HumanConfig, steps: int = 60) -> list[tuple[bool, bool]]:
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal",
                              presence_cues=True, objects=ObjectsConfig(blocks=0, balls=0)))
    w.reset(np.random.SeedSequence(seed))
    out = []
    for step in range(steps):
        h = w.humans[0]
        out.append((h.present, h.attending))
        w.step([None], [], step)
    w.close()
    return out


def test_the_schedule_is_seeded_and_follows_the_profile():
    human = replace(QUIET, p_present=0.6, p_attending=0.5, presence_every=2)
    a, b = _schedule(3, human), _schedule(3, human)
    assert a == b                                             # same seed, same schedule
    assert a != _schedule(4, human)
    assert all(att <= pres for pres, att in a)               # attending only when there
    # the state changes only on draws, every presence_every steps
    assert all(a[i] == a[i + 1] for i in range(0, len(a) - 1, 2))
    draws = [a[i] for i in range(0, len(a), 2)]
    there = np.mean([p for p, _ in draws])
    assert 0.3 < there < 0.9                                 # 30 draws at p = 0.6
    assert 0 < sum(att for _, att in draws) < sum(p for p, _ in draws)


def test_no_draw_while_she_is_busy_with_a_request():
    """While a request of hers waits for an answer she stays as she is (she would not walk
    away mid-request); once idle, the next draw step draws."""
    human = replace(QUIET, p_present=0.6, p_attending=0.5, presence_every=2)
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal",
                              presence_cues=True, objects=ObjectsConfig(blocks=0, balls=0)))
    w.reset(np.random.SeedSequence(3))
    h = w.humans[0]
    before = h.presence_rng.bit_generator.state
    h.state.request = "waiting"                     # any pending request
    h.end_step(w, 1)                                # a draw step (presence_every = 2)
    assert h.presence_rng.bit_generator.state == before
    h.state.request = None
    h.end_step(w, 2)                                # not a draw step
    assert h.presence_rng.bit_generator.state == before
    h.end_step(w, 3)                                # idle, a draw step: she draws
    assert h.presence_rng.bit_generator.state != before
    w.close()


def test_an_always_present_caregiver_draws_nothing():
    """The default profile uses no presence generator: tables before presence keep their
    bytes (the same scenario, the same hand)."""
    human = HumanConfig()
    assert not human.comes_and_goes
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal"))
    w.reset(np.random.SeedSequence(0))
    assert w.humans[0].presence_rng is None and w.humans[0].attends
    w.close()


def _pointing_world(human: HumanConfig) -> tuple[World, int]:
    w = World(cfg=WorldConfig(robots=1, humans=1, human=human, noise="ideal", presence_cues=True,
                              objects=ObjectsConfig(blocks=1, balls=0)))
    w.reset(np.random.SeedSequence(11))
    arm = w.arms[0]
    field = next(f.index for f in arm.fields if f.lifted and math.isclose(math.degrees(f.joint1), 10.0)
                 and math.isclose(math.degrees(f.joint3), 20.0))
    cam = w.cameras[0]
    tip = arm.fingertip_world_fk(field)
    z = w.cfg.objects.size / 2
    t = (cam.eye[2] - z) / (cam.eye[2] - tip[2])
    w.scene.place(w.scene.objects[0], (cam.eye + t * (tip - cam.eye))[:2])
    return w, field


@pytest.mark.parametrize("state", list(STATES))
def test_only_an_attending_caregiver_fetches(state):
    p_present, p_attending = STATES[state]
    w, field = _pointing_world(HumanConfig(present=False, fetch=True, p_help=1.0, help_delay=0.1,
                                           p_present=p_present, p_attending=p_attending))
    block = w.scene.objects[0]
    assert not w.arms[0].in_reach(w.scene.position(block)[:2], margin=w.reach_margin)
    events = [e["event"] for e in w.step([field], [], 0).events]
    fetched = w.arms[0].in_reach(w.scene.position(block)[:2])
    assert fetched == (state == "attending")
    assert ("fetch" in events) == (state == "attending")
    w.close()


@pytest.mark.parametrize("state", ["turned away", "away"])
def test_a_caregiver_who_does_not_attend_neither_presents_nor_answers_words(state):
    p_present, p_attending = STATES[state]
    w = World(cfg=WorldConfig(robots=1, humans=1, noise="ideal", presence_cues=True,
                              human=HumanConfig(present=True, present_every=1, fetch=True,
                                                speak=True, request=True, p_request=1.0,
                                                p_present=p_present, p_attending=p_attending),
                              objects=ObjectsConfig(blocks=1, balls=1)))
    w.reset(np.random.SeedSequence(5))
    events = []
    for step in range(4):
        events += [e["event"] for e in w.step([None], [(0, ["give", "ball"])], step).events]
    assert not {"present", "fetch", "request", "said"} & set(events)
    w.close()


def test_presence_observations_are_deterministic():
    human = replace(QUIET, present=True, p_present=0.6, p_attending=0.7, presence_every=3)

    def run() -> list[bytes]:
        env = socialpoint.parallel_env(robots=1, humans=1, presence_cues=True, human=human)
        obs, _ = env.reset(seed=9)
        out = [obs["arm_0"]["det_kind"].tobytes() + obs["arm_0"]["det_uv"].tobytes()]
        for _ in range(12):
            obs, *_ = env.step({"arm_0": np.array([env.stay, 0, 0])})
            out.append(obs["arm_0"]["det_kind"].tobytes() + obs["arm_0"]["det_uv"].tobytes())
        env.close()
        return out

    assert run() == run()


def test_bad_presence_profiles_are_refused_by_name():
    with pytest.raises(ValueError, match="p_present"):
        HumanConfig(p_present=1.5)
    with pytest.raises(ValueError, match="p_attending"):
        HumanConfig(p_attending=-0.1)
    with pytest.raises(ValueError, match="presence_every"):
        HumanConfig(presence_every=0)
    with pytest.raises(TypeError, match="presence_cues"):
        WorldConfig(presence_cues="yes")


@pytest.mark.parametrize("camera", [(580, 580), (640, 360), (1024, 300), (300, 400)])
def test_both_backends_see_the_same_of_her_through_any_camera(camera):
    """Through cameras of other shapes, a body cut by the frame while its centre is in view
    is seen by neither backend (project went by the centre alone), nor is the face of a
    human turned away (it was on the back of her head, seen past it from the side)."""
    seen = []
    for seat in range(1, 8):
        for p_attending in (1.0, 0.0):
            project = _people_seen("project", seat, p_attending, camera)
            assert _people_seen("render", seat, p_attending, camera) == project, (seat,
                                                                                  p_attending)
            assert p_attending or "face" not in project
            seen.append(project)
    assert any(seen)
