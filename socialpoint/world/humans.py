"""Scripted humans: a visible kinematic hand and seeded, composable behaviours.

Behaviours (each switchable in :class:`~socialpoint.world.config.HumanConfig`):

* **present** — put an object in or out of a robot's reach;
* **fetch** — watch the robots the way a human observer would; when a robot's
  finger is lifted at the reach limit and its eye-fingertip ray passes near an
  out-of-reach object, then (with probability ``p_help``, after ``help_delay``)
  carry that object into the robot's reach — out of the pointing robot's reach is all she
  asks of it: an object another robot could reach is fetched too, as a human would hand
  over what is pointed at wherever it lies;
* **request** — point at an object near a robot (and say the request word and the
  object's word, "<request> <kind>", when speaking) and take it as soon as it is pushed
  towards the human (within the same env step: she watches continuously; "towards" from
  where it lay when her hand arrived), putting it away in her lap, out of every camera's
  view, until she presents it again; unanswered, she gives up within her last waiting step,
  her hand home before the robots look again;
* **speak** — say the object's word while fetching it; fetch X when a robot says
  "<request> X". Words come from the table's vocabulary (``WorldConfig.vocabulary``,
  :mod:`socialpoint.vocabulary`): she means object kinds and the request, and says
  whatever words the vocabulary gives them;
* **expect_asking** — stage 6's caregiver: she answers a gesture made while its robot says
  the request word with ``p_help``, a silent one only with ``p_help_silent`` (with
  ``heed_asking`` off she hears no robot's words: every gesture ``p_help_silent``);
* **expect_sentences** — stage 7's: she answers "<request> X" by fetching X (``p_help``),
  any gesture only with ``p_help_silent``;
* **words only** (``p_words_only``, the share of her requests; 1 for an evaluation's) — she
  requests in words alone, "<request> <kind>", her open hand held out to the objects in
  the robot's reach (short of their centre), pointing at none: only the words say which
  she wants, and she says them again at every step she waits (a gesture stays; words
  are gone once said); she takes it once it has come ``TAKE_DISTANCE`` nearer her open
  hand.

Presence (``HumanConfig.p_present``, ``p_attending``, ``presence_every``): she comes and
goes, and looks at the table or away, on a schedule drawn from her own presence generator
while she is idle; away she is out of every camera's view, and only while she is at her
seat *and* attending does she do anything above. On a table that shows presence
(``WorldConfig.presence_cues``) her body is coloured and her head wears a face, turned
towards the table while she attends and away from it otherwise, so that what the robots'
cameras see of her (``body``, ``face``) is all they can know of it.

With caregiver noise (``NoiseConfig.reaction_sd_log``, ``p_misjudge``) the delay before
the human reacts to a gesture is drawn per gesture (log-normal, median ``help_delay``)
and now and then she misreads what is pointed at; ``judged_pointing`` events then say
so (``reaction_delay``, ``misjudged``, ``fetches``). A misread gesture is answered by
fetching the other object nearest to the one pointed at beyond the robot's reach or, with
none, not at all (she does not notice it): its event says ``helps`` false, ``fetches``
None. ``helps`` is always whether she answers the gesture.

The judgement "this robot is pointing at that object" (:func:`judge_pointing`)
lives here, in the human, and never in anything a robot runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from socialpoint.seating import HUMAN_OUTSET, TORSO_SIZE, box_corners, torso_box
from socialpoint.vocabulary import REQUEST
from socialpoint.world.config import POINTING_MIN_LIFT_DEG, HumanConfig, NoiseConfig
from socialpoint.world.scene import (
    BODY_CUE_RGBA,
    BODY_RGBA,
    FACE_RGBA,
    HAND_RGBA,
    TableObject,
    seat_pose,
)
from socialpoint.world.sim import GROUP_GHOST

if TYPE_CHECKING:
    from socialpoint.world.world import World

HAND_RADIUS = 0.03
#: How much nearer to the requester (m, table plane) a requested object must come for her
#: to take it.
TAKE_DISTANCE = 0.04
#: How far short of a requested object (m, table plane) her hand stops.
REQUEST_STOP = 0.12
#: How far (m) from where it should wait her hand may be, once arrived, before she holds it
#: out again (the object moved while her hand was on its way).
REAIM_DISTANCE = 0.01
#: Height (m) of a taken object in the requester's lap: below the table top, where no
#: camera sees it (``World.entities`` skips objects below -0.2 m).
LAP_HEIGHT = -0.3
#: How far a carried object's bottom stays above the top of the tallest object on the table
#: while she carries it across (m).
CARRY_CLEARANCE = 0.02
#: Height of her hand above the centre of the object she carries (m).
HOLD_ABOVE = 0.03
#: Where the body, head and hand of a human who is away are kept (m, world): beyond every
#: camera's far plane.
AWAY = np.array([0.0, 0.0, -20.0])
#: A presence-showing body (``WorldConfig.presence_cues``): torso (depth, width, height, m;
#: its top 0.2 m above the table), head radius and height of its centre (m), and the face
#: (thickness, width, height, m) on the head's front.
HEAD_RADIUS, HEAD_HEIGHT = 0.08, 0.27
FACE_SIZE = (0.01, 0.08, 0.05)
#: The grey body of a table that does not show presence: torso size (m), the height of its
#: centre, head radius and the height of its centre (m).
PLAIN_BODY = ((0.18, 0.36, 0.5), 0.05, 0.09, 0.42)


def judge_pointing(world: World, robot: int, *, tolerance_deg: float) -> TableObject | None:
    """What a human observer would say robot ``robot`` is pointing at, if anything.

    A robot points when its finger is lifted at the outer limit of its reach
    (lift joint raised, elbow straight) and the ray from its eye (camera) through
    its fingertip passes within ``tolerance_deg`` of an object beyond its reach.
    The object nearest the ray wins.
    """
    arm = world.arms[robot]
    q = arm.joint_angles()
    if q[2] < math.radians(POINTING_MIN_LIFT_DEG) or abs(q[1]) > math.radians(3.0):
        return None
    cam = world.cameras[robot]
    tip = arm.fingertip_world()
    best, best_angle = None, tolerance_deg
    for obj in world.scene.objects:
        pos = world.scene.position(obj)
        if pos[2] < 0.0 or arm.in_reach(pos[:2], margin=world.reach_margin):
            continue
        angle = cam.ray_angle_deg(tip, pos)
        if angle <= best_angle:
            best, best_angle = obj, angle
    return best


def _carry_height(world: World) -> float:
    """Height of her hand (m) while she carries an object across the table: the carried
    object's bottom ``CARRY_CLEARANCE`` above the top of the tallest object lying there (an
    object's edge; the objects of one table share their size)."""
    size = world.cfg.objects.size
    return size + CARRY_CLEARANCE + size / 2.0 + HOLD_ABOVE


