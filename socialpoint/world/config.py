"""Frozen configuration of the shared table: arms, cameras, objects, humans.

All lengths are in metres, angles in degrees unless a name ends in ``_rad``,
durations in seconds of simulated time. Every config validates itself in
``__post_init__`` and raises ``ValueError`` naming the offending value (``TypeError`` for a
flag that is not a boolean, a part of a ``WorldConfig`` that is not its config, a seating
that is not a list of seats).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from socialpoint.contract import MAX_MOTOR_FIELDS, OBJECT_KINDS
from socialpoint.validation import (
    MAX_EPISODE_LENGTH,
    flag,
    integer,
    integer_problem,
    number,
    probability,
)
from socialpoint.vocabulary import DEFAULT_VOCABULARY, REQUEST, Vocabulary

VISION_BACKENDS = ("project", "render")
#: The least lift (degrees) of a finger that a human judges a point (``judge_pointing``).
POINTING_MIN_LIFT_DEG = 3.0


def joint_grid_size(lo: float, hi: float, step: float) -> int:
    """How many joint angles :func:`joint_grid` has."""
    return int(math.floor((hi - lo) / step + 1e-9)) + 1


def joint_grid(lo: float, hi: float, step: float) -> list[float]:
    """Joint angles from ``lo`` to ``hi`` (degrees) in ``step`` increments (``hi`` itself
    where the range is a whole number of steps)."""
    return [lo + i * step for i in range(joint_grid_size(lo, hi, step))]


def _positive(name: str, value: float) -> None:
    number(name, value, positive=True)


def _non_negative_int(name: str, value: int) -> None:
    integer(name, value, lo=0)


def _probability(name: str, value: float) -> None:
    probability(name, value)


@dataclass(frozen=True, kw_only=True)
class ArmConfig:
    """The paper's arm (§III, §IV.F, Fig. 5) on a 2-D manifold over the table.

    Joint 1 (yaw, vertical axis at the shoulder) and joint 2 (elbow yaw) move
    the finger over the table plane in ``step_deg`` increments; joint 3 (lift,
    horizontal axis at the shoulder) raises the straight arm along a vertical
    arc and is usable only at the outer limit of the two-joint envelope
    (elbow straight).

    Attributes:
        upper_length: Shoulder-to-elbow link length (m).
        fore_length: Elbow-to-finger link length (m).
        shoulder_height: Height of the shoulder axis above the table top (m).
        finger_length: Vertical drop from the forearm end to the fingertip centre (m).
        tip_radius: Radius of the fingertip sphere (the end effector) (m).
        step_deg: Joint increment of the motor fields (degrees).
        yaw_range_deg: Inclusive range of joint 1 (degrees, 0 = towards the table centre).
        elbow_range_deg: Inclusive range of joint 2 (degrees, 0 = straight arm): from 0
            (the straight arm the lifted poses, the reach and the pointing judgement are
            at; the elbow bends one way only) to the most folded elbow, at most 180.
        lift_deg: Lift angles of joint 3 available with a straight arm (degrees, in
            [6, 90)): a human judges a finger lifted by less than
            :data:`POINTING_MIN_LIFT_DEG` (3) no point, and actuator noise can halve a lift.
        max_joint_speed: Joint speed limit of the position controller (rad/s).
        motor_force: Maximum motor torque (N m).
        joint_sync: Synchronised point-to-point moves: each joint's speed limit is scaled by
            its share of the largest joint change, so that every joint arrives together and
            the fingertip keeps nearer a straight line (as industrial controllers move);
            False (the default): every joint moves at ``max_joint_speed`` until it arrives.
        straight_moves: A move over the table plane keeps the fingertip on the straight
            line from where it is to the target (waypoints every ``STRAIGHT_STEP`` m on the
            line, solved for the two planar joints and passed without stopping), as a
            Cartesian controller moves; where the line leaves the arm's envelope, and for
            lifted poses, the move is as without. False (the default): joint-space moves.
    """

    upper_length: float = 0.25
    fore_length: float = 0.20
    shoulder_height: float = 0.10
    finger_length: float = 0.085
    tip_radius: float = 0.014
    step_deg: float = 10.0
    yaw_range_deg: tuple[float, float] = (-90.0, 90.0)
    elbow_range_deg: tuple[float, float] = (0.0, 130.0)
    lift_deg: tuple[float, ...] = (10.0, 20.0, 30.0, 40.0)
    max_joint_speed: float = 2.0
    motor_force: float = 40.0
    joint_sync: bool = False
    straight_moves: bool = False

    def __post_init__(self) -> None:
        flag("joint_sync", self.joint_sync)
        flag("straight_moves", self.straight_moves)
        if self.joint_sync and self.straight_moves:
            raise ValueError("joint_sync and straight_moves are two controllers: choose one")
        for name in ("upper_length", "fore_length", "shoulder_height", "finger_length",
                     "tip_radius", "step_deg", "max_joint_speed", "motor_force"):
            _positive(name, getattr(self, name))
        for name in ("yaw_range_deg", "elbow_range_deg"):
            pair = getattr(self, name)
            if not isinstance(pair, tuple | list) or len(pair) != 2:
                raise ValueError(f"{name} must be (low, high), got {pair!r}")
            lo = number(f"{name}[0]", pair[0], lo=-180.0, hi=180.0)
            hi = number(f"{name}[1]", pair[1], lo=-180.0, hi=180.0)
            if not lo <= hi:
                raise ValueError(f"{name} must be (low, high) with low <= high, got {(lo, hi)!r}")
        if self.elbow_range_deg[0] != 0 or not self.elbow_range_deg[1] > 0:
            raise ValueError(f"elbow_range_deg must be (0, most folded > 0): 0 is the straight "
                             f"arm the lifted poses are at, got {self.elbow_range_deg!r}")
        low = 2 * POINTING_MIN_LIFT_DEG
        if not isinstance(self.lift_deg, tuple | list) or any(
                number("lift_deg angle", a) < low or a >= 90.0 for a in self.lift_deg):
            raise ValueError(f"lift_deg must hold angles in [{low:g}, 90) (a human judges a lift "
                             f"below {POINTING_MIN_LIFT_DEG:g} degrees no point, and actuator "
                             f"noise can halve a lift), got {self.lift_deg!r}")
        for name in ("yaw_range_deg", "elbow_range_deg", "lift_deg"):   # (a list: unhashable)
            object.__setattr__(self, name, tuple(getattr(self, name)))
        # counted before any list is made: a step of 0.001 degrees would be 2e10 fields
        try:
            yaws = joint_grid_size(*self.yaw_range_deg, self.step_deg)
            fields = yaws * (joint_grid_size(*self.elbow_range_deg, self.step_deg)
                             + len(self.lift_deg))
        except OverflowError:         # (a step so small its angles are beyond counting)
            fields = math.inf
        if fields > MAX_MOTOR_FIELDS:
            raise ValueError(f"step_deg {self.step_deg!r} makes {fields:,} motor fields (at most "
                             f"{MAX_MOTOR_FIELDS:,})")

    @property
    def reach(self) -> float:
        """Planar reach of the fingertip from the shoulder axis with a straight arm (m)."""
        return self.upper_length + self.fore_length

    @property
    def min_reach(self) -> float:
        """Planar distance of the fingertip from the shoulder with the elbow folded most (m)."""
        e = math.radians(self.elbow_range_deg[1])
        a, b = self.upper_length, self.fore_length
        return math.sqrt(a * a + b * b + 2 * a * b * math.cos(e))


@dataclass(frozen=True, kw_only=True)
class CameraConfig:
    """A robot's camera, above and behind its arm base, looking out over the table.

    Attributes:
        width: Image width (px). The paper's camera gives 780.
        height: Image height (px). The paper's camera gives 580.
        height_above_table: Camera height above the table top (m).
        behind_base: Horizontal distance of the camera behind the arm base (m).
        pitch_deg: Downward tilt of the optical axis below the horizontal (degrees).
        vertical_fov_deg: Vertical field of view (degrees).
        near: Near clipping plane (m).
        far: Far clipping plane (m).
    """

    width: int = 780
    height: int = 580
    height_above_table: float = 0.5
    behind_base: float = 0.12
    pitch_deg: float = 40.0
    vertical_fov_deg: float = 66.0
    near: float = 0.02
    far: float = 5.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            integer(f"camera {name} (px)", getattr(self, name), lo=8, hi=4096)
        for name in ("height_above_table", "vertical_fov_deg", "near", "far"):
            _positive(f"camera {name}", getattr(self, name))
        number("camera behind_base", self.behind_base, lo=0.0)
        if number("camera pitch_deg", self.pitch_deg) <= 0 or self.pitch_deg >= 90:
            raise ValueError(f"camera pitch_deg must be in (0, 90), got {self.pitch_deg!r}")
        if self.vertical_fov_deg >= 180:
            raise ValueError(f"camera vertical_fov_deg must be below 180, got {self.vertical_fov_deg!r}")
        if not self.near < self.far:
            raise ValueError(f"camera near ({self.near}) must be below far ({self.far})")


@dataclass(frozen=True, kw_only=True)
class TableConfig:
    """A round table with evenly spaced seats.

    Eight seats by default: any 1-4 robots with 0-3 humans fit, and the reach of
    robots on neighbouring seats (0.47 m apart) overlaps, so a robot can push an
    object from its neighbour's pointing band into the neighbour's reach (see
    docs/architecture.md, geometry). One robot and one human sit opposite each
    other, as they did at the old four-seat table.

    Attributes:
        radius: Table top radius (m). The top is the plane z = 0.
        seats: Number of seats around the table (robots plus humans must fit).
        base_offset: Distance of an arm base outside the table edge (m).
    """

    radius: float = 0.6
    seats: int = 8
    base_offset: float = 0.02

    def __post_init__(self) -> None:
        _positive("table radius", self.radius)
        integer("table seats", self.seats, lo=1, hi=8)
        number("table base_offset", self.base_offset, lo=0.0)


@dataclass(frozen=True, kw_only=True)
class ObjectsConfig:
    """Objects on the table and how the seeded scenario places them.

    Attributes:
        blocks: Number of cubes (red).
        balls: Number of spheres (blue).
        cylinders: Number of upright cylinders (lime green).
        discs: Number of flat discs (violet), as wide as the others and half as high.
        size: Cube edge, ball diameter, cylinder diameter and height (m).
        mass: Mass of each object (kg).
        p_in_reach: Probability that the scenario places an object in the reach of
            a robot (otherwise beyond its reach, in its pointing band).
        far_reachable_by: A robot whose reach holds every spot drawn beyond another robot's
            reach (at the reset and when a human presents an object), so that it can push
            the object into that robot's reach — a robot teacher beside the student; None:
            a far spot lies in no robot's reach.
    """

    blocks: int = 2
    balls: int = 2
    cylinders: int = 0
    discs: int = 0
    size: float = 0.05
    mass: float = 0.1
    p_in_reach: float = 0.5
    far_reachable_by: int | None = None

    def __post_init__(self) -> None:
        if self.far_reachable_by is not None:
            _non_negative_int("far_reachable_by", self.far_reachable_by)
        for kind, n in (("blocks", self.blocks), ("balls", self.balls),
                        ("cylinders", self.cylinders), ("discs", self.discs)):
            _non_negative_int(kind, n)
        if self.count > 12:
            raise ValueError(f"at most 12 objects fit the table, got {self.count}")
        _positive("object size", self.size)
        _positive("object mass", self.mass)
        _probability("p_in_reach", self.p_in_reach)

    @property
    def count(self) -> int:
        """Total number of objects."""
        return self.blocks + self.balls + self.cylinders + self.discs

    def counts(self) -> tuple[tuple[str, int], ...]:
        """(object kind, how many) in the order the objects are made and named."""
        return (("block", self.blocks), ("ball", self.balls), ("cylinder", self.cylinders),
                ("disc", self.discs))

    def names(self) -> list[str]:
        """The objects' names, ``<kind>_<i>``, in the order they are made."""
        return [f"{kind}_{i}" for kind, n in self.counts() for i in range(n)]


