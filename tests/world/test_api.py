"""The PettingZoo contract, and the wrappers researchers put around the env."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test

COMBOS = [(1, 0), (1, 1), (2, 1), (1, 3), (3, 1), (4, 0), (3, 2), (4, 3)]


@pytest.mark.parametrize(("robots", "humans"), COMBOS)
def test_parallel_api(make_env, robots, humans):
    env = make_env(robots=robots, humans=humans)          # the default table seats them all
    parallel_api_test(env, num_cycles=12)


def test_the_module_is_an_env_module_for_pettingzoos_harness():
    """``socialpoint.env`` has ``parallel_env`` and ``env`` (the AEC form): the harness's
    max-cycles test truncates both at ``max_cycles``, and the AEC env passes its API test."""
    import socialpoint.env as module

    max_cycles_test(module)
    aec = module.env(robots=2, humans=1, max_cycles=10, camera_width=156, camera_height=116)
    api_test(aec, num_cycles=8)
    aec.close()


def test_every_allowed_combination_fits_the_default_table(make_env):
    for robots in range(1, 5):
        for humans in range(4):
            env = make_env(robots=robots, humans=humans)
            obs, infos = env.reset(seed=robots * 10 + humans)
            assert set(obs) == {f"arm_{i}" for i in range(robots)}
            seats = env.world.robot_seats + env.world.human_seats
            assert len(set(seats)) == robots + humans
            env.close()


def test_parallel_api_render_backend(make_env):
    env = make_env(robots=2, humans=1, vision="render")
    parallel_api_test(env, num_cycles=4)
    obs, _ = env.reset(seed=1)
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o)
        assert o["image"].dtype == np.uint8


def test_observations_in_spaces_and_fresh_dicts(make_env):
    env = make_env(robots=2, humans=1)
    obs, infos = env.reset(seed=3)
    rng = np.random.default_rng(0)
    previous = None
    for _ in range(6):
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o), agent
        assert set(infos) == set(env.agents)
        actions = {a: rng.integers(env.action_space(a).nvec) for a in env.agents}
        out = env.step(actions)
        if previous is not None:
            for d_new, d_old in zip(out, previous, strict=True):
                assert d_new is not d_old
        previous = out
        obs, rewards, terms, truncs, infos = out
        for a in env.agents:
            assert type(terms[a]) is bool and type(truncs[a]) is bool
            assert isinstance(rewards[a], float)
            assert isinstance(infos[a], dict)


def test_identical_spaces_for_every_agent(make_env):
    env = make_env(robots=3, humans=1)
    first = env.possible_agents[0]
    for a in env.possible_agents[1:]:
        assert env.observation_space(a) == env.observation_space(first)
        assert env.action_space(a) == env.action_space(first)


def test_supersuit_vector_env(make_env):
    ss = pytest.importorskip("supersuit")
    env = make_env(robots=2, humans=1, max_cycles=5)
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="gymnasium")
    obs, _ = venv.reset(seed=0)
    assert obs["joints"].shape == (4, 3)
    rng = np.random.default_rng(1)
    for _ in range(7):  # crosses an episode end: the vector env resets itself
        actions = np.stack([rng.integers(venv.action_space.nvec) for _ in range(venv.num_envs)])
        obs, rew, term, trunc, _ = venv.step(actions)
        assert rew.shape == (4,)
        assert obs["det_uv"].shape[0] == 4
    venv.close()


def test_rllib_parallel_wrapper(make_env):
    pytest.importorskip("ray.rllib")
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    env = ParallelPettingZooEnv(make_env(robots=2, humans=1, max_cycles=3))
    obs, infos = env.reset(seed=0)
    assert set(obs) == {"arm_0", "arm_1"}
    for _ in range(3):
        actions = {a: env.action_space[a].sample() if hasattr(env.action_space, "__getitem__")
                   else env.get_action_space(a).sample() for a in obs}
        obs, rew, term, trunc, infos = env.step(actions)
    assert trunc["__all__"] is True
