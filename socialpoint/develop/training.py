"""One robot's development with scripted caregivers, stage by stage (the curriculum).

The experimenter's side of LCAS: the student's own controller decides *when* a stage
saturates and its next constraint lifts; the experimenter then arranges the table for
the student's new stage as :data:`socialpoint.curriculum.CURRICULUM` says (stages 1-2:
an empty table and an idle caregiver; stage 3: objects on the table, the caregiver
presents them and fetches what the robot points at — or never fetches, in the
control). What a robot experiences as success is its stage's success signal, computed
from its own observations.

Ground truth read here (from ``infos``) is for the timeline and evaluation only; no
policy ever sees it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from copy import deepcopy
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from socialpoint.agents.agent_file import (
    ADDED_SINCE_VERSION_3,
    ADDED_SINCE_VERSION_4,
    ADDED_SINCE_VERSION_5,
    agent_document,
)
from socialpoint.agents.developmental import DevelopmentalConfig
from socialpoint.agents.persistence import memory_to_dict
from socialpoint.agents.policy import (
    PolicyContext,
    can_save,
    constraints_of,
    lifts_of,
    make_policy,
    memory_of,
    stage_of,
    tally_of,
    with_last_stage,
)
from socialpoint.contract import OBJECT_KINDS
from socialpoint.curriculum import (
    BEHAVIOURS,
    DEFAULT_STAGES,
    LAST_STAGE,
    SUCCESS,
    WORDS_ONLY_SHARE,
    Setup,
    Stage,
    check_held,
    stage,
)
from socialpoint.develop.timeline import Timeline
from socialpoint.env import SocialPointEnv, parallel_env
from socialpoint.seating import seat_beside, sees_body_from, table_seats  # noqa: F401 (re-exported)
from socialpoint.validation import (
    MAX_EPISODE_LENGTH,
    MAX_EVAL_TRIALS,
    MAX_SEED,
    MAX_STEPS,
    MIN_DEVELOP_EPISODE,
    flag,
    integer,
    number,
    one_of,
)
from socialpoint.vocabulary import Vocabulary
from socialpoint.world.config import (
    MIN_ARM_SPEED,
    NOISE_PROFILES,
    ArmConfig,
    HumanConfig,
    ObjectsConfig,
    PhysicsConfig,
    check_help_delay,
)

IDLE = HumanConfig(present=False, fetch=False, request=False, speak=False)

#: A robot seat's policy: (registered policy name, its params).
SeatPolicy = tuple[str, Mapping[str, Any]]


#: Presence fields and their defaults (left out of configs that keep them).
_PRESENCE_DEFAULTS: dict[str, Any] = {"presence": False, "p_present": 1.0, "p_attending": 1.0,
                                      "presence_every": 10}
#: Fields a config written before them does not name, at the values such a config ran with:
#: presence's, stage 4's demonstrations, a robot teacher's presenting and the arm's speed
#: limit (left out of :meth:`DevelopConfig.to_dict` at these values; read so by
#: :meth:`DevelopConfig.from_dict`).
_LATER_DEFAULTS: dict[str, Any] = {**_PRESENCE_DEFAULTS, "demonstrations": True,
                                    "present_through": None, "arm_speed": 2.0,
                                    "shuffle_words": False, "p_help_silent": 0.3,
                                    "heed_asking": True, "sleep_at_rest": False,
                                    "humans_speak": True, "held": (), "straight_moves": False}
#: The same of the developmental agent's config and of its staging.
_AGENT_PRESENCE_DEFAULTS: dict[str, Any] = {"presence_z": 2.0, "watch_weight": 0.0,
                                             "word_goal": 2.0, "word_reliability": 3.0,
                                             "sentence_samples": 60, "straight_ways": False}
#: The developmental agent's fields a config written before them does not name, at the
#: values such a config ran with (read so by :meth:`DevelopConfig.from_dict`; written
#: always): those an agent file of format 3 may lack (``ADDED_SINCE[3]``).
_AGENT_LATER_DEFAULTS: Mapping[str, Any] = {**ADDED_SINCE_VERSION_3, **ADDED_SINCE_VERSION_4,
                                             **ADDED_SINCE_VERSION_5}
_STAGING_PRESENCE_DEFAULTS: dict[str, Any] = {"see_presence": False, "plateau_window": 400,
                                              "plateau_margin": 0.02, "held": ()}


def _without_defaults(d: dict[str, Any], defaults: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k not in defaults or v != defaults[k]}


def agent_params(agent: DevelopmentalConfig) -> dict[str, Any]:
    """A developmental config as params: its fields, presence's left out where they hold
    their defaults (so agent files and reports read as before presence existed)."""
    d = _without_defaults(asdict(agent), _AGENT_PRESENCE_DEFAULTS)
    d["staging"] = _without_defaults(d["staging"], _STAGING_PRESENCE_DEFAULTS)
    return d


def reckoning_its_arm(agent: DevelopmentalConfig, *, straight_moves: bool) -> DevelopmentalConfig:
    """The controller ``agent`` reckoning the ways of its moves as its arm makes them: as
    straight lines in its image (``straight_ways``) when the arm's moves over the table are
    straight (``straight_moves``); else ``agent`` as it is."""
    return replace(agent, straight_ways=True) if straight_moves else agent


@dataclass(frozen=True, kw_only=True)
class HumanProfile:
    """A scripted human's own profile (see :attr:`DevelopConfig.other_humans`).

    Attributes:
        p_help: Probability of fetching what a robot points at.
        help_delay: Seconds of pointing before they react (below ``PhysicsConfig.max_step_time``,
            4 s: she times a gesture within one env step).
        present_every: Steps between two presentations of an object.
        placement_noise: Standard deviation (m) of where they put objects.
        p_present: Probability that they are at their seat (``HumanConfig.p_present``).
        p_attending: Probability that, there, they attend to the table
            (``HumanConfig.p_attending``).
        presence_every: Steps between two draws of their presence and attention.
        behaviours: Which of the behaviours a stage switches on this human takes part in
            (names of ``socialpoint.curriculum.BEHAVIOURS``); None: all of them. An
            experimenter who only shows gives: ``("demonstrate",)``.
    """

    p_help: float = 1.0
    help_delay: float = 0.2
    present_every: int = 6
    placement_noise: float = 0.01
    p_present: float = 1.0
    p_attending: float = 1.0
    presence_every: int = 10
    behaviours: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.behaviours is not None:
            if not isinstance(self.behaviours, tuple) or not all(
                    isinstance(b, str) for b in self.behaviours):
                raise TypeError(f"behaviours must be a tuple of names, got {self.behaviours!r}")
            unknown = sorted(set(self.behaviours) - BEHAVIOURS)
            if unknown:
                raise ValueError(f"unknown behaviour {unknown[0]!r}; choose from "
                                 f"{sorted(BEHAVIOURS)}")
        check_help_delay(HumanConfig(p_help=self.p_help, help_delay=self.help_delay,
                                     present_every=self.present_every,
                                     placement_noise=self.placement_noise,
                                     p_present=self.p_present, p_attending=self.p_attending,
                                     presence_every=self.presence_every),  # validates them
                         PhysicsConfig())                 # (the table develop runs at)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields; presence fields only where they differ from always there and
        attending (profiles written before presence existed read the same)."""
        d = _without_defaults(asdict(self), {**_PRESENCE_DEFAULTS, "behaviours": None})
        if self.behaviours is not None:
            d["behaviours"] = list(self.behaviours)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> HumanProfile:
        """A profile from :meth:`to_dict` output."""
        d = dict(data)
        if d.get("behaviours") is not None:
            d["behaviours"] = tuple(d["behaviours"])
        return cls(**d)