PLACES = ("in_reach", "far")


@dataclass(frozen=True)
class Placement:
    """Where ``World.reset`` puts one object (a value of the reset ``layout``).

    The strings ``"in_reach"`` and ``"far"`` in a layout mean ``Placement("in_reach")``
    and ``Placement("far")``: in robot 0's reach, or beyond it in its pointing band.

    Attributes:
        where: ``"in_reach"`` (in ``robot``'s reach annulus) or ``"far"`` (beyond
            ``robot``'s reach, in its pointing band: where its lifted finger points).
        robot: The robot whose reach or pointing band is meant (index of ``arm_<robot>``).
        reachable_by: Another robot whose reach must hold the object too, with room for
            its finger on every side (the object's centre at least ``World.reach_margin``
            inside its reach annulus), so that it can push the object any way; e.g.
            ``Placement("far", robot=0, reachable_by=1)`` puts an object that arm_0
            points at where arm_1, seated beside it, can push it into arm_0's reach.
            None: no such robot (a far object then lies in no robot's reach).
    """

    where: str = "far"
    robot: int = 0
    reachable_by: int | None = None

    def __post_init__(self) -> None:
        if self.where not in PLACES:
            raise ValueError(f"placement where must be one of {PLACES}, got {self.where!r}")
        _non_negative_int("placement robot", self.robot)
        if self.reachable_by is not None:
            _non_negative_int("placement reachable_by", self.reachable_by)
            if self.reachable_by == self.robot:
                raise ValueError(f"placement reachable_by must be another robot than robot "
                                 f"{self.robot}, got {self.reachable_by!r}")