@dataclass
class _Motion:
    """A straight hand movement, optionally carrying an object."""

    target: np.ndarray
    carry: TableObject | None = None
    release: bool = False
    blocking: bool = True


@dataclass
class _Request:
    obj: TableObject
    robot: int
    #: The object's distance from her rest when her hand arrived (None until then); an
    #: ask's: REQUEST_STOP from where her hand waits.
    start_distance: float | None
    steps_left: int
    started: int = 0                   # the env step it was made in
    shown_at: int | None = None        # the env step another human slid it to her in
    shown_by: int | None = None        # the human showing how it is answered
    towards: np.ndarray | None = None  # asked for another robot: where her hand waits (xy)
    for_robot: int | None = None       # asked for another robot: that robot
    open_hand: bool = False            # asked in words only: her hand held out to no object
    said: tuple[str, ...] = ()         # the words she asked with (repeated while she waits)


@dataclass
class _Demonstration:
    """A give another human shows: her hand goes behind the object (one env step), then
    slides it towards the requester (the next)."""

    requester: int
    request: _Request


@dataclass
class HumanState:
    """What a human is doing (kept across env steps)."""

    motions: list[_Motion] = field(default_factory=list)
    request: _Request | None = None
    decided: set[int] = field(default_factory=set)        # robots whose gesture this step is judged
    pointing_time: dict[int, float] = field(default_factory=dict)
    pointing_object: dict[int, str] = field(default_factory=dict)
    pointing_delay: dict[int, float] = field(default_factory=dict)   # with caregiver noise
    demonstration: _Demonstration | None = None
    asked: set[int] = field(default_factory=set)          # robots that said the request word this step
    kept: set[str] = field(default_factory=set)           # objects she took, in her lap

    def objects(self) -> set[str]:
        """The objects that are hers now: in her hand or on its way to it (a fetch, a
        presentation), asked for, or taken and kept in her lap."""
        mine = {m.carry.name for m in self.motions if m.carry is not None} | self.kept
        if self.request is not None:
            mine.add(self.request.obj.name)
        return mine


