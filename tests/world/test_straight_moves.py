"""Straight moves (``ArmConfig.straight_moves``): over the table the fingertip keeps to the
line from where it is to its target, where joint-space moves swing wide of it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from socialpoint.world.arm import fingertip_local, planar_joints
from socialpoint.world.config import ArmConfig


def test_planar_joints_invert_the_fingertips_kinematics():
    cfg = ArmConfig()
    for j1 in np.radians(np.arange(-90, 91, 10)):
        for j2 in np.radians(np.arange(0, 131, 10)):
            x, y, _ = fingertip_local(cfg, float(j1), float(j2), 0.0)
            got = planar_joints(cfg, float(x), float(y))
            assert got is not None and got == pytest.approx((j1, j2), abs=1e-6)
    assert planar_joints(cfg, 0.0, 0.0) is None                      # inside the inner limit
    assert planar_joints(cfg, cfg.reach + 0.01, 0.0) is None         # beyond the reach


def _deviations(make_env, straight: bool) -> tuple[list[float], list[int]]:
    env = make_env(robots=1, humans=0, noise="ideal", arm=ArmConfig(straight_moves=straight))
    env.reset(seed=0)
    world, arm = env.world, env.world.arms[0]
    fields = [k for k, f in enumerate(arm.fields) if not f.lifted]
    rng = np.random.default_rng(0)
    out, ends = [], []
    for _ in range(30):
        k = int(rng.choice(fields))
        a, b = arm.fingertip_world()[:2].copy(), arm.fingertip_world_fk(k)[:2]
        path: list[np.ndarray] = []
        world.frame_hook = lambda w, path=path: path.append(arm.fingertip_world()[:2].copy())
        world.hook_every = 1
        env.step({"arm_0": np.array([k, 0, 0])})
        ends.append(arm.current_field)
        q = arm.joint_angles()
        assert math.dist(fingertip_local(arm.cfg, q[0], q[1], 0.0)[:2],
                         fingertip_local(arm.cfg, arm.fields[k].joint1, arm.fields[k].joint2,
                                         0.0)[:2]) < 0.01          # it arrives, either way
        d = b - a
        if np.linalg.norm(d) < 0.05:
            continue
        n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
        out.append(max(abs(float((p - a) @ n)) for p in path))
    return out, ends


def test_straight_moves_keep_to_the_line_where_joint_moves_swing_wide(make_env):
    straight, ends = _deviations(make_env, True)
    free, ends_free = _deviations(make_env, False)
    assert ends == ends_free and len(straight) == len(free) > 20
    assert np.median(straight) < 0.02 < 0.03 < np.median(free)       # metres off the line
    assert np.median(free) > 2.5 * np.median(straight)
    assert sum(d < 0.02 for d in straight) > 2 * sum(d < 0.02 for d in free)


def test_two_controllers_at_once_are_refused():
    with pytest.raises(ValueError, match="joint_sync and straight_moves are two controllers"):
        ArmConfig(joint_sync=True, straight_moves=True)
    with pytest.raises(TypeError, match="straight_moves must be true or false"):
        ArmConfig(straight_moves=1)