@dataclass(frozen=True, kw_only=True)
class HumanConfig:
    """Behaviour of the scripted humans (caregivers). Every behaviour is switchable.

    The judgement "this robot is pointing at that object" is made here, by the
    human, from what a human observer sees (finger lifted at the reach limit,
    the eye-fingertip ray passing near an out-of-reach object).

    Attributes:
        present: Put objects in or out of a robot's reach every ``present_every`` steps.
        present_every: Env steps between two presentations (>= 1).
        p_present_in_reach: Probability that a presentation lands in reach.
        fetch: Fetch an object that a robot points at into that robot's reach.
        p_help: Probability that a judged pointing gesture is answered by a fetch.
        help_delay: Seconds of sustained pointing before the human reacts. She times a
            gesture within one env step (its timer starts afresh at every step), so the
            delay must be below ``PhysicsConfig.max_step_time`` (a table refuses one that is
            not: such a caregiver never answers, and every pointing step times out).
        pointing_tolerance_deg: Largest angle between the robot's eye-fingertip ray
            and the ray to the object for the human to judge it as pointed at.
        drop_at: Where a fetched object is put down, in the robot's frame: (fraction
            of the robot's reach, azimuth in degrees). Caregivers put the toy in front
            of the child; ``placement_noise`` scatters it. ``HumanConfig`` itself accepts
            a fraction in [0.1, 0.95] and an azimuth in [-60, 60]; a reset of the world
            also refuses a fraction below ``ArmConfig.min_reach / ArmConfig.reach`` (about
            0.434 with the default arm): a drop the folded arm cannot reach.
        request: Point at an object near a robot to request it, and take it when
            it is pushed towards them.
        p_request: Probability per env step of starting a request when idle.
        request_timeout: Env steps a request waits for the object before giving up.
        speak: Say word tokens (the table's vocabulary): the object's word while fetching
            or requesting, the request word with a request, and fetch X when a robot says
            the request word and X's word.
        shuffle_words: When speaking, name objects with a word drawn at random (her own
            generator) from the words of the kinds on the table, whatever the object — the
            control of stage 5, whose words say nothing of what they name. Without ``speak``
            it changes nothing (a shuffled run's profile before stage 5, when she is silent).
        say_first: Meanings (object kinds, ``"request"``) she says, in the table's
            vocabulary, in the first env step of an episode and does nothing else then (an
            evaluation's spoken probe: a word heard alone, a two-word request); needs
            ``speak``.
        hand_speed: Speed of the kinematic hand (m/s).
        placement_noise: Standard deviation of the noise on where objects are put (m).
        p_present: Probability that she is at her seat, drawn afresh (from her own presence
            generator) every ``presence_every`` env steps while she is idle; away, she is
            out of every camera's view and does nothing.
        p_attending: Probability that, when at her seat, she attends to the table (turned
            towards it, her face in the robots' view); otherwise she is turned away, busy
            with something else, and neither fetches, presents, requests nor answers words.
            Only an attending human acts.
        presence_every: Env steps between two draws of her presence and attention.
        demonstrate: Show a give (paper §IV.E: something for the robots to watch): when
            another attending human's request has waited ``demonstrate_after`` env steps
            unanswered, her hand goes behind the requested object and slides it
            ``demonstrate_push`` metres towards the one who asked, who takes it.
        demonstrate_after: Env steps a request waits before she shows how it is answered.
        demonstrate_push: How far she slides the object towards the requester (m).
        present_through: A robot she asks to present objects (an experimenter with a robot
            teacher): a presentation to another robot goes beyond that robot's reach, where
            this one can push it, and she asks this one for it with her hand waiting on the
            other's side; each time it has come ``TAKE_DISTANCE`` nearer her hand she holds
            it out beyond it again, and once it lies in the other's reach she leaves it
            there (after ``request_timeout`` steps with no push her way she gives up; while
            she waits she judges no pointing). None: she puts presented objects down herself.
        expect_asking: Stage 6's caregiver (the paper's supplementary word): she expects a
            pointing robot to ask. A gesture made while its robot says the request word (in
            the same env step) she answers with ``p_help``, a silent one (or one with other
            words) only with ``p_help_silent``.
        p_help_silent: Probability that she answers a gesture made without the request
            word, when she ``expect_asking``.
        heed_asking: She hears a robot's request word: off, she answers every gesture with
            ``p_help_silent`` when she ``expect_asking`` whatever is said, and fetches on no
            robot's "<request> X" (stage 6's control, in which asking makes no difference).
        p_words_only: The probability that a request she makes is in words only (stage 7's
            caregiver, 0.5; an evaluation's two-word request, 1): she says "<request>
            <kind>" (needs ``speak``) and, instead of holding her hand out to the object,
            holds it out open to the objects in that robot's reach (``REQUEST_STOP`` short
            of their centre, on the line from her seat), pointing at none of them, and says
            it again at every step she waits; she takes the object once it has come
            ``TAKE_DISTANCE`` nearer her open hand (a gesture's request: nearer her seat,
            along the line her hand is held out on). A draw is made only when it is
            strictly between 0 and 1.
        expect_sentences: Stage 7's caregiver (two-word sentences): she expects a robot to
            say what it wants. A robot's "<request> X" she answers by fetching an X beyond
            its reach (``p_help``, with ``speak`` and ``fetch``, as before); a pointing
            gesture, asked or not, only with ``p_help_silent``.
    """

    present: bool = True
    present_every: int = 8
    p_present_in_reach: float = 0.5
    fetch: bool = True
    p_help: float = 1.0
    help_delay: float = 0.2
    pointing_tolerance_deg: float = 8.0
    drop_at: tuple[float, float] = (0.6, 0.0)
    request: bool = False
    p_request: float = 0.1
    request_timeout: int = 4
    speak: bool = False
    shuffle_words: bool = False
    say_first: tuple[str, ...] = ()
    hand_speed: float = 2.0
    placement_noise: float = 0.01
    p_present: float = 1.0
    p_attending: float = 1.0
    presence_every: int = 10
    demonstrate: bool = False
    demonstrate_after: int = 2
    demonstrate_push: float = 0.07
    present_through: int | None = None
    expect_asking: bool = False
    p_help_silent: float = 0.3
    heed_asking: bool = True
    expect_sentences: bool = False
    p_words_only: float = 0.0

    @property
    def comes_and_goes(self) -> bool:
        """Whether her presence or attention is ever drawn (else she is always there and
        attending, and no presence generator is used)."""
        return self.p_present < 1.0 or self.p_attending < 1.0

    def __post_init__(self) -> None:
        for name in ("present", "fetch", "request", "speak", "shuffle_words", "demonstrate",
                     "expect_asking", "heed_asking", "expect_sentences"):
            object.__setattr__(self, name, flag(name, getattr(self, name)))  # (numpy's: bool)
        integer("present_every", self.present_every, lo=1, hi=MAX_EPISODE_LENGTH)
        _probability("p_present_in_reach", self.p_present_in_reach)
        _probability("p_help", self.p_help)
        _probability("p_help_silent", self.p_help_silent)
        _probability("p_request", self.p_request)
        number("help_delay (s)", self.help_delay, lo=0.0, hi=3600.0)
        if not 0 < number("pointing_tolerance_deg", self.pointing_tolerance_deg) < 45:
            raise ValueError(
                f"pointing_tolerance_deg must be in (0, 45), got {self.pointing_tolerance_deg!r}")
        if not isinstance(self.drop_at, tuple | list) or len(self.drop_at) != 2:
            raise ValueError(f"drop_at must be (fraction of reach, azimuth deg), got {self.drop_at!r}")
        frac, az = (number("drop_at fraction", self.drop_at[0]), number("drop_at azimuth", self.drop_at[1]))
        if not 0.1 <= frac <= 0.95 or not -60 <= az <= 60:
            raise ValueError(f"drop_at must be (fraction of reach in [0.1, 0.95], azimuth in "
                             f"[-60, 60] deg), got {self.drop_at!r}")
        object.__setattr__(self, "drop_at", tuple(self.drop_at))     # (a list: unhashable)
        integer("request_timeout", self.request_timeout, lo=1, hi=MAX_EPISODE_LENGTH)
        if not isinstance(self.say_first, tuple) or not all(
                isinstance(m, str) and m for m in self.say_first):
            raise ValueError(f"say_first must be a tuple of meanings, got {self.say_first!r}")
        if len(self.say_first) > 2:             # a human says at most two words a step
            raise ValueError(f"say_first says at most two words (a two-word request), got "
                             f"{self.say_first!r}")
        if self.say_first and not self.speak:
            raise ValueError(f"say_first {self.say_first!r} needs speak = true")
        for m in self.say_first:
            if m not in (*OBJECT_KINDS, REQUEST):
                raise ValueError(f"say_first meaning {m!r} is not an object kind or "
                                 f"{REQUEST!r} (a meaning: {', '.join((*OBJECT_KINDS, REQUEST))})")
        _probability("p_words_only", self.p_words_only)
        if self.p_words_only > 0 and not self.speak:
            raise ValueError(f"p_words_only {self.p_words_only!r} needs speak = true "
                             "(she asks in words only)")
        integer("demonstrate_after", self.demonstrate_after, lo=0, hi=MAX_EPISODE_LENGTH)
        number("demonstrate_push (m)", self.demonstrate_push, lo=0.01, hi=0.5)
        if self.present_through is not None:
            integer("present_through", self.present_through, lo=0, hi=3)
        number("hand_speed", self.hand_speed, positive=True)
        number("placement_noise (m)", self.placement_noise, lo=0.0, hi=1.0)
        _probability("p_present", self.p_present)
        _probability("p_attending", self.p_attending)
        integer("presence_every", self.presence_every, lo=1, hi=MAX_EPISODE_LENGTH)


