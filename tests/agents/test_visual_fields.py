"""Visual fields: discovery order, containment, spatial index vs brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from socialpoint.agents import VisualFields


def test_ids_in_discovery_order_and_containment():
    vf = VisualFields()
    assert vf.radius == 10.0 and len(vf) == 0
    assert vf.field_of(5, 5) is None and vf.nearest(5, 5) is None
    assert vf.observe(100, 100) == 0
    assert vf.observe(300, 40) == 1
    assert vf.observe(107, 93) == 0  # inside field 0 (distance < 10)
    assert vf.observe(110, 100) == 0  # on the boundary counts as inside
    assert vf.observe(111, 100) == 2  # just outside: a new field centred there
    assert len(vf) == 3
    assert vf.centre(2) == (111.0, 100.0)
    assert vf.field_of(300, 49.9) == 1
    assert vf.field_of(300, 50.1) is None


def test_pixel_in_two_fields_goes_to_nearest_centre():
    vf = VisualFields()
    vf.observe(0, 0)
    vf.observe(15, 0)
    assert vf.field_of(8, 0) == 1  # 7 from field 1, 8 from field 0
    assert vf.field_of(7, 0) == 0
    assert vf.nearest(1000, 3) == 1


def test_radius_is_configurable_and_validated():
    vf = VisualFields(radius=3)
    vf.observe(0, 0)
    assert vf.field_of(2.9, 0) == 0 and vf.field_of(3.1, 0) is None
    with pytest.raises(ValueError, match="-1"):
        VisualFields(radius=-1)
    with pytest.raises(ValueError):
        vf.observe(float("nan"), 0)
    with pytest.raises(TypeError):
        vf.observe("1", 0)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="5"):
        vf.centre(5)


def _brute_field_of(centres, r, u, v):
    best, best_d = None, r * r
    for i, (x, y) in enumerate(centres):
        d = (x - u) ** 2 + (y - v) ** 2
        if d <= best_d and (best is None or d < best_d):
            best, best_d = i, d
    return best


def _brute_nearest(centres, u, v):
    return min(range(len(centres)), key=lambda i: (math.dist(centres[i], (u, v)), i))


def test_spatial_index_agrees_with_brute_force_on_thousands_of_fields():
    rng = np.random.default_rng(7)
    vf = VisualFields(radius=10)
    pts = rng.uniform(0, [780, 580], size=(6000, 2))
    for u, v in pts:
        vf.observe(u, v)
    assert len(vf) > 1500  # thousands of observations, many distinct fields
    centres = vf.centres()
    # fields are created only outside all others: centres are > r apart
    queries = np.vstack([rng.uniform(-30, [810, 610], size=(400, 2)), pts[:100] + 0.5])
    for u, v in queries:
        assert vf.field_of(u, v) == _brute_field_of(centres, 10, u, v)
        assert vf.nearest(u, v) == _brute_nearest(centres, u, v)
    far = (5000.0, -4000.0)
    assert vf.nearest(*far) == _brute_nearest(centres, *far)


def test_serialisation_round_trip_keeps_ids():
    vf = VisualFields(radius=12.5)
    for p in [(1, 2), (50, 60), (51, 61), (300.25, 1.5)]:
        vf.observe(*p)
    back = VisualFields.from_dict(vf.to_dict())
    assert back == vf and back.radius == 12.5
    assert back.field_of(300, 1) == vf.field_of(300, 1) == 2
    with pytest.raises(ValueError, match="field 1"):
        VisualFields.from_dict({"radius": 10, "centres": [[0, 0], [1]]})