@dataclass(frozen=True, kw_only=True)
class DevelopConfig:
    """A development run.

    Attributes:
        seed: Root seed of the run (env, agent and evaluation generators).
        steps: Agent steps (env steps) of training.
        vision: ``"project"`` or ``"render"``.
        camera: Camera (width, height) in pixels.
        episode_length: Env steps per episode (at least 2: a developmental robot counts a
            step towards its stage at the next step of its episode).
        p_help: Probability that the caregiver fetches what the robot points at.
        help_delay: Seconds of pointing before the caregiver reacts (below
            ``PhysicsConfig.max_step_time``, 4 s: she times a gesture within one env step).
        present_every: Steps between two presentations of an object.
        blocks: Blocks on the table once objects are introduced.
        balls: Balls on the table once objects are introduced.
        cylinders: Cylinders on the table once objects are introduced.
        discs: Discs on the table once objects are introduced.
        eval_trials: Trials per evaluation measure.
        agent: The developmental controller's parameters (the seats' default policy).
        robots: Robots at the table.
        humans: Scripted humans at the table: the first is the caregiver (``p_help``,
            ``help_delay``, ``present_every``, ``placement_noise``); the others follow
            ``other_humans`` or, if it is empty, the caregiver's profile too.
        seats: Seats around the table.
        seating: Seat indices, robots then humans (None: the env's default).
        placement_noise: Standard deviation (m) of where the caregiver puts objects.
        student: Index of the robot the experimenter follows (``arm_<student>``): the table
            is arranged for its stage, and the report is about it.
        stages: Highest stage of the curriculum to develop (the developmental agent's
            ``staging.last_stage``).
        policies: (policy name, params) per robot seat; None: the developmental agent with
            ``agent`` in every seat.
        reach_trials: Trials of ``reach_accuracy`` (each a mapped visual field, none twice);
            None: every field of the motor-vision map once, in a seeded order.
        world: The world's noise profile (``socialpoint.world.config.NOISE_PROFILES``):
            ``"realistic"`` (the default: the paper's robot, camera and caregiver) or
            ``"ideal"`` (noise-free).
        p_request: Probability per step that an idle caregiver who requests (stage 4)
            starts a request.
        joint_sync: The arms move their joints in synchrony, every joint arriving together
            (``ArmConfig.joint_sync``); False: each joint at its speed limit.
        straight_moves: The arms' moves over the table keep the fingertip on a straight
            line (``ArmConfig.straight_moves``, a Cartesian controller). The robot reckons
            the way of its moves as that line only with ``agent=DevelopmentalConfig(
            straight_ways=True)``, which ``develop --straight-moves`` and an experiment
            file's ``straight_moves`` set for it; alone, this changes the arm, not the robot.
        arm_speed: The arms' joint speed limit (rad/s, ``ArmConfig.max_joint_speed``).
        far_reachable_by: A robot whose reach holds every spot drawn beyond another robot's
            reach (``ObjectsConfig.far_reachable_by``: a robot teacher beside the student);
            None: a far spot lies in no robot's reach.
        other_humans: A profile of its own for each human after the caregiver (none, or
            ``humans - 1``); each does what the stage switches on, with its own help
            probability, delay, presentation interval and placement noise.
        vocabulary: The words the humans speak (a
            :class:`~socialpoint.vocabulary.Vocabulary`, e.g. from ``load_vocabulary``);
            None: the default vocabulary (``socialpoint/data/vocabulary.toml``).
        presence: The table shows who is there (``WorldConfig.presence_cues``: bodies and
            faces the cameras see) and developmental robots perceive it from stage 3 on
            (``StagingConfig.see_presence``); the report adds the pointing rates with the
            caregiver attending, looking away and absent.
        p_present: Probability that the caregiver is at her seat (drawn every
            ``presence_every`` steps while she is idle).
        p_attending: Probability that, at her seat, she attends to the table (only then
            does she present, fetch, request or answer words).
        presence_every: Steps between two draws of her presence and attention.
        demonstrations: In stage 4, a human shows how another human's request is answered
            when the robot does not answer it (``HumanConfig.demonstrate``: her hand goes
            behind the object and slides it to the one who asked), for the robot to watch;
            it needs a second human at the table (``humans >= 2``).
        present_through: A robot (not the student) the humans ask to present objects to the
            others (``HumanConfig.present_through``: a robot teacher that presents when the
            experiment asks): an object for another robot is put beyond that robot's reach,
            where this one can push it, and this one is asked for it until the object lies
            in the other's reach or no push has come for a while; None: the humans put
            presented objects down themselves.
        shuffle_words: The humans name objects with words drawn at random from the kinds
            on the table (``HumanConfig.shuffle_words``): stage 5's control, whose words
            say nothing of what they name.
        p_help_silent: From stage 6 the humans expect a pointing robot to ask
            (``HumanConfig.expect_asking``): they answer a gesture made with the request
            word with ``p_help``, a silent one with this.
        heed_asking: The humans hear a robot's request word (off: stage 6's control, in
            which every gesture is answered with ``p_help_silent`` whatever is said).
        sleep_at_rest: Objects at rest sleep in the physics (``PhysicsConfig.sleep_at_rest``:
            frozen where they lie until touched or moved, nearly free to simulate); off: every
            object simulated at every step, the physics of runs made before 2026-12-23 (a
            config or agent file from then, which does not name this field, runs so).
        humans_speak: The humans say words where a stage has them speak (stage 5 on: the
            object's word as they fetch, "<request> <kind>" as they ask); off: they are
            silent, and the only words at the table are the robots' (a saved robot's that
            names what it acts on: ``("saved", {..., "names": True})``).
        held: Input constraints held in force for the developmental robots
            (``StagingConfig.held``): their stage still begins — the experimenter's setup
            and the success signal change as in the run — but the robots never perceive
            what the lift lets in. Stage 4's control holds ``("others",)``.
    """

    seed: int = 0
    steps: int = 2500
    vision: str = "project"
    camera: tuple[int, int] = (780, 580)
    episode_length: int = 60
    p_help: float = 1.0
    help_delay: float = 0.2
    present_every: int = 6
    blocks: int = 1
    balls: int = 1
    cylinders: int = 0
    discs: int = 0
    eval_trials: int = 40
    agent: DevelopmentalConfig = field(default_factory=DevelopmentalConfig)
    robots: int = 1
    humans: int = 1
    seats: int = 8
    seating: tuple[int, ...] | None = None
    placement_noise: float = 0.01
    student: int = 0
    stages: int = DEFAULT_STAGES
    policies: tuple[SeatPolicy, ...] | None = None
    reach_trials: int | None = None
    world: str = "realistic"
    p_request: float = 0.3
    joint_sync: bool = False
    straight_moves: bool = False
    arm_speed: float = ArmConfig.max_joint_speed
    far_reachable_by: int | None = None
    other_humans: tuple[HumanProfile, ...] = ()
    vocabulary: Vocabulary | None = None
    presence: bool = False
    p_present: float = 1.0
    p_attending: float = 1.0
    presence_every: int = 10
    demonstrations: bool = True
    present_through: int | None = None
    shuffle_words: bool = False
    p_help_silent: float = 0.3
    heed_asking: bool = True
    sleep_at_rest: bool = True
    humans_speak: bool = True
    held: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        flag("presence", self.presence)
        integer("stages", self.stages, lo=1, hi=LAST_STAGE)       # (before what it bounds)
        object.__setattr__(self, "held", check_held(self.held, self.stages))
        flag("humans_speak", self.humans_speak)
        flag("sleep_at_rest", self.sleep_at_rest)
        flag("heed_asking", self.heed_asking)
        number("p_help_silent", self.p_help_silent, lo=0.0, hi=1.0)
        flag("shuffle_words", self.shuffle_words)
        flag("demonstrations", self.demonstrations)
        if self.vocabulary is not None and not isinstance(self.vocabulary, Vocabulary):
            raise TypeError(f"vocabulary must be a Vocabulary or None, got {self.vocabulary!r}")
        integer("seed", self.seed, lo=0, hi=MAX_SEED)
        integer("steps", self.steps, lo=1, hi=MAX_STEPS)
        one_of("vision", self.vision, ("project", "render"))
        one_of("world", self.world, NOISE_PROFILES)
        ArmConfig(joint_sync=self.joint_sync, straight_moves=self.straight_moves)  # validates them
        number("arm_speed (rad/s)", self.arm_speed, lo=MIN_ARM_SPEED, hi=10.0)
        if self.far_reachable_by is not None:
            integer("far_reachable_by", self.far_reachable_by, lo=0, hi=self.robots - 1)
        if self.present_through is not None:
            integer("present_through", self.present_through, lo=0, hi=self.robots - 1)
            if self.present_through == self.student:
                raise ValueError(f"present_through must be another robot than the student "
                                 f"(arm_{self.student}), got {self.present_through!r}")
        if not isinstance(self.camera, tuple | list) or len(self.camera) != 2:
            raise ValueError(f"camera must be (width, height), got {self.camera!r}")
        for name, v in zip(("camera width", "camera height"), self.camera, strict=True):
            integer(name, v, lo=8, hi=4096)
        integer("episode_length", self.episode_length, lo=MIN_DEVELOP_EPISODE,
                hi=MAX_EPISODE_LENGTH)
        integer("eval_trials", self.eval_trials, lo=1, hi=MAX_EVAL_TRIALS)
        if self.reach_trials is not None:
            integer("reach_trials", self.reach_trials, lo=1, hi=MAX_EVAL_TRIALS)
        integer("blocks", self.blocks, lo=0, hi=12)
        integer("balls", self.balls, lo=0, hi=12)
        integer("cylinders", self.cylinders, lo=0, hi=12)
        integer("discs", self.discs, lo=0, hi=12)
        integer("robots", self.robots, lo=1, hi=4)
        integer("humans", self.humans, lo=0, hi=3)
        integer("seats", self.seats, lo=1, hi=8)
        integer("student", self.student, lo=0, hi=self.robots - 1)
        integer("stages", self.stages, lo=1, hi=LAST_STAGE)
        kinds = sum(n > 0 for n in (self.blocks, self.balls, self.cylinders, self.discs))
        if self.stages >= 3 and kinds < 1:
            raise ValueError(f"stage 3 on (reaching, pointing) needs an object on the table, "
                             f"got none (blocks, balls, cylinders, discs all 0) with "
                             f"stages={self.stages}")
        if self.stages >= 5 and kinds < 2:
            raise ValueError(f"words (stage 5 on) need at least two kinds of object to tell "
                             f"apart, got {kinds} (blocks, balls, cylinders, discs) with "
                             f"stages={self.stages}")
        if not isinstance(self.agent, DevelopmentalConfig):
            raise TypeError(f"agent must be a DevelopmentalConfig, got {self.agent!r}")
        if self.seating is not None and not (isinstance(self.seating, tuple) and all(
                isinstance(i, int | np.integer) and not isinstance(i, bool) for i in self.seating)):
            raise ValueError(f"seating must be a tuple of seat indices, got {self.seating!r}")
        if self.policies is not None:
            if not isinstance(self.policies, tuple):
                raise ValueError(f"policies must be a tuple of (policy name, params), got "
                                 f"{self.policies!r}")
            if len(self.policies) != self.robots:
                raise ValueError(f"policies must name one (policy, params) per robot seat "
                                 f"({self.robots}), got {len(self.policies)}")
            for i, seat in enumerate(self.policies):
                if (not isinstance(seat, tuple | list) or len(seat) != 2
                        or not isinstance(seat[0], str) or not isinstance(seat[1], Mapping)):
                    raise ValueError(f"policies[{i}] must be (policy name, params), got {seat!r}")
        check_help_delay(HumanConfig(p_help=self.p_help, help_delay=self.help_delay,
                                     present_every=self.present_every, p_request=self.p_request,
                                     placement_noise=self.placement_noise,
                                     p_present=self.p_present, p_attending=self.p_attending,
                                     presence_every=self.presence_every),  # validates them
                         PhysicsConfig())                 # (the table develop runs at)
        if not isinstance(self.other_humans, tuple) or not all(
                isinstance(h, HumanProfile) for h in self.other_humans):
            raise TypeError(f"other_humans must be a tuple of HumanProfile, got {self.other_humans!r}")
        if self.other_humans and len(self.other_humans) != self.humans - 1:
            raise ValueError(f"other_humans must give a profile to each of the {self.humans - 1} "
                             f"humans after the caregiver, got {len(self.other_humans)}")
        if not self.presence:
            for who, h in (("", self), *((f"other_humans[{i}].", h)
                                         for i, h in enumerate(self.other_humans))):
                for name in ("p_present", "p_attending"):
                    if getattr(h, name) < 1.0:
                        raise ValueError(
                            f"{who}{name} = {getattr(h, name):g} needs presence (a table that "
                            f"shows who is there: develop --presence, table.presence in an "
                            f"experiment file): without it the robot could not see her come "
                            f"and go")
                if h.presence_every != type(h).__dataclass_fields__["presence_every"].default:
                    raise ValueError(f"{who}presence_every = {h.presence_every} needs presence "
                                     f"(a table that shows who is there: develop --presence, "
                                     f"table.presence in an experiment file): without it nobody "
                                     f"comes and goes")
        elif self.stages > 3:
            raise ValueError(f"presence is built through stage 3 (stage 4's contexts do not "
                             f"carry who is there yet), got stages = {self.stages}")
        elif self.humans < 1:
            raise ValueError("presence needs a caregiver at the table, got humans = 0")
        else:
            self._caregiver_in_view()
        # the table as the world will build it (before any work: train built it first)
        table_seats(robots=self.robots, humans=self.humans, seats=self.seats,
                    seating=self.seating)
        ObjectsConfig(blocks=self.blocks, balls=self.balls, cylinders=self.cylinders,
                      discs=self.discs)
        if self.shuffle_words and self.stages < 5:
            raise ValueError(f"shuffle_words is stage 5's control (words): it needs stages >= 5, "
                             f"got stages = {self.stages}")
        if not self.heed_asking and self.stages < 6:
            raise ValueError(f"heed_asking = false is stage 6's control (asking): it needs "
                             f"stages >= 6, got stages = {self.stages}")

    def _caregiver_in_view(self) -> None:
        """Refuse presence with the caregiver where the student's camera cannot see her body
        (beside it: it could never tell whether she is there), before any work: the seats'
        geometry (``socialpoint.seating``, held to where the world builds them by a test)."""
        robots, humans = table_seats(robots=self.robots, humans=self.humans, seats=self.seats,
                                     seating=self.seating)
        if not sees_body_from(seats=self.seats, camera=tuple(self.camera),
                              robot_seat=robots[self.student], human_seat=humans[0]):
            raise ValueError(
                f"presence: the caregiver at seat {humans[0]} is out of the view of "
                f"{self.student_id}'s camera (seat {robots[self.student]}, "
                f"{self.camera[0]}x{self.camera[1]} px): seat her across the table from the "
                f"student (seating) and give the camera an image it can see her whole body in")

    @property
    def student_id(self) -> str:
        """The student's agent id."""
        return f"arm_{self.student}"

    def caregiver(self, setup: Setup | None = None) -> HumanConfig:
        """The caregiver profile with the behaviours of ``setup`` switched on (default:
        presenting and fetching, stage 3's)."""
        return self._profile(HumanProfile(p_help=self.p_help, help_delay=self.help_delay,
                                          present_every=self.present_every,
                                          placement_noise=self.placement_noise,
                                          p_present=self.p_present, p_attending=self.p_attending,
                                          presence_every=self.presence_every), setup)

    def _profile(self, profile: HumanProfile, setup: Setup | None) -> HumanConfig:
        on = setup.caregiver if setup is not None else stage(3).setup.caregiver
        if profile.behaviours is not None:
            on = on & frozenset(profile.behaviours)
        speak = "speak" in on and self.humans_speak
        return HumanConfig(present="present" in on, present_every=profile.present_every,
                           fetch="fetch" in on, p_help=profile.p_help,
                           help_delay=profile.help_delay, request="request" in on,
                           p_request=self.p_request, speak=speak,
                           p_words_only=WORDS_ONLY_SHARE if speak and "words_only" in on else 0.0,
                           placement_noise=profile.placement_noise, p_present=profile.p_present,
                           p_attending=profile.p_attending,
                           presence_every=profile.presence_every,
                           demonstrate="demonstrate" in on and self.demonstrations,
                           present_through=self.present_through,
                           shuffle_words=self.shuffle_words,
                           expect_asking="expect_asking" in on,
                           expect_sentences="expect_sentences" in on,
                           p_help_silent=self.p_help_silent, heed_asking=self.heed_asking)

    def human_configs(self, setup: Setup | None = None) -> HumanConfig | tuple[HumanConfig, ...]:
        """What the humans do under ``setup``: the caregiver's profile for all, or with
        ``other_humans`` one config per human (the caregiver first)."""
        if not self.other_humans:
            return self.caregiver(setup)
        return (self.caregiver(setup), *(self._profile(h, setup) for h in self.other_humans))

    def seat_policies(self) -> tuple[SeatPolicy, ...]:
        """(policy name, params) of every robot seat, the experiment's ``stages`` applied to
        developmental agents."""
        seats = self.policies or tuple(("developmental", agent_params(self.agent))
                                       for _ in range(self.robots))
        return tuple((name, with_last_stage(name, params, self.stages, see_presence=self.presence,
                                            held=self.held))
                     for name, params in seats)

    def control(self, which: int = 0) -> DevelopConfig:
        """The same run without the social ingredient of its last stage (the curriculum's
        control; for stage 3 a caregiver who never fetches, the paper's claim, §I) — taken
        from every human at the table (``other_humans`` too: nobody fetches).

        Args:
            which: Which of the last stage's controls (``Stage.controls``; 0: its
                ``control``).

        Raises:
            ValueError: The last stage has no control, or no control ``which``.
        """
        ctls = stage(self.stages).controls
        if not ctls:
            raise ValueError(f"stage {self.stages} has no control")
        if isinstance(which, bool) or not isinstance(which, int) or not 0 <= which < len(ctls):
            raise ValueError(f"stage {self.stages} has controls 0-{len(ctls) - 1}, "
                             f"got {which!r}")
        changes = dict(ctls[which].changes)
        # what the control takes from the caregiver it takes from every human at the table
        # (another who fetches would teach what the control removes)
        shared = {k: v for k, v in changes.items() if k in HumanProfile.__dataclass_fields__}
        if shared and self.other_humans:
            changes["other_humans"] = tuple(replace(h, **shared) for h in self.other_humans)
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (inverse: :meth:`from_dict`)."""
        d = asdict(self)
        d["camera"] = list(self.camera)
        d["seating"] = None if self.seating is None else list(self.seating)
        d["policies"] = (None if self.policies is None
                         else [[n, dict(p)] for n, p in self.policies])
        d["other_humans"] = [h.to_dict() for h in self.other_humans]
        d = _without_defaults(d, _LATER_DEFAULTS)        # as before these fields existed
        if "held" in d:
            d["held"] = list(d["held"])                 # as JSON reads it back (resume compares)
        d["agent"] = agent_params(self.agent)
        if self.vocabulary is None:
            del d["vocabulary"]                 # the default (files before it say nothing)
        else:
            d["vocabulary"] = self.vocabulary.to_dict()
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> DevelopConfig:
        """A config from :meth:`to_dict` output.

        Raises:
            ValueError / TypeError: Unknown or bad fields (the message names them).
        """
        from socialpoint.agents.policy import developmental_config

        if not isinstance(data, Mapping):
            raise TypeError(f"a development config must be a mapping, got {type(data).__name__}")
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown development config field {unknown[0]!r}")
        d = {**_LATER_DEFAULTS, **data}     # a config from before a field runs as it did then
        if "agent" in d:
            agent = d["agent"]
            if isinstance(agent, Mapping):
                agent = {**_AGENT_LATER_DEFAULTS, **agent}
            d["agent"] = developmental_config(agent)
        for key in ("camera", "seating", "held"):
            if isinstance(d.get(key), list):      # (anything else: __post_init__ names it)
                d[key] = tuple(d[key])
        if isinstance(d.get("policies"), list):
            d["policies"] = tuple((p[0], dict(p[1])) if isinstance(p, list | tuple) and len(p) == 2
                                  and isinstance(p[1], Mapping) else p for p in d["policies"])
        if "other_humans" in d:
            if not isinstance(d["other_humans"], list | tuple) or not all(
                    isinstance(h, Mapping) for h in d["other_humans"]):
                raise TypeError(f"other_humans must be a list of profiles, got {d['other_humans']!r}")
            d["other_humans"] = tuple(HumanProfile.from_dict(h) for h in d["other_humans"])
        if d.get("vocabulary") is not None:
            d["vocabulary"] = Vocabulary.from_dict(d["vocabulary"])
        return cls(**d)


def make_env(cfg: DevelopConfig, *, max_cycles: int | None = None, robots: int | None = None,
             seating: tuple[int, ...] | None = None, human: HumanConfig | None = None,
             images: bool = False) -> SocialPointEnv:
    """The env of a development run: the configured table, its caregiver profile.

    Args:
        cfg: The run.
        max_cycles: Steps per episode (default: ``cfg.episode_length``).
        robots, seating, human: The table with another number of robots, another seating
            or another caregiver profile (default: the run's).
        images: Pictures will be taken of it (frames, Fig. 4). Without, and with
            ``project`` vision, its bodies have no visual shapes: the same physics, cheaper
            resets (``PhysicsConfig.visual_shapes``).
    """
    return parallel_env(robots=cfg.robots if robots is None else robots, humans=cfg.humans,
                        seats=cfg.seats, seating=cfg.seating if seating is None else seating,
                        vision=cfg.vision, camera_width=cfg.camera[0], camera_height=cfg.camera[1],
                        blocks=cfg.blocks, balls=cfg.balls, cylinders=cfg.cylinders,
                        discs=cfg.discs, far_reachable_by=cfg.far_reachable_by,
                        max_cycles=max_cycles or cfg.episode_length,
                        human=cfg.caregiver() if human is None else human,
                        noise=cfg.world,
                        arm=ArmConfig(joint_sync=cfg.joint_sync, max_joint_speed=cfg.arm_speed,
                                      straight_moves=cfg.straight_moves),
                        physics=PhysicsConfig(sleep_at_rest=cfg.sleep_at_rest,
                                              visual_shapes=images or cfg.vision == "render"),
                        vocabulary=cfg.vocabulary, presence_cues=cfg.presence)


def episode_options(cfg: DevelopConfig, setup: Setup) -> dict[str, Any]:
    """Reset options that arrange the table as ``setup`` says."""
    options: dict[str, Any] = {"human": cfg.human_configs(setup)}
    if not setup.objects:
        options["layout"] = dict.fromkeys(object_names(cfg), "off")
    return options


def camera_image(cfg: DevelopConfig) -> np.ndarray:
    """What the student's camera sees of the empty table at the start (for Fig. 4)."""
    env = make_env(cfg, max_cycles=1, images=True)
    env.reset(seed=cfg.seed, options={"human": IDLE, "layout": dict.fromkeys(object_names(cfg), "off")})
    image = env.world.camera_image(cfg.student)
    env.close()
    return image


def seeds(cfg: DevelopConfig) -> dict[str, np.random.SeedSequence]:
    """The run's seed tree: env, agent (the student), evaluation, the other robots (``peers``)."""
    env_s, agent_s, eval_s, peers_s = np.random.SeedSequence(cfg.seed).spawn(4)
    return {"env": env_s, "agent": agent_s, "eval": eval_s, "peers": peers_s}


@dataclass(frozen=True)
class Checkpoint:
    """A robot at the end of a stage.

    Attributes:
        memory: Its schema memory document (``persistence.memory_to_dict``), if it has one.
        agent: Its agent document (``agent_file.agent_document``), if it can be saved.
    """

    memory: dict[str, Any] | None
    agent: dict[str, Any] | None


@dataclass
class TrainingResult:
    """Trained robots and what happened while they learnt.

    ``agent``, ``timeline`` and ``lifts`` are the student's; the other fields hold every
    robot at the table by agent id (the student included).

    Attributes:
        timeline: The student's per-step record (rows read as dicts: ``step``, ``stage``,
            ``schemas``, ``visual_fields``, ``choice`` and ground-truth flags), stored by
            column (:class:`~socialpoint.develop.timeline.Timeline`).
        timelines: agent id -> that robot's per-step record.
        checkpoints: agent id -> {stage number -> the robot at the end of that stage}.
        seats: agent id -> (policy name, params).
        contexts: agent id -> the seat's :class:`PolicyContext`.
        student: The student's agent id.
        timing: Where the wall time went: ``wall_s`` (the whole training), ``physics_s``
            (inside pybullet's ``stepSimulation``), ``agent_s`` (inside the policies'
            ``step``), ``steps`` (env steps) and ``physics_steps``.
    """

    agent: Any
    timeline: Timeline
    lifts: list[tuple[str, int]]
    wall_seconds: float
    policies: dict[str, Any] = field(default_factory=dict)
    timelines: dict[str, Timeline] = field(default_factory=dict)
    checkpoints: dict[str, dict[int, Checkpoint]] = field(default_factory=dict)
    seats: dict[str, SeatPolicy] = field(default_factory=dict)
    contexts: dict[str, PolicyContext] = field(default_factory=dict)
    student: str = "arm_0"
    timing: dict[str, float] = field(default_factory=dict)

    @property
    def snapshots(self) -> dict[int, Checkpoint]:
        """The student's checkpoints at the end of each finished stage."""
        return self.checkpoints.get(self.student, {})

    def agent_document(self, agent_id: str | None = None, *, meta: Mapping[str, Any] | None = None
                       ) -> dict[str, Any] | None:
        """The agent document of a robot as it is now (None if its policy cannot be saved)."""
        a = agent_id or self.student
        policy = self.policies[a]
        if not can_save(policy):
            return None
        name, params = self.seats[a]
        return agent_document(policy, name=name, params=params, context=self.contexts[a], meta=meta)


def checkpoint(policy: Any, name: str, params: Mapping[str, Any], context: PolicyContext, *,
               ended: int | None = None) -> Checkpoint:
    """The robot as it is now; with ``ended``, the robot at the end of stage ``ended``.

    A constraint lifts inside the robot's step, before the choice of the step's action, and
    the checkpoint is taken after that action: a developmental robot's document is then
    held at stage ``ended`` (the lift put back), so that it is the robot of that stage — its
    memory as the stage ended, its generator one choice further on. Other policies' documents
    are as they are.
    """
    memory = memory_of(policy)
    doc = (agent_document(policy, name=name, params=params, context=context)
           if can_save(policy) else None)
    if ended is not None and doc is not None:
        doc = held_at_stage(doc, ended, copy=False)
    return Checkpoint(memory=None if memory is None else memory_to_dict(memory), agent=doc)


def held_at_stage(doc: dict[str, Any], stage_: int, *, last_stage: int | None = None,
                  copy: bool = True) -> dict[str, Any]:
    """A developmental robot's agent document held at stage ``stage_``: the lifts after its
    first ``stage_ - 1`` put back (and, given, its ``last_stage``), the rest of its state as
    saved. Other documents unchanged. ``copy`` False changes ``doc`` itself (one just made).
    """
    if doc.get("policy") != "developmental":
        return doc
    out = deepcopy(doc) if copy else doc
    if last_stage is not None:
        out["params"] = with_last_stage("developmental", out["params"], last_stage)
    staging = out["state"]["staging"]
    staging["lifted"] = staging["lifted"][:stage_ - 1]
    return out


class SeatError(ValueError):
    """A seat's policy could not be made from its name and params (a saved robot that cannot
    take the seat, bad params): the message names the seat and the policy."""


class SeatStepError(SeatError, TypeError):
    """A seat's policy's ``step`` returned something other than ``(action, state)`` (the
    message names the seat, the policy and what it returned)."""


def _not_a_step(agent: str, name: str, got: Any) -> SeatStepError:
    what = (f"an array of shape {got.shape} (the action alone?)" if isinstance(got, np.ndarray)
            else f"a tuple of {len(got)}" if isinstance(got, tuple) else type(got).__name__)
    return SeatStepError(f"seat {agent} ({name!r} policy): step must return (action, state), "
                         f"got {what}")


def make_policies(cfg: DevelopConfig, env: SocialPointEnv) -> dict[str, Any]:
    """One policy per robot seat: the student from the seed tree's agent child, the others
    from children of its ``peers`` child (in seat order).

    Raises:
        SeatError: A seat's policy cannot be made (naming the seat, the policy and why).
    """
    tree = seeds(cfg)
    agents = env.possible_agents
    others = iter(tree["peers"].spawn(len(agents) - 1))
    seqs = {a: (tree["agent"] if a == cfg.student_id else next(others)) for a in agents}
    out = {}
    for a, (name, params) in zip(agents, cfg.seat_policies(), strict=True):
        try:
            out[a] = make_policy(name, context=PolicyContext.from_env(env, a),
                                 rng=np.random.Generator(np.random.PCG64(seqs[a])), params=params)
        except (TypeError, ValueError) as exc:
            raise SeatError(f"seat {a} ({name!r} policy): {exc}") from None
    return out


def current_stage(policy: Any, last: int = LAST_STAGE) -> Stage:
    """The curriculum stage the policy is in (at most ``last``, the run's last stage: a
    policy without constraints is in it)."""
    return stage(stage_of(policy, last))


def success_of(policy: Any, last: int = LAST_STAGE) -> Callable[..., float]:
    """The success signal of the policy's current stage (read from its observations)."""
    return SUCCESS[current_stage(policy, last).success]


def _read_only(obs: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    """Make every observation array read-only: the success signal of a step is read from
    the observations before and after it, so a policy that edited its observation in place
    would change its own reward (it now gets numpy's "assignment destination is read-only")."""
    for o in obs.values():
        for v in o.values():
            v.flags.writeable = False


def train(cfg: DevelopConfig, *, on_step: Callable[[int], None] | None = None) -> TrainingResult:
    """Train the robots at the table from a newborn state for ``cfg.steps`` steps.

    Every episode the table is arranged for the student's stage (its setup in the
    curriculum); when the student lifts a constraint the episode ends and the next one
    starts with the new stage's setup. Every robot is rewarded by its own stage's success
    signal, computed from its own observations.

    Args:
        cfg: The run.
        on_step: Called with the step index after every step (progress bars).
    """
    t0 = time.perf_counter()
    tree = seeds(cfg)
    env = make_env(cfg)
    policies = make_policies(cfg, env)
    seats = dict(zip(env.possible_agents, cfg.seat_policies(), strict=True))
    contexts = {a: PolicyContext.from_env(env, a) for a in policies}
    student_id = cfg.student_id
    agent = policies[student_id]
    env_seed = int(tree["env"].generate_state(1)[0])
    timelines: dict[str, Timeline] = {a: Timeline() for a in policies}
    checkpoints: dict[str, dict[int, Checkpoint]] = {a: {} for a in policies}
    index = {a: i for i, a in enumerate(env.possible_agents)}
    step = 0
    first = True
    agent_s = 0.0
    physics_steps = 0
    physics_s0 = env.world.sim.physics_seconds
    clock = time.perf_counter
    while step < cfg.steps:
        obs, infos = env.reset(seed=env_seed if first else None,
                               options=episode_options(cfg, current_stage(agent, cfg.stages).setup))
        _read_only(obs)
        first = False
        states = {a: p.initial_state() for a, p in policies.items()}
        rewards = dict.fromkeys(policies, 0.0)
        constrained = {a: (constraints_of(p), len(lifts_of(p))) for a, p in policies.items()}
        while env.agents and step < cfg.steps:
            actions = {}
            t_agent = clock()
            for a, p in policies.items():
                got = p.step(obs[a], rewards[a], states[a])
                if type(got) is not tuple or len(got) != 2:      # (cheap: every step)
                    raise _not_a_step(a, seats[a][0], got)
                actions[a], states[a] = got
            agent_s += clock() - t_agent
            before, before_obs = infos, obs
            obs, _, _, _, infos = env.step(actions)
            _read_only(obs)     # a policy sees its observation; its reward is read from it after
            physics_steps += infos[student_id]["sim_steps"]
            for a, p in policies.items():
                rewards[a] = success_of(p, cfg.stages)(before_obs[a], obs[a],
                                                       image_width=contexts[a].image_width)
                info, tally = infos[a], tally_of(p, states[a])
                timelines[a].append({
                    "step": step,
                    **{k: v for k, v in tally.items() if k != "choice"},
                    # ground truth, for the record only: a far object was on the table when
                    # the robot chose, and a human observer judged the robot to point at one
                    "far_present": _far_present(before[a]),
                    "only_far_present": _far_present(before[a]) and not _near_present(before[a]),
                    "pointing_far": _event_for(info, "judged_pointing", index[a])
                    or info["pointing_at"] is not None,
                    "touched": bool(obs[a]["touch"].any()),     # its touch sensors (a
                    # reward from stage 4 on may also be a give, without a touch)
                    "fetched": _event_for(info, "fetch", index[a]),
                    "choice": tally["choice"],
                })
            step += 1
            if on_step is not None:
                on_step(step)
            changed = False
            for a, p in policies.items():
                # a stage begins: a constraint lifted (or, held, its lift recorded)
                if (constraints_of(p), len(lifts_of(p))) != constrained[a]:
                    constrained[a] = (constraints_of(p), len(lifts_of(p)))
                    ended = stage_of(p) - 1
                    checkpoints[a][ended] = checkpoint(p, *seats[a], contexts[a], ended=ended)
                    changed |= a == student_id
            if changed:                       # the experimenter changes the scene; the
                break                         # last action's outcome is observed by no seat
                                              # (socialpoint.agents.policy's docstring)
        else:
            for a, p in policies.items():
                p.observe_outcome(obs[a], rewards[a], states[a])
    physics_s = env.world.sim.physics_seconds - physics_s0
    env.close()
    wall = time.perf_counter() - t0
    return TrainingResult(agent, timelines[student_id], lifts_of(agent), wall,
                          policies=policies, timelines=timelines, checkpoints=checkpoints,
                          seats=seats, contexts=contexts, student=student_id,
                          timing={"wall_s": wall, "physics_s": physics_s, "agent_s": agent_s,
                                  "steps": step, "physics_steps": physics_steps})


def _far_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and not info["in_reach"][n] for n, p in info["object_positions"].items())


def _near_present(info: dict[str, Any]) -> bool:
    return any(p[2] > 0 and info["in_reach"][n] for n, p in info["object_positions"].items())


def _event_for(info: dict[str, Any], kind: str, robot: int) -> bool:
    """An event of ``kind`` this step concerning robot index ``robot``."""
    return any(e["event"] == kind and e.get("robot") == robot for e in info["events"])


def kinds_on_table(kinds: int) -> dict[str, int]:
    """:class:`DevelopConfig` fields for one object of each of the first ``kinds`` object
    kinds (block, ball, cylinder, disc; ``contract.OBJECT_KINDS``)."""
    integer("kinds", kinds, lo=1, hi=len(OBJECT_KINDS))
    return {f"{k}s": int(i < kinds) for i, k in enumerate(OBJECT_KINDS)}


def object_names(cfg: DevelopConfig) -> list[str]:
    """The names of the run's objects, in the order the world makes them."""
    return ObjectsConfig(blocks=cfg.blocks, balls=cfg.balls, cylinders=cfg.cylinders,
                         discs=cfg.discs).names()