#: The slowest joint speed the develop CLI, experiment files and ``DevelopConfig`` take
#: (rad/s): the default arm's yaw crosses its 180 degrees in 3.9 s, within an env step's
#: ``PhysicsConfig.max_step_time`` (4 s; :func:`check_arm_speed`).
MIN_ARM_SPEED = 0.8


def check_arm_speed(arm: ArmConfig, physics: PhysicsConfig) -> None:
    """Refuse an arm too slow for an env step to hold its longest move: the step ends at
    ``physics.max_step_time`` wherever the arm is, so a joint that needs longer to cross its
    range at ``arm.max_joint_speed`` would leave such moves unfinished at every try (at
    0.5 rad/s, 47 of 150 steps to random motor fields timed out; none at 2 rad/s).

    Raises:
        ValueError: Naming the speed, the longest travel and the step's limit.
    """
    travel = math.radians(max(arm.yaw_range_deg[1] - arm.yaw_range_deg[0],
                              arm.elbow_range_deg[1] - arm.elbow_range_deg[0]))
    if travel / arm.max_joint_speed >= physics.max_step_time:
        raise ValueError(f"max_joint_speed {arm.max_joint_speed!r} rad/s is too slow: the "
                         f"arm's longest joint travel ({travel:.2f} rad) would take "
                         f"{travel / arm.max_joint_speed:.2f} s, and an env step ends at "
                         f"PhysicsConfig.max_step_time ({physics.max_step_time!r} s) wherever "
                         f"the arm is (at least {travel / physics.max_step_time:.2f} rad/s)")


