"""The noisy default and the noise-free world: noise off (the ideal profile) with the
noise-free controller reproduces stages 1-2 of the development made before noise existed,
to the byte; with noise the robot learns from repeated samples and its stages lift when
learning saturates, at steps that depend on what it saw."""

from __future__ import annotations

import hashlib
import json

import pytest

from socialpoint.agents.developmental import DevelopmentalConfig
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.develop import DevelopConfig, develop_one, train

#: sha256 of the canonical JSON of {metrics, lifts, memory, timeline} of
#: ``develop_one(DevelopConfig(seed=7, steps=766, eval_trials=10))`` (which then drew 10
#: reaching trials, as ``reach_trials=10`` does now) made on the code before
#: noise, repeated sampling and probability-change saturation existed (commit 5503bc3,
#: pybullet 3.2.7, numpy 2.4). A new pybullet or numpy may change the floats; re-record it
#: on that commit then, never on this code. Stages 1 and 2 and the step of the lift to
#: stage 3: since 2026-12-24 a human carries an object above the others, not through them,
#: which changes every carry of stage 3 on (1,200 steps, 4d5dc6f9..., until then).
BEFORE_NOISE = "9d7d5498e423824805157de75e2d1a1f890803a4130c6ae27c633d81e2b49180"
OLD_METRICS = ("reach_accuracy", "reach_trials", "touch_success_in_reach", "pointing_rate_far",
               "eval_trials")


def test_noise_off_reproduces_the_figures_from_before_noise_exactly():
    out = develop_one(DevelopConfig(seed=7, steps=766, eval_trials=10, world="ideal",
                                    agent=DevelopmentalConfig.noise_free(), reach_trials=10,
                                    sleep_at_rest=False))
    record = {"m": {k: out.metrics[k] for k in OLD_METRICS}, "lifts": out.training.lifts,
              "mem": memory_to_dict(out.agent.memory), "timeline": list(out.training.timeline)}
    digest = hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()
    assert digest == BEFORE_NOISE
    assert [s for _, s in out.training.lifts] == [382, 765]          # the arithmetic staircase


@pytest.fixture(scope="module")
def noisy_runs():
    """Stages 1-2 and the start of stage 3 of three seeds in the default (noisy) world."""
    return {seed: train(DevelopConfig(seed=seed, steps=1350)) for seed in (1, 2, 3)}


def test_with_noise_stage_lifts_depend_on_experience(noisy_runs):
    """Babbling lasts until re-running its commands stops surprising the robot (where they
    land), stage 2 until the effector's place under each motor field is known from repeated
    samples and probabilities have stopped moving: each longer than one look per field, and
    by a number of steps that differs between seeds."""
    lifts = {seed: dict(r.lifts) for seed, r in noisy_runs.items()}
    vision = {seed: v["vision"] for seed, v in lifts.items()}
    assert all(v > 382 for v in vision.values()), vision             # re-runs surprised it
    assert len(set(vision.values())) == 3, vision                    # experience decides
    objects = {seed: v["objects"] for seed, v in lifts.items()}
    assert all(o > vision[s] + 342 for s, o in objects.items()), objects  # repeated samples
    assert len(set(objects.values())) == 3, objects
    for seed, r in noisy_runs.items():
        stage2 = [t for t in r.timeline if lifts[seed]["vision"] <= t["step"] < objects[seed]]
        assert stage2 and all(t["stage"] == 2 for t in stage2)


def test_with_noise_motor_schemas_gather_several_effector_fields_and_still_map(noisy_runs):
    from socialpoint.agents.actions import MotorAction

    for seed, r in noisy_runs.items():
        agent = r.agent
        several = 0
        for k in range(agent.n_motor_fields):
            s = agent.memory.find([], MotorAction(k))
            fields = [p for p in s.post if p.condition.kind == "effector"]
            several += len(fields) > 1
            assert all(0.0 < p.probability <= 1.0 for p in fields)
        assert several >= 3, seed               # a noisy arm lands in a neighbour's field at times
        assert len(agent.motor_vision_map) >= 180, seed      # the visible fields are still mapped
        # the map's motor lands in its field most of the time (its own statistics say so)
        p = [agent.memory.find([], MotorAction(k)).probability(_eff(f))
             for f, k in agent.motor_vision_map.items()]
        assert sum(p) / len(p) >= 0.9, seed


def _eff(f):
    from socialpoint.agents.conditions import effector
    return effector(f)
