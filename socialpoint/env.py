"""The shared table as a PettingZoo parallel environment.

Robot arms sit with scripted humans around a round table in pybullet (paper:
Sheldon & Lee, "A developmental approach to the emergence of communication in
socially situated embodied agents", §III, §IV.F, §VI). Each robot moves its
finger over the table by choosing a *motor field* (a joint configuration of its
two planar joints, or a lifted pose at the outer limit of its reach) and may
utter word tokens. There is no "point", "touch" or "give" action: a lifted
finger only *looks* like pointing to a human observer, and the scripted humans
are the ones who interpret it.

This environment is part of the socialpoint library.

| Import             | ``from socialpoint import parallel_env``                     |
|--------------------|--------------------------------------------------------------|
| Actions            | MultiDiscrete                                                |
| Parallel API       | Yes                                                          |
| AEC API            | ``socialpoint.env.env(...)`` (``parallel_to_aec``)           |
| Manual control     | No                                                           |
| Agents             | ``agents = ["arm_0", ..., "arm_{robots-1}"]``                |
| Agents count       | 1-4                                                          |
| Action shape       | ``(1 + max_utterance,)``                                     |
| Action values      | ``[0, n_motor_fields] x [0, len(vocabulary.tokens) - 1]^max_utterance`` |
| Observation space  | Dict (see below)                                             |

Agents
------
One agent per robot arm, ``arm_0 ... arm_{n-1}``. Humans stay inside the
environment (they are part of the world, not agents); their behaviour is set by
``human=HumanConfig(...)``.

Action space
------------
``MultiDiscrete([n_motor_fields + 1] + [len(vocabulary.tokens)] * max_utterance)``:

* ``action[0]`` — the motor field to move to, ``0 ... n_motor_fields - 1``
  (the planar grid first, then the lifted poses; see
  :func:`socialpoint.world.arm.motor_fields`), or ``n_motor_fields``
  (:attr:`SocialPointEnv.stay`) to stay;
* ``action[1:]`` — the utterance, token ids of the table's vocabulary
  (:attr:`SocialPointEnv.vocabulary`; ``tokens[i]`` is token ``i``'s word), 0 = pad
  (silence).

A ``dict(motor=int, say=[ids])`` or a plain ``int`` (motor only) is accepted
too. Anything else, or any value out of range, raises ``ValueError`` /
``TypeError`` naming it; nothing is clipped. A live agent missing from the
action dict stays and says nothing.

Observation space
-----------------
A ``Dict`` with, for ``D`` detection slots and ``K`` heard-token slots:

* ``touch`` — ``MultiBinary(4)``: the finger's touch sensors, front/back/left/right,
  that fired during the step (touch is latched over the step);
* ``joints`` — ``Box(-pi, pi, (3,), float32)``: measured joint1 (shoulder yaw),
  joint2 (elbow), joint3 (lift), rad;
* ``det_mask`` — ``MultiBinary(D)``: which detection slots are filled;
* ``det_kind`` — ``MultiDiscrete([9] * D)``: 0 = empty, else 1 + index in
  :data:`socialpoint.world.vision.KINDS` (effector, hand, block, ball, cylinder, disc,
  body, face: a human at her seat and her face while she is turned towards the table, seen
  only with ``presence_cues``);
* ``det_owner`` — ``MultiDiscrete([5] * D)``: 0 = empty, else 1 + index in
  :data:`socialpoint.world.vision.OWNERS` (self, robot, human, object);
* ``det_uv`` — ``Box((D, 2), float32)``: pixel centroid (u right, v down) in
  this robot's own camera image; 0 in empty slots;
* ``heard`` — ``MultiDiscrete([len(vocabulary.tokens)] * K)``: tokens said by others
  during the step, 0 = pad;
* ``heard_from`` — ``MultiDiscrete([seats + 1] * K)``: the speaker's seat + 1
  for each heard token, 0 = none;
* ``image`` — ``Box(0, 255, (H, W, 3), uint8)``: the camera image, only when
  ``vision="render"``.

Rewards
-------
1.0 for a robot whose finger touched an object during the step (one of its touch sensors
fired), else 0: the curriculum's ``touch`` success signal
(:func:`socialpoint.curriculum.touch_success`), read from the robot's own observation.
Development runs reward each robot by its own stage's success signal instead
(``socialpoint.curriculum.CURRICULUM``), which for stages 1-3 is this one.

Infos
-----
Ground truth for evaluation only (policies must not read it), per agent:
``object_positions`` (world, m), ``object_kinds``, ``fingertip`` (world, m),
``in_reach`` (object name -> bool), ``pointing_at`` (what a human observer
judges the robot to be pointing at, or None), ``touching_objects`` (in the order the
finger first felt them over the step), ``events``
(present / judged_pointing / fetch / request / took / request_ended / said, shared by
all agents; with humans who come and go also ``presence``; with humans who show gives
``demonstrate``; with a human who asks a robot to present ``ask_to_present`` /
``pushed_nearer`` / ``presented`` / ``present_skipped``, and ``request_ended`` with
``to``; ``step_timeout``, with ``sim_time``, when an env step's simulation reaches
``PhysicsConfig.max_step_time`` (4 s simulated by default) while an arm is still
moving, a human is still busy or an object is not at rest: the step ends there),
``sim_steps``,
``detections_dropped`` (detections beyond the slots, the smallest left out),
``heard_dropped`` (tokens heard beyond the ``heard`` slots, the last left out); with
``presence_cues``, ``humans_present`` and ``humans_attending``
(one bool per human: at her seat; at her seat and attending).

Arguments
---------
``parallel_env(robots=1, humans=1, vision="project", render_mode=None,
max_cycles=200, camera_width=None, camera_height=None, camera=None, seats=8, seating=None,
blocks=2, balls=2, cylinders=0, discs=0, p_in_reach=0.5, far_reachable_by=None,
max_utterance=2,
human=HumanConfig(), arm=ArmConfig(), physics=PhysicsConfig(), noise="realistic",
vocabulary=None, presence_cues=False)``

* ``robots`` — 1-4 arms; ``humans`` — 0-3 scripted humans; together they must
  fit ``seats`` (1-8; the default 8 seats every combination; a smaller table
  that does not fit them raises ``ValueError``); ``seating`` lists seat
  indices, robots then humans (default: alternating, spread evenly, so one
  robot and one human sit opposite each other, at seats 0 and 4). Robots on
  neighbouring seats share part of their reach: one can push what the other
  points at into the other's reach (``Placement(..., reachable_by=...)``);
  ``far_reachable_by`` names a robot whose reach holds every spot drawn beyond another
  robot's reach (at a reset and when a human presents), e.g. a robot teacher beside the
  student (default None: a far spot lies in no robot's reach);
* ``vision`` — ``"project"`` (analytic, fast, default) or ``"render"``
  (TinyRenderer image + OpenCV);
* ``render_mode`` — None or ``"rgb_array"`` (an overhead view, uint8 HxWx3);
* ``camera_width``, ``camera_height`` — each robot's image size (px; 780 x 580 when
  neither they nor ``camera`` are given); ``camera`` — a whole
  :class:`~socialpoint.world.config.CameraConfig` instead (its size then; giving it with a
  size of its own is refused);
* ``max_cycles`` — steps per episode before truncation;
* ``noise`` — ``"realistic"`` (default: the paper's robot: actuator error, varying object
  friction and mass, detection jitter and misses, a caregiver whose reaction delay varies
  and who now and then misjudges a point), ``"ideal"`` (the deterministic world, no noise)
  or a :class:`~socialpoint.world.config.NoiseConfig`. All noise is
  seeded from the episode's seed; magnitudes and their reasons in docs/architecture.md.
  With caregiver noise, ``judged_pointing`` events also carry ``reaction_delay``,
  ``misjudged`` and ``fetches``;
* ``vocabulary`` — the words the humans speak and understand, a
  :class:`~socialpoint.vocabulary.Vocabulary` (default: ``socialpoint/data/vocabulary.toml``:
  ball, block, give, cylinder, disc). Its meanings stay in the world; a robot hears token
  ids, and :attr:`SocialPointEnv.words` (read by
  :class:`~socialpoint.agents.policy.PolicyContext`) gives it the words only;
* ``presence_cues`` — the humans' bodies are coloured and each wears a face on a head that
  turns, so that a robot's camera sees who is at a seat (``body``) and who attends to the
  table (``face``); with ``HumanConfig(p_present=..., p_attending=..., presence_every=...)``
  a human comes and goes and looks at the table or away on a seeded schedule, and acts
  (presents, fetches, requests, answers words) only while she is there and attending.
  Off (default): grey bodies that no camera detects, as before. The detection slots grow
  by two per human when on;
* ``HumanConfig(demonstrate=True)`` — a human who shows the robots how another human's
  unanswered request is answered (stage 4's experimenter; see the version history);
* ``HumanConfig(present_through=k)`` — an experimenter who asks robot ``k`` (a robot
  teacher) to present objects to the others: she puts an object for another robot beyond
  its reach, where ``k`` can push it, and asks ``k`` for it with her hand held out on the
  other's side (``infos`` event ``ask_to_present``); each time it has come 4 cm nearer her
  hand she holds her hand out beyond it again (``pushed_nearer``), and once it lies in the
  other's reach she leaves it there (``presented``); after ``request_timeout`` steps with
  no push her way she gives up (``request_ended`` with ``to``). While she waits she judges
  no pointing.

Version history
---------------
* v0 (socialpoint 0.1.0): first release; the ``noise`` argument (``"ideal"`` is the world
  as before, byte for byte, with ``PhysicsConfig(sleep_at_rest=False)`` since objects sleep
  at rest by default, below; the default became ``"realistic"``); eight seats by default; a
  requesting human (``HumanConfig(request=True)``) takes the object within the env step in
  which it comes 4 cm nearer to her and keeps it in her lap, out of view, until she
  presents it again (before: at the next step's start, onto the table at her edge);
  the ``vocabulary`` argument (the default keeps every token id of before, and adds
  cylinder and disc: ``heard`` and the action's token slots grew from 4 to 6 values);
  the ``cylinders`` and ``discs`` arguments (``det_kind`` grew from 5 to 7 values);
  the ``presence_cues`` argument and humans who come and go (``det_kind`` grew from 7 to 9
  values; without presence cues and with the default profile the bytes are as before);
  humans who show gives (``HumanConfig(demonstrate=True)``: when another human's request
  has waited ``demonstrate_after`` steps, her hand goes behind the object, then slides it
  towards the one who asked, who takes it at the next step's start; an ``infos`` event
  ``demonstrate``; off by default, and with one human nothing changes); an experimenter
  who asks a robot to present (``HumanConfig(present_through=...)``, events
  ``ask_to_present`` and ``presented``; off by default, bytes as before); a requesting
  human measures "nearer" from where the object lay when her hand arrived (holding her hand
  out to it again if it moved meanwhile), and gives up within the last step she waits, her
  hand home before it ends (before: from where it lay when she asked, and at the start of
  the step after, her hand still out in the robots' last look); a speaking human who names
  objects with shuffled words (``HumanConfig(shuffle_words=True)``, stage 5's control) and
  a spoken probe said in an episode's first step (``HumanConfig(say_first=...)``); both
  off by default, bytes as before. A caregiver who expects to be asked
  (``HumanConfig(expect_asking=True)``, stage 6): a robot's gesture made while it says the
  request word in the same step is answered with ``p_help``, a silent one with
  ``p_help_silent``; with ``heed_asking=False`` she hears no robot's words (every gesture
  ``p_help_silent``, no fetch on "<request> X"); off by default, bytes as before. A
  caregiver who expects sentences (``HumanConfig(expect_sentences=True)``, stage 7): any
  gesture ``p_help_silent``, "<request> X" fetched as before; a request in words alone
  (``HumanConfig(p_words_only=1.0)``, an evaluation's; 0.5, stage 7's): she says
  "<request> <kind>" and holds her hand out open to the objects in the robot's reach,
  pointing at none (the ``request`` event says ``in_words``); off by default, bytes as
  before. Objects at rest
  sleep in the physics (``PhysicsConfig(sleep_at_rest=True)``, the default since
  2026-12-23): frozen where they lie until touched or moved, which changes the floats of
  every episode with objects; ``PhysicsConfig(sleep_at_rest=False)`` gives the bytes of
  before. Since 2026-12-24: the spaces are kept by the env (a closed env is freed; they
  were cached for the life of the process), a copy made mid-episode (pickle, deepcopy)
  is stepped only after its own ``reset()``, and ``camera`` with a ``camera_width`` /
  ``camera_height`` of its own is refused (the size was silently the camera's). A carried
  object goes up, across above the others and down, colliding with nothing (it went
  through them, and could bump a robot's finger, which felt a touch), and what lies
  on an object a human picks up falls; placement noise keeps a presented spot in or beyond
  the reach as chosen: every carry's floats changed. ``env(...)``, the same table as an
  AEC env (PettingZoo's module convention: ``parallel_env`` and ``env``). Since
  2026-12-24: ``PhysicsConfig(visual_shapes=False)`` builds bodies without visual shapes
  (the same physics and bytes, cheaper resets; ``render`` vision, ``render_mode`` and any
  picture refused), which development runs use wherever they draw nothing. Also
  since 2026-12-24: an action list holding a boolean among its integers is refused (numpy read
  ``[True, 0, 0]`` as field 1); ``camera`` with ``camera_width=780, camera_height=580``
  given too is refused like any other size (the default could not be told from none);
  ``max_cycles`` takes a numpy integer; a reset refused with ``NoSpotError`` leaves the
  seed tree where it was. Since 2026-12-25: an action list is read value by value (a
  nested list, or an integer numpy would read as a float, is refused naming it; numpy
  integers and 0-d integer arrays in a list are taken); a ``say`` given as a set is refused
  (it has no order); an action dict with no keys or a key that is not a string, an
  unhashable agent id for ``observation_space``/``action_space``, and unknown reset options
  with keys of mixed types are refused or warned about by name; ``ArmConfig`` refuses a
  ``step_deg`` that makes more than ``contract.MAX_MOTOR_FIELDS`` motor fields. Every valid
  action and config gives the bytes of before.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from socialpoint.contract import PAD
from socialpoint.curriculum import touch_success
from socialpoint.vocabulary import DEFAULT_VOCABULARY, Vocabulary
from socialpoint.world.config import (
    ArmConfig,
    CameraConfig,
    HumanConfig,
    NoiseConfig,
    ObjectsConfig,
    PhysicsConfig,
    TableConfig,
    WorldConfig,
)
from socialpoint.world.vision import KINDS, OWNERS, Detection
from socialpoint.world.world import NoSpotError, World

RENDER_MODES = ("rgb_array",)


def parallel_env(*, robots: int = 1, humans: int = 1, vision: str = "project",
                 render_mode: str | None = None, **options: Any) -> SocialPointEnv:
    """Make the table environment (PettingZoo ``ParallelEnv``).

    Args:
        robots: Number of robot arms (1-4).
        humans: Number of scripted humans (0-3).
        vision: ``"project"`` or ``"render"``.
        render_mode: None or ``"rgb_array"``.
        **options: Further keyword arguments of :class:`SocialPointEnv`.
    """
    return SocialPointEnv(robots=robots, humans=humans, vision=vision, render_mode=render_mode,
                          **options)


def env(**kwargs: Any) -> AECEnv:
    """The table as a PettingZoo ``AECEnv`` (agents act in turn; an env step runs once
    every live agent has acted): :func:`parallel_env` with the same keyword arguments
    through ``pettingzoo.utils.conversions.parallel_to_aec``. With this and
    :func:`parallel_env` the module is what PettingZoo's test harness expects of an env
    module (``max_cycles_test``)."""
    return parallel_to_aec(parallel_env(**kwargs))


def _is_integer(value: Any) -> bool:
    """Whether ``value`` is an integer (a numpy one, or a 0-d integer array, too; never a
    boolean)."""
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iu"
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _copy_of(seq: np.random.SeedSequence) -> np.random.SeedSequence:
    """A seed sequence in the state of ``seq`` (the same children still to spawn)."""
    return np.random.SeedSequence(seq.entropy, spawn_key=seq.spawn_key, pool_size=seq.pool_size,
                                  n_children_spawned=seq.n_children_spawned)


class SocialPointEnv(ParallelEnv):
    """Robot arms and scripted humans around a shared table (see the module docstring)."""

    metadata = {"render_modes": list(RENDER_MODES), "name": "socialpoint_table_v0",
                "is_parallelizable": True, "render_fps": 4}

    def __init__(self, *, robots: int = 1, humans: int = 1, vision: str = "project",
                 render_mode: str | None = None, max_cycles: int = 200,
                 camera_width: int | None = None, camera_height: int | None = None,
                 seats: int = 8,
                 seating: tuple[int, ...] | None = None, blocks: int = 2, balls: int = 2,
                 cylinders: int = 0, discs: int = 0,
                 p_in_reach: float = 0.5, far_reachable_by: int | None = None,
                 max_utterance: int = 2,
                 human: HumanConfig | None = None, arm: ArmConfig | None = None,
                 physics: PhysicsConfig | None = None, camera: CameraConfig | None = None,
                 noise: str | NoiseConfig = "realistic",
                 vocabulary: Vocabulary | None = None, presence_cues: bool = False) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"unknown render_mode {render_mode!r}; choose None or one of "
                             f"{RENDER_MODES}")
        if (not isinstance(max_cycles, int | np.integer) or isinstance(max_cycles, bool)
                or max_cycles < 1):
            raise ValueError(f"max_cycles must be a positive integer, got {max_cycles!r}")
        max_cycles = int(max_cycles)
        if camera is None:
            camera = CameraConfig(width=780 if camera_width is None else camera_width,
                                  height=580 if camera_height is None else camera_height)
        elif camera_width is not None or camera_height is not None:
            raise ValueError(f"camera={camera!r} and camera_width/camera_height "
                             f"{camera_width}x{camera_height}: give the size in one place")
        self.cfg = WorldConfig(
            robots=robots, humans=humans, vision=vision,
            seating=seating,
            max_utterance=max_utterance, arm=ArmConfig() if arm is None else arm, camera=camera,
            table=TableConfig(seats=seats),
            objects=ObjectsConfig(blocks=blocks, balls=balls, cylinders=cylinders, discs=discs,
                                  p_in_reach=p_in_reach,
                                  far_reachable_by=far_reachable_by),
            human=HumanConfig() if human is None else human,
            physics=PhysicsConfig() if physics is None else physics,
            noise=NoiseConfig.named(noise),
            vocabulary=DEFAULT_VOCABULARY if vocabulary is None else vocabulary,
            presence_cues=presence_cues)
        #: The words spoken at this table, their meanings and token ids (the world's).
        self.vocabulary = self.cfg.vocabulary
        #: The words by token id, without their meanings: all a robot is told of them.
        self.words: tuple[str, ...] = self.vocabulary.tokens
        if render_mode is not None and not self.cfg.physics.visual_shapes:
            raise ValueError(f"render_mode={render_mode!r} draws the table: it needs "
                             "PhysicsConfig(visual_shapes=True), got visual_shapes=False")
        self.render_mode = render_mode
        self.max_cycles = max_cycles
        self.world = World(cfg=self.cfg)
        self.possible_agents = [f"arm_{i}" for i in range(robots)]
        self.agents: list[str] = []
        self._closed = False                     # close() called since the last reset()
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.n_motor_fields = len(self.world.arms[0].fields)
        #: Motor action value meaning "stay where you are".
        self.stay = self.n_motor_fields
        n_participants = robots + humans
        # a human showing presence adds her body (in up to two pieces) and her face
        self.detection_slots = 2 * (self.cfg.objects.count + n_participants
                                    + (humans if presence_cues else 0))
        # A human says at most two words a step ("give block"); a robot max_utterance.
        self.heard_slots = max(max_utterance, 2) * n_participants
        self._seat_of_robot = self.world.robot_seats
        self._seat_of_human = self.world.human_seats
        self._root: np.random.SeedSequence | None = None
        self._cycle = 0
        self._spaces: dict[tuple[str, str], spaces.Space] = {}

    # -- spaces -------------------------------------------------------------------

    def observation_space(self, agent: str) -> spaces.Dict:
        """The agent's observation space: the same object at every call, as PettingZoo asks
        (kept by the env, so it goes with the env)."""
        try:
            got = self._spaces.get(("observation", agent))
        except TypeError:                        # (an unhashable id: named below)
            got = None
        if got is None:
            self._check_agent_id(agent, self.possible_agents)
            got = self._spaces[("observation", agent)] = self._observation_space()
        return got

    def _observation_space(self) -> spaces.Dict:
        d, k = self.detection_slots, self.heard_slots
        cam = self.cfg.camera
        uv_high = np.tile(np.array([cam.width, cam.height], dtype=np.float32), (d, 1))
        parts: dict[str, spaces.Space] = {
            "touch": spaces.MultiBinary(4),
            "joints": spaces.Box(-math.pi, math.pi, (3,), np.float32),
            "det_mask": spaces.MultiBinary(d),
            "det_kind": spaces.MultiDiscrete([len(KINDS) + 1] * d),
            "det_owner": spaces.MultiDiscrete([len(OWNERS) + 1] * d),
            "det_uv": spaces.Box(np.zeros((d, 2), np.float32), uv_high, dtype=np.float32),
            "heard": spaces.MultiDiscrete([len(self.vocabulary.tokens)] * k),
            "heard_from": spaces.MultiDiscrete([self.cfg.table.seats + 1] * k),
        }
        if self.cfg.vision == "render":
            parts["image"] = spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8)
        return spaces.Dict(parts)

    def action_space(self, agent: str) -> spaces.MultiDiscrete:
        """The agent's action space: the same object at every call (kept by the env)."""
        try:
            got = self._spaces.get(("action", agent))
        except TypeError:                        # (an unhashable id: named below)
            got = None
        if got is None:
            self._check_agent_id(agent, self.possible_agents)
            got = self._spaces[("action", agent)] = spaces.MultiDiscrete(
                [self.n_motor_fields + 1] + [len(self.vocabulary.tokens)] * self.cfg.max_utterance)
        return got

    # -- episode --------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, dict], dict[str, dict]]:
        """Start an episode: rebuild the scene, place the objects.

        Args:
            seed: Reseed the environment's generator tree (only when given; later
                episodes go on from it). The first ``reset`` without a seed seeds the tree
                from the operating system's entropy, as Gymnasium does: such a run is not
                reproducible. ``socialpoint``'s own runs always seed their first reset.
            options: Optional episode settings: ``"human"`` — a ``HumanConfig`` for
                this episode (e.g. idle caregivers while the objects constraint holds),
                or a tuple of one per human (each with its own profile);
                ``"layout"`` — object name -> ``"in_reach"`` / ``"far"`` (of arm_0) /
                ``"off"`` (absent this episode) / a
                :class:`~socialpoint.world.config.Placement` (in reach of, or far for,
                any arm, optionally where another arm can push it, e.g.
                ``Placement("far", robot=0, reachable_by=1)``); an object it places is
                put there or the reset is refused (``NoSpotError``, naming it), never put
                elsewhere — the episode that was running is then gone (``agents`` empty)
                but the seed tree has not moved, so the next unseeded reset is the one the
                refused reset would have been; objects it does not name are placed at
                random. Other keys are
                ignored with a warning.
        """
        if seed is not None and (not isinstance(seed, int | np.integer) or isinstance(seed, bool)
                                 or seed < 0):
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict (e.g. {{'layout': ..., 'human': ...}}), "
                            f"got {options!r}")
        options = dict(options or {})
        human = options.pop("human", None)
        if isinstance(human, tuple | list):
            if len(human) != self.world.cfg.humans or not all(isinstance(h, HumanConfig)
                                                               for h in human):
                raise TypeError(f"options['human'] must be a HumanConfig or a tuple of one per "
                                f"human ({self.world.cfg.humans}), got {human!r}")
        elif human is not None and not isinstance(human, HumanConfig):
            raise TypeError(f"options['human'] must be a HumanConfig, got {human!r}")
        layout = options.pop("layout", None)
        if layout is not None and not isinstance(layout, Mapping):
            raise TypeError(f"options['layout'] must be a dict of object name -> place, got {layout!r}")
        if options:
            gymnasium.logger.warn(f"reset() ignores unknown options "
                                  f"{', '.join(sorted(map(repr, options)))}")
        # every argument checked before the seed tree moves: a refused reset changes nothing
        self.world.check_episode(human=human, layout=layout)
        before = None if self._root is None else _copy_of(self._root)   # (spawning moves it)
        if seed is not None:
            self._root = np.random.SeedSequence(int(seed))
        elif self._root is None:
            self._root = np.random.SeedSequence()
        (episode,) = self._root.spawn(1)
        self.agents = []                         # until the new episode is built
        try:
            self.world.reset(episode, human=human, layout=layout)
        except NoSpotError:
            # no spot for a placed object: the episode is gone, but the seed tree is as it
            # was, so the next reset is the one this would have been
            self._root = before
            raise
        self.agents = list(self.possible_agents)
        self._closed = False
        self._cycle = 0
        self._said: list[list[int]] = [[] for _ in self.possible_agents]
        from socialpoint.world.world import StepReport
        return self._observe_all(StepReport())

    def step(self, actions: Mapping[str, Any]
             ) -> tuple[dict[str, dict], dict[str, float], dict[str, bool], dict[str, bool],
                        dict[str, dict]]:
        """Advance one step: every arm moves to its motor field, humans watch and act."""
        if not self.agents and not self._closed:
            raise RuntimeError("step() called with no live agents; call reset() first")
        if self._closed or not self.world.built:
            raise RuntimeError("step() after close(): the physics client is released; call "
                               "reset() to start a new episode")
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict of agent id -> action, got "
                            f"{type(actions).__name__}")
        commands: list[int | None] = [None] * len(self.possible_agents)
        said: list[list[int]] = [[] for _ in self.possible_agents]
        for agent, action in actions.items():
            self._check_agent_id(agent, self.agents)
            motor, tokens = self._parse_action(agent, action)
            i = self._index[agent]
            commands[i] = None if motor == self.stay else motor
            said[i] = tokens
        self._said = said
        heard = [(i, self.vocabulary.words_of(t)) for i, t in enumerate(said) if t]
        report = self.world.step(commands, heard, self._cycle)
        self._cycle += 1
        obs, infos = self._observe_all(report)
        rewards = {a: touch_success(None, obs[a]) for a in self.agents}
        terminations = {a: False for a in self.agents}
        truncated = self._cycle >= self.max_cycles
        truncations = {a: truncated for a in self.agents}
        if truncated:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _check_agent_id(self, agent: Any, allowed: list[str]) -> None:
        if agent not in allowed:
            raise ValueError(f"unknown agent id {agent!r}; agents are {allowed}")

    def _parse_action(self, agent: str, action: Any) -> tuple[int, list[int]]:
        n_say = self.cfg.max_utterance
        if isinstance(action, Mapping):
            extra = set(action) - {"motor", "say"}
            if extra or "motor" not in action:
                got = f"keys {', '.join(sorted(map(repr, action)))}" if action else "no keys"
                raise ValueError(f"action for {agent} must have keys 'motor' and optionally "
                                 f"'say', got {got}")
            raw = action.get("say", [])
            if isinstance(raw, str | bytes | Mapping | AbstractSet) or not isinstance(raw, Iterable):
                raise TypeError(f"utterance ('say') for {agent} must be a list of token ids, "
                                f"got {raw!r}")           # (a set has no order to say them in)
            say = list(raw)
            if len(say) > n_say:
                raise ValueError(f"utterance for {agent} has {len(say)} tokens, at most "
                                 f"{n_say} allowed: {say!r}")
            values = [action["motor"], *say, *([PAD] * (n_say - len(say)))]
        elif isinstance(action, int | np.integer) and not isinstance(action, bool):
            values = [action, *([PAD] * n_say)]
        else:
            if isinstance(action, Sequence) and not isinstance(action, str | bytes):
                # each an integer, read as given: numpy would read True among ints as 1,
                # integers beyond int64 (or an unsigned one beside a negative) as floats,
                # and refuse a nested list in words of its own
                for v in action:
                    if not _is_integer(v):
                        raise TypeError(f"action for {agent} must hold integers, got {v!r} in "
                                        f"{action!r}")
                if len(action) != 1 + n_say:
                    raise ValueError(f"action for {agent} must have shape ({1 + n_say},), got "
                                     f"shape ({len(action)},): {action!r}")
                values = [int(v) for v in action]
                if any(not -2**63 <= v < 2**63 for v in values):
                    raise ValueError(f"action for {agent} holds an integer too large for a "
                                     f"motor field or token id: {action!r}")
            else:
                arr = np.asarray(action)
                if arr.dtype == object:
                    for v in arr.reshape(-1):
                        if not _is_integer(v):
                            raise TypeError(f"action for {agent} must hold integers, got "
                                            f"{v!r} in {action!r}")
                elif arr.dtype.kind not in "iu":
                    raise TypeError(f"action for {agent} must hold integers, got {action!r} "
                                    f"(dtype {arr.dtype})")
                if arr.shape != (1 + n_say,):
                    raise ValueError(f"action for {agent} must have shape ({1 + n_say},), got "
                                     f"shape {arr.shape}: {action!r}")
                values = [int(v) for v in arr] if arr.dtype == object else arr.tolist()
        for v in values:
            if not isinstance(v, int | np.integer) or isinstance(v, bool):
                raise TypeError(f"action for {agent} must hold integers, got {v!r} in {action!r}")
        motor = int(values[0])
        if not 0 <= motor <= self.stay:
            raise ValueError(f"motor field {motor} for {agent} is out of range "
                             f"[0, {self.stay}] ({self.stay} = stay)")
        tokens = [int(t) for t in values[1:]]
        for t in tokens:
            if not 0 <= t < len(self.vocabulary.tokens):
                raise ValueError(f"token id {t} for {agent} is out of range "
                                 f"[0, {len(self.vocabulary.tokens) - 1}]")
        return motor, [t for t in tokens if t != PAD]

    # -- observations -----------------------------------------------------------------

    def _heard_by(self, robot: int) -> list[tuple[int, int]]:
        """(token, speaker seat + 1) pairs heard by a robot this step."""
        out: list[tuple[int, int]] = []
        for h, human in enumerate(self.world.humans):
            seat = self._seat_of_human[h]
            out += [(self.vocabulary.token_id(w), seat + 1) for w in human.said]
        for r, tokens in enumerate(self._said):
            if r != robot:
                out += [(t, self._seat_of_robot[r] + 1) for t in tokens]
        return out

    def _observe_all(self, report: Any) -> tuple[dict[str, dict], dict[str, dict]]:
        world = self.world
        entities = world.entities() if self.cfg.vision == "project" else None
        positions = world.object_positions()
        kinds = {o.name: o.kind for o in world.scene.objects}
        obs, infos = {}, {}
        for agent in self.agents:
            i = self._index[agent]
            image = world.camera_image(i) if self.cfg.vision == "render" else None
            dets = world.detect(i, entities=entities, image=image)
            touch, touched = world.touching(i)
            heard = self._heard_by(i)
            o, dropped = self._encode(world.arms[i].joint_angles(), touch, dets, heard, image)
            obs[agent] = o
            arm = world.arms[i]
            infos[agent] = {
                "object_positions": {k: list(v) for k, v in positions.items()},
                "object_kinds": dict(kinds),
                "fingertip": [float(x) for x in arm.fingertip_world()],
                "in_reach": {k: bool(v[2] > 0 and arm.in_reach(np.asarray(v[:2]),
                                                                margin=world.reach_margin))
                             for k, v in positions.items()},
                "pointing_at": world.pointing_at(i),
                "touching_objects": touched,
                "events": [dict(e) for e in report.events],
                "sim_steps": int(report.sim_steps),
                "detections_dropped": dropped,
                "heard_dropped": max(0, len(heard) - self.heard_slots),
            }
            if self.cfg.presence_cues:
                infos[agent]["humans_present"] = [h.present for h in world.humans]
                infos[agent]["humans_attending"] = [h.attends for h in world.humans]
        return obs, infos

    def _encode(self, joints: np.ndarray, touch: np.ndarray, dets: list[Detection],
                heard: list[tuple[int, int]], image: np.ndarray | None
                ) -> tuple[dict[str, np.ndarray], int]:
        d, k = self.detection_slots, self.heard_slots
        dropped = 0
        if len(dets) > d:
            dropped = len(dets) - d
            # the d largest (the first of equal ones), in their order; by position, so that
            # two equal detections cannot both pass for one kept
            keep = sorted(sorted(range(len(dets)), key=lambda i: -dets[i].area)[:d])
            dets = [dets[i] for i in keep]
        mask = np.zeros(d, np.int8)
        kind = np.zeros(d, np.int64)
        owner = np.zeros(d, np.int64)
        uv = np.zeros((d, 2), np.float32)
        for j, det in enumerate(dets):
            mask[j] = 1
            kind[j] = KINDS.index(det.kind) + 1
            owner[j] = OWNERS.index(det.owner) + 1
            uv[j] = (det.u, det.v)
        tokens = np.zeros(k, np.int64)
        speakers = np.zeros(k, np.int64)
        for j, (t, s) in enumerate(heard[:k]):
            tokens[j], speakers[j] = t, s
        o = {
            "touch": touch.astype(np.int8),
            "joints": joints.astype(np.float32),
            "det_mask": mask, "det_kind": kind, "det_owner": owner, "det_uv": uv,
            "heard": tokens, "heard_from": speakers,
        }
        if image is not None:
            o["image"] = image
        return o, dropped

    # -- rendering ------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """A copy (pickle, deepcopy) holds no physics client: an episode in progress does not
        go with it, and it is stepped only after its own ``reset()``."""
        state = self.__dict__.copy()
        state["agents"] = []
        return state

    def render(self) -> np.ndarray | None:
        """An overhead view of the table (uint8 HxWx3) in ``"rgb_array"`` mode."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; "
                                  "pass render_mode='rgb_array' to parallel_env()")
            return None
        if not self.world.built:
            raise RuntimeError("render() before reset() (or after close())")
        return self.world.top_view()

    def close(self) -> None:
        """Release the physics client and end the episode (no live agents: a
        ``while env.agents:`` loop stops); safe to call twice."""
        self.agents = []
        self._closed = True
        self.world.close()