def check_help_delay(human: HumanConfig, physics: PhysicsConfig) -> None:
    """Refuse a caregiver whose ``help_delay`` no env step lasts: she times a gesture within
    one step (from its start, or from when the arm settled), and a step lasts at most
    ``physics.max_step_time``, so she would never answer and every pointing step would time
    out.

    Raises:
        ValueError: Naming both values.
    """
    if human.help_delay >= physics.max_step_time:
        raise ValueError(f"help_delay {human.help_delay!r} s must be below PhysicsConfig."
                         f"max_step_time ({physics.max_step_time!r} s): she times a gesture "
                         "within one env step, so she would never answer it")


@dataclass(frozen=True, kw_only=True)
class PhysicsConfig:
    """Physics integration and the duration of one env step.

    Attributes:
        timestep: Physics timestep (s).
        min_step_time: Shortest simulated duration of one env step (s).
        max_step_time: Longest simulated duration of one env step (s).
        settle_tolerance: Joint error below which an arm has reached its target (rad).
        check_every: Physics steps between two controller/observer checks.
        sleep_at_rest: Objects that have lain at rest for 2 s of simulated time sleep
            (pybullet's sleeping: frozen where they lie, nearly free to simulate, woken by a
            touch or a move). An object at rest on the table otherwise costs about as much
            to simulate as the arm; False: every object is simulated at every step (the
            physics of runs before 2026-12-23).
        visual_shapes: Bodies are built with visual shapes, which every picture needs (the
            ``render`` vision, ``render()``, frames and videos). False: collision shapes
            alone — the same physics, byte for byte, and a scene about 40% cheaper to build
            at every reset, but nothing to draw (a picture asked of such a world is an
            error). For runs that draw nothing.
    """

    timestep: float = 1.0 / 240.0
    min_step_time: float = 0.1
    max_step_time: float = 4.0
    settle_tolerance: float = 0.02
    check_every: int = 6
    sleep_at_rest: bool = True
    visual_shapes: bool = True

    def __post_init__(self) -> None:
        for name in ("timestep", "min_step_time", "max_step_time", "settle_tolerance"):
            _positive(name, getattr(self, name))
        if self.min_step_time > self.max_step_time:
            raise ValueError(
                f"min_step_time ({self.min_step_time}) exceeds max_step_time ({self.max_step_time})")
        integer("check_every", self.check_every, lo=1, hi=10_000)
        flag("sleep_at_rest", self.sleep_at_rest)
        flag("visual_shapes", self.visual_shapes)
        if self.max_step_time / self.timestep > 1_000_000:
            raise ValueError(f"max_step_time / timestep must be at most 1,000,000 physics steps, got "
                             f"{self.max_step_time} / {self.timestep}")