class ScriptedHuman:
    """A caregiver at a seat with one visible hand.

    Args:
        index: Human index (0-based).
        seat: Seat index at the table.
        cfg: Behaviour configuration.
        rng: This human's own random generator (a child of the env's seed tree).
        noise: The world's noise (its caregiver part applies here).
        noise_rng: This human's caregiver-noise generator (None: no caregiver noise).
        presence_rng: This human's presence generator (None: always there, attending;
            required when ``cfg.comes_and_goes``).
        words_rng: The generator her shuffled words are drawn from (required when
            ``cfg.shuffle_words``; her own ``rng`` is left as it would be without them).

    Attributes:
        present: She is at her seat.
        attending: She is at her seat and turned towards the table.
    """

    def __init__(self, *, index: int, seat: int, cfg: HumanConfig,
                 rng: np.random.Generator, noise: NoiseConfig | None = None,
                 noise_rng: np.random.Generator | None = None,
                 presence_rng: np.random.Generator | None = None,
                 words_rng: np.random.Generator | None = None) -> None:
        if cfg.comes_and_goes and presence_rng is None:
            raise ValueError(f"human {index}: a human who comes and goes (p_present "
                             f"{cfg.p_present}, p_attending {cfg.p_attending}) needs a "
                             "presence generator")
        self.index = index
        self.seat = seat
        self.cfg = cfg
        self.rng = rng
        self.noise = noise or NoiseConfig()
        self.noise_rng = noise_rng
        self.presence_rng = presence_rng if cfg.comes_and_goes else None
        if cfg.shuffle_words and words_rng is None:
            raise ValueError(f"human {index}: a human who shuffles her words needs a words "
                             "generator")
        self.words_rng = words_rng if cfg.shuffle_words else None
        self.hand = -1
        self.state = HumanState()
        self.rest = np.zeros(3)
        self.hand_pos = np.zeros(3)
        self.said: list[str] = []
        self.present = True
        self.attending = True
        self._torso = self._head = self._face = -1
        self._seat_xy = np.zeros(2)
        self._heading = 0.0
        self._turn: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0)
        self._torso_at = self._head_at = (0.0, 0.0, 0.0)

    # -- building -----------------------------------------------------------------

    def build(self, world: World) -> None:
        """Create the body (torso, head: visual only) and the kinematic hand; draw whether
        she is there and attending at the episode's start."""
        sim = world.sim
        xy, heading = seat_pose(world.cfg.table, self.seat, HUMAN_OUTSET)
        self._seat_xy, self._heading = xy, heading
        self._turn = turn = tuple(sim.quaternion_from_euler((0, 0, heading)))
        cues = world.cfg.presence_cues
        torso_size, torso_z, head_radius, head_z = (
            (TORSO_SIZE, 0.0, HEAD_RADIUS, HEAD_HEIGHT) if cues else PLAIN_BODY)
        self._torso_at = (xy[0], xy[1], torso_z)
        self._head_at = (xy[0], xy[1], head_z)
        self._torso = sim.add_body("box", torso_size, position=self._torso_at,
                                   rgba=BODY_CUE_RGBA if cues else BODY_RGBA, collide=False,
                                   orientation=turn)
        self._head = sim.add_body("sphere", (head_radius,), position=self._head_at,
                                  rgba=BODY_RGBA, collide=False)
        if cues:
            self._face = sim.add_body("box", FACE_SIZE, position=tuple(self.face_position()),
                                      rgba=FACE_RGBA, collide=False, orientation=turn)
        edge, _ = seat_pose(world.cfg.table, self.seat, -0.05)
        self.rest = np.array([edge[0], edge[1], 0.14])
        self.hand_pos = self.rest.copy()
        self.hand = sim.add_body("sphere", (HAND_RADIUS,), position=tuple(self.rest),
                                 rgba=HAND_RGBA, collide=False, group=GROUP_GHOST, mask=GROUP_GHOST)
        self.state = HumanState()
        self.present = self.attending = True
        if self.presence_rng is not None:
            self._draw_presence(world, start=True)

    # -- presence -------------------------------------------------------------------

    def face_position(self) -> np.ndarray:
        """Centre of her face (world, m), on the front of her head, towards the table (while
        she looks away it is not seen: its body is put away, beyond every camera)."""
        d = np.array([math.cos(self._heading), math.sin(self._heading)])
        xy = self._seat_xy + d * (HEAD_RADIUS + FACE_SIZE[0] / 2)
        return np.array([xy[0], xy[1], HEAD_HEIGHT])

    def face_corners(self) -> np.ndarray:
        """The corners (world, m; (8, 3)) of her face."""
        return box_corners(self.face_position(), FACE_SIZE, self._heading)

    def body_position(self) -> np.ndarray:
        """Centre of the part of her torso above the table (world, m)."""
        return np.array([self._seat_xy[0], self._seat_xy[1], TORSO_SIZE[2] / 4])

    def body_corners(self) -> np.ndarray:
        """The corners (world, m; (8, 3)) of the part of her torso above the table."""
        return torso_box(self.body_position(), self._heading)

    @property
    def attends(self) -> bool:
        """She is at her seat and attending to the table (only then does she act)."""
        return self.present and self.attending

    def _draw_presence(self, world: World, *, start: bool = False) -> None:
        """Draw whether she is at her seat and attending (two draws, always both), and put
        her body, head, face and hand where that says (``start``: the episode's first
        draw, at her build)."""
        assert self.presence_rng is not None
        u = self.presence_rng.random(2)
        present = bool(u[0] < self.cfg.p_present)
        attending = present and bool(u[1] < self.cfg.p_attending)
        if (present, attending) == (self.present, self.attending) and not start:
            return
        was_present = self.present
        self.present, self.attending = present, attending
        if not start:
            world.log_event("presence", human=self.index, present=present, attending=attending)
        sim = world.sim
        if not present:
            self.state.motions.clear()
            if self.state.demonstration is not None:       # she leaves without showing it
                self.state.demonstration.request.shown_by = None
                self.state.demonstration = None
            self.hand_pos = self.rest.copy()
            for body in (self._torso, self._head, self._face, self.hand):
                if body >= 0:
                    sim.move_body(body, AWAY)
            return
        if not was_present:
            sim.move_body(self.hand, self.hand_pos)
        sim.move_body(self._torso, self._torso_at, self._turn)
        sim.move_body(self._head, self._head_at)
        if self._face >= 0:            # turned away, her face is seen from no seat at all
            sim.move_body(self._face, self.face_position() if attending else AWAY, self._turn)

    def end_step(self, world: World, step: int) -> None:
        """At the end of env step ``step``: every ``presence_every`` steps, while she is idle
        (no blocking movement, no request waiting), draw her presence and attention for the
        steps that follow (so what a robot sees after a step is what holds while it acts)."""
        if self.presence_rng is None or (step + 1) % self.cfg.presence_every:
            return
        st = self.state
        if (st.request is not None or st.demonstration is not None
                or any(m.blocking for m in st.motions)):
            return
        self._draw_presence(world)

    @property
    def busy(self) -> bool:
        """True while a blocking movement (a fetch, a presentation, a take) is under way,
        or while the human is watching a gesture it has not yet answered."""
        st = self.state
        return (any(m.blocking for m in st.motions)
                or any(r not in st.decided for r in st.pointing_time))

    # -- per env step ---------------------------------------------------------------

    def begin_step(self, world: World, step: int, heard: list[tuple[int, list[str]]]) -> None:
        """Decide at the start of an env step: answer words, present objects, requests.

        Args:
            world: The world.
            step: Env step index within the episode.
            heard: (robot index, words) said by each robot with its action of this step
                (heard before the arms move).
        """
        st = self.state
        st.decided.clear()
        st.pointing_time.clear()
        st.pointing_object.clear()
        st.pointing_delay.clear()
        self.said = []
        cfg = self.cfg
        vocabulary = world.cfg.vocabulary
        st.asked = {robot for robot, words in heard
                    if cfg.heed_asking and any(vocabulary.meaning(w) == REQUEST for w in words)}
        if not self.attends:
            return                              # away, or busy with something else
        if step == 0 and cfg.say_first:
            self._say(world, *cfg.say_first)    # a spoken probe, and nothing else now
            return
        if any(m.blocking for m in st.motions):
            return
        if st.request is not None:
            self._continue_request(world, step)
            if any(m.blocking for m in st.motions) or st.request is not None:
                return
        if cfg.demonstrate and self._demonstrate(world, step):
            return
        if cfg.speak and cfg.fetch and cfg.heed_asking:
            for robot, words in heard:
                meant = [vocabulary.meaning(w) for w in words]
                if REQUEST in meant:
                    kinds = [m for m in meant if m is not None and m != REQUEST]
                    if kinds and self.rng.random() < cfg.p_help:
                        obj = self._far_object_of_kind(world, robot, kinds[0])
                        if obj is not None:
                            self._fetch(world, robot, obj)
                            return
        if cfg.present and step % cfg.present_every == 0:
            self._present(world, step)
            if any(m.blocking for m in st.motions):
                return
        if cfg.request and self.rng.random() < cfg.p_request:
            self._start_request(world, step)

    def tick(self, world: World, dt: float) -> None:
        """Advance by ``dt`` seconds of simulated time: watch robots, move the hand."""
        st = self.state
        cfg = self.cfg
        if not self.present:
            return
        moving = any(m.blocking for m in st.motions)
        if not self.attending:
            self._move(world, dt)
            return
        if st.request is not None and not moving and st.request.shown_at is None:
            self._take_if_given(world)
            moving = any(m.blocking for m in st.motions)
        if cfg.fetch and not moving and st.request is None:
            for robot in range(len(world.arms)):
                if robot in st.decided or not world.arms[robot].settled:
                    continue
                obj = judge_pointing(world, robot, tolerance_deg=cfg.pointing_tolerance_deg)
                if obj is not None and obj.name in self._others(world):
                    obj = None                         # another human has it: not hers to fetch
                if obj is None:
                    st.pointing_time.pop(robot, None)     # a gesture broken off: start over
                    st.pointing_object.pop(robot, None)
                    continue
                if st.pointing_object.get(robot) != obj.name:
                    st.pointing_object[robot] = obj.name
                    st.pointing_time[robot] = 0.0
                    if self.noise_rng is not None:            # a new gesture: its delay
                        st.pointing_delay[robot] = cfg.help_delay * math.exp(
                            self.noise_rng.normal(0.0, self.noise.reaction_sd_log))
                st.pointing_time[robot] += dt
                delay = st.pointing_delay.get(robot, cfg.help_delay)
                if st.pointing_time[robot] >= delay:
                    st.decided.add(robot)
                    helps = bool(self.rng.random() < self._p_help(robot))
                    fetches: TableObject | None = obj
                    if self.noise_rng is None:
                        world.log_event("judged_pointing", human=self.index, robot=robot,
                                        object=obj.name, helps=helps)
                    else:
                        misjudged = bool(self.noise_rng.random() < self.noise.p_misjudge)
                        if misjudged:
                            fetches = self._misread(world, robot, obj)
                            # no other object to take it for: she does not notice it
                            helps = helps and fetches is not None
                        world.log_event("judged_pointing", human=self.index, robot=robot,
                                        object=obj.name, helps=helps, reaction_delay=delay,
                                        misjudged=misjudged,
                                        fetches=None if not helps or fetches is None
                                        else fetches.name)
                    if helps and fetches is not None:
                        self._fetch(world, robot, fetches)
                        break
        self._move(world, dt)
        req = st.request
        if req is not None and req.start_distance is None and not any(
                m.blocking for m in st.motions):
            self._arrive(world, req, world.scene.position(req.obj))   # her hand is there

    def _others(self, world: World) -> set[str]:
        """The objects another human has now (:meth:`HumanState.objects`): she leaves them
        alone — she does not present, fetch, misread or ask for them."""
        out: set[str] = set()
        for h in world.humans:
            if h is not self:
                out |= h.state.objects()
        return out

    def _free_objects(self, world: World) -> list[TableObject]:
        """The episode's objects that no other human has (:meth:`_others`): hers to act on."""
        theirs = self._others(world)
        return [o for o in world.available_objects() if o.name not in theirs]

    def _p_help(self, robot: int) -> float:
        """How likely she answers ``robot``'s gesture: ``p_help``, or ``p_help_silent`` when
        she expects to be asked and it did not say the request word this step, or expects
        to be told what it wants in words."""
        cfg = self.cfg
        if cfg.expect_sentences or (cfg.expect_asking and robot not in self.state.asked):
            return cfg.p_help_silent
        return cfg.p_help

    def _misread(self, world: World, robot: int, obj: TableObject) -> TableObject | None:
        """What a caregiver who misreads a gesture at ``obj`` takes it to point at: the other
        object nearest to ``obj`` beyond the robot's reach, or None (she does not notice)."""
        arm = world.arms[robot]
        here = world.scene.position(obj)
        best, best_d = None, math.inf
        for other in self._free_objects(world):
            if other is obj or world.is_carried(other):
                continue
            pos = world.scene.position(other)
            if pos[2] < 0.0 or arm.in_reach(pos[:2], margin=world.reach_margin):
                continue
            d = float(np.hypot(*(pos[:2] - here[:2])))
            if d < best_d:
                best, best_d = other, d
        return best

    def put_down_targets(self) -> list[np.ndarray]:
        """Where her hand is on its way to put an object down (world xy, m): the spots of
        her pending releases, taken although nothing lies there yet."""
        return [m.target[:2] for m in self.state.motions if m.carry is not None and m.release]

    # -- behaviours -------------------------------------------------------------------
    # -- behaviours -------------------------------------------------------------------

    def _say(self, world: World, *meanings: str) -> tuple[str, ...]:
        """Say the words of ``meanings`` (object kinds, :data:`REQUEST`) in the table's
        vocabulary; the words said (none if she does not speak)."""
        if not self.cfg.speak:
            return ()
        if self.cfg.shuffle_words:                  # the control: words name nothing
            kinds = sorted({o.kind for o in world.scene.objects})
            meanings = tuple(m if m == REQUEST
                             else kinds[int(self.words_rng.integers(len(kinds)))]
                             for m in meanings)
        words = [world.cfg.vocabulary.word(m) for m in meanings]
        self.said.extend(words)
        world.log_event("said", human=self.index, words=words)
        return tuple(words)

    def _drop_point(self, world: World, robot: int) -> np.ndarray:
        """Where to put a fetched object: ``drop_at`` in front of robot ``robot``, or the
        nearest free spot around it."""
        arm = world.arms[robot]
        frac, az_deg = self.cfg.drop_at
        r, az = frac * arm.cfg.reach, math.radians(az_deg)
        for ring in range(6):
            offsets = [0.0] if ring == 0 else [ring * 0.2, -ring * 0.2]
            for da in offsets:
                p = arm.to_world(np.array([r * math.cos(az + da), r * math.sin(az + da), 0.0]))[:2]
                if world.free_spot(p):
                    return p
        return p

    #: Placement-noise draws tried for a spot that must keep fitting (:meth:`_pick_and_place`).
    NOISE_TRIES = 10

    def _pick_and_place(self, world: World, obj: TableObject, xy: np.ndarray,
                        fits: Callable[[np.ndarray], bool] | None = None) -> np.ndarray:
        """Carry ``obj`` to ``xy`` (with placement noise) and go home; returns where it is put.

        ``fits``: what the spot was chosen for (in reach or beyond it, free): the noise is
        drawn again until the spot still fits (a presentation beyond the reach never lands
        in it), and after ``NOISE_TRIES`` draws that do not she puts it at ``xy`` itself."""
        xy = np.asarray(xy, dtype=np.float64)
        for _ in range(self.NOISE_TRIES):
            noisy = xy + self.rng.normal(0.0, self.cfg.placement_noise, size=2)
            if fits is None or fits(noisy):
                xy = noisy
                break
        self.state.kept.discard(obj.name)                # out of her lap: in her hand
        pos = world.scene.position(obj)
        above = np.array([pos[0], pos[1], max(pos[2], 0.0) + 0.06])
        z = world.scene.rest_height(obj)
        high = _carry_height(world)
        st = self.state
        st.motions.append(_Motion(above))
        # up, across above every object on the table, and down (not through them)
        st.motions.append(_Motion(np.array([pos[0], pos[1], high]), carry=obj))
        st.motions.append(_Motion(np.array([xy[0], xy[1], high]), carry=obj))
        st.motions.append(_Motion(np.array([xy[0], xy[1], z + HOLD_ABOVE]), carry=obj,
                                  release=True))
        st.motions.append(_Motion(self.rest.copy(), blocking=False))
        return xy

    def _fetch(self, world: World, robot: int, obj: TableObject) -> None:
        drop = self._drop_point(world, robot)
        self._say(world, obj.kind)
        world.log_event("fetch", human=self.index, robot=robot, object=obj.name)
        self._pick_and_place(world, obj, drop)

    def _far_object_of_kind(self, world: World, robot: int, kind: str) -> TableObject | None:
        arm = world.arms[robot]
        for obj in self._free_objects(world):
            pos = world.scene.position(obj)
            # beyond the bare reach, on purpose: a helpful caregiver fetches what is asked
            # for in words where a finger at full stretch might just touch it, while
            # pointing is judged with the margin (judged with the margin here too, stage
            # 6-7 training changes: tried and left out on 2026-12-24)
            if obj.kind == kind and pos[2] > 0 and not arm.in_reach(pos[:2]):
                return obj
        return None

    def _present(self, world: World, step: int) -> None:
        objs = self._free_objects(world)
        if not objs:
            return
        fallen = [o for o in objs if world.scene.position(o)[2] < -0.1]
        pool = fallen or objs                      # put fallen objects back first
        obj = pool[int(self.rng.integers(len(pool)))]
        robot = int(self.rng.integers(len(world.arms)))
        via = self.cfg.present_through
        if via is not None and robot != via:
            self._present_through(world, step, obj, robot, via)
            return
        in_reach = bool(self.rng.random() < self.cfg.p_present_in_reach)
        xy = world.random_spot(self.rng, robot, in_reach=in_reach)
        if xy is None:
            return
        world.log_event("present", human=self.index, robot=robot, object=obj.name,
                        in_reach=in_reach)
        self._pick_and_place(world, obj, xy,
                             lambda p: world.spot_fits(p, robot, in_reach=in_reach))

    def _present_through(self, world: World, step: int, obj: TableObject, robot: int,
                         via: int) -> None:
        """Present ``obj`` to ``robot`` through robot ``via`` (``cfg.present_through``): put
        it beyond ``robot``'s reach where ``via`` can push it, then ask ``via`` for it on
        ``robot``'s behalf — her hand waits ``REQUEST_STOP`` from the object on the side of
        ``robot``'s front (she says the request and the object's word when speaking). Each
        time the object has come ``TAKE_DISTANCE`` nearer her hand she holds her hand out
        ``REQUEST_STOP`` beyond it again, her patience renewed; once it lies in ``robot``'s
        reach she leaves it there. After ``request_timeout`` env steps without it coming
        nearer she gives up. Whether ``via`` pushes is its own doing. With no spot where
        ``via`` can push it she presents nothing (event ``present_skipped``)."""
        xy = world.random_spot(self.rng, robot, in_reach=False, reachable_by=via)
        if xy is None:
            world.log_event("present_skipped", human=self.index, robot=via, to=robot,
                            object=obj.name, reason="no free spot beyond its reach that the "
                                                    "robot asked can push from every side")
            return
        xy = self._pick_and_place(
            world, obj, xy, lambda p: world.spot_fits(p, robot, in_reach=False, reachable_by=via))
        wait = self._beyond(world, xy, robot)
        st = self.state
        # instead of going home after putting it down, her hand goes to wait for the push
        st.motions[-1] = _Motion(np.array([wait[0], wait[1], 0.10]), blocking=True)
        st.request = _Request(obj, via, REQUEST_STOP, self.cfg.request_timeout, started=step,
                              towards=wait, for_robot=robot)
        self._say(world, REQUEST, obj.kind)
        world.log_event("ask_to_present", human=self.index, robot=via, to=robot, object=obj.name)

    @staticmethod
    def _beyond(world: World, xy: np.ndarray, robot: int) -> np.ndarray:
        """Where her hand waits for an object at ``xy`` to be pushed to ``robot``:
        ``REQUEST_STOP`` from it towards the spot in front of ``robot`` (0.6 of its reach)."""
        arm = world.arms[robot]
        front = arm.to_world(np.array([0.6 * arm.cfg.reach, 0.0, 0.0]))[:2]
        d = front - xy
        return xy + d / max(float(np.linalg.norm(d)), 1e-9) * REQUEST_STOP

    def _start_request(self, world: World, step: int) -> None:
        candidates = []
        free = self._free_objects(world)
        for robot, arm in enumerate(world.arms):
            for obj in free:
                pos = world.scene.position(obj)
                if pos[2] > 0 and arm.in_reach(pos[:2]):
                    candidates.append((robot, obj))
        if not candidates:
            return
        robot, obj = candidates[int(self.rng.integers(len(candidates)))]
        p = self.cfg.p_words_only
        words_only = p >= 1.0 or (p > 0.0 and bool(self.rng.random() < p))
        if words_only:
            # an open hand held out to the robot's objects, pointing at none of them: short
            # of the centre of every object she could ask it for
            mine = [world.scene.position(o)[:2] for r, o in candidates if r == robot]
            stop, _ = self._short_of(np.mean(mine, axis=0))
        else:
            stop, _ = self._short_of(world.scene.position(obj))
        self.state.motions.append(_Motion(np.array([stop[0], stop[1], 0.10]), blocking=True))
        self.state.request = _Request(obj, robot, None, self.cfg.request_timeout,
                                      started=step, open_hand=words_only)
        self.state.request.said = self._say(world, REQUEST, obj.kind)
        world.log_event("request", human=self.index, robot=robot, object=obj.name,
                        **({"in_words": True} if words_only else {}))

    def _demonstrate(self, world: World, step: int) -> bool:
        """Show a give to the robots watching (``cfg.demonstrate``): for the first other
        attending human whose request has waited ``demonstrate_after`` env steps, her hand
        goes behind the requested object (seen from the requester) and stops; at her next
        step it slides the object ``demonstrate_push`` towards the requester, who takes it
        at the start of the step after. True if she is showing one."""
        st = self.state
        demo = st.demonstration
        if demo is not None:
            st.demonstration = None
            other = world.humans[demo.requester]
            req = demo.request
            if other.state.request is not req or not other.attends or world.is_carried(req.obj) \
                    or world.scene.position(req.obj)[2] < 0.0:
                # answered, given up or gone meanwhile: her hand goes back
                req.shown_by = None
                st.motions.append(_Motion(self.rest.copy(), blocking=False))
                return False
            pos = world.scene.position(req.obj)
            u = self._towards(pos, other)
            z = world.scene.rest_height(req.obj)
            to = pos[:2] + u * self.cfg.demonstrate_push
            st.motions.append(_Motion(np.array([pos[0], pos[1], z + 0.03])))
            st.motions.append(_Motion(np.array([to[0], to[1], z + 0.03]), carry=req.obj,
                                      release=True))
            st.motions.append(_Motion(self.rest.copy(), blocking=False))
            req.shown_at = step
            world.log_event("demonstrate", human=self.index, requester=demo.requester,
                            object=req.obj.name)
            return True
        for other in world.humans:
            req = other.state.request
            if (other is self or req is None or req.shown_by is not None or not other.attends
                    or world.is_carried(req.obj) or req.for_robot is not None):
                continue
            if step - req.started < self.cfg.demonstrate_after:
                continue
            pos = world.scene.position(req.obj)
            if pos[2] < 0.0:
                continue
            behind = pos[:2] - self._towards(pos, other) * (HAND_RADIUS + 0.05)
            z = world.scene.rest_height(req.obj)
            st.motions.append(_Motion(np.array([behind[0], behind[1], z + 0.05])))
            st.demonstration = _Demonstration(other.index, req)
            req.shown_by = self.index
            return True
        return False

    @staticmethod
    def _towards(pos: np.ndarray, other: ScriptedHuman) -> np.ndarray:
        """Unit vector (table plane) from ``pos`` towards ``other``'s seat edge."""
        d = other.rest[:2] - pos[:2]
        return d / max(float(np.linalg.norm(d)), 1e-9)

    def _take_if_given(self, world: World) -> bool:
        """Take the requested object if it has come ``TAKE_DISTANCE`` nearer to her: her hand
        goes to it and puts it away in her lap, below the table edge (out of view). An ask for
        another robot goes to :meth:`_follow_ask`. True if she took, left or followed it."""
        req = self.state.request
        assert req is not None
        pos = world.scene.position(req.obj)
        if req.for_robot is not None:
            return self._follow_ask(world, req, pos)
        if req.start_distance is None:
            self._arrive(world, req, pos)
            return False
        dist = float(np.linalg.norm(pos[:2] - self._receiver(req)))
        if dist > req.start_distance - TAKE_DISTANCE:
            return False
        world.log_event("took", human=self.index, robot=req.robot, object=req.obj.name)
        self.state.request = None
        self.state.kept.add(req.obj.name)               # hers until she presents it again
        lap, _ = seat_pose(world.cfg.table, self.seat, 0.12)
        st = self.state
        high = _carry_height(world)
        st.motions.append(_Motion(np.array([pos[0], pos[1], max(pos[2], 0.0) + 0.06])))
        st.motions.append(_Motion(np.array([pos[0], pos[1], high]), carry=req.obj))
        st.motions.append(_Motion(np.array([lap[0], lap[1], high]), carry=req.obj))
        st.motions.append(_Motion(np.array([lap[0], lap[1], LAP_HEIGHT + HOLD_ABOVE]),
                                  carry=req.obj))
        # no release: she keeps it (kinematic, out of view) until she presents it again
        st.motions.append(_Motion(self.rest.copy(), blocking=False))
        return True

    def _arrive(self, world: World, req: _Request, pos: np.ndarray) -> None:
        """Her hand has arrived short of the requested object: what counts as "nearer" is
        measured from where the object lies now (a robot may have moved it while her hand
        was on its way), and if it no longer lies ``REQUEST_STOP`` from her hand she holds
        her hand out to it again, that far short of where it is."""
        if req.open_hand:                      # her open hand stays where it is
            req.start_distance = float(np.linalg.norm(pos[:2] - self._receiver(req)))
            return
        stop, req.start_distance = self._short_of(pos)
        if float(np.linalg.norm(stop - self.hand_pos[:2])) > REAIM_DISTANCE:
            self.state.motions.append(_Motion(np.array([stop[0], stop[1], 0.10]), blocking=True))

    def _receiver(self, req: _Request) -> np.ndarray:
        """Where "nearer to her" is measured from (table plane): her seat, or for a request
        in words alone the open hand she holds out to receive it."""
        return self.hand_pos[:2] if req.open_hand else self.rest[:2]

    def _short_of(self, pos: np.ndarray) -> tuple[np.ndarray, float]:
        """Where her hand waits for an object at ``pos`` (``REQUEST_STOP`` short of it on the
        line from her rest; table plane) and the object's distance from her rest (m)."""
        d = pos[:2] - self.rest[:2]
        dist = float(np.linalg.norm(d))
        return self.rest[:2] + d * max(0.0, (dist - REQUEST_STOP) / max(dist, 1e-9)), dist

    def _follow_ask(self, world: World, req: _Request, pos: np.ndarray) -> bool:
        """An ask for another robot (:meth:`_present_through`): once the object lies, on the
        table, in that robot's reach she leaves it there (True); once it has come
        ``TAKE_DISTANCE`` nearer her waiting hand short of it, she holds her hand out
        ``REQUEST_STOP`` beyond it again, her patience renewed (True); else False."""
        if pos[2] < 0.0 or world.is_carried(req.obj):
            return False                       # fallen, or in someone's hand: not pushed
        st = self.state
        assert req.for_robot is not None and req.towards is not None
        if world.arms[req.for_robot].in_reach(pos[:2]):
            world.log_event("presented", human=self.index, robot=req.robot, to=req.for_robot,
                            object=req.obj.name)
            st.request = None
            st.motions.append(_Motion(self.rest.copy(), blocking=False))
            return True
        if float(np.linalg.norm(pos[:2] - req.towards)) > req.start_distance - TAKE_DISTANCE:
            return False
        req.towards = self._beyond(world, pos[:2], req.for_robot)
        req.start_distance = REQUEST_STOP
        req.steps_left = self.cfg.request_timeout
        st.motions = [_Motion(np.array([req.towards[0], req.towards[1], 0.10]), blocking=False)]
        world.log_event("pushed_nearer", human=self.index, robot=req.robot, to=req.for_robot,
                        object=req.obj.name)
        return True

    def settle(self, world: World) -> bool:
        """The world has come to rest at the end of an env step: a request (or an ask) on
        the last step she waits for it, not answered, is given up now and her hand goes home
        within this step, so that what the robots see next is her hand withdrawn — not a hand
        still held out in a step in which she no longer takes anything. True if her hand
        starts moving (the step goes on until it is home)."""
        req = self.state.request
        if (req is None or not self.attends or req.steps_left > 1 or req.shown_at is not None
                or any(m.blocking for m in self.state.motions)):
            return False                      # (a give being shown is taken next step)
        if self._take_if_given(world):
            return any(m.blocking for m in self.state.motions)
        self._end_request(world, req)
        self.state.motions.append(_Motion(self.rest.copy(), blocking=True))
        return True

    def _end_request(self, world: World, req: _Request) -> None:
        to = {} if req.for_robot is None else {"to": req.for_robot}
        world.log_event("request_ended", human=self.index, robot=req.robot,
                        object=req.obj.name, **to)
        self.state.request = None

    def _continue_request(self, world: World, step: int) -> None:
        req = self.state.request
        assert req is not None
        if self._take_if_given(world):
            return
        if req.shown_at is not None and req.shown_at < step:
            req.shown_at = None                # shown, not far enough: watch pushes again
        req.steps_left -= 1
        if req.steps_left <= 0:               # not settled last step (it timed out)
            self._end_request(world, req)
            self.state.motions.append(_Motion(self.rest.copy(), blocking=False))
        elif req.open_hand and req.said:      # asked in words alone: she says it again
            self.said.extend(req.said)
            world.log_event("said", human=self.index, words=list(req.said))

    def _move(self, world: World, dt: float) -> None:
        motions = self.state.motions
        if not motions:
            return                                 # the hand rests where it was put
        budget = self.cfg.hand_speed * dt
        sim = world.sim
        while motions and budget > 0:
            m = motions[0]
            delta = m.target - self.hand_pos
            dist = float(np.linalg.norm(delta))
            if dist <= budget:
                self.hand_pos = m.target.copy()
                budget -= dist
                arrived = True
            else:
                self.hand_pos = self.hand_pos + delta * (budget / dist)
                budget = 0.0
                arrived = False
            if m.carry is not None:
                if not world.is_carried(m.carry):
                    world.set_carried(m.carry, True)
                sim.move_body(m.carry.body, self.hand_pos - np.array([0.0, 0.0, HOLD_ABOVE]))
            if arrived:
                motions.pop(0)
                if m.carry is not None and m.release:
                    world.scene.place(m.carry, self.hand_pos[:2])
                    world.set_carried(m.carry, False)
        sim.move_body(self.hand, self.hand_pos)
