"""Experiment files (TOML in ``populations/``): schema, validation and loading.

An experiment describes the table (robots and the policy in each robot seat, humans,
seats, objects), the teachers (who occupies the caregiver's seat, with a profile:
help probability, delay, noise in where they put things), the conditions (a teacher,
optionally another policy in the student's seat), the seeds and the stages. The full
format is in ``docs/populations.md``; :func:`load_experiment` checks every field and
raises :class:`ExperimentError` with one line naming the field and the problem.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from socialpoint.agents.policy import (
    PolicyContext,
    available_policies,
    can_save,
    get_policy,
    with_last_stage,
)
from socialpoint.curriculum import BEHAVIOURS, LAST_STAGE
from socialpoint.validation import (
    MAX_EPISODE_LENGTH,
    MAX_EVAL_TRIALS,
    MAX_SEED,
    MAX_SEEDS,
    MAX_STEPS,
    MIN_DEVELOP_EPISODE,
)
from socialpoint.vocabulary import Vocabulary, vocabulary_problem

MAX_ROBOTS = 4
MAX_HUMANS = 3
MAX_SEATS = 8
MAX_STAGE = LAST_STAGE   # the curriculum's stages on main
VISION = ("project", "render")
#: The world's noise profiles (``socialpoint.world.config.NOISE_PROFILES``; a test holds
#: them equal — the population package does not import the world).
WORLD_PROFILES = ("ideal", "realistic")
#: The arms' joint speed limit by default (rad/s; ``DevelopConfig.arm_speed``, which a test
#: holds equal).
ARM_SPEED = 2.0
#: The slowest it takes (rad/s; ``socialpoint.world.config.MIN_ARM_SPEED``, which a test
#: holds equal: an env step holds the arm's longest move).
MIN_ARM_SPEED = 0.8
#: The longest an env step lasts (s; ``PhysicsConfig().max_step_time``, which a test holds
#: equal): a teacher's ``help_delay`` must be below it, since she times a gesture within one.
MAX_STEP_TIME = 4.0
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Longest name of an experiment, condition or teacher: each names a directory or file of
#: the run (``memories/<condition>/...``), well inside a file system's 255 bytes.
MAX_NAME = 64


class ExperimentError(ValueError):
    """A bad experiment file: the message names the file, the field and the problem."""


@dataclass(frozen=True, kw_only=True)
class Teacher:
    """Who answers the student's pointing.

    A scripted human (``kind = "human"``) occupies the caregiver's seat with a profile. A
    trained robot (``kind = "robot"``: an agent file, e.g. from ``socialpoint develop
    --stages 4`` or an earlier run) takes the seat beside the student and teaches only
    with what it learnt: frozen, seeking reward, it sees the student's raised finger like
    anything else and may push the object into the student's reach, or not. The human at
    the table then only presents objects (``present_every``, ``placement_noise``), never
    fetches and never speaks (from stage 5 the only words at the table are the robots').

    Attributes:
        name: The profile's name (the ``[teachers.NAME]`` table).
        kind: ``"human"`` or ``"robot"``.
        p_help: Probability of fetching what the student points at (a human's; 0 with a
            robot teacher: the human never fetches).
        help_delay: Seconds of pointing before the teacher reacts (a human's).
        placement_noise: Standard deviation (m) of where the human puts objects.
        present_every: Steps between two presentations of an object.
        generation: The teacher's generation (-1: a scripted human; a robot's from its agent
            file, 0 if it names none; students are one more).
        agent_file: A robot teacher's agent file (None: a robot profile that only gives the
            noise of conditions ``taught_by`` an earlier condition).
        seat: A robot teacher's seat (beside the student: the next seat round the table,
            else the one before).
        answer_p: A robot teacher's probability of acting at a step (else it keeps still).
        overlook: A robot teacher's probability of overlooking one object it sees at a
            step (so it may give the wrong one). See :mod:`socialpoint.agents.saved`.
        p_present: A human's probability of being at her seat (drawn every
            ``presence_every`` steps while she is idle; away, she does nothing).
        p_attending: A human's probability, at her seat, of attending to the table (only
            then does she act). Both are seen only at a table that shows presence
            (``table.presence``).
        presence_every: Steps between two draws of a human's presence and attention.
        behaviours: Which of the behaviours a stage switches on a human takes part in (None:
            all); for the humans after the first (``table.human_profiles``), e.g. an
            experimenter who only shows gives: ``["demonstrate"]``.
        presents: A robot teacher presents the objects when the experiment asks
            (``DevelopConfig.present_through``): the human puts an object for the student
            beyond its reach, where the teacher can push it, and asks the teacher for it with
            her hand on the student's side, until it lies in the student's reach or no push
            has come for a while; what reaches the student is what the teacher pushes.
            False: the human presents them herself.
        shuffle_words: A speaking human (stage 5 on) names objects with words drawn at
            random from the kinds on the table (``HumanConfig.shuffle_words``): stage 5's
            control, in an experiment.
        p_help_silent: From stage 6 a human expects a pointing student to ask: she answers a
            gesture made with the request word with ``p_help``, a silent one with this.
        heed_asking: A human hears the student's request word (false: stage 6's control, in
            which asking makes no difference).
        names: A robot teacher names what it acts on with its own words (the ``saved``
            seat's ``names``: a robot whose voice has lifted, stage 6 on).
        silent: A robot teacher says nothing (the ``saved`` seat's ``silent``).
    """

    name: str
    kind: str = "human"
    p_help: float = 1.0
    help_delay: float = 0.2
    placement_noise: float = 0.01
    present_every: int = 6
    generation: int = -1
    agent_file: str | None = None
    seat: int | None = None
    answer_p: float = 1.0
    overlook: float = 0.0
    p_present: float = 1.0
    p_attending: float = 1.0
    presence_every: int = 10
    behaviours: tuple[str, ...] | None = None
    presents: bool = False
    shuffle_words: bool = False
    p_help_silent: float = 0.3
    heed_asking: bool = True
    names: bool = False
    silent: bool = False

    @property
    def seat_params(self) -> dict[str, float | bool]:
        """A robot teacher's seat noises that are on (``answer_p`` < 1, ``overlook`` > 0)
        and its voice (``names``, ``silent``, where true), as params of its ``"saved"``
        seat."""
        out: dict[str, float | bool] = {}
        if self.answer_p < 1.0:
            out["answer_p"] = self.answer_p
        if self.overlook > 0.0:
            out["overlook"] = self.overlook
        if self.names:
            out["names"] = True
        if self.silent:
            out["silent"] = True
        return out


@dataclass(frozen=True, kw_only=True)
class RobotSeat:
    """A robot seat and the policy in it.

    Attributes:
        policy: A registered policy name (``socialpoint.policies``).
        params: The policy's parameters.
        seat: Seat index, or None for the env's default seating.
    """

    policy: str = "developmental"
    params: Mapping[str, Any] = field(default_factory=dict)
    seat: int | None = None


@dataclass(frozen=True, kw_only=True)
class Table:
    """The table: seats, robots (``arm_0`` first: the student), humans, objects.

    ``human_profiles`` names a scripted-human teacher profile for each human after the first
    (the first is the condition's teacher); empty: every human follows the teacher's.
    ``presence``: the table shows who is there (bodies and faces the robots' cameras see) and
    developmental robots perceive it from stage 3 on (``DevelopConfig.presence``).
    ``demonstrations``: in stage 4, a human shows how another human's unanswered request is
    answered, for the robots to watch (``DevelopConfig.demonstrations``; it takes two humans)."""

    seats: int = 8
    humans: int = 1
    human_seats: tuple[int, ...] | None = None
    robots: tuple[RobotSeat, ...] = (RobotSeat(),)
    blocks: int = 1
    balls: int = 1
    cylinders: int = 0
    discs: int = 0
    human_profiles: tuple[str, ...] = ()
    presence: bool = False
    demonstrations: bool = True

    @property
    def seating(self) -> tuple[int, ...] | None:
        """Seat indices, robots then humans, or None for the default."""
        if self.human_seats is None:
            return None
        return tuple(r.seat for r in self.robots) + self.human_seats   # type: ignore[operator]


@dataclass(frozen=True, kw_only=True)
class Condition:
    """One experimental condition.

    Attributes:
        name: Its name (used in the results and in paths).
        teacher: The teacher profile's name.
        policy: Another policy for the student's seat (``arm_0``), or None.
        params: That policy's parameters.
        stages: The condition's robots develop only to this stage (at most the
            experiment's ``stages``, on which every condition is measured), e.g. a control
            whose "others" never lift; None: the experiment's.
        taught_by: An earlier condition whose student of the same seed, as it ended its
            training (its last agent file), is this condition's teacher: a robot teacher
            beside the student (``teacher`` is then ``"robot:<taught_by>"``, a profile made
            for it);
            chains and trees of generations are conditions taught by conditions. None: the
            ``teacher`` profile teaches.
        noise: With ``taught_by``: the robot profile (no agent file) whose ``answer_p`` and
            ``overlook`` that teacher gets (the file's ``teacher`` key); None: noise-free.
        held: Input constraints held in force for the condition's developmental robots
            (``DevelopConfig.held``): their stages begin as the others', with the same
            setup and success signal, but what the lift would let in is never perceived —
            e.g. ``["others"]``, stage 4's control.
    """

    name: str
    teacher: str
    policy: str | None = None
    params: Mapping[str, Any] = field(default_factory=dict)
    stages: int | None = None
    taught_by: str | None = None
    noise: str | None = None
    held: tuple[str, ...] = ()


@dataclass(frozen=True, kw_only=True)
class Experiment:
    """A validated experiment file.

    Attributes:
        name: The experiment's name (the ``run`` column of the results).
        description: Free text.
        seeds: Root seeds; every condition runs every seed (paired).
        steps: Training steps per run.
        stages: Highest stage of the curriculum to develop (1 to ``MAX_STAGE``).
        eval_trials: Trials per frozen evaluation measure.
        vision: ``"project"`` or ``"render"``.
        world: The world's noise profile (``"realistic"``, the default, or ``"ideal"``).
        camera: Camera (width, height) in px.
        episode_length: Env steps per episode.
        arm_speed: The arms' joint speed limit (rad/s; ``DevelopConfig.arm_speed``).
        straight_moves: The arms' moves over the table keep the fingertip on a straight
            line (``DevelopConfig.straight_moves``; the students reckon their ways so, unless
            a condition's params say otherwise).
        record_every: Steps between two samples of the schema counts.
        window: Steps per window of the training-time rates (pointing, touching, helps).
        table: The table.
        teachers: Teacher profiles by name.
        conditions: The conditions, in file order.
        source: The file's text (kept in the run directory).
        vocabulary: The words the humans speak, from the file's ``[vocabulary]`` table
            (meaning = "word", as in ``socialpoint/data/vocabulary.toml``'s ``[words]``);
            None: the default vocabulary.
    """

    name: str
    description: str = ""
    seeds: tuple[int, ...] = (0,)
    steps: int = 2000
    stages: int = 3
    eval_trials: int = 20
    vision: str = "project"
    world: str = "realistic"
    camera: tuple[int, int] = (780, 580)
    episode_length: int = 60
    arm_speed: float = ARM_SPEED
    straight_moves: bool = False
    record_every: int = 10
    window: int = 100
    table: Table = field(default_factory=Table)
    teachers: Mapping[str, Teacher] = field(default_factory=dict)
    conditions: tuple[Condition, ...] = ()
    source: str = ""
    vocabulary: Vocabulary | None = None

    @property
    def digest(self) -> str:
        """SHA-256 of the file's text: a run directory belongs to one experiment."""
        return hashlib.sha256(self.source.encode("utf-8")).hexdigest()

    def condition(self, name: str) -> Condition:
        """The condition called ``name``."""
        for c in self.conditions:
            if c.name == name:
                return c
        raise KeyError(name)


# -- checking values --------------------------------------------------------------------------


class _Checker:
    def __init__(self, where: str, *, reading: bool = False) -> None:
        self.where = where
        #: Reading a finished run's experiment: its files (a robot teacher's agent file) and
        #: its policies' factories are not opened again — the run is read wherever it is
        #: and whatever is installed now.
        self.reading = reading
        #: The words a seat hears (the experiment's vocabulary; None: the default), as a job
        #: gives them to its policies.
        self.words: tuple[str, ...] | None = None

    def fail(self, path: str, problem: str) -> ExperimentError:
        return ExperimentError(f"{self.where}: {path}: {problem}")

    def table(self, value: Any, path: str, *, known: set[str], required: set[str] = frozenset()
              ) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(path, f"expected a table, got {_kind(value)} {value!r}")
        unknown = sorted(set(value) - known)
        if unknown:
            raise self.fail(_join(path, unknown[0]),
                            f"unknown key (allowed: {', '.join(sorted(known))})")
        missing = sorted(required - set(value))
        if missing:
            raise self.fail(_join(path, missing[0]), "missing required field")
        return value

    def int_(self, value: Any, path: str, *, lo: int | None = None, hi: int | None = None) -> int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.fail(path, f"expected an integer, got {_kind(value)} {value!r}")
        if lo is not None and value < lo:
            what = "negative" if lo == 0 else f"below {lo}"
            raise self.fail(path, f"must be >= {lo}, got {value} ({what})")
        if hi is not None and value > hi:
            raise self.fail(path, f"must be <= {hi}, got {value}")
        return value

    def num(self, value: Any, path: str, *, lo: float | None = None, hi: float | None = None) -> float:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise self.fail(path, f"expected a number, got {_kind(value)} {value!r}")
        if not math.isfinite(value):
            raise self.fail(path, f"must be a finite number, got {value!r}")
        if lo is not None and value < lo:
            raise self.fail(path, f"must be >= {lo:g}, got {value!r}")
        if hi is not None and value > hi:
            raise self.fail(path, f"must be <= {hi:g}, got {value!r}")
        return float(value)

    def str_(self, value: Any, path: str, *, choices: tuple[str, ...] | None = None,
             name: bool = False) -> str:
        if not isinstance(value, str):
            raise self.fail(path, f"expected a string, got {_kind(value)} {value!r}")
        if choices is not None and value not in choices:
            raise self.fail(path, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        if name and not _NAME.fullmatch(value):
            raise self.fail(path, f"{value!r} is not a name (letters, digits, '_', '-', '.')")
        if name and len(value) > MAX_NAME:    # (it names files and directories of the run)
            raise self.fail(path, f"a name is at most {MAX_NAME} characters, got "
                                  f"{len(value)}: {value[:20]!r}...")
        return value

    def bool_(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, f"must be true or false, got {value!r}")
        return value

    def list_(self, value: Any, path: str, *, min_len: int = 0) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(path, f"expected an array, got {_kind(value)} {value!r}")
        if len(value) < min_len:
            raise self.fail(path, f"needs at least {min_len} entr{'y' if min_len == 1 else 'ies'}")
        return value


def _help_delay(ck: _Checker, value: Any, path: str) -> float:
    """A teacher's ``help_delay`` (s): a number in [0, :data:`MAX_STEP_TIME`)."""
    delay = ck.num(value, path, lo=0)
    if delay >= MAX_STEP_TIME:
        raise ck.fail(path, f"must be below {MAX_STEP_TIME:g} s (she times a gesture within "
                            f"one env step, which lasts at most {MAX_STEP_TIME:g} s), got {value!r}")
    return delay


def _kind(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


# -- the schema ---------------------------------------------------------------------------------

_TOP = {"name", "description", "seeds", "steps", "stages", "eval_trials", "vision", "world", "camera",
        "episode_length", "arm_speed", "straight_moves", "record_every", "window", "table",
        "teachers", "conditions", "vocabulary"}
_TABLE = {"seats", "humans", "human_seats", "robots", "blocks", "balls", "cylinders", "discs",
          "human_profiles", "presence", "demonstrations"}
_ROBOT = {"policy", "params", "seat"}
_TEACHER = {"kind", "p_help", "help_delay", "placement_noise", "present_every", "agent_file",
            "answer_p", "overlook", "p_present", "p_attending", "presence_every", "behaviours",
            "presents", "shuffle_words", "p_help_silent", "heed_asking", "names", "silent"}
#: What only a scripted human teacher has.
_HUMAN_ONLY = ("p_help", "help_delay", "p_present", "p_attending", "presence_every",
               "shuffle_words", "p_help_silent", "heed_asking")
#: What only a robot teacher has (the noises of its seat).
_ROBOT_ONLY = ("agent_file", "answer_p", "overlook", "presents", "names", "silent")
_CONDITION = {"name", "teacher", "policy", "params", "stages", "taught_by", "held"}


#: The seat sizes a policy is checked against at load time besides the experiment's camera:
#: the default arm's motor fields and the env's utterance slots (tested against the env).
N_MOTOR_FIELDS, UTTERANCE_SLOTS = 342, 2


#: Settings of a human profile that only the caregiver (a condition's teacher) has.
_CAREGIVER_ONLY = ("shuffle_words", "p_help_silent", "heed_asking")
_PLAIN = Teacher(name="plain")


def _built(name: str, params: Mapping[str, Any], stages: int, camera: tuple[int, int], *,
           words: tuple[str, ...] | None = None, agent: str = "arm_0") -> Any:
    """A policy as a job would seat it, at seat ``agent`` hearing ``words`` (its factory
    checks its parameters)."""
    return get_policy(name)(
        context=PolicyContext(n_motor_fields=N_MOTOR_FIELDS, image_width=camera[0],
                              image_height=camera[1], utterance_slots=UTTERANCE_SLOTS,
                              agent_id=agent, words=words),
        rng=np.random.Generator(np.random.PCG64(0)), params=policy_params(name, params, stages))


def _policy(ck: _Checker, value: Any, path: str, params: Any, params_path: str, stages: int,
            camera: tuple[int, int], *, agent: str = "arm_0") -> tuple[str, dict[str, Any]]:
    name, params, _ = _seat_policy(ck, value, path, params, params_path, stages, camera,
                                   agent=agent)
    return name, params


def _seat_policy(ck: _Checker, value: Any, path: str, params: Any, params_path: str,
                 stages: int, camera: tuple[int, int], *, agent: str = "arm_0"
                 ) -> tuple[str, dict[str, Any], Any]:
    """A seat's policy name and params, checked by building the policy as a job would
    seat it; with the policy built (None when reading a finished run)."""
    name = ck.str_(value, path)
    if not isinstance(params, dict):
        raise ck.fail(params_path, f"expected a table, got {_kind(params)} {params!r}")
    if ck.reading:                            # (a finished run: what is installed now aside)
        return name, dict(params), None
    if name not in available_policies():
        raise ck.fail(path, f"unknown policy {name!r} (available: "
                            f"{', '.join(available_policies())})")
    staging = params.get("staging") if name == "developmental" else None
    for key, by in (("last_stage", "the condition's stages"),
                    ("see_presence", "table.presence")):
        if isinstance(staging, Mapping) and key in staging:   # set by the run, never the seat
            raise ck.fail(f"{params_path}.staging.{key}",
                          f"a developmental seat's {key} is the run's: set {by} instead")
    try:                      # the factory checks its own parameters
        built = _built(name, params, stages, camera, words=ck.words, agent=agent)
    except (TypeError, ValueError) as exc:
        raise ck.fail(params_path, str(exc)) from None
    return name, dict(params), built


def policy_params(name: str, params: Mapping[str, Any], stages: int) -> dict[str, Any]:
    """A policy's params with the experiment's ``stages`` as the developmental agent's last stage."""
    return with_last_stage(name, params, stages)


def parse_experiment(data: dict[str, Any], *, where: str = "<experiment>", source: str = "",
                     reading: bool = False) -> Experiment:
    """Validate parsed TOML and build the :class:`Experiment`. ``reading``: the experiment
    of a finished run, read back from its store — a robot teacher's agent file is not
    opened again (its ``generation`` reads 0) and policies are not built, so that the run
    reads wherever it lies and whatever is installed; never for running it."""
    ck = _Checker(where, reading=reading)
    top = ck.table(data, "", known=_TOP, required={"name", "seeds", "steps", "teachers", "conditions"})
    name = ck.str_(top["name"], "name", name=True)
    description = ck.str_(top.get("description", ""), "description")
    raw_seeds = top["seeds"]
    if isinstance(raw_seeds, int) and not isinstance(raw_seeds, bool):
        seeds = tuple(range(ck.int_(raw_seeds, "seeds", lo=1, hi=MAX_SEEDS)))
    else:
        items = ck.list_(raw_seeds, "seeds", min_len=1)
        if len(items) > MAX_SEEDS:
            raise ck.fail("seeds", f"at most {MAX_SEEDS} seeds, got {len(items)}")
        seeds = tuple(ck.int_(s, f"seeds[{i}]", lo=0, hi=MAX_SEED) for i, s in enumerate(items))
        if len(set(seeds)) != len(seeds):
            dup = next(s for s in seeds if seeds.count(s) > 1)
            raise ck.fail("seeds", f"seed {dup} is listed twice")
    steps = ck.int_(top["steps"], "steps", lo=1, hi=MAX_STEPS)
    stages = ck.int_(top.get("stages", 3), "stages", lo=1, hi=MAX_STAGE)
    eval_trials = ck.int_(top.get("eval_trials", 20), "eval_trials", lo=1, hi=MAX_EVAL_TRIALS)
    vision = ck.str_(top.get("vision", "project"), "vision", choices=VISION)
    world = ck.str_(top.get("world", "realistic"), "world", choices=WORLD_PROFILES)
    cam = ck.list_(top.get("camera", [780, 580]), "camera")
    if len(cam) != 2:
        raise ck.fail("camera", f"expected [width, height], got {cam!r}")
    camera = (ck.int_(cam[0], "camera[0]", lo=8, hi=4096), ck.int_(cam[1], "camera[1]", lo=8, hi=4096))
    episode_length = ck.int_(top.get("episode_length", 60), "episode_length",
                            lo=MIN_DEVELOP_EPISODE, hi=MAX_EPISODE_LENGTH)
    arm_speed = ck.num(top.get("arm_speed", ARM_SPEED), "arm_speed", lo=MIN_ARM_SPEED, hi=10.0)
    straight_moves = ck.bool_(top.get("straight_moves", False), "straight_moves")
    record_every = ck.int_(top.get("record_every", 10), "record_every", lo=1, hi=MAX_STEPS)
    window = ck.int_(top.get("window", 100), "window", lo=1, hi=MAX_STEPS)
    vocabulary = None
    if "vocabulary" in top:
        words = top["vocabulary"]
        if not isinstance(words, dict):
            raise ck.fail("vocabulary", f"expected a table of meaning = \"word\", got "
                                        f"{_kind(words)} {words!r}")
        problem = vocabulary_problem(words)
        if problem:
            raise ck.fail(f"vocabulary.{problem[0]}", problem[1])
        vocabulary = Vocabulary(entries=tuple(words.items()))
        ck.words = vocabulary.tokens

    # the table
    tb = ck.table(top.get("table", {}), "table", known=_TABLE)
    seats = ck.int_(tb.get("seats", 8), "table.seats", lo=2, hi=MAX_SEATS)
    humans = ck.int_(tb.get("humans", 1), "table.humans", lo=0, hi=MAX_HUMANS)
    if humans < 1:
        raise ck.fail("table.humans", "must be >= 1: the teacher occupies a caregiver's seat")
    blocks = ck.int_(tb.get("blocks", 1), "table.blocks", lo=0, hi=6)
    balls = ck.int_(tb.get("balls", 1), "table.balls", lo=0, hi=6)
    cylinders = ck.int_(tb.get("cylinders", 0), "table.cylinders", lo=0, hi=6)
    discs = ck.int_(tb.get("discs", 0), "table.discs", lo=0, hi=6)
    n_objects = blocks + balls + cylinders + discs
    if n_objects < 1:
        raise ck.fail("table", "needs at least one object (blocks + balls + cylinders + discs >= 1)")
    if n_objects > 6:
        raise ck.fail("table", f"at most 6 objects fit the table, got {n_objects}")
    raw_robots = ck.list_(tb.get("robots", [{}]), "table.robots", min_len=1)
    if len(raw_robots) > MAX_ROBOTS:
        raise ck.fail("table.robots", f"at most {MAX_ROBOTS} robots, got {len(raw_robots)}")
    robots = []
    for i, r in enumerate(raw_robots):
        p = f"table.robots[{i}]"
        r = ck.table(r, p, known=_ROBOT)
        pol, params = _policy(ck, r.get("policy", "developmental"), f"{p}.policy",
                              r.get("params", {}), f"{p}.params", stages, camera, agent=f"arm_{i}")
        seat = None if "seat" not in r else ck.int_(r["seat"], f"{p}.seat", lo=0, hi=seats - 1)
        robots.append(RobotSeat(policy=pol, params=params, seat=seat))
    if len(robots) + humans > seats:
        raise ck.fail("table", f"{len(robots)} robots and {humans} humans do not fit {seats} seats")
    human_seats = None
    given = [r.seat is not None for r in robots]
    if "human_seats" in tb or any(given):
        if not all(given) or "human_seats" not in tb:
            raise ck.fail("table", "impossible seating: give every robot a seat and table.human_seats, "
                                   "or none of them")
        hs = ck.list_(tb["human_seats"], "table.human_seats")
        human_seats = tuple(ck.int_(s, f"table.human_seats[{i}]", lo=0, hi=seats - 1)
                            for i, s in enumerate(hs))
        if len(human_seats) != humans:
            raise ck.fail("table.human_seats", f"lists {len(human_seats)} seats for {humans} humans")
        taken = [r.seat for r in robots] + list(human_seats)
        dup = next((s for s in taken if taken.count(s) > 1), None)
        if dup is not None:
            raise ck.fail("table", f"impossible seating: seat {dup} is taken twice")
    raw_profiles = ck.list_(tb.get("human_profiles", []), "table.human_profiles")
    if raw_profiles and len(raw_profiles) != humans - 1:
        raise ck.fail("table.human_profiles", f"names {len(raw_profiles)} profiles for the "
                                              f"{humans - 1} humans after the first (the first is "
                                              "the condition's teacher)")
    table = Table(seats=seats, humans=humans, human_seats=human_seats, robots=tuple(robots),
                  blocks=blocks, balls=balls, cylinders=cylinders, discs=discs,
                  human_profiles=tuple(ck.str_(x, f"table.human_profiles[{i}]")
                                       for i, x in enumerate(raw_profiles)),
                  presence=ck.bool_(tb.get("presence", False), "table.presence"),
                  demonstrations=ck.bool_(tb.get("demonstrations", True),
                                          "table.demonstrations"))

    # teachers
    raw_teachers = ck.table(top["teachers"], "teachers", known=set(top["teachers"])
                            if isinstance(top["teachers"], dict) else set())
    if not raw_teachers:
        raise ck.fail("teachers", "needs at least one teacher profile")
    teachers = {}
    for tname, t in raw_teachers.items():
        p = f"teachers.{tname}"
        ck.str_(tname, p, name=True)
        t = ck.table(t, p, known=_TEACHER)
        kind = ck.str_(t.get("kind", "human"), f"{p}.kind", choices=("human", "robot"))
        common = {
            "placement_noise": ck.num(t.get("placement_noise", 0.01), f"{p}.placement_noise",
                                      lo=0, hi=1.0),              # (the world's and develop's)
            "present_every": ck.int_(t.get("present_every", 6), f"{p}.present_every", lo=1,
                                     hi=MAX_EPISODE_LENGTH)}
        if kind == "human":
            for key in _ROBOT_ONLY:
                if key in t:
                    raise ck.fail(f"{p}.{key}", f"only a robot teacher has {key} (kind = \"robot\")")
            teachers[tname] = Teacher(
                name=tname, kind=kind, **common,
                p_help=ck.num(t.get("p_help", 1.0), f"{p}.p_help", lo=0, hi=1),
                help_delay=_help_delay(ck, t.get("help_delay", 0.2), f"{p}.help_delay"),
                p_present=ck.num(t.get("p_present", 1.0), f"{p}.p_present", lo=0, hi=1),
                p_attending=ck.num(t.get("p_attending", 1.0), f"{p}.p_attending", lo=0, hi=1),
                presence_every=ck.int_(t.get("presence_every", 10), f"{p}.presence_every", lo=1,
                                       hi=MAX_EPISODE_LENGTH),
                shuffle_words=ck.bool_(t.get("shuffle_words", False), f"{p}.shuffle_words"),
                p_help_silent=ck.num(t.get("p_help_silent", 0.3), f"{p}.p_help_silent", lo=0,
                                     hi=1),
                heed_asking=ck.bool_(t.get("heed_asking", True), f"{p}.heed_asking"),
                behaviours=None if "behaviours" not in t else tuple(
                    ck.str_(b, f"{p}.behaviours[{i}]", choices=tuple(sorted(BEHAVIOURS)))
                    for i, b in enumerate(ck.list_(t["behaviours"], f"{p}.behaviours"))))
        elif "behaviours" in t:
            raise ck.fail(f"{p}.behaviours", "only a scripted human has behaviours")
        else:
            teachers[tname] = _robot_teacher(ck, tname, t, common, table, stages, camera)

    for tname, t in teachers.items():
        if t.shuffle_words and stages < 5:
            raise ck.fail(f"teachers.{tname}.shuffle_words", f"words are stage 5's: it needs "
                                                             f"stages >= 5, got {stages}")
        if not t.heed_asking and stages < 6:
            raise ck.fail(f"teachers.{tname}.heed_asking", f"asking is stage 6's: it needs "
                                                           f"stages >= 6, got {stages}")
        if t.p_help_silent != _PLAIN.p_help_silent and stages < 6:
            raise ck.fail(f"teachers.{tname}.p_help_silent", f"asking is stage 6's: it needs "
                                                             f"stages >= 6, got {stages}")
        if t.kind == "robot" and t.names and stages < 6:
            raise ck.fail(f"teachers.{tname}.names", f"a robot names objects once its voice "
                                                     f"has lifted (stage 6 on): it needs "
                                                     f"stages >= 6, got {stages}")
        for field_ in ("p_present", "p_attending"):
            if t.kind == "human" and getattr(t, field_) < 1.0 and not table.presence:
                raise ck.fail(f"teachers.{tname}.{field_}", f"{getattr(t, field_):g} needs a table "
                                                          "that shows who is there "
                                                          "(table.presence = true)")
        if (t.kind == "human" and t.presence_every != _PLAIN.presence_every
                and not table.presence):
            raise ck.fail(f"teachers.{tname}.presence_every",
                          f"{t.presence_every} needs a table that shows who is there "
                          "(table.presence = true): without it nobody comes and goes")
    if table.presence and stages > 3:
        raise ck.fail("table.presence", f"presence is built through stage 3, got stages = "
                                        f"{stages}")
    if table.presence and table.humans:
        _caregiver_in_view(ck, table, camera)

    for i, pname in enumerate(table.human_profiles):
        if pname not in teachers or teachers[pname].kind != "human":
            raise ck.fail(f"table.human_profiles[{i}]", f"{pname!r} is not a scripted human's "
                                                        "profile (human teachers: " + ", ".join(
                                                            sorted(k for k, t in teachers.items()
                                                                   if t.kind == "human")) + ")")
        # what the caregiver says and hears is the table's (the condition's teacher): a
        # further human's profile gives how she acts, not that
        said = [k for k in _CAREGIVER_ONLY if getattr(teachers[pname], k) != getattr(_PLAIN, k)]
        if said:
            raise ck.fail(f"teachers.{pname}.{said[0]}",
                          f"{pname!r} is a further human's profile (table.human_profiles[{i}]), "
                          f"and {said[0]} is the caregiver's: set it on the condition's teacher")

    # conditions (a taught_by condition's robot teacher is a profile made for it,
    # "robot:<condition>": one a condition may not name, as the file does not define it)
    declared = dict(teachers)
    raw_conds = ck.list_(top["conditions"], "conditions", min_len=1)
    conditions = []
    for i, c in enumerate(raw_conds):
        p = f"conditions[{i}]"
        c = ck.table(c, p, known=_CONDITION, required={"name"})
        cname = ck.str_(c["name"], f"{p}.name", name=True)
        if any(x.name == cname for x in conditions):
            raise ck.fail(f"{p}.name", f"condition {cname!r} is defined twice")
        alike = next((x.name for x in conditions if x.name.lower() == cname.lower()), None)
        if alike is not None:              # (their memories/ folders would be one on some disks)
            raise ck.fail(f"{p}.name", f"condition {cname!r} differs from {alike!r} only in "
                                       "case")
        taught_by = noise = None
        if "taught_by" in c:
            taught_by = ck.str_(c["taught_by"], f"{p}.taught_by")
            if not any(x.name == taught_by for x in conditions):
                earlier = ", ".join(x.name for x in conditions) or "none"
                raise ck.fail(f"{p}.taught_by", f"{taught_by!r} is not an earlier condition "
                                                f"(earlier: {earlier})")
            by = next(x for x in conditions if x.name == taught_by)
            by_policy = by.policy or robots[0].policy
            by_params = by.params if by.policy is not None else robots[0].params
            if not ck.reading and not can_save(_built(by_policy, by_params, stages, camera,
                                                      words=ck.words)):
                raise ck.fail(f"{p}.taught_by", f"{taught_by!r}'s student ({by_policy!r}) "
                                                "cannot be saved, so it cannot teach")
            if "teacher" in c:
                noise = _noise_profile(ck, f"{p}.teacher", c["teacher"], declared)
            teacher = f"robot:{taught_by}" + ("" if noise is None else f"+{noise}")
            if teacher not in teachers:
                teachers[teacher] = _lineage_teacher(ck, p, teacher, table,
                                                     None if noise is None else teachers[noise])
        elif "teacher" not in c:
            raise ck.fail(p, "needs a teacher (a profile) or taught_by (an earlier condition)")
        else:
            teacher = ck.str_(c["teacher"], f"{p}.teacher")
            if teacher not in declared:
                raise ck.fail(f"{p}.teacher", f"unknown teacher {teacher!r} (teachers: "
                                              f"{', '.join(sorted(declared))})")
            if teachers[teacher].behaviours is not None:
                raise ck.fail(f"{p}.teacher", f"{teacher!r} takes part only in "
                                              f"{list(teachers[teacher].behaviours)}: a "
                                              "condition's teacher is the caregiver, who does "
                                              "all the stage asks (name such a profile in "
                                              "table.human_profiles)")
            if teachers[teacher].kind == "robot" and teachers[teacher].agent_file is None:
                raise ck.fail(f"{p}.teacher", f"the robot profile {teacher!r} has no agent_file: "
                                              "give it one, or use it with taught_by (as the "
                                              "noise of an earlier condition's robot)")
        pol, params = None, {}
        if "policy" in c or "params" in c:
            pol, params = _policy(ck, c.get("policy", robots[0].policy), f"{p}.policy",
                                  c.get("params", {}), f"{p}.params", stages, camera)
        cstages = (None if "stages" not in c
                   else ck.int_(c["stages"], f"{p}.stages", lo=1, hi=stages))
        t = teachers.get(teacher) if teacher is not None else None
        for key, at, on in (("shuffle_words", 5, t is not None and t.shuffle_words),
                            ("heed_asking", 6, t is not None and not t.heed_asking)):
            if on and cstages is not None and cstages < at:     # a control that controls nothing
                raise ck.fail(f"{p}.stages", f"its teacher {teacher!r} sets {key}, stage "
                                             f"{at}'s control: it needs stages >= {at}, got "
                                             f"{cstages}")
        held = _held(ck, f"{p}.held", c.get("held", []), cstages or stages)
        if held and (pol or robots[0].policy) != "developmental":
            raise ck.fail(f"{p}.held", f"only a developmental student has constraints to hold; "
                                       f"this condition's student is {(pol or robots[0].policy)!r}")
        conditions.append(Condition(name=cname, teacher=teacher, policy=pol, params=params,
                                    stages=cstages, taught_by=taught_by, noise=noise, held=held))

    named = ({c.teacher for c in conditions} | {c.noise for c in conditions}
             | set(table.human_profiles))
    unused = sorted(set(declared) - named)
    if unused:                                  # (a forgotten condition, most likely)
        raise ck.fail(f"teachers.{unused[0]}", "no condition names it (as its teacher, or as "
                                               "the noise of a taught_by one) and no "
                                               "table.human_profiles: add the condition, or "
                                               "remove the profile")
    reached = max(c.stages or stages for c in conditions)
    kinds = sum(n > 0 for n in (blocks, balls, cylinders, discs))
    if reached >= 5 and kinds < 2:
        raise ck.fail("table", f"words (stage 5 on) need at least two kinds of object to tell "
                               f"apart, got {kinds} (blocks, balls, cylinders, discs)")
    return Experiment(name=name, description=description, seeds=seeds, steps=steps, stages=stages,
                      eval_trials=eval_trials, vision=vision, world=world, camera=camera,
                      episode_length=episode_length, arm_speed=arm_speed,
                      straight_moves=straight_moves,
                      record_every=record_every, window=window,
                      table=table, teachers=teachers, conditions=tuple(conditions), source=source,
                      vocabulary=vocabulary)


def _robot_teacher(ck: _Checker, name: str, t: Mapping[str, Any], common: Mapping[str, Any],
                   table: Table, stages: int, camera: tuple[int, int]) -> Teacher:
    """A robot teacher's profile: its agent file checked like a saved seat's, its seat
    beside the student, its generation from its file."""
    p = f"teachers.{name}"
    for key in _HUMAN_ONLY:
        if key in t:
            raise ck.fail(f"{p}.{key}", "a robot teacher answers with what it learnt; "
                                        f"{key} is a scripted human's")
    noise = {"answer_p": ck.num(t.get("answer_p", 1.0), f"{p}.answer_p", lo=0, hi=1),
             "overlook": ck.num(t.get("overlook", 0.0), f"{p}.overlook", lo=0, hi=1),
             "presents": ck.bool_(t.get("presents", False), f"{p}.presents"),
             "names": ck.bool_(t.get("names", False), f"{p}.names"),
             "silent": ck.bool_(t.get("silent", False), f"{p}.silent")}
    if noise["names"] and noise["silent"]:
        raise ck.fail(f"{p}.names", "a robot teacher that names cannot be silent too")
    if "agent_file" not in t:                 # a noise for conditions taught_by another
        return Teacher(name=name, kind="robot", p_help=0.0, help_delay=0.2, generation=0,
                       seat=_teacher_seat(ck, p, table), **common, **noise)
    path = ck.str_(t["agent_file"], f"{p}.agent_file")
    voice = {k: True for k in ("names", "silent") if noise[k]}
    generation = 0                            # (reading a finished run: the file not opened)
    if not ck.reading:                        # the file is read once, by the seat's check
        _, _, seat = _seat_policy(ck, "saved", f"{p}.agent_file", {"agent_file": path, **voice},
                                  f"{p}.agent_file", stages, camera,
                                  agent=f"arm_{len(table.robots)}")
        generation = seat.meta.get("generation", 0)
        if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
            raise ck.fail(f"{p}.agent_file", f"{path}: meta.generation must be an integer "
                                             f">= 0, got {generation!r}")
    return Teacher(name=name, kind="robot", p_help=0.0, help_delay=0.2, generation=generation,
                   agent_file=path, seat=_teacher_seat(ck, p, table), **common, **noise)


def _noise_profile(ck: _Checker, path: str, value: Any, teachers: Mapping[str, Teacher]) -> str:
    """The robot profile giving a ``taught_by`` condition's teacher its noise: a robot
    profile without an agent file (the teacher itself is the earlier condition's robot)."""
    name = ck.str_(value, path)
    t = teachers.get(name)
    if t is None or t.kind != "robot" or t.agent_file is not None:
        raise ck.fail(path, f"with taught_by the teacher is the earlier condition's robot; "
                            f"teacher may only name a robot profile without agent_file that "
                            f"gives its noise (answer_p, overlook) or asks it to present "
                            f"(presents), got {name!r}")
    return name


def _held(ck: _Checker, path: str, value: Any, stages: int) -> tuple[str, ...]:
    """A condition's held constraints (:func:`socialpoint.curriculum.check_held`)."""
    from socialpoint.curriculum import check_held

    try:
        return check_held(value, stages)
    except ValueError as exc:                    # (the path names the field)
        raise ck.fail(path, str(exc).removeprefix("held: ").removeprefix("held ")) from None


def _caregiver_in_view(ck: _Checker, table: Table, camera: tuple[int, int]) -> None:
    """Refuse a table that shows presence whose caregiver the student's camera cannot see
    (it could never tell whether she is there): the check a development makes, here on
    load."""
    from socialpoint.seating import sees_body_from, table_seats

    robots, humans = table_seats(robots=len(table.robots), humans=table.humans,
                                 seats=table.seats, seating=table.seating)
    if not sees_body_from(seats=table.seats, camera=camera, robot_seat=robots[0],
                          human_seat=humans[0]):
        field_ = "table.human_seats" if table.human_seats else "table.seating"
        raise ck.fail(field_, f"with presence the caregiver (seat {humans[0]}) must sit where "
                              f"the student's camera (seat {robots[0]}) sees her body: seat "
                              f"her across the table from it")


def _teacher_seat(ck: _Checker, path: str, table: Table) -> int:
    """The seat beside the student (the next round the table, else the one before)."""
    from socialpoint.seating import seat_beside, table_seats

    if len(table.robots) + 1 > MAX_ROBOTS:
        raise ck.fail(path, f"a robot teacher is one more robot at the table, and "
                            f"{len(table.robots)} robots + the teacher > {MAX_ROBOTS}")
    robots, humans = table_seats(robots=len(table.robots), humans=table.humans,
                                 seats=table.seats, seating=table.seating)
    seat = seat_beside(robots, humans, table.seats)
    if seat is None:
        raise ck.fail(path, f"no free seat beside the student (seat {robots[0]}) for a robot teacher")
    return seat


def _lineage_teacher(ck: _Checker, path: str, name: str, table: Table,
                     noise: Teacher | None) -> Teacher:
    """The robot teacher of a condition taught by an earlier condition's students (with the
    noise of the robot profile ``noise``, if any): its agent file is known only when that
    job has run (``JobSpec.teacher_job``)."""
    extra = {} if noise is None else {
        "answer_p": noise.answer_p, "overlook": noise.overlook,
        "placement_noise": noise.placement_noise, "present_every": noise.present_every,
        "presents": noise.presents, "names": noise.names, "silent": noise.silent}
    return Teacher(name=name, kind="robot", p_help=0.0, help_delay=0.2,
                   seat=_teacher_seat(ck, path, table), **extra)


def loads_experiment(text: str, *, where: str = "<experiment>", reading: bool = False
                     ) -> Experiment:
    """Parse and validate an experiment from TOML text (``reading``: see
    :func:`parse_experiment`)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ExperimentError(f"{where}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ExperimentError(f"{where}: not valid TOML (nested too deeply)") from None
    except ValueError as exc:      # e.g. an integer of more digits than Python converts
        raise ExperimentError(f"{where}: not valid TOML: {str(exc).splitlines()[0]}") from None
    return parse_experiment(data, where=where, source=text, reading=reading)


def load_experiment(path: str | Path) -> Experiment:
    """Read, parse and validate an experiment file."""
    if not str(path).strip():
        raise ExperimentError(f"{str(path)!r} names no experiment file")
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ExperimentError(f"{path}: no such experiment file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ExperimentError(f"{path}: cannot read it: {exc}") from None
    return loads_experiment(text, where=str(path))