#: Image width (px) of the paper's camera (AVT Stingray F-046C, 780 x 580): the width at
#: which :attr:`NoiseConfig.centroid_sd_px` is given.
REFERENCE_WIDTH = 780
#: Image height (px) of the paper's camera.
REFERENCE_HEIGHT = 580


def equivalent_width(width: int, height: int) -> float:
    """The width (px) of a camera of the paper's 780:580 aspect whose pixels span the same
    angle as this one's: what pixel sizes given "at 780 px" scale with. The field of view is
    vertical (:attr:`CameraConfig.vertical_fov_deg`), so the height sets a pixel's angle: the
    width itself at the paper's aspect, else ``height * 780 / 580``."""
    if width * REFERENCE_HEIGHT == height * REFERENCE_WIDTH:
        return width
    return height * REFERENCE_WIDTH / REFERENCE_HEIGHT


@dataclass(frozen=True, kw_only=True)
class NoiseConfig:
    """How far the world departs from its ideal, noise-free self (docs/architecture.md, Noise).

    Every field at 0 (the default, :meth:`ideal`) is the deterministic world: nothing is
    drawn and every byte is as without noise. :meth:`realistic` gives magnitudes of the
    order the paper's hardware shows (a real arm, a real camera, a human caregiver); the
    docs justify each. Draws come from children of the episode's seed (``World.reset``).

    Attributes:
        joint_sd_deg: Standard deviation (degrees) of the error with which a commanded
            shoulder-yaw and elbow angle lands, drawn afresh for every motor command
            (backlash, dead-band). Noisy targets are clipped to the joint ranges (the
            range ends are hard stops: a straight arm cannot bend the wrong way).
        lift_sd_deg: The same for the lift joint, applied only to lifted (pointing)
            poses: noise never lifts a planar pose, and a lifted pose stays lifted.
        friction_spread: Every object's friction coefficients (lateral, rolling,
            spinning) are scaled per episode by a factor drawn uniformly from
            [1 - spread, 1 + spread].
        mass_spread: Every object's mass is scaled per episode by a factor drawn
            uniformly from [1 - spread, 1 + spread].
        centroid_sd_px: Standard deviation of the Gaussian jitter of every detection's
            pixel centroid, per axis, in pixels at :data:`REFERENCE_WIDTH` (780 px) and
            scaled with the image width: the same angle at any resolution (at another
            aspect, with :func:`equivalent_width`, as the field of view is vertical).
        centroid_quantum_px: Detections are reported on a grid of this many pixels at any
            resolution (1: whole pixels, the centre of the pixel the centroid falls in;
            0: not quantised). Fixed in pixels, so a lower resolution loses precision.
        p_missed: Probability that a detection is missing from a step's observation.
        reaction_sd_log: Standard deviation of the logarithm of the caregiver's reaction
            delay: per judged gesture the delay is ``help_delay * exp(N(0, sd))``
            (log-normal with median ``help_delay``).
        p_misjudge: Probability that the caregiver misreads a judged pointing gesture:
            she fetches the other object nearest to the one pointed at (one beyond the
            robot's reach), or, if there is none, does not notice the gesture at all.
    """

    joint_sd_deg: float = 0.0
    lift_sd_deg: float = 0.0
    friction_spread: float = 0.0
    mass_spread: float = 0.0
    centroid_sd_px: float = 0.0
    centroid_quantum_px: float = 0.0
    p_missed: float = 0.0
    reaction_sd_log: float = 0.0
    p_misjudge: float = 0.0

    def __post_init__(self) -> None:
        number("noise joint_sd_deg", self.joint_sd_deg, lo=0.0, hi=10.0)
        number("noise lift_sd_deg", self.lift_sd_deg, lo=0.0, hi=5.0)
        number("noise friction_spread", self.friction_spread, lo=0.0, hi=0.9)
        number("noise mass_spread", self.mass_spread, lo=0.0, hi=0.9)
        number("noise centroid_sd_px", self.centroid_sd_px, lo=0.0, hi=50.0)
        number("noise centroid_quantum_px", self.centroid_quantum_px, lo=0.0, hi=20.0)
        probability("noise p_missed", self.p_missed)
        number("noise reaction_sd_log", self.reaction_sd_log, lo=0.0, hi=2.0)
        probability("noise p_misjudge", self.p_misjudge)

    @classmethod
    def ideal(cls) -> NoiseConfig:
        """The deterministic world: no noise anywhere (every byte as without noise)."""
        return cls()

    @classmethod
    def realistic(cls) -> NoiseConfig:
        """Magnitudes of the order of the paper's robot, camera and caregiver (justified in
        docs/architecture.md, Noise)."""
        return cls(joint_sd_deg=0.25, lift_sd_deg=0.25, friction_spread=0.2, mass_spread=0.1,
                   centroid_sd_px=1.0, centroid_quantum_px=1.0, p_missed=0.01,
                   reaction_sd_log=0.3, p_misjudge=0.05)

    @classmethod
    def named(cls, profile: str | NoiseConfig) -> NoiseConfig:
        """The noise of a profile name (one of :data:`NOISE_PROFILES`), or ``profile`` itself
        if it is a :class:`NoiseConfig`.

        Raises:
            ValueError: An unknown profile name.
        """
        if isinstance(profile, NoiseConfig):
            return profile
        if not isinstance(profile, str) or profile not in NOISE_PROFILES:
            raise ValueError(f"noise must be a NoiseConfig or one of the profiles "
                             f"{', '.join(map(repr, NOISE_PROFILES))}, got {profile!r}")
        return getattr(cls, profile)()

    @property
    def actuators(self) -> bool:
        """Whether commanded joint angles land with an error."""
        return self.joint_sd_deg > 0 or self.lift_sd_deg > 0

    @property
    def dynamics(self) -> bool:
        """Whether object friction and mass vary from episode to episode."""
        return self.friction_spread > 0 or self.mass_spread > 0

    @property
    def detections(self) -> bool:
        """Whether detections jitter, are quantised or go missing."""
        return self.centroid_sd_px > 0 or self.centroid_quantum_px > 0 or self.p_missed > 0

    @property
    def caregiver(self) -> bool:
        """Whether the caregiver's reaction delay varies or she misjudges gestures."""
        return self.reaction_sd_log > 0 or self.p_misjudge > 0

    @property
    def is_ideal(self) -> bool:
        """True when nothing is noisy."""
        return not (self.actuators or self.dynamics or self.detections or self.caregiver)


