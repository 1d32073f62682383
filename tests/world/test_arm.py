"""Motor fields, forward kinematics, touch sensors and pushing, through the physics."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from socialpoint.contract import TOUCH_SENSORS
from socialpoint.world.arm import fingertip_local, motor_fields
from socialpoint.world.config import ArmConfig, ObjectsConfig, WorldConfig
from socialpoint.world.world import World


def _empty_world(objects: ObjectsConfig | None = None) -> World:
    w = World(cfg=WorldConfig(robots=1, humans=0, noise="ideal",
                              objects=objects or ObjectsConfig(blocks=0, balls=0)))
    w.reset(np.random.SeedSequence(0))
    return w


def test_motor_field_table_matches_the_paper():
    fields = motor_fields(ArmConfig())
    planar = [f for f in fields if not f.lifted]
    lifted = [f for f in fields if f.lifted]
    assert 200 <= len(fields) <= 350
    assert len(planar) == 19 * 14 and len(lifted) == 19 * 4
    steps = {round(math.degrees(f.joint1)) % 10 for f in fields}
    assert steps == {0}                                  # 10-degree increments
    assert all(f.joint2 == 0.0 for f in lifted)         # lift only with a straight arm
    assert [f.index for f in fields] == list(range(len(fields)))


def test_every_motor_field_puts_the_finger_where_kinematics_says():
    w = _empty_world()
    arm = w.arms[0]
    errors = []
    for f in arm.fields:
        w.step([f.index], [], 0)
        errors.append(float(np.linalg.norm(arm.fingertip_world() - arm.fingertip_world_fk(f.index))))
    assert max(errors) < 0.003, f"worst fingertip error {max(errors):.4f} m"
    w.close()


def test_lifted_pose_raises_finger_on_a_vertical_arc():
    cfg = ArmConfig()
    tips = [fingertip_local(cfg, 0.0, 0.0, math.radians(a)) for a in (0, 10, 20, 30, 40)]
    heights = [t[2] for t in tips]
    assert heights == sorted(heights) and heights[-1] - heights[0] > 0.25
    radii = [math.hypot(cfg.reach, cfg.finger_length)] * len(tips)
    for t, r in zip(tips, radii, strict=True):
        assert math.isclose(math.hypot(t[0], t[2] - cfg.shoulder_height), r, rel_tol=1e-9)


@pytest.mark.parametrize("side", TOUCH_SENSORS)
def test_touch_sensor_fires_on_contact_from_its_side(side):
    w = _empty_world(ObjectsConfig(blocks=0, balls=1))
    arm = w.arms[0]
    field = next(f.index for f in arm.fields if f.joint1 == 0 and math.isclose(f.joint2, math.radians(60)))
    w.step([field], [], 0)
    tip = arm.fingertip_world()
    heading = arm.base_yaw + arm.fields[field].joint1 + arm.fields[field].joint2
    angle = {"front": 0.0, "left": math.pi / 2, "back": math.pi, "right": -math.pi / 2}[side]
    direction = np.array([math.cos(heading + angle), math.sin(heading + angle)])
    ball = w.scene.objects[0]
    gap = arm.cfg.tip_radius + w.cfg.objects.size / 2 - 0.002
    w.scene.place(ball, tip[:2] + gap * direction)
    w.sim.step(2)
    bits, touched = arm.touch()
    assert touched == {ball.body}
    assert [TOUCH_SENSORS[i] for i in np.flatnonzero(bits)] == [side]
    w.close()


def test_no_touch_without_contact():
    w = _empty_world(ObjectsConfig(blocks=0, balls=1))
    w.scene.place(w.scene.objects[0], np.array([0.0, 0.3]))
    w.step([w.arms[0].fields[5].index], [], 0)
    bits, touched = w.arms[0].touch()
    assert not bits.any() and not touched
    w.close()


def test_a_moving_finger_pushes_an_object():
    w = _empty_world(ObjectsConfig(blocks=1, balls=0))
    arm = w.arms[0]
    by_pose = {(round(math.degrees(f.joint1)), round(math.degrees(f.joint2))): f.index
               for f in arm.fields if not f.lifted}
    start, end = by_pose[(-30, 60)], by_pose[(30, 60)]
    w.step([start], [], 0)
    block = w.scene.objects[0]
    middle = arm.fingertip_world_fk(by_pose[(0, 60)])
    w.scene.place(block, middle[:2])
    before = w.scene.position(block).copy()
    w.step([end], [], 1)
    moved = float(np.linalg.norm(w.scene.position(block)[:2] - before[:2]))
    assert moved > 0.02, f"the block moved only {moved:.4f} m"
    w.close()


def test_the_objects_touched_are_listed_in_the_order_the_finger_felt_them():
    """A sweep that passes the ball before the block lists the ball first (before, the
    list was in the table's order, block first, whichever the finger met first)."""
    w = _empty_world(ObjectsConfig(blocks=1, balls=1))
    arm = w.arms[0]
    by_pose = {(round(math.degrees(f.joint1)), round(math.degrees(f.joint2))): f.index
               for f in arm.fields if not f.lifted}
    w.step([by_pose[(-40, 60)]], [], 0)
    block, ball = w.scene.objects
    assert (block.kind, ball.kind) == ("block", "ball")
    w.scene.place(ball, arm.fingertip_world_fk(by_pose[(-20, 60)])[:2])
    w.scene.place(block, arm.fingertip_world_fk(by_pose[(20, 60)])[:2])
    w.step([by_pose[(40, 60)]], [], 1)
    assert w.touching(0)[1] == [ball.name, block.name]
    w.close()


def test_reward_is_the_touch_felt_by_the_robots_own_sensors(make_env):
    """The env's reward, read from the touch observation, is exactly the ground truth of the
    finger touching an object (infos), step by step."""
    env = make_env(robots=2, humans=0, blocks=3, balls=3, p_in_reach=1.0, max_cycles=80)
    obs, infos = env.reset(seed=4)
    rng = np.random.Generator(np.random.PCG64(4))
    touched = 0
    while env.agents:
        actions = {a: np.array([int(rng.integers(env.stay)), 0, 0]) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        for a in rewards:
            assert rewards[a] == float(bool(infos[a]["touching_objects"]))
            assert rewards[a] == float(obs[a]["touch"].any())
            touched += rewards[a] > 0
    assert touched >= 3


def _joint_progress(joint_sync: bool) -> list[tuple[float, float]]:
    """(progress of joint 1, progress of joint 2) at every check of a move from (-70°, 40°)
    to (70°, 80°): each joint's share of its way done."""
    w = World(cfg=WorldConfig(robots=1, humans=0, noise="ideal", arm=ArmConfig(joint_sync=joint_sync),
                              objects=ObjectsConfig(blocks=0, balls=0)))
    w.reset(np.random.SeedSequence(0))
    arm = w.arms[0]
    by_pose = {(round(math.degrees(f.joint1)), round(math.degrees(f.joint2))): f.index
               for f in arm.fields if not f.lifted}
    w.step([by_pose[(-70, 40)]], [], 0)
    q0 = arm.joint_angles()
    goal = np.radians([70.0, 80.0])
    arm.command(by_pose[(70, 80)])
    out = []
    while not arm.update():
        w.sim.step(w.cfg.physics.check_every)
        q = arm.joint_angles()
        out.append(tuple(float(x) for x in (q[:2] - q0[:2]) / (goal - q0[:2])))
    assert np.allclose(arm.joint_angles()[:2], goal, atol=0.03)      # it arrives either way
    w.close()
    return out


def test_synchronised_joints_arrive_together_and_free_ones_do_not():
    free, sync = _joint_progress(False), _joint_progress(True)
    gap = {name: max(abs(a - b) for a, b in run) for name, run in (("free", free), ("sync", sync))}
    assert gap["sync"] < 0.12 < 0.25 < gap["free"], gap
    with pytest.raises(TypeError, match="joint_sync must be true or false"):
        ArmConfig(joint_sync="yes")


def test_far_spots_can_be_kept_where_a_neighbour_can_push_them():
    """``far_reachable_by``: spots beyond robot 0's reach (resets, presentations) lie in its
    neighbour's reach; without it they lie in no robot's reach."""
    def spots(helper):
        w = World(cfg=WorldConfig(robots=2, humans=1, seating=(0, 1, 4), noise="ideal",
                                  objects=ObjectsConfig(blocks=0, balls=0, far_reachable_by=helper)))
        w.reset(np.random.SeedSequence(1))
        rng = np.random.default_rng(2)
        out = [w.random_spot(rng, 0, in_reach=False) for _ in range(20)]
        inside = [bool(w.arms[1].in_reach(p)) for p in out]
        far = [not w.arms[0].in_reach(p) for p in out]
        w.close()
        return inside, far

    inside, far = spots(1)
    assert all(inside) and all(far)
    inside, far = spots(None)
    assert not any(inside) and all(far)
    with pytest.raises(ValueError, match="far_reachable_by must be one of the 2 robots"):
        WorldConfig(robots=2, objects=ObjectsConfig(far_reachable_by=2))


@pytest.mark.parametrize("elbow", [(20.0, 130.0), (-30.0, 130.0), (0.0, 0.0)])
def test_an_elbow_range_that_does_not_start_straight_is_refused(elbow):
    """The lifted poses are at a straight elbow (0). A range from 20 degrees was accepted:
    without noise the lifted poses ran outside it, and with the default noise every one was
    clipped to a 20 degree elbow, which no human judges a point (it never fetched)."""
    with pytest.raises(ValueError, match=r"elbow_range_deg must be \(0, .*" + re.escape(repr(elbow))):
        ArmConfig(elbow_range_deg=elbow)
    assert ArmConfig(elbow_range_deg=(0.0, 90.0)).min_reach > ArmConfig().min_reach


@pytest.mark.parametrize("lift", [(2.0,), (10.0, 4.0)])
def test_a_lift_no_human_judges_a_point_is_refused(lift):
    """A human judges a finger lifted by less than 3 degrees no point, and actuator noise
    can halve a lift: lift_deg=(2,) was accepted and none of its 19 lifted poses was ever
    judged pointing (none fetched), and a 3.5 degree lift landed below 3 under the default
    noise."""
    with pytest.raises(ValueError, match=r"lift_deg must hold angles in \[6, 90\)"):
        ArmConfig(lift_deg=lift)
    assert ArmConfig(lift_deg=(6.0, 89.0)).lift_deg == (6.0, 89.0)


def test_a_motor_field_command_must_be_an_index_of_the_table():
    """Before: command(-1) took the last field and command(True) field 1, silently."""
    from socialpoint.env import parallel_env

    env = parallel_env(robots=1, humans=1)
    env.reset(seed=0)
    arm = env.world.arms[0]
    for bad in (-1, True, 2.5, len(arm.fields)):
        with pytest.raises(ValueError, match="motor field must be an integer"):
            arm.command(bad)
    arm.command(np.int64(3))
    assert arm.current_field == 3
    env.close()


def test_an_arm_too_fine_to_build_is_refused_naming_its_step_and_its_fields():
    # (0.001 degrees is 2e10 motor fields: it hung, building them, before any error)
    from socialpoint.world.config import MAX_MOTOR_FIELDS, joint_grid

    with pytest.raises(ValueError, match=r"step_deg 0.001 makes 23,401,030,005 motor fields"):
        ArmConfig(step_deg=0.001)
    assert len(motor_fields(ArmConfig(step_deg=0.5))) == 95_665 <= MAX_MOTOR_FIELDS
    with pytest.raises(ValueError, match="148,830 motor fields"):
        ArmConfig(step_deg=0.4)
    # (a step so small that 180 degrees over it overflows: "cannot convert float infinity
    # to integer", an OverflowError naming nothing)
    with pytest.raises(ValueError, match=r"step_deg 1e-310 makes inf motor fields"):
        ArmConfig(step_deg=1e-310)
    # the most an arm may have is the most a policy's seat may have: one number
    import socialpoint.agents.policy
    import socialpoint.contract
    import socialpoint.world.config
    assert (socialpoint.world.config.MAX_MOTOR_FIELDS is socialpoint.agents.policy.MAX_MOTOR_FIELDS
            is socialpoint.contract.MAX_MOTOR_FIELDS)
    # the count refused is the count the grid motor_fields builds from would make
    cfg = ArmConfig()
    yaws = joint_grid(*cfg.yaw_range_deg, 0.4)
    assert len(yaws) * (len(joint_grid(*cfg.elbow_range_deg, 0.4)) + len(cfg.lift_deg)) == 148_830
