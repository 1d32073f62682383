"""Observation -> conditions in the robot's own camera frame, under input constraints."""

from __future__ import annotations

import numpy as np
import pytest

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


def _one_detection(kind: int, owner: int, u: float = 100.0, v: float = 100.0) -> dict:
    d = 4
    mask = np.zeros(d, np.int8)
    mask[0] = 1
    kinds, owners = np.zeros(d, np.int64), np.zeros(d, np.int64)
    kinds[0], owners[0] = kind, owner
    uv = np.zeros((d, 2), np.float32)
    uv[0] = (u, v)
    return {"touch": np.zeros(4, np.int8), "det_mask": mask, "det_kind": kinds,
            "det_owner": owners, "det_uv": uv, "heard": np.zeros(2, np.int64)}


@pytest.mark.parametrize(("kind", "owner", "u", "match"), [
    (0, 4, 100.0, r"det_kind\[0\] = 0"),
    (-1, 4, 100.0, r"det_kind\[0\] = -1"),
    (99, 4, 100.0, r"det_kind\[0\] = 99"),
    (3, -3, 100.0, r"det_owner\[0\] = -3"),
    (3, 9, 100.0, r"det_owner\[0\] = 9"),
    (3, 4, -500.0, r"det_uv\[0\] = \[-500.0"),
    (3, 4, float("nan"), r"det_uv\[0\]"),
])
def test_a_detection_the_env_never_writes_is_refused(kind, owner, u, match):
    """Codes are 1-based (0 is "none"): a negative or out-of-range one would index
    another kind or owner (Python's negative indexing), and a centroid off the image would
    make a visual field."""
    p = Perception(fields=VisualFields(10.0))
    with pytest.raises(ValueError, match=match):
        p.perceive(_one_detection(kind, owner, u), constrained=frozenset())
    good = p.perceive(_one_detection(3, 4), constrained=frozenset())   # a block: fine
    assert good.objects == (("block", 0),)