#: Named noise profiles (``parallel_env(noise=NAME)``, ``DevelopConfig(world=NAME)``).
NOISE_PROFILES = ("ideal", "realistic")


@dataclass(frozen=True, kw_only=True)
class WorldConfig:
    """Everything that defines a table scene.

    Attributes:
        robots: Number of robot arms (1-4).
        humans: Number of scripted humans (0-3).
        seating: Seat index of every participant, robots first then humans; None
            seats robots and humans alternately around the table.
        vision: Vision backend, ``"project"`` (analytic) or ``"render"`` (OpenCV on images).
        max_utterance: Token slots in a robot's utterance and in what a robot hears.
        noise: Actuator, object-dynamics, detection and caregiver noise, or the name of a
            profile in :data:`NOISE_PROFILES` (default: :meth:`NoiseConfig.realistic`, the
            paper's robot; ``"ideal"`` / :meth:`NoiseConfig.ideal` for the deterministic
            world).
        vocabulary: The words the humans speak and understand, and their token ids
            (default: ``socialpoint/data/vocabulary.toml``).
        presence_cues: The humans' bodies are coloured, and each wears a face on a head
            that turns, so that the robots' cameras see who is at a seat (``body``) and
            who attends to the table (``face``, seen only while she is turned towards it);
            off: grey bodies that no camera detects (the tables before presence existed).
    """

    robots: int = 1
    humans: int = 1
    seating: tuple[int, ...] | None = None
    vision: str = "project"
    max_utterance: int = 2
    arm: ArmConfig = field(default_factory=ArmConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    table: TableConfig = field(default_factory=TableConfig)
    objects: ObjectsConfig = field(default_factory=ObjectsConfig)
    human: HumanConfig = field(default_factory=HumanConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    noise: NoiseConfig = field(default_factory=lambda: NoiseConfig.realistic())
    vocabulary: Vocabulary = DEFAULT_VOCABULARY
    presence_cues: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.vocabulary, Vocabulary):
            raise TypeError(f"vocabulary must be a Vocabulary, got {self.vocabulary!r}")
        for name, kind in (("arm", ArmConfig), ("camera", CameraConfig), ("table", TableConfig),
                           ("objects", ObjectsConfig), ("human", HumanConfig),
                           ("physics", PhysicsConfig)):
            if not isinstance(getattr(self, name), kind):
                article = "an" if kind.__name__[0] in "AEIOU" else "a"
                raise TypeError(f"{name} must be {article} {kind.__name__}, got "
                                f"{getattr(self, name)!r}")
        integer("robots", self.robots, lo=1, hi=4)
        integer("humans", self.humans, lo=0, hi=3)
        check_help_delay(self.human, self.physics)
        check_arm_speed(self.arm, self.physics)
        for name, helper in (("far_reachable_by", self.objects.far_reachable_by),
                             ("present_through", self.human.present_through)):
            if helper is not None and helper >= self.robots:
                raise ValueError(f"{name} must be one of the {self.robots} robots "
                                 f"(0-{self.robots - 1}), got {helper!r}")
        if self.vision not in VISION_BACKENDS:
            raise ValueError(f"unknown vision backend {self.vision!r}; choose one of {VISION_BACKENDS}")
        if self.vision == "render" and not self.physics.visual_shapes:
            raise ValueError("vision='render' draws the robots' images: it needs "
                             "PhysicsConfig(visual_shapes=True), got visual_shapes=False")
        n = self.robots + self.humans
        if n > self.table.seats:
            raise ValueError(
                f"{self.robots} robots + {self.humans} humans = {n} participants do not fit "
                f"{self.table.seats} seats; pass seats={n} (a TableConfig(seats={n})) or fewer agents")
        if self.seating is not None:
            if isinstance(self.seating, str | bytes | Mapping) or not isinstance(
                    self.seating, Iterable):
                raise TypeError(f"seating must list the seat indices (robots then humans), "
                                f"got {self.seating!r}")
            seats = tuple(self.seating)
            if len(seats) != n:
                raise ValueError(f"seating must list {n} seats (robots then humans), got {seats!r}")
            for s in seats:
                if integer_problem(s, lo=0, hi=self.table.seats - 1):
                    raise ValueError(f"seat {s!r} is not a seat of a {self.table.seats}-seat "
                                     f"table (an integer in [0, {self.table.seats - 1}])")
            seats = tuple(int(s) for s in seats)
            object.__setattr__(self, "seating", seats)
            if len(set(seats)) != len(seats):
                raise ValueError(f"seating puts two participants on one seat: {seats!r}")
        integer("max_utterance", self.max_utterance, lo=1, hi=8)
        flag("presence_cues", self.presence_cues)
        # A profile name is taken for its NoiseConfig (an unknown one raises ValueError).
        object.__setattr__(self, "noise", NoiseConfig.named(self.noise))

    def seat_assignment(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """Seats of the robots and of the humans.

        Returns:
            (robot_seats, human_seats), seat indices around the table.
        """
        if self.seating is not None:
            seats = tuple(self.seating)
            return seats[: self.robots], seats[self.robots :]
        # Alternate robots and humans so each robot has a caregiver beside or opposite it.
        order: list[str] = []
        r, h = self.robots, self.humans
        while r or h:
            if r:
                order.append("r")
                r -= 1
            if h:
                order.append("h")
                h -= 1
        # Spread the participants over the seats as evenly as possible.
        n_seats = self.table.seats
        positions = [round(i * n_seats / len(order)) % n_seats for i in range(len(order))]
        robot_seats = tuple(p for p, kind in zip(positions, order, strict=True) if kind == "r")
        human_seats = tuple(p for p, kind in zip(positions, order, strict=True) if kind == "h")
        return robot_seats, human_seats
