"""Objects asleep at rest (``PhysicsConfig.sleep_at_rest``): frozen where they lie, woken by a
finger, another object or a move."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from socialpoint.world.config import ObjectsConfig, PhysicsConfig, WorldConfig
from socialpoint.world.world import World

#: Simulated seconds after which pybullet lets a body at rest sleep is 2; a little more.
ASLEEP_AFTER = int(2.5 * 240)


def _world(*, sleep: bool = True, blocks: int = 1, balls: int = 0) -> World:
    w = World(cfg=WorldConfig(robots=1, humans=0, noise="ideal",
                              physics=PhysicsConfig(sleep_at_rest=sleep),
                              objects=ObjectsConfig(blocks=blocks, balls=balls)))
    w.reset(np.random.SeedSequence(0))
    return w


def _pose(arm, joint1: int, joint2: int) -> int:
    return next(f.index for f in arm.fields if not f.lifted
                and round(math.degrees(f.joint1)) == joint1 and round(math.degrees(f.joint2)) == joint2)


def _resting_block(w: World, xy) -> object:
    block = w.scene.objects[0]
    w.scene.place(block, np.asarray(xy, dtype=float))
    w.sim.step(ASLEEP_AFTER)
    return block


def test_an_object_at_rest_sleeps_frozen_and_only_with_sleeping_on():
    for sleep in (True, False):
        w = _world(sleep=sleep)
        block = _resting_block(w, (0.0, 0.3))
        before = w.scene.position(block).copy()
        w.sim.step(240)
        frozen = np.array_equal(w.scene.position(block), before)
        w.close()
        assert frozen == sleep, f"sleep_at_rest={sleep}: frozen={frozen}"


def test_a_sleeping_object_moved_into_the_air_falls():
    w = _world()
    block = _resting_block(w, (0.0, 0.3))
    w.sim.move_body(block.body, (0.1, 0.3, 0.3))
    w.sim.step(240)
    z = float(w.scene.position(block)[2])
    w.close()
    assert z == pytest.approx(w.scene.rest_height(block), abs=0.005), f"it hangs at {z:.3f} m"


def test_a_moving_finger_pushes_a_sleeping_object():
    moved = {}
    for sleep in (True, False):
        w = _world(sleep=sleep)
        arm = w.arms[0]
        w.step([_pose(arm, -30, 60)], [], 0)
        block = _resting_block(w, arm.fingertip_world_fk(_pose(arm, 0, 60))[:2])
        before = w.scene.position(block).copy()
        w.step([_pose(arm, 30, 60)], [], 1)
        moved[sleep] = float(np.linalg.norm(w.scene.position(block)[:2] - before[:2]))
        w.close()
    assert moved[True] > 0.02, f"the sleeping block moved only {moved[True]:.4f} m"
    assert moved[True] == pytest.approx(moved[False], abs=0.005)


def test_a_sleeping_object_is_knocked_on_by_another():
    moved = {}
    for sleep in (True, False):
        w = _world(sleep=sleep, blocks=1, balls=1)
        block, ball = w.scene.objects
        _resting_block(w, (0.0, 0.3))
        w.scene.place(ball, np.array([-0.15, 0.3]))
        w.sim.step(1)              # (a velocity set on a body waking in this step is lost)
        pybullet.resetBaseVelocity(ball.body, [2.0, 0.0, 0.0], physicsClientId=w.sim.cid)
        before = w.scene.position(block).copy()
        w.sim.step(480)
        moved[sleep] = float(np.linalg.norm(w.scene.position(block)[:2] - before[:2]))
        w.close()
    assert moved[True] > 0.01, f"the sleeping block moved only {moved[True]:.4f} m"
    assert moved[True] == pytest.approx(moved[False], abs=0.005)

