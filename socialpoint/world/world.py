"""The shared table world: one scene of arms, cameras, objects and scripted humans.

:class:`World` joins the parts of ``socialpoint.world`` and runs one env step:
every arm moves to its commanded motor field through the physics while the
humans watch and act; the step lasts until the arms have settled and no human
is in the middle of a movement (between ``min_step_time`` and
``max_step_time`` of simulated time).

Randomness: one ``numpy.random.SeedSequence`` per episode, spawned into the
scenario's generator and one generator per human, then into one more child for the
noise (``WorldConfig.noise``), itself spawned into actuators (one per arm), object
dynamics, cameras (one per robot) and caregivers (one per human). The noise child
comes after the others, so their streams are the same with noise or without; with the
ideal profile nothing is drawn from it. A last child, after the noise, is spawned into one
presence generator per human, drawn from only by a human who comes and goes
(``HumanConfig.p_present`` or ``p_attending`` below 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from socialpoint.world.arm import Arm
from socialpoint.world.camera import Camera
from socialpoint.world.config import HumanConfig, Placement, WorldConfig, check_help_delay
from socialpoint.world.humans import HAND_RADIUS, ScriptedHuman, judge_pointing
from socialpoint.world.scene import FINGER_RGBA, Scene, TableObject, seat_pose
from socialpoint.world.sim import Sim
from socialpoint.world.vision import (
    Detection,
    DetectionNoise,
    Entity,
    ProjectVision,
    RenderVision,
)


class NoSpotError(RuntimeError):
    """A reset's layout asks for a spot the table has no room for (e.g. a shared spot of
    two robots' reaches that other objects or robots leave no room in, or more objects in
    one robot's reach than fit there). An object the layout places is never put elsewhere."""


#: Further spots drawn for an object the layout places before refusing the layout (objects
#: placed at random go to the other region instead).
EXTRA_TRIES = 600


@dataclass
class StepReport:
    """What happened in one world step (ground truth for infos and evaluation)."""

    sim_steps: int = 0
    sim_time: float = 0.0
    events: list[dict[str, Any]] = field(default_factory=list)


