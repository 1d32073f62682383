"""Same seed, same bytes: a multi-step determinism test of our own.

PettingZoo's ``parallel_seed_test`` before 1.27 compares one step only.
"""

from __future__ import annotations

import numpy as np
import pytest


def _rollout(make_env, seed: int, steps: int, **table):
    env = make_env(**{"robots": 2, "humans": 1, **table}, max_cycles=steps + 5)
    obs, infos = env.reset(seed=seed)
    rng = np.random.default_rng(1234)          # the same actions in every rollout
    trace = [(obs, infos)]
    for _ in range(steps):
        actions = {}
        for a in env.agents:
            motor = int(rng.integers(env.stay + 1))
            actions[a] = np.array([motor, 0, 0])
        trace.append(env.step(actions))
    return trace


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


def test_same_seed_identical_over_200_steps(make_env):
    first = _rollout(make_env, seed=7, steps=210)
    second = _rollout(make_env, seed=7, steps=210)
    assert len(first) == len(second) == 211
    for t, (x, y) in enumerate(zip(first, second, strict=True)):
        assert _same(x, y), f"rollouts diverge at step {t}"
    # The rollout did things worth comparing: objects moved, humans acted.
    events = [e["event"] for step in first[1:] for e in step[4]["arm_0"]["events"]]
    assert "present" in events


def test_one_robot_and_one_human_sit_as_at_the_old_four_seat_table(make_env):
    """Seats 0 and 4 of 8 are seats 0 and 2 of 4: the same bytes, step after step."""
    eight = _rollout(make_env, seed=3, steps=60, robots=1, humans=1)
    four = _rollout(make_env, seed=3, steps=60, robots=1, humans=1, seats=4)
    for t, (x, y) in enumerate(zip(eight, four, strict=True)):
        assert _same(x, y), f"the eight- and four-seat tables diverge at step {t}"
    events = {e["event"] for step in eight[1:] for e in step[4]["arm_0"]["events"]}
    assert {"present", "fetch"} <= events          # the caregiver presented and fetched
    env8, env4 = make_env(), make_env(seats=4)
    assert env8.world.arms[0].base_xy == env4.world.arms[0].base_xy
    assert env8.world.arms[0].base_yaw == env4.world.arms[0].base_yaw
    # Only the range of a speaker's seat differs (nobody speaks in stages 1-3).
    assert env8.observation_space("arm_0")["heard_from"].nvec[0] == 9
    assert env4.observation_space("arm_0")["heard_from"].nvec[0] == 5


def test_different_seeds_differ(make_env):
    a = _rollout(make_env, seed=1, steps=3)
    b = _rollout(make_env, seed=2, steps=3)
    assert not _same(a[0][1], b[0][1])     # the scenario placed objects elsewhere


def test_reset_without_seed_continues_the_seed_tree(make_env):
    env1, env2 = make_env(), make_env()
    env1.reset(seed=5)
    env2.reset(seed=5)
    _, i1 = env1.reset()
    _, i2 = env2.reset()
    assert _same(i1, i2)
    _, i0 = env1.reset(seed=5)
    assert not _same(i0, i1)              # a second episode is a new placement


def test_skipping_impossible_touch_queries_changes_nothing(make_env, monkeypatch):
    """The world skips the per-physics-step touch queries of a finger no object can reach
    in the next chunk; with every query made the rollout is the same, byte for byte —
    over rollouts full of touches and pushes (objects in reach, two arms babbling)."""
    from socialpoint.world.world import World

    table = {"blocks": 3, "balls": 3, "p_in_reach": 1.0}
    skipping = _rollout(make_env, seed=11, steps=120, **table)
    monkeypatch.setattr(World, "skip_impossible_touch", False)
    querying = _rollout(make_env, seed=11, steps=120, **table)
    for t, (x, y) in enumerate(zip(skipping, querying, strict=True)):
        assert _same(x, y), f"skipping touch queries changed step {t}"
    touches = sum(step[1][a] > 0 for step in skipping[1:] for a in step[1])
    assert touches >= 10                        # there was touching to get wrong


def test_an_episode_is_its_seed_whatever_came_before_it():
    """An episode that ended on a touch left its touch in the next reset's observation
    and infos (so an episode's bytes depended on the one before it); and a refused reset
    moved the seed tree all the same."""
    import hashlib

    import socialpoint

    def digest(obs, infos) -> str:
        h = hashlib.sha256()
        for a in sorted(obs):
            for k in sorted(obs[a]):
                h.update(k.encode() + obs[a][k].tobytes())
            h.update(repr(infos[a]["touching_objects"]).encode())
        return h.hexdigest()

    fresh = socialpoint.parallel_env(robots=1, humans=1, noise="ideal", max_cycles=12)
    first = digest(*fresh.reset(seed=7))
    fresh.close()
    env = socialpoint.parallel_env(robots=1, humans=1, noise="ideal", max_cycles=12)
    ended_on_touch = False
    for s in range(60):
        env.reset(seed=100 + s)
        rng = np.random.Generator(np.random.PCG64(s))
        while env.agents:
            obs, *_ = env.step({"arm_0": rng.integers(env.action_space("arm_0").nvec)})
        if obs["arm_0"]["touch"].any():
            ended_on_touch = True
            break
    assert ended_on_touch
    assert digest(*env.reset(seed=7)) == first
    # a refused reset changes nothing: the next reset() goes on from seed 7's tree
    after = digest(*env.reset())
    env.reset(seed=7)
    with pytest.raises(ValueError, match="layout names unknown object 'nope'"):
        env.reset(options={"layout": {"nope": "off"}})
    assert digest(*env.reset()) == after
    env.close()
