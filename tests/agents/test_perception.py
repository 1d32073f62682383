"""Observation -> conditions in the robot's own camera frame, under input constraints."""

from __future__ import annotations

import numpy as np

from socialpoint.agents.conditions import effector, hand, heard, obj, touching
from socialpoint.agents.perception import CONSTRAINTS, Perception, field_radius_for
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.contract import KINDS, OWNERS
from socialpoint.vocabulary import DEFAULT_VOCABULARY


def observation(dets, *, touch=(0, 0, 0, 0), words=(), slots=8):
    mask = np.zeros(slots, np.int8)
    kind = np.zeros(slots, np.int64)
    owner = np.zeros(slots, np.int64)
    uv = np.zeros((slots, 2), np.float32)
    for i, (k, o, u, v) in enumerate(dets):
        mask[i], kind[i], owner[i], uv[i] = 1, KINDS.index(k) + 1, OWNERS.index(o) + 1, (u, v)
    heard_ids = np.zeros(4, np.int64)
    for i, w in enumerate(words):
        heard_ids[i] = DEFAULT_VOCABULARY.token_id(w)
    return {"touch": np.array(touch, np.int8), "joints": np.zeros(3, np.float32),
            "det_mask": mask, "det_kind": kind, "det_owner": owner, "det_uv": uv,
            "heard": heard_ids, "heard_from": np.zeros(4, np.int64)}


OBS = observation([("effector", "self", 100, 100), ("block", "object", 300, 80),
                   ("hand", "human", 500, 40), ("ball", "object", 104, 102)],
                  touch=(1, 0, 0, 0), words=("ball",))


def test_everything_is_hidden_at_birth():
    p = Perception(fields=VisualFields(10)).perceive(OBS, constrained=frozenset(CONSTRAINTS))
    assert p.conditions == {touching()} and p.effector_field is None and not p.objects


def test_vision_then_objects_then_others_then_words():
    fields = VisualFields(10)
    per = Perception(fields=fields)
    p = per.perceive(OBS, constrained=frozenset({"objects", "others", "words"}))
    assert p.conditions == {touching(), effector(0)} and len(fields) == 1
    p = per.perceive(OBS, constrained=frozenset({"others", "words"}))
    # the ball is 4.5 px from the effector: inside its field, so no new field for it
    assert p.conditions == {touching(), effector(0), obj("block", 1), obj("ball", 0)}
    p = per.perceive(OBS, constrained=frozenset({"words"}))
    assert hand(2) in p.conditions and heard("ball") not in p.conditions
    p = per.perceive(OBS, constrained=frozenset())
    assert heard("ball") in p.conditions
    assert p.objects == (("ball", 0), ("block", 1))


def test_frozen_perception_creates_no_field_and_maps_to_the_nearest():
    fields = VisualFields(10)
    per = Perception(fields=fields)
    per.perceive(OBS, constrained=frozenset())
    n = len(fields)
    far = observation([("block", "object", 340, 80)])       # 40 px from the block's field
    p = per.perceive(far, constrained=frozenset(), learn=False)
    assert len(fields) == n and p.objects == (("block", 1),)
    p = per.perceive(far, constrained=frozenset(), learn=True)
    assert len(fields) == n + 1 and p.objects == (("block", n),)


def test_field_radius_scales_with_the_image():
    assert field_radius_for(780) == 10.0 and field_radius_for(390) == 5.0


PEOPLE = observation([("effector", "self", 100, 100), ("block", "object", 300, 80),
                      ("hand", "human", 500, 40), ("body", "human", 390, 70),
                      ("face", "human", 390, 20)])


def test_who_is_there_is_perceived_only_once_presence_lifts():
    from socialpoint.agents.conditions import attending, present

    fields = VisualFields(10)
    per = Perception(fields=fields)
    hidden = per.perceive(PEOPLE, constrained=frozenset({"presence"}))
    assert not {present(), attending()} & hidden.conditions
    n = len(fields)
    seen = per.perceive(PEOPLE, constrained=frozenset())
    assert {present(), attending()} <= seen.conditions
    assert len(fields) == n                   # no field for a body or a face: who, not where
    # a body and a face are not hands, whatever constraint is in force
    hands = {c for c in seen.conditions if c.kind == "hand"}
    assert len(hands) == 1
    turned_away = observation([("body", "human", 390, 70)])
    assert per.perceive(turned_away, constrained=frozenset()).conditions == {present()}
    assert per.perceive(observation([]), constrained=frozenset()).conditions == frozenset()