class World:
    """The pybullet table scene.

    Args:
        cfg: The scene configuration.
    """

    def __init__(self, *, cfg: WorldConfig) -> None:
        self.cfg = cfg
        self.sim = Sim(timestep=cfg.physics.timestep, sleep_at_rest=cfg.physics.sleep_at_rest,
                       visual_shapes=cfg.physics.visual_shapes)
        self.scene = Scene(sim=self.sim, table=cfg.table, objects=cfg.objects)
        robot_seats, human_seats = cfg.seat_assignment()
        self.robot_seats = robot_seats
        self.human_seats = human_seats
        self.arms: list[Arm] = []
        self.cameras: list[Camera] = []
        for i, seat in enumerate(robot_seats):
            xy, heading = seat_pose(cfg.table, seat, cfg.table.base_offset)
            self.arms.append(Arm(sim=self.sim, cfg=cfg.arm, base_xy=(xy[0], xy[1]),
                                 base_yaw=heading, tip_rgba=FINGER_RGBA[i],
                                 settle_tolerance=cfg.physics.settle_tolerance))
            self.cameras.append(Camera(cfg=cfg.camera, base_xy=(xy[0], xy[1]), base_yaw=heading))
        self.humans: list[ScriptedHuman] = []
        self.vision = (ProjectVision() if cfg.vision == "project"
                       else RenderVision(robots=cfg.robots, presence=cfg.presence_cues))
        #: Margin (m) beyond the planar reach within which an object still counts as in reach.
        self.reach_margin = cfg.arm.tip_radius + cfg.objects.size / 2
        self._carried: set[int] = set()
        self._report = StepReport()
        #: Called as ``hook(world)`` after the first and then every ``hook_every``-th physics
        #: chunk of a step (for videos).
        self.frame_hook: Callable[[World], None] | None = None
        self.hook_every = 4
        self.absent: set[str] = set()
        self._present: list[TableObject] = []
        self._touch_bits = [np.zeros(4, np.int8) for _ in self.arms]
        # the bodies each finger touched this step, in the order it first felt them
        self._touched: list[dict[int, None]] = [{} for _ in self.arms]
        self._detection_noise: list[DetectionNoise | None] = [None for _ in self.arms]
        self.built = False

    # -- episode ------------------------------------------------------------------

    def check_episode(self, *, human: HumanConfig | Sequence[HumanConfig] | None = None,
                      layout: Mapping[str, str | Placement] | None = None
                      ) -> tuple[list[HumanConfig], dict[str, str | Placement]]:
        """The episode's human profiles (one per human) and layout, checked: what
        :meth:`reset` takes, refused before anything of the episode is drawn or built.

        Raises:
            ValueError: A profile or layout entry that does not fit this table, named.
        """
        if human is None or isinstance(human, HumanConfig):
            profiles = [human or self.cfg.human] * self.cfg.humans
        else:
            profiles = list(human)
            if len(profiles) != self.cfg.humans or not all(isinstance(h, HumanConfig)
                                                           for h in profiles):
                raise ValueError(f"human must be a HumanConfig or one per human "
                                 f"({self.cfg.humans}), got {human!r}")
        arm = self.cfg.arm
        for h in profiles:
            if h.drop_at[0] * arm.reach < arm.min_reach:      # fetched into the arm's reach
                raise ValueError(f"drop_at {h.drop_at!r} puts a fetched object "
                                 f"{h.drop_at[0] * arm.reach:.3f} m from the base, inside the "
                                 f"{arm.min_reach:.3f} m the folded arm leaves unreachable "
                                 f"(fraction >= {arm.min_reach / arm.reach:.3f})")
            check_help_delay(h, self.cfg.physics)
            if h.present_through is not None and h.present_through >= len(self.arms):
                raise ValueError(f"present_through must be one of the {len(self.arms)} robots "
                                 f"(0-{len(self.arms) - 1}), got {h.present_through!r}")
        layout = dict(layout or {})
        names = {o for o in self._object_names()}
        for name, where in layout.items():
            if name not in names:
                raise ValueError(f"layout names unknown object {name!r}; objects are {sorted(names)}")
            if isinstance(where, Placement):
                for role in ("robot", "reachable_by"):
                    r = getattr(where, role)
                    if r is not None and r >= len(self.arms):
                        raise ValueError(f"layout for {name!r}: {role}={r} is not one of the "
                                         f"{len(self.arms)} robots in {where!r}")
            elif where not in ("in_reach", "far", "off"):
                raise ValueError(f"layout for {name!r} must be 'in_reach', 'far', 'off' or a "
                                 f"Placement, got {where!r}")
        return profiles, layout

    def reset(self, seed_sequence: np.random.SeedSequence, *,
              human: HumanConfig | Sequence[HumanConfig] | None = None,
              layout: Mapping[str, str | Placement] | None = None) -> None:
        """Rebuild the scene from scratch and place the objects for a new episode (unbuilt
        until it is done: a reset that fails leaves no half-built episode to step).

        Args:
            seed_sequence: The episode's seed.
            human: Behaviour of the humans for this episode: one profile for all, or one
                per human (default: the config's).
            layout: Where to put named objects: ``"in_reach"`` (of robot 0),
                ``"far"`` (beyond robot 0's reach, in its pointing band), ``"off"``
                (not on the table this episode) or a :class:`Placement` (in reach of /
                far for any robot, optionally where another robot can push it);
                unnamed objects are placed at random.
        """
        profiles, layout = self.check_episode(human=human, layout=layout)
        for bits, bodies in zip(self._touch_bits, self._touched, strict=True):
            bits[:] = 0                  # nothing is felt before the episode's first step
            bodies.clear()               # (before, the last episode's last touch was)
        scenario_seq, *human_seqs = seed_sequence.spawn(1 + self.cfg.humans)
        (noise_seq,) = seed_sequence.spawn(1)      # after the others: their streams stay
        actuator_s, dynamics_s, camera_s, caregiver_s = noise_seq.spawn(4)
        noise = self.cfg.noise
        self.rng = np.random.Generator(np.random.PCG64(scenario_seq))
        self.built = False                         # until the new scene is whole
        self.sim.reset()
        self.scene.build()
        if noise.dynamics:
            self.scene.vary_dynamics(_generator(dynamics_s), friction_spread=noise.friction_spread,
                                     mass_spread=noise.mass_spread)
        for arm, seq in zip(self.arms, actuator_s.spawn(len(self.arms)), strict=True):
            arm.build(home_field=self._home_field(arm))
            arm.set_noise(_generator(seq) if noise.actuators else None,
                          joint_sd_deg=noise.joint_sd_deg, lift_sd_deg=noise.lift_sd_deg)
        cam = self.cfg.camera
        self._detection_noise = [
            DetectionNoise(_generator(seq), noise, width=cam.width, height=cam.height)
            if noise.detections else None
            for seq in camera_s.spawn(len(self.arms))]
        caregiver_seqs = caregiver_s.spawn(self.cfg.humans)
        # after the noise: every stream above stays as it was before presence existed
        (presence_seq,) = seed_sequence.spawn(1)
        presence_seqs = presence_seq.spawn(self.cfg.humans)
        # shuffled words draw from their own streams, after every other (and only when some
        # human shuffles), so that the rest of a shuffled-words control's world is its pair's
        words_seqs = (seed_sequence.spawn(1)[0].spawn(self.cfg.humans)
                      if any(p.shuffle_words for p in profiles) else [None] * self.cfg.humans)
        self.humans = [ScriptedHuman(index=i, seat=seat, cfg=profiles[i],
                                     rng=np.random.Generator(np.random.PCG64(human_seqs[i])),
                                     noise=noise,
                                     noise_rng=(_generator(caregiver_seqs[i]) if noise.caregiver
                                                else None),
                                     presence_rng=(_generator(presence_seqs[i])
                                                   if profiles[i].comes_and_goes else None),
                                     words_rng=(_generator(words_seqs[i])
                                                if profiles[i].shuffle_words else None))
                       for i, seat in enumerate(self.human_seats)]
        for h in self.humans:
            h.build(self)
        self._carried = set()
        self._untouchable = frozenset({self.scene.table_body})
        self._place_objects(layout)
        self._present = [o for o in self.scene.objects if o.name not in self.absent]
        self.sim.step(10)
        self.built = True

    def _object_names(self) -> list[str]:
        return self.cfg.objects.names()

    @staticmethod
    def _home_field(arm: Arm) -> int:
        """A tucked pose: shoulder straight ahead, elbow folded most."""
        best = 0
        for f in arm.fields:
            if f.lifted:
                continue
            score = abs(f.joint1) - f.joint2
            if score < abs(arm.fields[best].joint1) - arm.fields[best].joint2:
                best = f.index
        return best

    def _place_objects(self, layout: Mapping[str, str | Placement]) -> None:
        p_in = self.cfg.objects.p_in_reach
        #: Names of objects kept off the table this episode (humans leave them alone).
        self.absent: set[str] = set()
        for k, obj in enumerate(self.scene.objects):
            robot = int(self.rng.integers(len(self.arms)))
            in_reach = bool(self.rng.random() < p_in)
            where = layout.get(obj.name)
            if where == "off":
                self.absent.add(obj.name)
                self.sim.move_body(obj.body, (0.0, 0.0, -3.0 - 0.1 * k))
                self.sim.set_dynamics(obj.body, mass=0.0)   # parked below the floor, static
                continue
            if isinstance(where, Placement) and where.reachable_by is not None:
                xy = self.random_spot(self.rng, where.robot, in_reach=where.where == "in_reach",
                                      reachable_by=where.reachable_by)
                if xy is None:
                    raise NoSpotError(f"no free spot on the table for {obj.name} at {where!r}")
                self.scene.place(obj, xy, yaw=float(self.rng.uniform(-math.pi, math.pi)))
                continue
            if isinstance(where, Placement):           # the string form is robot 0's
                robot, in_reach = where.robot, where.where == "in_reach"
            elif where is not None:
                robot, in_reach = 0, where == "in_reach"
            xy = self.random_spot(self.rng, robot, in_reach=in_reach)
            if xy is None and where is not None:     # named: never put somewhere else
                xy = self.random_spot(self.rng, robot, in_reach=in_reach, tries=EXTRA_TRIES)
                if xy is None:
                    raise NoSpotError(f"no free spot for {obj.name} "
                                      f"{'in' if in_reach else 'beyond'} robot {robot}'s reach "
                                      f"(layout {where!r}): too many objects named there")
            if xy is None:
                xy = self.random_spot(self.rng, robot, in_reach=not in_reach)
            if xy is None:
                raise NoSpotError(f"no free spot on the table for {obj.name}")
            self.scene.place(obj, xy, yaw=float(self.rng.uniform(-math.pi, math.pi)))

    def random_spot(self, rng: np.random.Generator, robot: int, *, in_reach: bool,
                    reachable_by: int | None = None, tries: int = 60) -> np.ndarray | None:
        """A free table spot in robot ``robot``'s reach, or beyond it in its pointing band.

        In reach: from 2 cm beyond the folded arm to 0.9 of the reach, azimuth within ±50°.
        Beyond: from just past
        the reach to 0.95 m from the base, azimuth within ±40°, and on the table.
        A far spot lies in no robot's reach, except ``reachable_by``'s (by default
        ``ObjectsConfig.far_reachable_by``'s, unless that is ``robot`` itself).

        Args:
            rng: The generator to draw from.
            robot: The robot whose reach or pointing band is meant.
            in_reach: In its reach (True) or beyond it (False).
            reachable_by: Another robot whose reach annulus must hold the spot at least
                :attr:`reach_margin` inside its edges, so that its finger can get at an
                object there from every side (None: no such robot).
            tries: Spots drawn before giving up (not with ``reachable_by``).

        Returns:
            The spot (world xy, m), or None if none was found.
        """
        reachable_by = self._pusher(robot, in_reach=in_reach, reachable_by=reachable_by)
        if reachable_by is not None:
            return self._shared_spot(rng, robot, reachable_by, in_reach=in_reach)
        arm = self.arms[robot]
        reach = arm.cfg.reach
        for _ in range(tries):
            if in_reach:
                r = rng.uniform(arm.cfg.min_reach + 0.02, 0.9 * reach)
                a = math.radians(rng.uniform(-50.0, 50.0))
            else:
                r = rng.uniform(reach + self.reach_margin + 0.02, 0.95)
                a = math.radians(rng.uniform(-40.0, 40.0))
            p = arm.to_world(np.array([r * math.cos(a), r * math.sin(a), 0.0]))[:2]
            if self._fits(p, robot, in_reach=in_reach, reachable_by=None):
                return p
        return None

    def spot_fits(self, p: np.ndarray, robot: int, *, in_reach: bool,
                  reachable_by: int | None = None) -> bool:
        """Whether a table point is one :meth:`random_spot` could have returned for the same
        arguments: free, in ``robot``'s reach (or beyond it, in its pointing band and no other
        robot's reach but ``reachable_by``'s, which must hold it :attr:`reach_margin` inside
        its edges)."""
        return self._fits(p, robot, in_reach=in_reach,
                          reachable_by=self._pusher(robot, in_reach=in_reach,
                                                    reachable_by=reachable_by))

    def _pusher(self, robot: int, *, in_reach: bool, reachable_by: int | None) -> int | None:
        """The robot that must be able to push an object at a spot for ``robot``:
        ``reachable_by``, else for a spot beyond ``robot``'s reach
        ``ObjectsConfig.far_reachable_by`` (unless that is ``robot`` itself)."""
        if reachable_by is None and not in_reach:
            helper = self.cfg.objects.far_reachable_by
            if helper is not None and helper != robot:
                return helper
        return reachable_by

    def _fits(self, p: np.ndarray, robot: int, *, in_reach: bool, reachable_by: int | None
              ) -> bool:
        """:meth:`spot_fits` with the pusher given (None: none)."""
        m = self.reach_margin
        if not self._in_region(robot, p, in_reach=in_reach):
            return False
        if reachable_by is not None:
            if not self.arms[reachable_by].in_reach(p, margin=-m):
                return False
            if not in_reach and any(o.in_reach(p, margin=m) for k, o in enumerate(self.arms)
                                    if k not in (robot, reachable_by)):
                return False
        elif not in_reach and any(o.in_reach(p, margin=m) for o in self.arms):
            return False
        return self.free_spot(p)

    def _in_region(self, robot: int, p: np.ndarray, *, in_reach: bool) -> bool:
        """Whether a table point lies in the region :meth:`random_spot` samples for
        ``robot`` (its reach, or its pointing band beyond it)."""
        arm = self.arms[robot]
        local = arm.to_local(np.array([p[0], p[1], 0.0]))
        r = math.hypot(local[0], local[1])
        az = abs(math.degrees(math.atan2(local[1], local[0])))
        margin = self.reach_margin
        if in_reach:
            inside = arm.cfg.min_reach + 0.02 <= r <= 0.9 * arm.cfg.reach and az <= 50.0
        else:
            inside = arm.cfg.reach + margin + 0.02 <= r <= 0.95 and az <= 40.0
        return (inside and self.scene.on_table(p, margin=0.05)
                and in_reach == arm.in_reach(p, margin=margin))

    def _shared_spot(self, rng: np.random.Generator, robot: int, other: int, *, in_reach: bool
                     ) -> np.ndarray | None:
        """A free spot of ``robot``'s region (see :meth:`random_spot`) that ``other`` can
        push from every side: drawn in ``other``'s reach annulus shrunk by
        :attr:`reach_margin`. Where neighbours' envelopes overlap this is a patch of a few
        hundred cm² (see docs/architecture.md, geometry), hence the many draws."""
        arm = self.arms[other]
        m = self.reach_margin
        for _ in range(400):
            r = rng.uniform(arm.cfg.min_reach + m, arm.cfg.reach - m)
            a = math.radians(rng.uniform(-90.0, 90.0))
            p = arm.to_world(np.array([r * math.cos(a), r * math.sin(a), 0.0]))[:2]
            if self._fits(p, robot, in_reach=in_reach, reachable_by=other):
                return p
        return None

    def free_spot(self, xy: np.ndarray, clearance: float | None = None) -> bool:
        """Whether no object or fingertip is within ``clearance`` m of a table point, nor a
        spot where a human is about to put an object down (two humans presenting in one
        step would otherwise put theirs in one place)."""
        clearance = 1.6 * self.cfg.objects.size if clearance is None else clearance
        for obj in self.scene.objects:
            pos = self.scene.position(obj)
            if pos[2] > -0.1 and np.hypot(*(pos[:2] - xy)) < clearance:
                return False
        for arm in self.arms:
            if arm.body >= 0 and np.hypot(*(arm.fingertip_world()[:2] - xy)) < clearance:
                return False
        for h in self.humans:
            for target in h.put_down_targets():
                if np.hypot(*(target - xy)) < clearance:
                    return False
        return True

    def available_objects(self) -> list[TableObject]:
        """Objects taking part in this episode (not kept off the table)."""
        return [o for o in self.scene.objects if o.name not in self.absent]

    # -- carrying -------------------------------------------------------------------

    def is_carried(self, obj: TableObject) -> bool:
        """Whether a human hand is carrying ``obj``."""
        return obj.body in self._carried

    def set_carried(self, obj: TableObject, carried: bool) -> None:
        """Make an object kinematic while carried (mass 0), colliding with nothing (as her
        hand: she carries it round the robots' fingers), and dynamic and solid again on
        release; what lies on it when it is picked up is woken (it falls once it is carried
        away)."""
        if carried:
            self.sim.wake_touching(obj.body)
            self._carried.add(obj.body)
            self.sim.set_dynamics(obj.body, mass=0.0)
            self.sim.set_ghost(obj.body, True)
        else:
            self._carried.discard(obj.body)
            self.sim.set_ghost(obj.body, False)
            self.sim.set_dynamics(obj.body, mass=obj.mass)

    def log_event(self, kind: str, **data: Any) -> None:
        """Record an event of the current step (goes to ``infos``)."""
        self._report.events.append({"event": kind, **data})

    # -- stepping -----------------------------------------------------------------

    def step(self, commands: list[int | None], heard: list[tuple[int, list[str]]],
             step_index: int) -> StepReport:
        """Run one env step: until the arms have settled, no human is mid-movement and the
        objects have come to rest (or ``max_step_time``).

        Args:
            commands: Motor field per arm (None: stay).
            heard: (robot index, words) the robots said, for the humans to hear.
            step_index: Index of this step in the episode.

        Returns:
            The step's report (physics steps, simulated time, events).
        """
        self._report = StepReport()
        phys = self.cfg.physics
        for arm, cmd in zip(self.arms, commands, strict=True):
            arm.command(cmd)
        for h in self.humans:
            h.begin_step(self, step_index, heard)
        dt = phys.timestep * phys.check_every
        t = 0.0
        n = 0
        for bits, bodies in zip(self._touch_bits, self._touched, strict=True):
            bits[:] = 0
            bodies.clear()
        while True:
            feeling = self._arms_that_may_touch(phys.timestep * phys.check_every)
            if not feeling:
                self.sim.step(phys.check_every)          # no object can reach a finger meanwhile
            for _ in range(phys.check_every if feeling else 0):
                self.sim.step(1)
                for i in feeling:                       # touch is felt at every physics step
                    arm = self.arms[i]
                    if not self.sim.touches_anything(arm.body, 3):
                        continue
                    bits, bodies = arm.touch(ignore=self._untouchable)
                    if bodies:
                        self._touch_bits[i] |= bits
                        first = self._touched[i]
                        for b in sorted(bodies):            # (felt at the same physics step:
                            first.setdefault(b, None)       # by body id, the scene's order)
            n += phys.check_every
            t += dt
            arms_done = True
            for arm in self.arms:
                arms_done &= arm.update()
            for h in self.humans:
                h.tick(self, dt)
            if self.frame_hook is not None and (n // phys.check_every - 1) % self.hook_every == 0:
                self.frame_hook(self)
            if (t >= phys.min_step_time and arms_done and not any(h.busy for h in self.humans)
                    and self._objects_at_rest()):
                if any([h.settle(self) for h in self.humans]):
                    continue                      # someone's last look ends with a movement
                break
            if t >= phys.max_step_time:
                self.log_event("step_timeout", sim_time=t)
                break
        for h in self.humans:
            h.end_step(self, step_index)
        self._report.sim_steps = n
        self._report.sim_time = t
        return self._report

    #: Skip the per-physics-step touch queries of a finger no object can reach meanwhile
    #: (a conservative bound: the results are the same as querying always; tested).
    skip_impossible_touch = True

    def _arms_that_may_touch(self, horizon: float) -> list[int]:
        """Indices of the arms whose fingertip could touch an object within ``horizon``
        seconds. An object must come nearer than the fingertip's radius, the object's
        bounding radius and a margin (touch distance, a release's drop); the two approach
        at most at the fingertip's speed bound (:meth:`Arm.tip_speed_bound`) plus the
        object's (twice its own speed for a knock from another object, the hand's for a
        carried one). A skipped query could have found nothing."""
        arms = self.arms
        if not self.skip_impossible_touch:
            return list(range(len(arms)))
        sim = self.sim
        objects = self._present
        if not objects:
            return []
        reach = self.cfg.arm.tip_radius + 0.5 * math.sqrt(3.0) * self.cfg.objects.size + 0.02
        hand = max((h.cfg.hand_speed for h in self.humans), default=self.cfg.human.hand_speed)
        near = []
        for o in objects:
            v = hand if o.body in self._carried else 2.0 * sim.speed(o.body) + 0.05
            near.append((sim.position(o.body), v))
        out = []
        for i, arm in enumerate(arms):
            tx, ty, tz = sim.link_position(arm.body, 3)
            v_tip = arm.tip_speed_bound()
            for (x, y, z), v in near:
                limit = reach + (v_tip + v) * horizon
                if (x - tx) ** 2 + (y - ty) ** 2 + (z - tz) ** 2 <= limit * limit:
                    out.append(i)
                    break
        return out

    def _objects_at_rest(self, speed: float = 0.03) -> bool:
        """Whether every object on the table moves slower than ``speed`` (m/s)."""
        for obj in self.scene.objects:
            if obj.body in self._carried or obj.name in self.absent:
                continue
            v = self.sim.base_velocity(obj.body)
            if v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > speed * speed:
                if self.scene.position(obj)[2] > -0.2:   # fallen objects do not hold the step
                    return False
        return True

    # -- perception and ground truth ------------------------------------------------

    def entities(self) -> list[Entity]:
        """Everything cameras can see: objects on the table, fingertips, the hands of the
        humans at their seats and, on a table that shows presence, their bodies and the faces
        of those turned towards the table."""
        ents = []
        for obj in self.scene.objects:
            pos = self.scene.position(obj)
            if pos[2] > -0.2:
                ents.append(Entity(obj.kind, pos))
        for i, arm in enumerate(self.arms):
            ents.append(Entity("effector", arm.fingertip_world(), robot=i))
        cues = self.cfg.presence_cues
        for h in self.humans:
            if not h.present:
                continue
            ents.append(Entity("hand", h.hand_pos.copy()))
            if cues:
                ents.append(Entity("body", h.body_position(), corners=h.body_corners()))
                if h.attending:
                    ents.append(Entity("face", h.face_position(), corners=h.face_corners()))
        return ents

    def camera_image(self, robot: int) -> np.ndarray:
        """Render robot ``robot``'s camera (uint8 HxWx3)."""
        cam = self.cameras[robot]
        return self.sim.camera_image(width=cam.cfg.width, height=cam.cfg.height,
                                     view=cam.view, projection=cam.projection)

    def detect(self, robot: int, entities: list[Entity] | None = None,
               image: np.ndarray | None = None, *, noisy: bool = True) -> list[Detection]:
        """Detections of robot ``robot``'s camera with the configured backend, through the
        camera's detection noise when the world is noisy (each call draws from it; with
        ``noisy`` False — a picture, not the robot's look — nothing is drawn)."""
        if isinstance(self.vision, RenderVision):
            if image is None:
                image = self.camera_image(robot)
            dets = self.vision.detect(self.cameras[robot], [], robot, image)
        else:
            dets = self.vision.detect(self.cameras[robot],
                                      self.entities() if entities is None else entities, robot)
        noise = self._detection_noise[robot] if noisy else None
        return dets if noise is None else noise.apply(dets)

    def touching(self, robot: int) -> tuple[np.ndarray, list[str]]:
        """Touch sensors of robot ``robot`` that fired during the last step, and the names
        of the objects it touched, in the order its finger first felt them (two felt at the
        same physics step in the scene's order).

        Touch is an event: a finger that pushes an object ahead of it feels it even if
        the object slides free before the arm comes to rest, so the sensors are latched
        over the step (sampled every ``check_every`` physics steps).
        """
        bits, bodies = self._touch_bits[robot], self._touched[robot]
        by_body = {o.body: o.name for o in self.scene.objects}
        names = [by_body[b] for b in bodies if b in by_body]
        return bits.copy(), names

    def pointing_at(self, robot: int) -> str | None:
        """Ground truth for evaluation: what a human observer judges robot ``robot`` points at."""
        # (judged as the episode's caregiver judges: her profile of this episode)
        judge = self.humans[0].cfg if self.humans else self.cfg.human
        obj = judge_pointing(self, robot, tolerance_deg=judge.pointing_tolerance_deg)
        return None if obj is None else obj.name

    def object_dynamics(self) -> dict[str, dict[str, float]]:
        """Ground truth: each object's mass (kg) and lateral friction this episode."""
        return {o.name: {"mass": o.mass, "friction": o.friction} for o in self.scene.objects}

    def object_positions(self) -> dict[str, list[float]]:
        """World positions of all objects (m)."""
        return {o.name: [float(x) for x in self.scene.position(o)] for o in self.scene.objects}

    def top_view(self, size: int = 320) -> np.ndarray:
        """An overhead picture of the whole table (uint8 size x size x 3)."""
        r = self.cfg.table.radius + 0.45
        eye = np.array([0.0, 0.0, 2.2])
        from socialpoint.world.camera import look_at, perspective
        view = look_at(eye, np.zeros(3), np.array([0.0, 1.0, 0.0]))
        fov = math.degrees(2 * math.atan(r / 2.2))
        proj = perspective(fov, 1.0, 0.1, 5.0)
        return self.sim.camera_image(width=size, height=size, view=view, projection=proj)

    def side_view(self, robot: int, size: tuple[int, int] = (390, 290)) -> np.ndarray:
        """Robot ``robot`` seen from its left, at table height (uint8 HxWx3): its arm, the
        table plane and the raised pointing plane of paper Fig. 5 side by side, so that a
        lifted finger is plain to see."""
        from socialpoint.world.camera import look_at, perspective
        arm = self.arms[robot]
        ahead = arm.to_world(np.array([0.35, 0.0, 0.12]))
        eye = arm.to_world(np.array([0.3, 0.95, 0.22]))
        view = look_at(eye, ahead, np.array([0.0, 0.0, 1.0]))
        w, h = size
        proj = perspective(45.0, w / h, 0.05, 5.0)
        return self.sim.camera_image(width=w, height=h, view=view, projection=proj)

    def close(self) -> None:
        """Release the physics client."""
        self.sim.close()
        self.built = False

    def __getstate__(self) -> dict[str, Any]:
        """A copy (pickle, deepcopy) holds no physics client (:class:`Sim`): it is unbuilt,
        and its scene is built again at its next reset."""
        state = self.__dict__.copy()
        state["built"] = False
        return state


def _generator(seq: np.random.SeedSequence) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(seq))


__all__ = ["World", "StepReport", "HAND_RADIUS", "NoSpotError"]
