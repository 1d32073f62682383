"""Behavioural probes (``socialpoint.develop.probes``): every robot of one seed is asked the
same requests at the same table whatever table it was trained at; answers are what it did
(ground truth); agreement is the share of probes with the same answer."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from socialpoint.agents.policy import PolicyContext, make_policy
from socialpoint.develop import DevelopConfig
from socialpoint.develop.probes import NO_ANSWER, probe_config, request_answers
from socialpoint.population.lineages import agreement, lineages

CFG = DevelopConfig(seed=12, steps=10, eval_trials=12, world="ideal")
CTX = PolicyContext(n_motor_fields=342, image_width=780, image_height=580, utterance_slots=2)


def _babbler(seed):
    return make_policy("random-babbler", context=CTX, rng=np.random.default_rng(seed), params={})


def test_answers_are_what_the_robot_did_and_differ_between_robots():
    a = request_answers(_babbler(1), CFG)
    assert [i for i, _, _ in a] == list(range(12))
    assert all(ans == NO_ANSWER or ans.split(":")[0] in ("gave", "moved", "touched") for _, _, ans in a)
    assert request_answers(_babbler(1), CFG) == a                 # same robot, same answers
    b = request_answers(_babbler(2), CFG)
    assert [asked for _, asked, _ in b] == [asked for _, asked, _ in a]   # the same requests
    assert any(ans != NO_ANSWER for _, _, ans in a + b)
    assert agreement(a, a) == 1.0 and agreement(a, b) < 1.0


def test_a_student_beside_its_teacher_is_probed_at_the_teachers_table():
    taught = replace(CFG, robots=2, seating=(0, 1, 4), p_help=0.0, far_reachable_by=1,
                     present_through=1,
                     policies=(("developmental", {}), ("saved", {"agent_file": "t.json"})))
    probe = probe_config(taught)
    assert (probe.robots, probe.seating, probe.far_reachable_by) == (1, (0, 4), None)
    assert probe.present_through is None          # the teacher is not at the probe table
    assert request_answers(_babbler(5), taught) == request_answers(_babbler(5), CFG)
    other_seed = request_answers(_babbler(5), replace(CFG, seed=13))
    assert other_seed != request_answers(_babbler(5), CFG)


def test_agreement_matches_probes_by_index_and_request():
    a = [(0, "ball_0", "gave:ball_0"), (1, "block_0", NO_ANSWER), (2, "ball_0", "touched:block_0")]
    b = [(0, "ball_0", "gave:ball_0"), (1, "block_0", "touched:block_0"), (2, "block_0", NO_ANSWER)]
    assert agreement(a, b) == 0.5                         # probe 2 was another request
    assert agreement(a, []) is None


def test_lineages_are_the_chains_from_a_first_generation_to_each_leaf():
    rows = [("g0/seed-0", "g0", 0, 0, ""), ("a/seed-0", "a", 0, 1, "g0/seed-0"),
            ("b/seed-0", "b", 0, 2, "a/seed-0"), ("c/seed-0", "c", 0, 1, "g0/seed-0"),
            ("solo/seed-0", "solo", 0, 0, "")]
    got = [(g.name, g.jobs, g.generations) for g in lineages(rows)]
    assert got == [("g0 > a > b", ("g0/seed-0", "a/seed-0", "b/seed-0"), (0, 1, 2)),
                   ("g0 > c", ("g0/seed-0", "c/seed-0"), (0, 1)),
                   ("solo", ("solo/seed-0",), (0,))]


def test_presenting_through_the_student_or_a_missing_robot_is_refused():
    with pytest.raises(ValueError, match="another robot than the student.*got 0"):
        replace(CFG, robots=2, present_through=0)
    with pytest.raises(ValueError, match="present_through.*got 2"):
        replace(CFG, robots=2, present_through=2)
