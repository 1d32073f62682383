"""Testing the reliability of its movements (paper Fig. 3): during babbling the robot re-runs
motor commands and feels, in its joints, where they land. While landings surprise it (beyond
its own estimate of their spread) it is still learning; babbling saturates when they stop.
Driven through the policy's ``step`` with observations from a stand-in arm (joints only, no
camera: stage 1 sees nothing)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig

N_FIELDS = 60
DETECTIONS = 4


def _agent(config: DevelopmentalConfig | None = None) -> DevelopmentalAgent:
    return DevelopmentalAgent(n_motor_fields=N_FIELDS, image_width=780, utterance_slots=2,
                              rng=np.random.default_rng(0), config=config)


def _observation(joints: np.ndarray) -> dict[str, np.ndarray]:
    return {"touch": np.zeros(4, np.int8), "joints": joints.astype(np.float32),
            "det_mask": np.zeros(DETECTIONS, np.int8), "det_kind": np.zeros(DETECTIONS, np.int64),
            "det_owner": np.zeros(DETECTIONS, np.int64),
            "det_uv": np.zeros((DETECTIONS, 2), np.float32),
            "heard": np.zeros(2, np.int64), "heard_from": np.zeros(2, np.int64)}


def _babble(agent: DevelopmentalAgent, *, sd_deg: float, seed: int, steps: int = 400
            ) -> int | None:
    """Run the agent against an arm whose command k lands at a fixed pose plus Gaussian
    noise of ``sd_deg`` per joint; the step of its first lift (None if none)."""
    arm = np.random.default_rng(seed)
    poses = np.stack([np.linspace(-1.0, 1.0, N_FIELDS), np.linspace(0.2, 1.2, N_FIELDS),
                      np.zeros(N_FIELDS)], axis=1)
    state = agent.initial_state()
    obs = _observation(poses[0])
    for _ in range(steps):
        action, state = agent.step(obs, 0.0, state)
        if agent.staging.lifted:
            return agent.staging.lifted[0][1]
        k = int(action[0])
        noise = arm.normal(0.0, math.radians(sd_deg), 3) * (1, 1, 0)
        obs = _observation(poses[k] + noise)
    return None


#: The lift of a robot that nothing it re-runs surprises: every command once (the first step
#: has nothing to learn from), then a window of quiet steps.
ONE_LOOK = N_FIELDS - 1 + DevelopmentalConfig().staging.window


def test_a_noiseless_arm_babbles_each_command_once_then_saturates():
    assert _babble(_agent(), sd_deg=0.0, seed=1) == ONE_LOOK


def test_a_noisy_arm_babbles_longer_by_a_number_of_steps_its_landings_decide():
    lifts = {seed: _babble(_agent(), sd_deg=0.25, seed=seed) for seed in range(6)}
    assert all(lift is not None and lift > ONE_LOOK for lift in lifts.values()), lifts
    assert len(set(lifts.values())) >= 3, lifts


def test_the_noise_free_controller_is_never_surprised_by_where_it_lands():
    assert _babble(_agent(DevelopmentalConfig.noise_free()), sd_deg=0.25, seed=1) == ONE_LOOK


def test_once_it_knows_its_spread_only_a_landing_beyond_it_surprises():
    agent = _agent()
    _babble(agent, sd_deg=0.25, seed=4, steps=300)
    first = np.array(agent.joints[5])
    assert not agent._landed(5, first + math.radians(0.3) * np.array([1, 1, 0]))
    assert agent._landed(5, first + math.radians(2.0) * np.array([1, 0, 0]))


def test_its_estimate_of_the_spread_is_learnt_from_the_landings():
    agent = _agent()
    _babble(agent, sd_deg=0.25, seed=3, steps=300)
    assert agent._landings > 0
    sd = np.degrees(np.sqrt(agent._landing_sq / agent._landings))
    # a difference of two landings: sqrt(2) x 0.25 degrees on the two noisy joints, 0 on the third
    assert sd[:2] == pytest.approx([0.25 * math.sqrt(2)] * 2, rel=0.25)
    assert sd[2] == 0.0


def test_landings_round_trip_through_the_state_and_damage_is_named():
    agent = _agent()
    _babble(agent, sd_deg=0.25, seed=2, steps=150)
    state = agent.state_dict()
    other = _agent()
    other.load_state_dict(state)
    assert other._landings == agent._landings
    assert np.array_equal(other._landing_sq, agent._landing_sq)


@pytest.mark.parametrize("damaged", [{"n": -1, "sq": [0.0, 0.0, 0.0]},
                                     {"n": 3, "sq": [float("inf"), 0.0, 0.0]},
                                     {"n": 3, "sq": [0.0, 0.0]}, {"n": 3}, [3, [0, 0, 0]],
                                     {"n": 3, "sq": 0.0}, {"n": True, "sq": [0, 0, 0]}])
def test_damaged_landings_are_refused_by_name_before_anything_is_restored(damaged):
    agent = _agent()
    _babble(agent, sd_deg=0.25, seed=2, steps=150)
    state = agent.state_dict()
    state["landings"] = damaged
    fresh = _agent()
    with pytest.raises(ValueError, match="landings"):
        fresh.load_state_dict(state)
    assert fresh.steps == 0 and not fresh.joints            # nothing half-restored


def test_a_state_saved_before_landings_existed_loads_knowing_none():
    agent = _agent()
    _babble(agent, sd_deg=0.25, seed=2, steps=150)
    state = agent.state_dict()
    del state["landings"]
    old = _agent()
    old.load_state_dict(state)
    assert old._landings == 0 and not old._landing_sq.any()


@pytest.mark.parametrize("name, value", [("landing_surprise", -1.0),
                                         ("landing_resolution_deg", float("nan"))])
def test_bad_landing_settings_are_refused_by_name(name, value):
    with pytest.raises(ValueError, match=name):
        DevelopmentalConfig(**{name: value})
