"""The single pybullet facade: the only module of socialpoint that imports pybullet.

A :class:`Sim` owns one pybullet client in DIRECT mode. The client is connected
lazily, on first use, so an object holding a ``Sim`` can be pickled to a worker
process before anything is built; pickling drops the connection and the
receiving side reconnects (and rebuilds its scene on ``reset``).

World frame: metres, z up, the table top is the plane z = 0.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np


@contextlib.contextmanager
def _quiet_native_output() -> Iterator[None]:
    """Silence what pybullet's C code prints (build time, ``argv[0]=``) on fds 1 and 2."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
    except (OSError, ValueError):  # no real file descriptors (e.g. captured streams)
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


with _quiet_native_output():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)

#: Collision groups (bit masks). Arms' fingers and objects collide with each other
#: and with the table; the rest of an arm and the humans' hands collide with nothing.
GROUP_STATIC = 1
GROUP_OBJECT = 2
GROUP_FINGER = 4
GROUP_GHOST = 0


class Sim:
    """A lazily connected pybullet DIRECT client with a small body-building API.

    Args:
        timestep: Physics timestep (s).
        sleep_at_rest: Dynamic bodies (``add_body`` with a mass) may fall asleep once at rest
            (pybullet's sleeping: below its velocity threshold for 2 s of simulated time); a
            sleeping body is frozen, costs almost nothing to simulate, and wakes when an
            active body touches it or it is moved (``move_body``, a new mass).
        visual_shapes: Build bodies with visual shapes (every picture needs them). Without,
            bodies have collision shapes alone: the same physics, cheaper to build, and
            :meth:`camera_image` and :meth:`segmentation` refuse to draw.
    """

    _closed = False        # (a copy pickled before the flag existed is open)

    def __init__(self, *, timestep: float, sleep_at_rest: bool, visual_shapes: bool = True) -> None:
        self._timestep = float(timestep)
        self.sleep_at_rest = bool(sleep_at_rest)
        self.visual_shapes = bool(visual_shapes)
        self._sleepers: set[int] = set()
        #: (group, mask) of every colliding body built with ``add_body``.
        self._filters: dict[int, tuple[int, int]] = {}
        self._client: BulletClient | None = None
        self._cid = -1
        #: ``close()`` called since the last ``reset()``: its bodies are gone, and a call
        #: that needs them raises instead of connecting a new, empty client.
        self._closed = False
        self.steps_taken = 0
        #: Increases whenever the simulated state may have changed (a step, a reset, a joint
        #: teleport): readings cached under an older epoch are stale.
        self.epoch = 0
        #: Wall-clock seconds spent inside ``stepSimulation`` (for benchmarks).
        self.physics_seconds = 0.0

    # -- connection ---------------------------------------------------------------

    @property
    def client(self) -> BulletClient:
        """The pybullet client, connected on first access.

        Raises:
            RuntimeError: After :meth:`close` and before the next :meth:`reset` (the bodies
                are gone; connecting a new client would answer of an empty world, and leave
                the client connected).
        """
        if self._client is None:
            if self._closed:
                raise RuntimeError("this simulation is closed (close()): its bodies are gone; "
                                   "reset() connects a new client")
            with _quiet_native_output():
                self._client = BulletClient(connection_mode=pybullet.DIRECT)
            self._cid = self._client._client
        return self._client

    @property
    def cid(self) -> int:
        """The physics client id, for hot paths that call pybullet directly (BulletClient's
        per-call attribute wrapping costs more than the call itself)."""
        if self._client is None:
            _ = self.client
        return self._cid

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_client"] = None
        state["_cid"] = -1
        return state

    def close(self) -> None:
        """Disconnect; safe to call any number of times. Until the next :meth:`reset`, what
        needs the client raises ``RuntimeError``."""
        self._closed = True
        if self._client is not None:
            try:
                self._client.disconnect()
            except pybullet.error:
                pass
            self._client = None

    def reset(self) -> None:
        """Remove every body and restore gravity and the timestep (connecting a client if
        there is none, after :meth:`close` too)."""
        self._closed = False
        c = self.client
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -9.81)
        c.setTimeStep(self._timestep)
        c.setPhysicsEngineParameter(numSolverIterations=30, deterministicOverlappingPairs=1)
        self._sleepers = set()
        self._filters = {}
        self.steps_taken = 0
        self.epoch += 1

    # -- building -----------------------------------------------------------------

    def _shapes(self, kind: str, size: Sequence[float], rgba: Sequence[float],
                collide: bool, offset: Vec3 = (0.0, 0.0, 0.0),
                orientation: Quat = IDENTITY) -> tuple[int, int]:
        c = self.client
        if kind == "box":
            geom = pybullet.GEOM_BOX
            vis_args = col_args = {"halfExtents": [x / 2.0 for x in size]}
        elif kind == "sphere":
            geom = pybullet.GEOM_SPHERE
            vis_args = col_args = {"radius": size[0]}
        elif kind in ("capsule", "cylinder"):
            geom = pybullet.GEOM_CAPSULE if kind == "capsule" else pybullet.GEOM_CYLINDER
            radius, length = size
            vis_args = {"radius": radius, "length": length}
            col_args = {"radius": radius, "height": length}   # pybullet names it differently
        else:  # pragma: no cover - internal misuse
            raise ValueError(f"unknown primitive {kind!r}")
        vis = (c.createVisualShape(geom, rgbaColor=list(rgba), visualFramePosition=offset,
                                   visualFrameOrientation=orientation, **vis_args)
               if self.visual_shapes else -1)
        col = (c.createCollisionShape(geom, collisionFramePosition=offset,
                                      collisionFrameOrientation=orientation, **col_args)
               if collide else -1)
        return col, vis

    def add_body(self, kind: str, size: Sequence[float], *, position: Vec3,
                 rgba: Sequence[float], mass: float = 0.0, collide: bool = True,
                 orientation: Quat = IDENTITY, group: int = GROUP_STATIC,
                 mask: int = GROUP_OBJECT | GROUP_FINGER, friction: float = 0.6) -> int:
        """Add a single-link primitive body.

        Args:
            kind: "box" (size = full extents x, y, z), "sphere" (size = (radius,)),
                "capsule" or "cylinder" (size = (radius, length), along z).
            position: World position of the body centre (m).
            rgba: Colour, components in [0, 1].
            mass: Mass (kg); 0 makes the body static (or kinematic when moved by hand).
            collide: Give the body a collision shape.
            group: Collision group bit mask of the body.
            mask: Collision mask (groups it collides with).
            friction: Lateral friction coefficient.

        Returns:
            The pybullet body id.
        """
        c = self.client
        col, vis = self._shapes(kind, size, rgba, collide)
        body = c.createMultiBody(baseMass=mass, baseCollisionShapeIndex=col,
                                 baseVisualShapeIndex=vis, basePosition=position,
                                 baseOrientation=orientation)
        if collide:
            c.setCollisionFilterGroupMask(body, -1, group, mask)
            self._filters[body] = (group, mask)
            c.changeDynamics(body, -1, lateralFriction=friction)
        if mass > 0.0 and self.sleep_at_rest:
            c.changeDynamics(body, -1, activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING)
            self._sleepers.add(body)
        return body

    def add_arm(self, *, base_position: Vec3, base_yaw: float, shoulder_height: float,
                upper_length: float, fore_length: float, finger_length: float,
                tip_radius: float, tip_rgba: Sequence[float], link_rgba: Sequence[float],
                link_mass: float = 0.3) -> int:
        """Add the three-joint arm of paper Fig. 5 as one multibody.

        Links (joint index = link index): 0 shoulder yaw (revolute about z), 1 lift
        (revolute about the shoulder's -y axis, positive lifts the arm), 2 elbow yaw and
        forearm (revolute about the upper arm's z; the forearm slopes down from the elbow
        to the fingertip, so the camera behind and above sees the tip in front of it),
        3 fingertip (fixed, the end effector). Link frames: x along the upper arm, z up.
        Only the fingertip collides (with objects and the table): the rest of the arm
        passes over objects, so every push is made, and felt, by the finger.

        Returns:
            The pybullet body id.
        """
        c = self.client
        half_pi_y = c.getQuaternionFromEuler((0.0, np.pi / 2.0, 0.0))
        fore_len = float(np.hypot(fore_length, finger_length))
        slope = float(np.arctan2(finger_length, fore_length))
        fore_orn = c.getQuaternionFromEuler((0.0, np.pi / 2.0 + slope, 0.0))
        base_col, base_vis = self._shapes("cylinder", (0.04, shoulder_height + 0.05), link_rgba,
                                          False, offset=(0.0, 0.0, -(shoulder_height + 0.05) / 2))
        yaw_col, yaw_vis = self._shapes("sphere", (0.03,), link_rgba, False)
        up_col, up_vis = self._shapes("capsule", (0.018, upper_length), link_rgba, False,
                                      offset=(upper_length / 2, 0, 0), orientation=half_pi_y)
        fore_radius = 0.6 * tip_radius
        stop = fore_len - tip_radius  # the forearm ends inside the tip sphere
        fore_col, fore_vis = self._shapes(
            "capsule", (fore_radius, stop), link_rgba, False,
            offset=(np.cos(slope) * stop / 2, 0, -np.sin(slope) * stop / 2),
            orientation=fore_orn)
        tip_col, tip_vis = self._shapes("sphere", (tip_radius,), tip_rgba, True)
        base_orn = c.getQuaternionFromEuler((0.0, 0.0, base_yaw))
        body = c.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=base_col,
            baseVisualShapeIndex=base_vis,
            basePosition=(base_position[0], base_position[1], shoulder_height),
            baseOrientation=base_orn,
            linkMasses=[link_mass, link_mass, link_mass, 0.05],
            linkCollisionShapeIndices=[yaw_col, up_col, fore_col, tip_col],
            linkVisualShapeIndices=[yaw_vis, up_vis, fore_vis, tip_vis],
            linkPositions=[(0, 0, 0), (0, 0, 0), (upper_length, 0, 0),
                           (fore_length, 0, -finger_length)],
            linkOrientations=[IDENTITY] * 4,
            linkInertialFramePositions=[(0, 0, 0)] * 4,
            linkInertialFrameOrientations=[IDENTITY] * 4,
            linkParentIndices=[0, 1, 2, 3],
            linkJointTypes=[pybullet.JOINT_REVOLUTE, pybullet.JOINT_REVOLUTE,
                            pybullet.JOINT_REVOLUTE, pybullet.JOINT_FIXED],
            linkJointAxis=[(0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 0, 1)],
            useMaximalCoordinates=False,
        )
        for link in range(4):
            solid = link == 3
            c.setCollisionFilterGroupMask(body, link, GROUP_FINGER if solid else GROUP_GHOST,
                                          GROUP_OBJECT if solid else GROUP_GHOST)
            c.changeDynamics(body, link, lateralFriction=0.5, linearDamping=0.0,
                             angularDamping=0.0, jointDamping=0.0)
        c.setCollisionFilterGroupMask(body, -1, GROUP_GHOST, GROUP_GHOST)
        for joint in range(3):
            c.setJointMotorControl2(body, joint, pybullet.VELOCITY_CONTROL, force=0.0)
        return body

    def set_dynamics(self, body: int, **kwargs: float) -> None:
        """Change dynamics of a body's base (pybullet ``changeDynamics`` keywords); a body
        that may sleep is woken."""
        self.client.changeDynamics(body, -1, **kwargs)
        self._wake(body)

    def set_ghost(self, body: int, ghost: bool) -> None:
        """Make a body built with ``add_body`` collide with nothing (``ghost``) or with what
        it collided with before."""
        group, mask = (GROUP_GHOST, GROUP_GHOST) if ghost else self._filters[body]
        self.client.setCollisionFilterGroupMask(body, -1, group, mask)

    def wake_touching(self, body: int) -> None:
        """Wake every body that may sleep and is in contact with ``body`` (at the last
        physics step): pybullet does not wake a sleeping body whose support is teleported
        away, and it would hang in the air."""
        for cp in pybullet.getContactPoints(bodyA=body, physicsClientId=self.cid):
            self._wake(cp[2])

    def _wake(self, body: int) -> None:
        # pybullet does not wake a sleeping body it teleports or re-weighs: without this a
        # body put in the air would hang there.
        if body in self._sleepers:
            pybullet.changeDynamics(body, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP,
                                    physicsClientId=self.cid)

    def dynamics(self, body: int) -> dict[str, float]:
        """Mass (kg) and lateral, rolling and spinning friction of a body's base, as the
        physics has them (for tests and evaluation)."""
        info = self.client.getDynamicsInfo(body, -1)
        return {"mass": float(info[0]), "lateral_friction": float(info[1]),
                "rolling_friction": float(info[6]), "spinning_friction": float(info[7])}

    # -- stepping and state -------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps."""
        cid = self.cid
        step = pybullet.stepSimulation
        t0 = time.perf_counter()
        for _ in range(n):
            step(physicsClientId=cid)
        self.physics_seconds += time.perf_counter() - t0
        self.steps_taken += n
        self.epoch += 1

    def set_joint_targets(self, body: int, targets: Sequence[float], *, force: float,
                          max_velocity: float | Sequence[float]) -> None:
        """Position-control joints 0..len(targets)-1 towards ``targets`` (rad), each at most
        at ``max_velocity`` (rad/s; one for all joints, or one per joint)."""
        c = self.client
        limits = ([float(max_velocity)] * len(targets) if isinstance(max_velocity, int | float)
                  else [float(v) for v in max_velocity])
        for j, (q, v) in enumerate(zip(targets, limits, strict=True)):
            c.setJointMotorControl2(body, j, pybullet.POSITION_CONTROL, targetPosition=float(q),
                                    force=force, maxVelocity=v, positionGain=0.3,
                                    velocityGain=1.0)

    def reset_joints(self, body: int, angles: Sequence[float]) -> None:
        """Teleport joints to ``angles`` (rad) with zero velocity (used when building)."""
        for j, q in enumerate(angles):
            self.client.resetJointState(body, j, float(q), 0.0)
        self.epoch += 1

    def joint_angles(self, body: int, n: int) -> np.ndarray:
        """Angles (rad) and velocities (rad/s) of joints 0..n-1, shape (2, n)."""
        q, qd = self.joint_state(body, n)
        return np.array([q, qd], dtype=np.float64)

    def joint_state(self, body: int, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Angles (rad) and velocities (rad/s) of joints 0..n-1 as tuples of floats (hot path)."""
        states = pybullet.getJointStates(body, list(range(n)), physicsClientId=self.cid)
        return tuple(s[0] for s in states), tuple(s[1] for s in states)

    def position(self, body: int) -> tuple[float, float, float]:
        """World position (m) of a body's base as a tuple (hot path)."""
        return pybullet.getBasePositionAndOrientation(body, physicsClientId=self.cid)[0]

    def link_position(self, body: int, link: int) -> tuple[float, float, float]:
        """World position (m) of a link frame as a tuple (hot path)."""
        return pybullet.getLinkState(body, link, computeForwardKinematics=True,
                                     physicsClientId=self.cid)[4]

    def speed(self, body: int) -> float:
        """Linear speed (m/s) of a body's base (hot path)."""
        v = pybullet.getBaseVelocity(body, physicsClientId=self.cid)[0]
        return (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) ** 0.5

    def touches_anything(self, body: int, link: int) -> bool:
        """Whether a link has any contact point at all (the cheap test before reading them)."""
        return bool(pybullet.getContactPoints(bodyA=body, linkIndexA=link, physicsClientId=self.cid))

    def link_pose(self, body: int, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World position (m) and orientation quaternion (x, y, z, w) of a link frame."""
        state = pybullet.getLinkState(body, link, computeForwardKinematics=True,
                                      physicsClientId=self.cid)
        return np.asarray(state[4], dtype=np.float64), np.asarray(state[5], dtype=np.float64)

    def base_pose(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """World position (m) and orientation quaternion of a body's base."""
        pos, orn = pybullet.getBasePositionAndOrientation(body, physicsClientId=self.cid)
        return np.asarray(pos, dtype=np.float64), np.asarray(orn, dtype=np.float64)

    def move_body(self, body: int, position: Sequence[float],
                  orientation: Sequence[float] = IDENTITY) -> None:
        """Teleport a body (kinematic motion) and zero its velocity."""
        cid = self.cid
        pybullet.resetBasePositionAndOrientation(body, list(position), list(orientation),
                                                 physicsClientId=cid)
        pybullet.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)
        self._wake(body)

    def base_velocity(self, body: int) -> np.ndarray:
        """Linear velocity of a body's base (m/s)."""
        return np.asarray(pybullet.getBaseVelocity(body, physicsClientId=self.cid)[0],
                          dtype=np.float64)

    def contacts(self, body: int, link: int, *, max_distance: float
                 ) -> list[tuple[int, np.ndarray, float]]:
        """Contacts of one link with anything, within ``max_distance`` (m).

        Returns:
            A list of (other body id, contact normal pointing from the other body
            towards this link (world frame), contact distance (m)).
        """
        out = []
        for cp in pybullet.getContactPoints(bodyA=body, linkIndexA=link, physicsClientId=self.cid):
            if cp[8] <= max_distance:
                out.append((cp[2], np.asarray(cp[7], dtype=np.float64), cp[8]))
        return out

    def matrix_from_quaternion(self, orn: Sequence[float]) -> np.ndarray:
        """3x3 rotation matrix of a quaternion (x, y, z, w)."""
        return np.asarray(pybullet.getMatrixFromQuaternion(list(orn)),
                          dtype=np.float64).reshape(3, 3)

    def quaternion_from_euler(self, rpy: Sequence[float]) -> np.ndarray:
        """Quaternion (x, y, z, w) from roll, pitch, yaw (rad)."""
        return np.asarray(self.client.getQuaternionFromEuler(list(rpy)), dtype=np.float64)

    # -- cameras ------------------------------------------------------------------

    def camera_image(self, *, width: int, height: int, view: np.ndarray,
                     projection: np.ndarray, shadows: bool = False) -> np.ndarray:
        """Render an RGB image with TinyRenderer.

        Args:
            view: 4x4 view matrix (pybullet's column-major convention, as a numpy array
                of shape (4, 4) whose ``ravel(order="F")`` is what pybullet takes).
            projection: 4x4 projection matrix, same convention.

        Returns:
            uint8 array of shape (height, width, 3).

        Raises:
            RuntimeError: The bodies were built without visual shapes.
        """
        self._drawable()
        _, _, rgba, _, _ = self.client.getCameraImage(
            width, height,
            viewMatrix=view.ravel(order="F").tolist(),
            projectionMatrix=projection.ravel(order="F").tolist(),
            renderer=pybullet.ER_TINY_RENDERER,
            shadow=1 if shadows else 0,
            lightDirection=[0.4, -0.3, 1.0],
            lightAmbientCoeff=0.75, lightDiffuseCoeff=0.35, lightSpecularCoeff=0.0,
            flags=pybullet.ER_NO_SEGMENTATION_MASK,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(rgba[:, :, :3])

    def segmentation(self, *, width: int, height: int, view: np.ndarray,
                     projection: np.ndarray) -> np.ndarray:
        """Render pybullet's segmentation mask (body id + ((link + 1) << 24); -1 = nothing).

        For tests and evaluation only: a robot's perception never sees it.
        """
        self._drawable()
        _, _, _, _, seg = self.client.getCameraImage(
            width, height,
            viewMatrix=view.ravel(order="F").tolist(),
            projectionMatrix=projection.ravel(order="F").tolist(),
            renderer=pybullet.ER_TINY_RENDERER,
            flags=pybullet.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
        )
        return np.asarray(seg, dtype=np.int64).reshape(height, width)

    def _drawable(self) -> None:
        if not self.visual_shapes:
            raise RuntimeError("this world was built without visual shapes "
                               "(PhysicsConfig(visual_shapes=False)): it has nothing to draw")

    def view_matrix(self, eye: Sequence[float], target: Sequence[float],
                    up: Sequence[float]) -> np.ndarray:
        """pybullet's view matrix as a 4x4 numpy array (see :meth:`camera_image`)."""
        m = self.client.computeViewMatrix(list(eye), list(target), list(up))
        return np.asarray(m, dtype=np.float64).reshape(4, 4, order="F")

    def projection_matrix(self, *, fov_deg: float, aspect: float, near: float,
                          far: float) -> np.ndarray:
        """pybullet's perspective projection matrix as a 4x4 numpy array."""
        m = self.client.computeProjectionMatrixFOV(fov_deg, aspect, near, far)
        return np.asarray(m, dtype=np.float64).reshape(4, 4, order="F")

    def ray_hits(self, starts: np.ndarray, ends: np.ndarray) -> list[int]:
        """Body id first hit by each ray from ``starts[i]`` to ``ends[i]`` (-1: nothing)."""
        if len(starts) == 0:
            return []
        res = self.client.rayTestBatch(starts.tolist(), ends.tolist())
        return [r[0] for r in res]
