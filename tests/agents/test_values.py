"""A place's value: what was seen there, pulled towards nearby places and those towards
every place reached in the same plane of the motor space (hierarchical shrinkage), so that
where a caregiver helps only sometimes one failure does not condemn a place, while repeated
ones still do."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig


def _agent(**changes) -> DevelopmentalAgent:
    return DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                              rng=np.random.default_rng(0), config=DevelopmentalConfig(**changes))


def _place(agent: DevelopmentalAgent, rewards: dict[tuple[int, int], list[float]],
           kind: str = "block") -> dict:
    """Reaches for an object of ``kind`` at image points (px) with these rewards; their
    visual fields."""
    fields = {}
    for (u, v), rs in rewards.items():
        f = agent.memory.visual_fields.observe(u, v)
        pre, act = agent.reach_context(kind, f)
        for r in rs:
            agent.memory.record(pre, act, frozenset(), reward=r)
        fields[(u, v)] = f
    agent._target_fields.setdefault(kind, set()).update(fields.values())
    return fields


HERE = (300, 300)
AROUND = {(340, 300): [0.9], (260, 300): [0.0], (300, 340): [0.9], (300, 260): [0.0]}


def test_one_failure_amid_helped_places_says_less_than_the_places_around():
    values = {}
    for evidence in (0.0, 0.5):
        agent = _agent(plane_weight=0.0, neighbour_evidence=evidence)
        f = _place(agent, {HERE: [0.0], **AROUND})[HERE]
        values[evidence] = agent.target_value("block", f)
    # nearby places: mean 0.45 over 4 activations; here one failure
    assert values[0.0] == pytest.approx(0.45 * 1 / 2)          # prior weighed as 1 activation
    assert values[0.5] == pytest.approx(0.45 * 3 / 4)          # ... as 1 + 0.5 x 4
    assert values[0.0] < DevelopmentalConfig().min_task_value <= values[0.5]


def test_repeated_failures_at_a_place_still_condemn_it():
    agent = _agent(plane_weight=0.0, neighbour_evidence=0.5)
    f = _place(agent, {HERE: [0.0] * 10, **AROUND})[HERE]
    assert agent.target_value("block", f) == pytest.approx(0.45 * 3 / 13)
    assert agent.target_value("block", f) < DevelopmentalConfig().min_task_value


def test_a_place_never_tried_is_pulled_towards_the_places_of_its_plane():
    values = {}
    neighbours = {(340, 300): [0.0], (260, 300): [0.0]}            # two unlucky ones nearby
    elsewhere = {(600, 100): [0.9], (630, 100): [0.9], (660, 100): [0.9]}   # beyond the radius
    for weight, helped in ((0.0, 0.9), (2.0, 0.9), (2.0, 0.0)):
        agent = _agent(plane_weight=weight, neighbour_evidence=0.5)
        fields = _place(agent, {**neighbours, **{uv: [helped] for uv in elsewhere}})
        here = agent.memory.visual_fields.observe(*HERE)
        assert here not in fields.values()
        values[weight, helped] = agent.target_value("block", here)
    assert values[0.0, 0.9] == 0.0                                 # the neighbours alone
    plane = 3 * 0.9 / 5                                            # every place, by activations
    assert values[2.0, 0.9] == pytest.approx((2 * 0.0 + 2 * plane) / (2 + 2))
    assert values[2.0, 0.0] == 0.0                  # where nothing was ever helped, nothing lifts it


def test_a_kind_reached_for_rarely_in_a_plane_borrows_from_the_other_kinds_there():
    """Two unlucky reaches for a block beside a place never tried; elsewhere in the plane
    reaches for a ball were helped. The block's own plane mean is 0; pulled towards every
    kind's with ``kind_weight`` pseudo-activations, it is not."""
    neighbours = {(340, 300): [0.0], (260, 300): [0.0]}
    balls = {(600, 100): [0.9], (630, 100): [0.9], (660, 100): [0.9]}
    values = {}
    for kind_weight in (0.0, 4.0):
        agent = _agent(plane_weight=2.0, neighbour_evidence=0.5, kind_weight=kind_weight)
        _place(agent, neighbours)
        _place(agent, balls, kind="ball")
        values[kind_weight] = agent.target_value("block", agent.memory.visual_fields.observe(*HERE))
    assert values[0.0] == 0.0
    every = 3 * 0.9 / 5                                   # both kinds' places, by activations
    block_plane = (0.0 + 4.0 * every) / (2 + 4.0)
    assert values[4.0] == pytest.approx((2 * 0.0 + 2.0 * block_plane) / (2 + 2.0))


def test_where_no_kind_was_ever_helped_pooling_the_kinds_lifts_nothing():
    agent = _agent(plane_weight=2.0, neighbour_evidence=0.5, kind_weight=8.0)
    _place(agent, {(340, 300): [0.0], (260, 300): [0.0]})
    _place(agent, {(600, 100): [0.0], (630, 100): [0.0, 0.0]}, kind="ball")
    assert agent.target_value("block", agent.memory.visual_fields.observe(*HERE)) == 0.0


def test_the_weights_are_checked():
    for name in ("plane_weight", "neighbour_evidence", "kind_weight"):
        with pytest.raises(ValueError, match=name):
            DevelopmentalConfig(**{name: -1.0})
    free = DevelopmentalConfig.noise_free()
    assert free.plane_weight == 0.0 and free.neighbour_evidence == 0.0


def test_a_place_joining_forgets_only_the_neighbour_lists_it_could_enter(monkeypatch):
    """When a field joins a kind's places, the neighbour lists kept for the kind's other
    fields are those a fresh computation gives: the ones it could enter are forgotten, and
    the ones kept (beyond its radius) are still exact."""
    from socialpoint.agents.developmental import DevelopmentalAgent
    from socialpoint.develop import DevelopConfig, train

    forget = DevelopmentalAgent._forget_neighbours_near
    kept_and_checked = []

    def checking(self, kind, g):
        forget(self, kind, g)
        kept = dict(self._near)
        self._near.clear()
        for (k, f), near in kept.items():
            assert self._neighbours(k, f) == near, (k, f, g)
        kept_and_checked.append(sum(1 for k in kept if k[0] == kind))

    monkeypatch.setattr(DevelopmentalAgent, "_forget_neighbours_near", checking)
    train(DevelopConfig(seed=101, steps=1400))
    assert len(kept_and_checked) > 20 and sum(kept_and_checked) > 100


def test_task_mode_keeps_still_when_nothing_is_worth_min_task_value(monkeypatch):
    """Task mode acts only on a chain worth at least ``min_task_value``: a best candidate
    worth 0.2 keeps the arm still under the default 0.25, and is taken under 0.1."""
    from socialpoint.agents.actions import TargetAction
    from socialpoint.agents.choice import Choice
    from socialpoint.agents.conditions import effector, obj
    from socialpoint.agents.perception import Percept

    chosen = {}
    for threshold in (0.25, 0.1):
        agent = _agent(min_task_value=threshold)
        agent.staging.lifted = [("vision", 1), ("objects", 2)]
        target = Choice("target", 3, frozenset({obj("block", 5)}), TargetAction({effector(5)}),
                        value=0.2)
        monkeypatch.setattr(agent, "_targets", lambda *a, t=target, **k: [t])
        percept = Percept(frozenset({obj("block", 5)}), None, (("block", 5),), False)
        chosen[threshold] = agent._choose(percept, mode="task", learn=False, current=None)
    assert chosen[0.25].kind == "stay" and chosen[0.1] is not None and chosen[0.1].kind == "target"
    assert DevelopmentalConfig().min_task_value == 0.25
