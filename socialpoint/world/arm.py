"""The robot arm: motor fields, manifold-respecting position control, touch sensors.

Joint naming follows the paper's tables (§V): ``joint1`` is the shoulder yaw,
``joint2`` the elbow yaw, ``joint3`` the lift. In pybullet the joint indices are
0 = shoulder yaw, 1 = lift, 2 = elbow (see :meth:`Sim.add_arm`).

Arm-local frame: origin on the table top below the shoulder axis, x towards the
table centre, y to the arm's left, z up; metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from socialpoint.validation import integer_problem
from socialpoint.world.config import ArmConfig, joint_grid
from socialpoint.world.sim import Sim


@dataclass(frozen=True)
class MotorField:
    """One joint configuration the arm can be commanded to.

    Attributes:
        index: Position in the arm's motor-field table.
        joint1: Shoulder yaw (rad).
        joint2: Elbow yaw (rad).
        joint3: Lift (rad); non-zero only with a straight arm (joint2 = 0).
    """

    index: int
    joint1: float
    joint2: float
    joint3: float

    @property
    def lifted(self) -> bool:
        """True for the pointing-plane poses (lift joint used)."""
        return self.joint3 > 0.0

    def pybullet_targets(self) -> tuple[float, float, float]:
        """Targets in pybullet joint order (yaw, lift, elbow)."""
        return (self.joint1, self.joint3, self.joint2)


def motor_fields(cfg: ArmConfig) -> tuple[MotorField, ...]:
    """All motor fields of an arm: the planar grid, then the lifted (pointing) poses.

    Planar poses: joint1 over ``yaw_range_deg`` and joint2 over ``elbow_range_deg``
    in ``step_deg`` increments, lift 0. Lifted poses: straight arm (joint2 = 0),
    joint1 over the same yaw grid, joint3 over ``lift_deg``.
    """

    yaws = joint_grid(*cfg.yaw_range_deg, cfg.step_deg)
    elbows = joint_grid(*cfg.elbow_range_deg, cfg.step_deg)
    fields: list[MotorField] = []
    for y in yaws:
        for e in elbows:
            fields.append(MotorField(len(fields), math.radians(y), math.radians(e), 0.0))
    for lift in cfg.lift_deg:
        for y in yaws:
            fields.append(MotorField(len(fields), math.radians(y), 0.0, math.radians(lift)))
    return tuple(fields)


def planar_joints(cfg: ArmConfig, x: float, y: float) -> tuple[float, float] | None:
    """Inverse kinematics on the table plane: (joint1, joint2) (rad) that put the fingertip
    at arm-local (x, y) (m), lift 0, within the joint ranges; None where no pose does (the
    elbow bends one way only, so there is at most one)."""
    l1, l2 = cfg.upper_length, cfg.fore_length
    c = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 - 1e-12 <= c <= 1.0 + 1e-12:
        return None
    c = min(max(c, -1.0), 1.0)               # (a straight arm's rounding)
    j2 = math.acos(c)
    j1 = math.atan2(y, x) - math.atan2(l2 * math.sin(j2), l1 + l2 * math.cos(j2))
    lo, hi = (math.radians(a) for a in cfg.elbow_range_deg)
    ylo, yhi = (math.radians(a) for a in cfg.yaw_range_deg)
    if not (lo - 1e-9 <= j2 <= hi + 1e-9 and ylo - 1e-9 <= j1 <= yhi + 1e-9):
        return None
    return j1, j2


def fingertip_local(cfg: ArmConfig, joint1: float, joint2: float, joint3: float) -> np.ndarray:
    """Forward kinematics: fingertip centre in the arm-local frame (m).

    Args:
        cfg: The arm.
        joint1: Shoulder yaw (rad).
        joint2: Elbow yaw (rad).
        joint3: Lift (rad).
    """
    # In the lifted shoulder frame: upper arm along x, forearm rotated by the elbow, finger down.
    x = cfg.upper_length + cfg.fore_length * math.cos(joint2)
    y = cfg.fore_length * math.sin(joint2)
    z = -cfg.finger_length
    # Lift: rotation about -y by joint3 raises +x.
    cl, sl = math.cos(joint3), math.sin(joint3)
    x, z = x * cl - z * sl, x * sl + z * cl
    ca, sa = math.cos(joint1), math.sin(joint1)
    return np.array([x * ca - y * sa, x * sa + y * ca, cfg.shoulder_height + z])


class Arm:
    """One arm in the simulation, driven by motor-field commands.

    Args:
        sim: The pybullet facade.
        cfg: Arm geometry and control limits.
        base_xy: World position of the arm base on the table plane (m).
        base_yaw: Heading of the arm-local x axis in the world (rad).
        tip_rgba: Colour of the fingertip (the end effector cameras see).
        settle_tolerance: Joint error (rad) under which a waypoint counts as reached.
    """

    def __init__(self, *, sim: Sim, cfg: ArmConfig, base_xy: tuple[float, float],
                 base_yaw: float, tip_rgba: tuple[float, float, float, float],
                 settle_tolerance: float) -> None:
        self.sim = sim
        self.cfg = cfg
        self.fields = motor_fields(cfg)
        self.base_xy = (float(base_xy[0]), float(base_xy[1]))
        self.base_yaw = float(base_yaw)
        self.tip_rgba = tip_rgba
        self.settle_tolerance = settle_tolerance
        c, s = math.cos(base_yaw), math.sin(base_yaw)
        self._rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self._origin = np.array([self.base_xy[0], self.base_xy[1], 0.0])
        self.body = -1
        self.current_field: int = 0
        self._waypoints: list[tuple[float, float, float]] = []
        #: How many of the first waypoints are passed on the way (straight moves), not
        #: settled at.
        self._passing = 0
        self._state: tuple[tuple[float, ...], tuple[float, ...]] = ((0.0,) * 3, (0.0,) * 3)
        self._state_epoch = -1
        #: Fastest the fingertip can move (m/s): every joint at the speed limit, with the
        #: lever arm of the straight arm (a bound used to skip touch queries safely).
        self.max_tip_speed = 3.0 * cfg.max_joint_speed * (cfg.reach + cfg.finger_length)
        #: The targets (pybullet order) of the last command, noise included.
        self._commanded: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._noise_rng: np.random.Generator | None = None
        self._noise_sd = np.zeros(3)
        self._yaw_range = tuple(math.radians(a) for a in cfg.yaw_range_deg)
        self._elbow_range = tuple(math.radians(a) for a in cfg.elbow_range_deg)

    # -- frames -------------------------------------------------------------------

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Arm-local point(s) (m), shape (..., 3), to the world frame."""
        return local @ self._rot.T + self._origin

    def to_local(self, world: np.ndarray) -> np.ndarray:
        """World point(s) (m), shape (..., 3), to the arm-local frame."""
        return (world - self._origin) @ self._rot

    def fingertip_world_fk(self, field: int) -> np.ndarray:
        """Where forward kinematics puts the fingertip centre for a motor field (world, m)."""
        f = self.fields[field]
        return self.to_world(fingertip_local(self.cfg, f.joint1, f.joint2, f.joint3))

    def in_reach(self, world_xy: np.ndarray, margin: float = 0.0) -> bool:
        """Whether a table point lies in the planar work envelope, an annulus between the
        folded and the straight arm (widened by ``margin`` m), in front of the base."""
        p = self.to_local(np.array([world_xy[0], world_xy[1], 0.0]))
        r = math.hypot(p[0], p[1])
        return self.cfg.min_reach - margin <= r <= self.cfg.reach + margin and p[0] > -margin

    # -- building and control ------------------------------------------------------

    def build(self, *, home_field: int = 0) -> None:
        """Create the multibody in the current simulation, resting at ``home_field``."""
        self.body = self.sim.add_arm(
            base_position=(self.base_xy[0], self.base_xy[1], 0.0), base_yaw=self.base_yaw,
            shoulder_height=self.cfg.shoulder_height, upper_length=self.cfg.upper_length,
            fore_length=self.cfg.fore_length, finger_length=self.cfg.finger_length,
            tip_radius=self.cfg.tip_radius, tip_rgba=self.tip_rgba,
            link_rgba=(0.35, 0.35, 0.38, 1.0))
        targets = self.fields[home_field].pybullet_targets()
        self.sim.reset_joints(self.body, targets)
        self.current_field = home_field
        self._commanded = targets
        self._waypoints = []
        self._passing = 0
        self._drive(targets)

    def set_noise(self, rng: np.random.Generator | None, *, joint_sd_deg: float = 0.0,
                  lift_sd_deg: float = 0.0) -> None:
        """Make every later command land with a seeded error (None: exactly).

        Args:
            rng: This arm's actuator-noise generator (a child of the episode's seed).
            joint_sd_deg: Standard deviation of the shoulder-yaw and elbow error (degrees).
            lift_sd_deg: Standard deviation of the lift error of lifted poses (degrees).
        """
        self._noise_rng = rng
        self._noise_sd = np.radians([joint_sd_deg, joint_sd_deg, lift_sd_deg])

    def _noisy(self, target: MotorField) -> tuple[float, float, float]:
        """Pybullet targets of a motor field with this command's actuator error.

        One draw of three normals per command. Noisy angles are clipped to the joint ranges
        (their ends are hard stops, so a straight arm stays straight or bends the allowed
        way); the lift error applies only to lifted poses, which stay lifted (at least half
        their nominal lift), and a planar pose is never lifted.
        """
        assert self._noise_rng is not None
        e1, e2, e3 = self._noise_rng.normal(0.0, self._noise_sd)
        j1 = min(max(target.joint1 + e1, self._yaw_range[0]), self._yaw_range[1])
        j2 = min(max(target.joint2 + e2, self._elbow_range[0]), self._elbow_range[1])
        j3 = 0.0
        if target.lifted:
            j3 = min(max(target.joint3 + e3, 0.5 * target.joint3), math.radians(89.0))
        return (float(j1), float(j3), float(j2))

    #: With ``joint_sync``, no joint's speed limit falls below this share of
    #: ``max_joint_speed`` (a joint that barely moves can still hold its pose).
    SYNC_FLOOR = 0.1

    def _drive(self, targets: tuple[float, float, float]) -> None:
        cfg = self.cfg
        if not cfg.joint_sync:
            self.sim.set_joint_targets(self.body, targets, force=cfg.motor_force,
                                       max_velocity=cfg.max_joint_speed)
            return
        q = self._joint_state()[0]
        change = [abs(t - c) for t, c in zip(targets, q, strict=True)]
        most = max(change)
        speeds = [cfg.max_joint_speed * (max(d / most, self.SYNC_FLOOR) if most > 0 else 1.0)
                  for d in change]
        self.sim.set_joint_targets(self.body, targets, force=cfg.motor_force,
                                   max_velocity=speeds)

    def command(self, field: int | None) -> None:
        """Start moving to a motor field (None: stay where commanded last).

        Motion stays on the paper's manifold: the arm lowers before it leaves the
        pointing plane, and reaches the straight pose before it lifts. With actuator
        noise (:meth:`set_noise`) the joints aim at the field's angles plus this command's
        error, and the intermediate waypoints share its yaw.
        """
        if field is None:
            return
        problem = integer_problem(field, lo=0, hi=len(self.fields) - 1)
        if problem:                        # (-1 or True indexed the table silently)
            raise ValueError(f"motor field {problem}")
        target = self.fields[field]
        current = self.fields[self.current_field]
        q = self.joint_angles()
        lifted_now = q[2] > 0.02 or current.lifted
        final = target.pybullet_targets() if self._noise_rng is None else self._noisy(target)
        waypoints: list[tuple[float, float, float]] = []
        if lifted_now and not target.lifted:
            waypoints.append((self._commanded[0], 0.0, 0.0))      # lower first
        elif target.lifted and not lifted_now:
            waypoints.append((final[0], 0.0, 0.0))                # straighten, then lift
        passing = []
        if self.cfg.straight_moves and not waypoints and not target.lifted and not lifted_now:
            passing = self._line(q, final)
        waypoints = passing + waypoints
        waypoints.append(final)
        self._commanded = final
        self._waypoints = waypoints
        self._passing = len(passing)
        self.current_field = field
        self._drive(self._waypoints[0])

    #: Spacing (m) of a straight move's waypoints along its line.
    STRAIGHT_STEP = 0.015
    #: Joint error (rad) at which a straight move's waypoint on the way counts as passed.
    STRAIGHT_PASS = 0.06

    def _line(self, q: np.ndarray, final: tuple[float, float, float]) -> list[tuple[float, float, float]]:
        """Waypoints (pybullet order) every ``STRAIGHT_STEP`` m on the straight line from the
        fingertip's pose ``q`` (the paper's order) to ``final``, ends excluded; none if the
        line leaves the envelope."""
        cfg = self.cfg
        a = fingertip_local(cfg, float(q[0]), float(q[1]), 0.0)[:2]
        b = fingertip_local(cfg, final[0], final[2], 0.0)[:2]
        n = int(float(np.linalg.norm(b - a)) // self.STRAIGHT_STEP)
        out = []
        for i in range(1, n + 1):
            x, y = a + (b - a) * (i / (n + 1))
            pose = planar_joints(cfg, float(x), float(y))
            if pose is None:
                return []
            out.append((pose[0], 0.0, pose[1]))
        return out

    def _joint_state(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Angles and velocities of the three joints in pybullet order, read once per
        simulator epoch (a physics step or a reset invalidates it)."""
        epoch = self.sim.epoch
        if self._state_epoch != epoch:
            self._state = self.sim.joint_state(self.body, 3)
            self._state_epoch = epoch
        return self._state

    def tip_speed_bound(self) -> float:
        """An upper bound (m/s) on how fast the fingertip can move until the next waypoint
        change: the fastest the joints allow while a move is pending; once settled, what its
        measured joint speeds allow (position control holds the pose)."""
        if self._waypoints:
            return self.max_tip_speed
        qd = self._joint_state()[1]
        lever = self.cfg.reach + self.cfg.finger_length
        return 1.5 * lever * (abs(qd[0]) + abs(qd[1]) + abs(qd[2])) + 0.05

    def joint_angles(self) -> np.ndarray:
        """Measured (joint1, joint2, joint3) in radians (the paper's order)."""
        q = self._joint_state()[0]
        return np.array([q[0], q[2], q[1]])

    def update(self) -> bool:
        """Advance the waypoint sequence; True once the final target is reached and still."""
        if not self._waypoints:
            return True
        q, qd = self._joint_state()
        w = self._waypoints[0]
        err = max(abs(q[0] - w[0]), abs(q[1] - w[1]), abs(q[2] - w[2]))
        if self._passing:                          # on a straight move's way: pass it
            if err < self.STRAIGHT_PASS:
                self._waypoints.pop(0)
                self._passing -= 1
                self._drive(self._waypoints[0])
            return False
        if err < self.settle_tolerance and max(abs(qd[0]), abs(qd[1]), abs(qd[2])) < 0.2:
            self._waypoints.pop(0)
            if not self._waypoints:
                return True
            self._drive(self._waypoints[0])
        return False

    @property
    def settled(self) -> bool:
        """True when no waypoint is pending."""
        return not self._waypoints

    # -- sensing ------------------------------------------------------------------

    def fingertip_world(self) -> np.ndarray:
        """Measured fingertip centre in the world (m)."""
        return self.sim.link_pose(self.body, 3)[0]

    def touch(self, *, max_distance: float = 0.003, ignore: frozenset[int] = frozenset()
              ) -> tuple[np.ndarray, set[int]]:
        """The four directional touch sensors of the finger.

        A sensor fires when the fingertip is in contact (within
        ``max_distance`` m) with a body on that side of the finger, in the tip frame:
        front = along the forearm, left = the forearm's left. Contacts from above or
        below (the contact direction mostly vertical) fire no side sensor.

        Args:
            max_distance: Contact distance under which a sensor fires (m).
            ignore: Bodies the side sensors cannot feel anyway (the table under the
                finger), skipped early because this runs at every physics step.

        Returns:
            (uint8 array of 4 bits in :data:`TOUCH_SENSORS` order, ids of touched bodies).
        """
        bits = np.zeros(4, dtype=np.int8)
        touched: set[int] = set()
        contacts = [c for c in self.sim.contacts(self.body, 3, max_distance=max_distance)
                    if c[0] not in ignore]
        if not contacts:
            return bits, touched
        rot = self.sim.matrix_from_quaternion(self.sim.link_pose(self.body, 3)[1])
        for other, normal, _dist in contacts:
            d = rot.T @ (-normal)            # from the finger towards the contact, tip frame
            if math.hypot(d[0], d[1]) < 0.5:
                continue                     # from above or below: the table, a lid
            ang = math.degrees(math.atan2(d[1], d[0]))
            if -45.0 <= ang <= 45.0:
                bits[0] = 1
            elif ang >= 135.0 or ang <= -135.0:
                bits[1] = 1
            elif ang > 0:
                bits[2] = 1
            else:
                bits[3] = 1
            touched.add(other)
        return bits, touched
