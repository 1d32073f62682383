"""The developmental agent: observation -> conditions -> schema memory -> controller -> action.

It sees only its observation (never ``infos`` or simulator state) and knows
nothing of pointing or giving. Its repertoire is the env's: motor fields (the
context-free motor actions of stage 1) and, once it sees things, target actions
"End effector in field F" resolved through its own motor-vision map (stage 2).
Whatever it ends up doing with a far object is what its schemas valued.

Controller (paper §IV.F):

* **play** mode picks among candidate actions by predicted excitement:
  novelty (an action in a context that would create a schema, or a motor schema
  not run since the last constraint was lifted) plus predicted reward, where
  reward is valued through chains of schemas (an action whose outcome puts an
  object where a touch is rewarded is worth the discounted touch). An action is
  eligible only if its excitement is above a threshold below the global
  excitation level (a running mean of the excitement of what was executed);
  among eligible known schemas the fewest activations are preferred.
* **task** mode plans to reward: the most valuable target action, or nothing
  (stay) when no chain leads to reward.

Values of target actions use the robot's contiguous visual space: a field with
no specific schema of its own takes the value of the nearest fields that have
one (within ``neighbour_radius``), falling back to the general ``$x`` schema.
This is the paper's suggested next step (§V.D, "a second generalised schema
representing the pointing space"), done by locality in the image.

From stage 4 on, reaches and moves beside objects near others are valued by
:class:`~socialpoint.agents.social_values.SocialValues` (a part of this agent);
:class:`~socialpoint.agents.choice.Choice` is what the controller considers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from socialpoint.agents.actions import MotorAction, TargetAction
from socialpoint.agents.choice import _NO_PRE, Choice, _Memo
from socialpoint.agents.conditions import Condition, effector, heard, obj, touching
from socialpoint.agents.memory import SchemaMemory
from socialpoint.agents.perception import (
    PRESENCE_CONDITION_KINDS,
    Percept,
    Perception,
    field_radius_for,
)
from socialpoint.agents.rng_state import generator_from_state, generator_state
from socialpoint.agents.schema import Schema
from socialpoint.agents.social_values import (
    _OTHERS,
    LIFT_FELT,
    SocialValues,
    _HeardCount,
    _is_social,
)
from socialpoint.agents.staging import Staging, StagingConfig
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.agents.voice import ALONE, Voice
from socialpoint.validation import (
    MAX_STEPS,
    flag,
    integer,
    number,
    one_of,
    parts_problem,
    probability,
)

#: What a perceptual schema records of a scene: the objects and the others in it.
_WATCHED = _OTHERS | {"object"}


def subject_key(kind: str, presence: frozenset[Condition] = frozenset()) -> str:
    """The key a reach's values are kept under: the object's kind, and, for a robot that sees
    who is there, who is (``"block@attending+present"``): a reach for a block with someone
    attending is another place to learn about than the same reach with nobody there."""
    if not presence:
        return kind
    return kind + "@" + "+".join(sorted(c.kind for c in presence))


def split_key(key: str) -> tuple[str, frozenset[Condition]]:
    """Inverse of :func:`subject_key`: (object kind, presence conditions)."""
    kind, _, tag = key.partition("@")
    return kind, frozenset(Condition(t, ()) for t in tag.split("+")) if tag else frozenset()


def _presence_of(conditions: Iterable[Condition]) -> frozenset[Condition]:
    return frozenset(c for c in conditions if c.kind in PRESENCE_CONDITION_KINDS)


def _key_of(pre: Iterable[Condition]) -> tuple[str, int]:
    """(subject key, field) of a non-social reach context."""
    pre = tuple(pre)
    (kind, f), = ((str(c.args[0]), int(c.args[1])) for c in pre if c.kind == "object")
    return subject_key(kind, _presence_of(pre)), f


@dataclass(frozen=True, kw_only=True)
class DevelopmentalConfig:
    """Parameters of the developmental controller.

    Attributes:
        staging: When LCAS lifts constraints.
        field_radius: Visual-field radius at the paper's 780 px image width (px);
            scaled to the actual width.
        novelty_weight: Excitement of an action that would create a new schema.
        reward_weight: Excitement per unit of predicted (chained) reward.
        activation_bonus: Excitement bonus ``b / (1 + activations)`` of known schemas.
        excitation_threshold: An action runs only if its excitement is at least the
            global excitation level minus this.
        excitation_rate: Update rate of the global excitation level (running mean).
        temperature: Softmax temperature of the random choice among eligible actions.
        discount: Value of reward one schema later (chaining).
        neighbour_radius: Pixel radius (at 780 px width) within which a field takes
            the value of nearby fields' specific schemas.
        neighbours: How many nearest fields to average.
        generalise_every: Steps between two generalisation passes.
        min_task_value: Task mode acts only on a chain worth at least this.
        reliable: Probability above which a motor schema's effector field counts as
            its effect (the motor-vision map).
        prior_weight: Pseudo-activations of the prior (nearby places) in a field's value.
        plane_weight: Pseudo-activations, in that prior, of every place where the robot
            reached for an object of the kind in the same plane of its motor space (their
            activation-weighted mean): the nearby places' evidence is pulled towards what it
            knows of reaching in that plane (hierarchical shrinkage), so that a few unlucky
            neighbours, each tried once, do not condemn a place never tried (0: nearby
            places alone, the noise-free prior).
        kind_weight: Pseudo-activations with which the plane's mean for one kind of object
            is pulled towards its mean over every kind (what reaching in that plane brought,
            whatever was reached for): a kind reached for there only a few times, unluckily,
            borrows from the others (0: each kind alone).
        plane_every: While learning, the plane's pooled value is refreshed every this many
            steps (frozen, it is always exact).
        presence_z: For a robot that sees who is there (``staging.see_presence``): who is
            there counts for a plane of its motor space once its reaches there with these
            people differ from those with others by more than this many standard errors
            (:meth:`DevelopmentalAgent._presence_prior`).
        neighbour_evidence: How much an activation at a nearby place counts, against one at
            the place itself, in the weight of that prior: ``prior_weight`` plus this times
            the nearby places' activations (0: ``prior_weight`` alone, the noise-free
            weight). Where the caregiver helps only sometimes, one failure here then says
            less than several helps around it.
        min_motor_samples: After the vision lift, every motor schema is worth re-running
            (novel) until it has been run this many times, so that its effector field is
            known from repeated samples, not one look.
        max_motor_samples: ... and, while its effector outcome is still ambiguous (its most
            probable effector field below ``reliable``), up to this many times. With noise
            the number of re-runs, and so the length of stage 2, depends on what the robot
            sees. ``min_motor_samples = max_motor_samples = 1`` is the noise-free
            controller's single look (and its motor-vision map that never forgets).
        neighbour_weighting: How nearby places are pooled into a field's prior: ``"uniform"``
            (their plain mean) or ``"activations"`` (weighted by how often each was tried).
        same_motor_plane: Pool only nearby places that the robot reaches in the same plane
            of its motor space (the lift joint used or not, as its own joints tell it):
            the paper's suggested "second generalised schema representing the pointing
            space" (§V.D), found in the robot's body rather than in the image alone.
        approach_radius: Once others are seen (stage 4), the robot may first put its finger
            in a mapped table-plane field within this many pixels (at 780 px width) of an
            object and reach for the object from there; what that does is learnt.
        approach_fields: ... at most this many such fields per object, the nearest.
        approach_similarity: Two reaches for an object look alike when the finger's start
            and the other's hand, each relative to the object in the image, lie within this
            many pixels (at 780 px width) of each other's ...
        approach_weber: ... plus this fraction of their distance from the object.
        approach_anywhere: Reaches look alike by that geometry relative to the object
            wherever the object lay, among reaches into the same plane of the robot's
            motor space (what a push on the table does is learnt once for every place: the
            finger's approach and the other's hand, relative to the object, decide where
            it goes); False: also only for objects within ``neighbour_radius`` of each
            other (giving about half as often; docs/stages.md).
        approach_shrinkage: Pseudo-activations with which the value of reaches alike is
            pulled towards that of every reach for objects near there.
        approach_task_prior: ... in task mode: ``"pooled"``, as in play (robots saved
            before 2026-12-24); ``"before_others"``, towards what reaching for the object
            there was worth before others were seen instead. The reaches near there are
            mostly the ones the robot chose to make, after moving its finger where reaching
            had given, so their pool holds a reach from wherever the finger is at what its
            chosen starts brought; but it is also what draws the robot to objects near
            someone's hand. ``"per_object"`` (the default): which object it acts on is
            what acting on it is worth as pooled, and how it acts on it — which reach or
            move beside — as ``"before_others"`` values the ways. Giving 0.44 / 0.52 / 0.50
            on ten seeds; as a robot teacher its clean students point at 0.63 / 0.09 / 0.74
            of far objects (docs/stages.md).
        caution: In task mode a move beside an object counts for the value of the reach it
            leads to this many standard errors below its estimate (0.5; 0.25 before
            2026-12-22, which went round objects nobody asked for: docs/stages.md).
        A stage-4 action is novel when it would be a reach unlike any the robot made.
        map_tolerance: With repeated samples, a motor field enters the motor-vision map for
            the visual field holding the mean of where it put the effector, if that mean
            lies within this fraction of the field radius from the field's centre.
        landing_surprise: Testing the reliability of its movements (paper Fig. 3): a motor
            command run again lands (its measured joint angles) somewhere near where it
            first landed; when one joint lands more than this many standard deviations of a
            difference of two landings away, the robot is surprised, and the step counts
            as learning in a stage without objects. The standard deviation per joint is the
            robot's own estimate, pooled over every repeated command it has run. Babbling
            therefore lasts until re-running its commands stops surprising it: how long
            depends on how its arm landed. 0: landings never surprise (the noise-free
            controller, whose babbling is one run of every command).
        landing_resolution_deg: ... and never by less than this (degrees): differences the
            arm's settling leaves even without noise (at most about 0.11 degrees) are not
            felt.
        watch_weight: Stage 4, mirror valuing: a watched scene in which someone else's hand
            (the one seen nearest the object) moved an object while another's was near
            joins the pool of reaches as if the robot's finger had started where that hand
            was, with this many pseudo-activations, valued by what its own success signal
            says of the outcome (a give: the object left the table at the next look; else a
            touch). 0: what it watches is recorded and linked but not valued.
        word_goal: Stage 5 on, in task mode: a word heard is a goal (paper §I.A.5, §IV.E:
            goal, not movement). Acting on an object of a kind counts for this many units
            of reward times how often the robot's own reaches for that kind, from anywhere
            (``$x`` over places), have been followed by hearing the words it hears now.
        word_goal_discounted: ... and on a move beside the object counts discounted, as the
            reach it leads to does (robots saved before 2026-12-24, agent files of format
            <= 5). False (the default): a word says which object is wanted, not how to act
            on it, so it counts the same for every way of acting on the named kind (the
            reach from where the finger is and every move beside the object first).
        word_reliability: ... counted only for a kind whose reaches were followed by those
            words more often than the other kinds' by at least this many standard errors
            (a two-proportion z over its activations): a word whose experience says nothing
            reliable of a kind is not acted on. 3, not 2: each heard word is tested against
            every kind (16 tests with four kinds), and at 2 about one robot in three whose
            words were shuffled relied on a word by chance (docs/stages.md). From stage 6
            the same evidence is asked of a word it says: in task mode it says a word only
            where what that word brought beats what everything else it said there brought
            by this many standard errors (``agents.voice``).
        sentence_samples: Stage 7, in play: a sentence ("<word> $x") is novel until it has
            been said this many times about objects reached on one plane (at 20 the right
            sentence stood only 2.6-3.5 standard errors clear on seeds 1802-1803).
        sweep_radius: Stage 4: a move beside an object is not offered when the robot's own
            body says its way would pass within this many pixels (at 780 px width) of the
            object, on the way or at its end — from the joint angles of the motor fields it
            ran and where each put its effector in its image, every joint moving at one
            speed (lowered and straightened first when leaving the raised plane): a move
            that knocks the object on its way is a push, not a move beside it. 0: every
            move beside is offered (robots saved before 2026-12-23).
        straight_ways: The way of a move over the table is reckoned as the straight line in
            its image from where the effector is to where the goal field put it (a body
            whose moves keep to a line: ``ArmConfig.straight_moves``), not from the joints
            moving at one speed. False (the default): joint-space ways.
    """

    staging: StagingConfig = field(default_factory=StagingConfig)
    field_radius: float = 10.0
    novelty_weight: float = 1.0
    reward_weight: float = 1.0
    activation_bonus: float = 0.15
    excitation_threshold: float = 0.35
    excitation_rate: float = 0.05
    temperature: float = 0.05
    discount: float = 0.9
    neighbour_radius: float = 60.0
    neighbours: int = 6
    generalise_every: int = 20
    min_task_value: float = 0.25
    reliable: float = 0.8
    prior_weight: float = 1.0
    plane_weight: float = 8.0
    kind_weight: float = 8.0
    neighbour_evidence: float = 0.5
    plane_every: int = 100
    presence_z: float = 2.0
    min_motor_samples: int = 2
    max_motor_samples: int = 5
    map_tolerance: float = 0.6
    neighbour_weighting: str = "activations"
    same_motor_plane: bool = True
    approach_radius: float = 90.0
    approach_fields: int = 16
    approach_similarity: float = 20.0
    approach_weber: float = 0.3
    approach_anywhere: bool = True
    approach_shrinkage: float = 3.0
    approach_task_prior: str = "per_object"
    caution: float = 0.5
    landing_surprise: float = 3.0
    landing_resolution_deg: float = 0.2
    watch_weight: float = 0.0
    word_goal: float = 2.0
    word_goal_discounted: bool = False
    word_reliability: float = 3.0
    sentence_samples: int = 60
    sweep_radius: float = 25.0
    straight_ways: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.staging, StagingConfig):
            raise TypeError(f"staging must be a StagingConfig, got {self.staging!r}")
        for name in ("field_radius", "temperature", "neighbour_radius"):
            number(name, getattr(self, name), positive=True)
        for name in ("discount", "reliable", "excitation_rate"):
            number(name, getattr(self, name), lo=0.0, hi=1.0)
            if getattr(self, name) == 0:
                raise ValueError(f"{name} must be in (0, 1], got 0")
        for name in ("novelty_weight", "reward_weight", "activation_bonus", "excitation_threshold",
                     "min_task_value", "prior_weight", "plane_weight", "kind_weight",
                     "neighbour_evidence", "presence_z", "watch_weight", "word_goal",
                     "word_reliability"):
            number(name, getattr(self, name), lo=0.0)
        integer("neighbours", self.neighbours, lo=1, hi=1000)
        integer("sentence_samples", self.sentence_samples, lo=0, hi=MAX_STEPS)
        number("approach_radius", self.approach_radius, positive=True)
        number("approach_similarity", self.approach_similarity, positive=True)
        number("approach_weber", self.approach_weber, lo=0.0, hi=10.0)
        number("approach_shrinkage", self.approach_shrinkage, lo=0.0)
        number("caution", self.caution, lo=0.0)
        number("sweep_radius", self.sweep_radius, lo=0.0, hi=1000.0)
        flag("straight_ways", self.straight_ways)
        integer("approach_fields", self.approach_fields, lo=0, hi=1000)
        integer("generalise_every", self.generalise_every, lo=1, hi=MAX_STEPS)
        integer("plane_every", self.plane_every, lo=1, hi=MAX_STEPS)
        integer("min_motor_samples", self.min_motor_samples, lo=1, hi=100)
        integer("max_motor_samples", self.max_motor_samples, lo=self.min_motor_samples, hi=100)
        number("map_tolerance", self.map_tolerance, lo=0.0, hi=1.0)
        number("landing_surprise", self.landing_surprise, lo=0.0, hi=100.0)
        number("landing_resolution_deg", self.landing_resolution_deg, lo=0.0, hi=90.0)
        one_of("neighbour_weighting", self.neighbour_weighting, ("uniform", "activations"))
        one_of("approach_task_prior", self.approach_task_prior,
               ("pooled", "before_others", "per_object"))
        for name in ("same_motor_plane", "approach_anywhere", "word_goal_discounted"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be true or false, got {getattr(self, name)!r}")

    @classmethod
    def noise_free(cls, **changes: Any) -> DevelopmentalConfig:
        """The controller as it was for the noise-free world: one look at each motor field
        after the vision lift, a motor-vision map that never forgets, a plain mean of the 3
        nearest places as a field's prior (not pulled towards the plane's places, weighed
        as one activation), landings that never surprise, saturation on novelty alone and
        reaches alike only for objects near each other.
        In the ideal world with every object awake (``DevelopConfig.sleep_at_rest=False``)
        it reproduces the earlier development to the byte (tested)."""
        base = dict(min_motor_samples=1, max_motor_samples=1, neighbours=3, plane_weight=0.0,
                    neighbour_evidence=0.0, kind_weight=0.0, landing_surprise=0.0,
                    neighbour_weighting="uniform", same_motor_plane=False,
                    approach_anywhere=False, sweep_radius=0.0, approach_task_prior="pooled",
                    staging=StagingConfig(probability_change=None))
        return cls(**{**base, **changes})

    @property
    def repeated_samples(self) -> bool:
        """Whether the motor-vision map is learnt from repeated samples (and revised)."""
        return self.max_motor_samples > 1


@dataclass
class EpisodeState:
    """What the agent carries from one step of an episode to the next."""

    percept: Percept | None = None
    choice: Choice | None = None


class DevelopmentalAgent(SocialValues):
    """A robot that develops through LCAS stages with its own schema memory.

    Args:
        n_motor_fields: Number of motor fields of the arm (the action space's first
            dimension minus the "stay" value).
        image_width: Width of the robot's camera image (px).
        utterance_slots: Token slots of the action after the motor field.
        rng: The agent's own random generator.
        config: Controller parameters.
        words: The word of each token id it hears (id 0: silence), without their meanings
            (None: the default vocabulary's words).
    """

    def __init__(self, *, n_motor_fields: int, image_width: int, utterance_slots: int,
                 rng: np.random.Generator, config: DevelopmentalConfig | None = None,
                 words: tuple[str, ...] | None = None) -> None:
        if not isinstance(n_motor_fields, int) or n_motor_fields < 1:
            raise ValueError(f"n_motor_fields must be a positive integer, got {n_motor_fields!r}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator, got {rng!r}")
        self.cfg = config or DevelopmentalConfig()
        if not isinstance(utterance_slots, int) or utterance_slots < 0:
            raise ValueError(f"utterance_slots must be an integer >= 0, got {utterance_slots!r}")
        last = self.cfg.staging.last_stage       # its voice lifts at 6, sentences at 7
        need = 2 if last >= 7 else 1 if last >= 6 else 0
        if utterance_slots < need:
            raise ValueError(f"a robot that goes on to stage {last} says up to {need} words "
                             f"at once: it needs {need} utterance slots in its action, got "
                             f"{utterance_slots} (the table's max_utterance)")
        self.n_motor_fields = n_motor_fields
        self.stay = n_motor_fields
        self.utterance_slots = utterance_slots
        self.rng = rng
        self.scale = image_width / 780.0
        self.memory = SchemaMemory(
            visual_fields=VisualFields(field_radius_for(image_width, self.cfg.field_radius)),
            retain_experience=True)
        self.words = words
        self.perception = Perception(fields=self.memory.visual_fields, words=words)
        self.staging = Staging(cfg=self.cfg.staging)
        self.steps = 0
        self.excitation = self.cfg.novelty_weight          # starts eager
        self.max_reward = 0.0                              # the largest reward it has had
        self.joints: dict[int, tuple[float, float, float]] = {}
        #: Repeated landings: how many, and per joint the sum of squared differences
        #: (rad^2) from where each command first landed (the robot's own reliability).
        self._landings = 0
        self._landing_sq = np.zeros(3)
        self._eff_map: dict[int, tuple[int, float]] = {}    # effector field -> (motor, p)
        self._eff_fields = np.zeros(0, dtype=np.int64)
        self._eff_centres = np.zeros((0, 2))
        self._target_fields: dict[str, set[int]] = {}
        #: Sums and counts of where each motor field put the effector in the image (px).
        self._uv_sum = np.zeros((n_motor_fields, 2))
        self._uv_n = np.zeros(n_motor_fields, dtype=np.int64)
        #: Stage 4: every context the robot reached for an object from, by kind: (object
        #: field, effector field or -1, the nearest other's condition or None), in the order
        #: first tried.
        self._approaches: dict[str, list[tuple[int, int, Condition | None]]] = {}
        #: ... and the index of each there.
        self._approach_seen: dict[tuple[str, tuple[int, int, Condition | None]], int] = {}
        #: Watched outcomes of remembered reaches (``watch_weight``): (kind, row index) ->
        #: [sum of values x weight, weight]; the scene awaiting its outcome.
        self._watched: dict[tuple[str, int], list[float]] = {}
        self._watch_pending: tuple[str, int, int] | None = None
        #: Stage 6 on: its lexicon and what its utterances brought (``agents.voice``).
        self.voice = Voice()
        # (kind, field) of each object -> its best target value, at the last look
        self._next_values: dict[tuple[str, int], float] = {}
        #: A seat's role, not something learnt (``saved`` seats' ``names``): with its voice
        #: lifted, every target action also says the robot's own name for the kind of
        #: object it is about (:meth:`name_of`), where it has one and does not say it already.
        self.names_objects = False
        self._init_caches()

    def _init_caches(self) -> None:
        """Arrays and memos derived from the memory (rebuilt after a restore)."""
        n = self.n_motor_fields
        #: Per motor field: run since the last lift; its context-free schema known, its
        #: reward probability and activations (kept up to date as motor schemas change).
        self._tested = np.zeros(n, dtype=np.int64)          # runs since the last lift
        self._m_ambiguous = np.zeros(n, dtype=bool)
        self._m_known = np.zeros(n, dtype=bool)
        self._m_value = np.zeros(n, dtype=np.float64)
        self._m_acts = np.zeros(n, dtype=np.int64)
        for k in range(n):
            self._refresh_motor(k)
        self._motor_field: dict[int, int] = {}            # motor -> field holding its mean
        self._motor_dist = np.full(n, math.inf)            # ... and how far from its centre
        self._field_members: dict[int, set[int]] = {}      # field -> motors placed there
        self._kind_arrays: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._contexts: dict[tuple[str, int], tuple[frozenset[Condition], TargetAction]] = {}
        self._reach_ids: dict[tuple[str, int], int] = {}   # (kind, field) -> its reach's schema id
        self._near: dict[tuple[str, int], tuple[int, ...]] = {}
        #: per kind: its stage-4 values, kept while they hold (``SocialValues._sync_values``)
        self._kind_values: dict[str, dict] = {}
        self._values_dirty: set[str] = set()           # kinds whose reaches joined or were watched
        self._values_sync: list = [None, 0]            # (epoch, memory version) they are of
        #: ... and, kept apart until what they read changes: values near places ((kind,
        #: field) -> (value,); per kind, the fields kept), reaches' values ((kind, reach) ->
        #: (value,)), which values near places read each reach ((kind, reach) -> fields) and
        #: what read each value near a place ((kind, field) -> (kind, reach or -1 for a
        #: value of that kind's))
        self._near_kept: dict[tuple[str, int], tuple[float]] = {}
        self._near_at: dict[str, set[int]] = {}
        self._near_readers: dict[tuple[str, int], set[int]] = {}
        self._near_users: dict[tuple[str, int], set[tuple[str, int]]] = {}
        self._row_kept: dict[tuple[str, int], tuple[tuple[float, int] | None]] = {}
        self._values_held = False                  # synced for the decision being made
        self._way_buffer: np.ndarray | None = None     # scratch of SocialValues._way_seen
        self._heard_all: dict[str, tuple[dict[str, float], float]] | None = None  # per kind
        self._target_values = _Memo()          # per (non-motor version, map version, learning)
        self._map_version = 0                  # counts changes of the motor-vision map
        self._plane_values = _Memo()           # while learning, per plane_every epoch
        self._planes = _Memo()                 # field -> its reach plane, per map version
        self._body = _Memo()                   # its joints and effector places, per map version
        self._planes_of_rows = _Memo()         # kind -> its reaches' planes, per map version
        self._learning = False                 # inside a learning step (see _plane_value)
        self._approach_arrays: dict[str, tuple[np.ndarray, ...]] = {}
        #: per reach: its schema's context, replaced by the schema's id once it exists
        self._approach_keys: dict[str, list[tuple[frozenset[Condition], TargetAction] | int]] = {}
        self._near_rows: dict[tuple, list] = {}    # (kind, field) -> nearest reaches, as they join
        self._pool_rows = _Memo()                  # candidate -> nearest reaches, per map version
        self._alike_store = _Memo()                # (kind, field, other, finger) -> alike reaches
        self._gotos: dict[int, TargetAction] = {}
        self._made_conditions: dict[Any, Condition] = {}   # (kind, field) or field -> its condition
        self._near_fields: dict[int, tuple[int, ...]] = {}
        #: per kind: what each of its reaches adds to the words heard after them
        self._heard_kept: dict[str, _HeardCount] = {}
        self._row_by_id: dict[int, tuple[str, int]] = {}   # schema id -> (kind, its reach)

    def _refresh_motor(self, k: int) -> Schema | None:
        s = self.memory.find(_NO_PRE, MotorAction(k))
        if s is not None:
            self._m_known[k] = True
            self._m_value[k] = s.mean_reward
            self._m_acts[k] = s.activations
            eff = [st.probability for st in s.post if st.condition.kind == "effector"]
            self._m_ambiguous[k] = bool(eff) and max(eff) < self.cfg.reliable
        return s

    # -- the policy protocol ------------------------------------------------------

    @classmethod
    def for_env(cls, env: Any, agent: str, *, rng: np.random.Generator,
                config: DevelopmentalConfig | None = None) -> DevelopmentalAgent:
        """An agent sized from an env's spaces, hearing its words (``env.words``: by token
        id, without their meanings)."""
        nvec = env.action_space(agent).nvec
        width = int(env.observation_space(agent)["det_uv"].high[0, 0])
        words = getattr(env, "words", None)
        return cls(n_motor_fields=int(nvec[0]) - 1, image_width=width,
                   utterance_slots=len(nvec) - 1, rng=rng, config=config,
                   words=None if words is None else tuple(words))

    def initial_state(self) -> EpisodeState:
        """State at the start of an episode."""
        return EpisodeState()

    def forced(self, state: EpisodeState, action: np.ndarray) -> EpisodeState:
        """The episode state as if it had chosen ``action`` itself, silent (for a replay
        that puts another first action in its place: its next choice then starts from
        where its finger went, not from where it meant to send it)."""
        k = int(action[0])
        choice = (Choice("stay", None) if k == self.stay
                  else Choice("motor", k, _NO_PRE, MotorAction(k)))
        return EpisodeState(percept=state.percept, choice=choice)

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: EpisodeState, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, EpisodeState]:
        """Learn from the outcome of the previous action, then choose the next one.

        Args:
            observation: This agent's observation (nothing else is read).
            reward: Reward for the previous action.
            state: The episode state returned by the previous call.
            learn: Record experience and grow visual fields (False: frozen memory).
            mode: ``"play"`` or ``"task"``.

        Returns:
            (env action, new episode state).
        """
        if mode not in ("play", "task"):
            raise ValueError(f"mode must be 'play' or 'task', got {mode!r}")
        self._learning = learn
        try:
            return self._step(observation, reward, state, learn=learn, mode=mode)
        finally:
            self._learning = False

    def _step(self, observation: Mapping[str, np.ndarray], reward: float, state: EpisodeState, *,
              learn: bool, mode: str) -> tuple[np.ndarray, EpisodeState]:
        percept = self.perception.perceive(observation, constrained=self.staging.constrained,
                                           learn=learn)
        if learn and state.percept is not None and state.choice is not None:
            novel = self._learn(state.percept, state.choice, percept, observation, reward)
            self._watch(state.percept, percept)
            if "objects" not in self.staging.constrained:       # saturation on prediction
                novel = _surprised(state.choice, reward)
            if self.staging.observe(self.steps, novel) is not None:
                self._tested[:] = 0
            if self.steps % self.cfg.generalise_every == 0:
                self.memory.generalise()
        voiced = "voice" not in self.staging.constrained
        if learn and voiced:
            self.voice.hear(sorted(str(c.args[0]) for c in percept.heard_conditions()))
        current = state.choice.motor if state.choice is not None else None
        choice = self._choose(percept, mode=mode, learn=learn, current=current)
        if learn and voiced and state.choice is not None and state.choice.words is not None:
            # what the last utterance brought: the step's reward and, discounted, what the
            # object it acted on is worth where it went (the action's post-condition: nothing
            # if it stayed where it was; 0 if it is gone or nothing can be done with it)
            # (an episode's last utterance is not valued: nothing is chosen after it)
            kind, f = _object_of(state.choice.pre)
            moved = (kind, f) not in percept.objects
            # (where it went is not known by field: the best of its kind now in view)
            after = max((v for (k, _), v in self._next_values.items() if k == kind),
                        default=0.0) if moved else 0.0
            context = (state.choice.spoken_in if state.choice.kind == "speak"
                       else self._voice_context(state.choice.motor))
            if context is not None:
                self.voice.record(context, state.choice.words,
                                  reward + self.cfg.discount * after)
        if learn:
            self.steps += 1
        return self._encode(choice), EpisodeState(percept, choice)

    def _encode(self, choice: Choice) -> np.ndarray:
        """The env action of a choice: its motor field (or stay) and its utterance."""
        if len(choice.say) > self.utterance_slots:
            raise ValueError(f"utterance {choice.say!r} has more tokens than the "
                             f"{self.utterance_slots} slots of the action")
        action = np.zeros(1 + self.utterance_slots, dtype=np.int64)
        action[0] = self.stay if choice.motor is None else choice.motor
        action[1:1 + len(choice.say)] = choice.say
        return action

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: EpisodeState) -> None:
        """Learn from the last action of an episode (no new action is chosen)."""
        if state.percept is None or state.choice is None:
            return
        percept = self.perception.perceive(observation, constrained=self.staging.constrained)
        self._learn(state.percept, state.choice, percept, observation, reward)

    # -- learning -------------------------------------------------------------------

    def _learn(self, before: Percept, choice: Choice, after: Percept,
               observation: Mapping[str, np.ndarray], reward: float) -> bool:
        self.max_reward = max(self.max_reward, float(reward))
        if choice.kind in ("stay", "speak"):
            return False
        body = set()
        if after.effector_field is not None:
            body.add(effector(after.effector_field))
        if after.touching:
            body.add(touching())
        changed = after.object_conditions() - before.object_conditions()
        post = frozenset(body | changed)
        k = choice.motor
        assert k is not None
        novel = False
        if k not in self.joints:
            self.joints[k] = tuple(float(x) for x in observation["joints"])
            self._map_version += 1                 # which plane a place is reached in
        elif self.cfg.landing_surprise > 0:
            novel = self._landed(k, observation["joints"])
        motor = MotorAction(k, joints=self.joints[k])
        # stages with objects saturate on prediction: probability changes are not looked for
        change = (self.cfg.staging.probability_change if "objects" in self.staging.constrained
                  else None)
        before_motor = self.memory.find(_NO_PRE, motor) if change is not None else None
        result = self.memory.record(_NO_PRE, motor, post, reward=reward)
        novel |= result.novel or _changed(before_motor, result.schema, change)
        self._tested[k] += 1
        self._update_motor_map(k, self._refresh_motor(k))
        self._sample_effector(k, after.effector_uv)
        if choice.kind == "target":
            assert isinstance(choice.action, TargetAction)
            # what it heard after acting on an object (once "words" lift) is part of what
            # that action brought
            post = post | after.heard_conditions()
            before = (self.memory.find(choice.pre, choice.action) if change is not None else None)
            result = self.memory.record(choice.pre, choice.action, post, reward=reward)
            novel |= result.novel or _changed(before, result.schema, change)
            if _is_social(choice.pre):
                self._note_approach(choice.pre, choice.action)
                return novel
            kind, f = _key_of(choice.pre)
            fields = self._target_fields.setdefault(kind, set())
            if f not in fields:
                fields.add(f)
                self._kind_arrays.pop(kind, None)
                self._forget_neighbours_near(kind, f)
        return novel

    def _landed(self, k: int, joints: np.ndarray) -> bool:
        """Where a repeated command landed: whether it surprised the robot (a joint beyond
        ``landing_surprise`` standard deviations of its estimate, and never within
        ``landing_resolution_deg``), then that estimate updated with the landing."""
        d = np.asarray(joints, dtype=np.float64) - np.asarray(self.joints[k])
        # of a difference of two landings (twice the variance of one); 0 before any re-run
        sd = np.sqrt(self._landing_sq / max(self._landings, 1))
        limit = np.maximum(self.cfg.landing_surprise * sd,
                           math.radians(self.cfg.landing_resolution_deg))
        surprised = bool(np.any(np.abs(d) > limit))
        self._landings += 1
        self._landing_sq += d * d
        return surprised

    def _watch(self, before: Percept, after: Percept) -> None:
        """Watching others (paper §IV.E), once the "others" constraint has lifted: when the
        objects it sees changed while its own finger touched nothing and another's hand or
        effector was in view, what it saw becomes a perceptual (action-less) schema — the
        objects and the others' hands and effectors before, and after, in its own camera
        frame. The memory links it to the robot's own schemas that bring about the same
        world change (goal, not movement: a hand moving with no object changing makes no
        goal and no link). (Stages with objects saturate on prediction, so what it watches
        does not count towards saturation.)
        """
        if "others" in self.staging.constrained:
            return
        self.watch_outcome(before, after)
        if after.touching:
            return
        if before.object_conditions() == after.object_conditions():
            return
        pre = frozenset(c for c in before.conditions if c.kind in _WATCHED)
        if any(c.kind in _OTHERS for c in pre):
            post = frozenset(c for c in after.conditions if c.kind in _WATCHED)
            self.memory.record_observation(pre, post)

    def _update_motor_map(self, k: int, s: Schema | None) -> None:
        """What motor field ``k`` reliably does, into the motor-vision map: its most probable
        effector field, if at least ``reliable`` (the single-look map, which never forgets;
        with repeated samples :meth:`_place_motor` builds the map instead)."""
        if s is None or self.cfg.repeated_samples:
            return
        best = None
        for st in s.post:
            c = st.condition
            if c.kind == "effector" and st.probability >= self.cfg.reliable:
                if best is None or st.probability > best[1]:
                    best = (int(c.args[0]), st.probability)
        if best is None:
            return
        f, p = best
        old = self._eff_map.get(f)
        if old is None or p > old[1]:
            self._eff_map[f] = (k, p)
            if old is None or old[0] != k:
                self._map_version += 1
            if old is None:
                if self.cfg.same_motor_plane:
                    self._near.clear()
                self._near_fields.clear()
                self._eff_fields = np.append(self._eff_fields, f)
                self._eff_centres = np.vstack([self._eff_centres,
                                               self.memory.visual_fields.centre(f)])

    def _sample_effector(self, k: int, uv: tuple[float, float] | None) -> None:
        """One more look at where motor field ``k`` puts the effector (repeated samples)."""
        if uv is None or not self.cfg.repeated_samples:
            return
        self._uv_sum[k, 0] += uv[0]
        self._uv_sum[k, 1] += uv[1]
        self._uv_n[k] += 1
        self._place_motor(k)

    def _place_motor(self, k: int) -> None:
        """Put motor field ``k`` in the motor-vision map by the mean of its effector samples:
        the visual field holding that mean, if it lies within ``map_tolerance`` of the
        field's radius from its centre and ``k`` has been sampled ``min_motor_samples``
        times. Each field keeps the motor whose mean lies nearest its centre."""
        n = int(self._uv_n[k])
        old = self._motor_field.get(k)
        new, dist = None, math.inf
        if n >= self.cfg.min_motor_samples:
            u, v = self._uv_sum[k] / n
            f = self.memory.visual_fields.field_of(float(u), float(v))
            if f is not None:
                cu, cv = self.memory.visual_fields.centre(f)
                dist = math.hypot(u - cu, v - cv)
                if dist <= self.cfg.map_tolerance * self.memory.visual_fields.radius:
                    new = f
        self._motor_dist[k] = dist
        if new is None:
            self._motor_field.pop(k, None)
        else:
            self._motor_field[k] = new
            self._field_members.setdefault(new, set()).add(k)
        if old is not None and old != new:
            self._field_members[old].discard(k)
        changed = False
        for f in {old, new} - {None}:
            members = self._field_members.get(f, set())
            best = min(members, key=lambda m: (self._motor_dist[m], m), default=None)
            had = f in self._eff_map
            was = self._eff_map[f][0] if had else None
            if best is None:
                self._eff_map.pop(f, None)
            else:
                s = self.memory.find(_NO_PRE, MotorAction(best))
                self._eff_map[f] = (best, 0.0 if s is None else s.probability(effector(f)))
            if was != best:
                self._map_version += 1
            changed |= had != (f in self._eff_map)
        if changed:
            self._near.clear()                     # which plane a place is reached in may change
            self._near_fields.clear()
            keep = [f for f in self._eff_fields.tolist() if f in self._eff_map]
            keep += [f for f in self._eff_map if f not in set(keep)]
            self._eff_fields = np.array(keep, dtype=np.int64)
            vf = self.memory.visual_fields
            self._eff_centres = (np.array([vf.centre(f) for f in keep]) if keep
                                 else np.zeros((0, 2)))

    # -- the motor-vision map --------------------------------------------------------

    def resolve(self, target_field: int) -> int | None:
        """Motor field that puts the effector in (or nearest to) a visual field."""
        hit = self._eff_map.get(target_field)
        if hit is not None:
            return hit[0]
        if len(self._eff_fields) == 0:
            return None
        c = np.asarray(self.memory.visual_fields.centre(target_field))
        i = int(np.argmin(np.sum((self._eff_centres - c) ** 2, axis=1)))
        return self._eff_map[int(self._eff_fields[i])][0]

    @property
    def motor_vision_map(self) -> dict[int, int]:
        """Effector field -> the motor field that reliably puts the effector there."""
        return {f: k for f, (k, _) in self._eff_map.items()}

    # -- valuing -------------------------------------------------------------------------

    def reach_context(self, kind: str, f: int) -> tuple[frozenset[Condition], TargetAction]:
        """The schema context of reaching for an object of ``kind`` seen in visual field
        ``f``: pre-conditions {Object kind in field f} (and, for a robot that sees who is
        there, who is: ``kind`` is then a :func:`subject_key`), action "End effector in
        field f" (immutable values, made once per place)."""
        key = (kind, f)
        got = self._contexts.get(key)
        if got is None:
            name, presence = split_key(kind)
            got = self._contexts[key] = (frozenset({obj(name, f)}) | presence,
                                         TargetAction(frozenset({effector(f)})))
        return got

    def _reach_schema(self, kind: str, f: int) -> Schema | None:
        """The specific schema of reaching for an object of ``kind`` in field ``f``
        (:meth:`reach_context`), as the memory has it now; once found, looked up by its id
        (a schema keeps its id and is never removed)."""
        key = (kind, f)
        sid = self._reach_ids.get(key)
        if sid is not None:
            return self.memory[sid]
        s = self.memory.find(*self.reach_context(kind, f))
        if s is not None:
            self._reach_ids[key] = s.id
        return s

    def _specific_value(self, s: Schema, depth: int) -> float:
        r = s.mean_reward
        if depth <= 0:
            return r
        chain = 0.0
        pre = s.pre
        presence = _presence_of(pre)
        for st in s.post:
            c = st.condition
            if c.kind == "object" and c not in pre:
                chain += st.probability * self.target_value(
                    subject_key(str(c.args[0]), presence), int(c.args[1]), depth - 1)
        return max(r, self.cfg.discount * min(1.0, chain))

    def _kind_fields(self, kind: str) -> tuple[np.ndarray, np.ndarray] | None:
        """Sorted visual fields holding a specific schema for reaching an object of ``kind``,
        and their centres (kept as arrays, rebuilt when a field joins)."""
        got = self._kind_arrays.get(kind)
        if got is None:
            known = self._target_fields.get(kind)
            if not known:
                return None
            fields = np.fromiter(sorted(known), dtype=np.int64, count=len(known))
            vf = self.memory.visual_fields
            got = (fields, np.array([vf.centre(int(x)) for x in fields], dtype=np.float64))
            self._kind_arrays[kind] = got
        return got

    def _neighbours(self, kind: str, f: int) -> tuple[int, ...]:
        """The nearest other fields (at most ``neighbours``, within ``neighbour_radius``, nearest
        first) that hold a specific schema for reaching an object of ``kind``. Geometry only:
        kept until a field joins the kind's places."""
        key = (kind, f)
        got = self._near.get(key)
        if got is not None:
            return got
        arrays = self._kind_fields(kind)
        out: list[int] = []
        if arrays is not None:
            fields, centres = arrays
            others = fields != f
            if others.any():
                fields, centres = fields[others], centres[others]
                c = np.asarray(self.memory.visual_fields.centre(f))
                d = np.sqrt(np.sum((centres - c) ** 2, axis=1))
                radius = self.cfg.neighbour_radius * self.scale
                if self.cfg.same_motor_plane:
                    plane = self._reach_plane(f)
                    for i in np.argsort(d, kind="stable"):
                        if d[i] > radius or len(out) >= self.cfg.neighbours:
                            break
                        if self._reach_plane(int(fields[i])) == plane:
                            out.append(int(fields[i]))
                else:
                    for i in np.argsort(d, kind="stable")[: self.cfg.neighbours]:
                        if d[i] > radius:
                            break
                        out.append(int(fields[i]))
        self._near[key] = got = tuple(out)
        return got

    def _forget_neighbours_near(self, kind: str, g: int) -> None:
        """Field ``g`` has joined ``kind``'s places: forget the neighbour lists of ``kind``
        that it could enter — those of the fields within ``neighbour_radius`` of it (with a
        hair's margin); a field farther away lies beyond every such list's radius, so the
        others stay exact."""
        keys = [k for k in self._near if k[0] == kind]
        if not keys:
            return
        vf = self.memory.visual_fields
        centres = np.array([vf.centre(k[1]) for k in keys], dtype=np.float64)
        d = np.sqrt(np.sum((centres - np.asarray(vf.centre(g))) ** 2, axis=1))
        for k, near in zip(keys, d <= self.cfg.neighbour_radius * self.scale + 1e-6,
                           strict=True):
            if near:
                del self._near[k]

    def reach_plane(self, f: int) -> bool | None:
        """Whether reaching into visual field ``f`` is a reach into the raised plane (a
        point, beyond the table plane), False for the table plane, None if it cannot reach
        there yet (its own proprioception: :meth:`_reach_plane`)."""
        return self._reach_plane(f)

    def _reach_plane(self, f: int) -> bool | None:
        """Whether reaching into visual field ``f`` uses the lift joint: the robot's own
        proprioception of the motor field its motor-vision map resolves ``f`` to (the table
        plane or the raised plane of paper Fig. 5); None if it cannot reach there yet."""
        planes = self._planes.fresh(self._map_version)
        if f in planes:
            return planes[f]
        k = self.resolve(f)
        got = None if k is None or k not in self.joints else self.joints[k][2] > LIFT_FELT
        planes[f] = got
        return got

    def _neighbour_value(self, kind: str, f: int, depth: int) -> tuple[float, float] | None:
        """Value of the nearest other fields (within ``neighbour_radius``) that hold a
        specific schema for reaching an object of ``kind`` — their mean, each weighted by its
        activations (``neighbour_weighting = "activations"``: what was tried often says more)
        or plainly (``"uniform"``) — and the weight of that evidence (their activations, or
        their number); None if there are none."""
        vals, weights = [], []
        for g in self._neighbours(kind, f):
            gs = self._reach_schema(kind, g)
            if gs is not None:
                vals.append(self._specific_value(gs, depth))
                weights.append(gs.activations)
        if not vals:
            return None
        if self.cfg.neighbour_weighting == "uniform":
            return float(np.mean(vals)), float(len(vals))
        return float(np.dot(vals, weights) / sum(weights)), float(sum(weights))

    def _target_memo(self) -> _Memo:
        """The memo of target values: they hold until a schema other than a motor schema or
        the motor-vision map next changes, and are kept apart while learning (when the
        plane's pool may be older than the memory)."""
        return self._target_values.fresh(
            (self.memory.version_beyond_motor, self._map_version, self._learning))

    def _plane_value(self, kind: str, plane: bool | None, depth: int) -> float | None:
        """Activation-weighted mean value of every place holding a specific schema for
        reaching an object of ``kind`` whose reach lies in motor plane ``plane`` (with
        ``same_motor_plane`` off, every place: ``plane`` None), pulled with ``kind_weight``
        pseudo-activations towards the same mean over every kind of object; None if no
        kind has a place there.
        While learning it is what the robot knew of the plane when it last pooled it
        (every ``plane_every`` steps: pooling every place, chained, costs ~6 ms, several
        decisions' worth, and the pool moves slowly); frozen, it is exact (memoised with the
        target values)."""
        memo = (self._plane_values.fresh(self.steps // self.cfg.plane_every) if self._learning
                else self._target_memo())
        key = ("plane", kind, plane, depth)
        if key in memo:
            return memo[key]
        kw = self.cfg.kind_weight
        if kw > 0:
            tag = kind.partition("@")[2]          # pooled with who is there kept apart
            every = {k: self._plane_pool(k, plane, depth) for k in sorted(self._target_fields)
                     if k.partition("@")[2] == tag}
            total, weight = every.get(kind, (0.0, 0.0))
            t_all = sum(t for t, _ in every.values())
            w_all = sum(w for _, w in every.values())
            if w_all:
                total, weight = total + kw * t_all / w_all, weight + kw
        else:
            total, weight = self._plane_pool(kind, plane, depth)
        memo[key] = got = total / weight if weight else None
        return got

    def _plane_pool(self, kind: str, plane: bool | None, depth: int) -> tuple[float, float]:
        """(activation-weighted sum of values, activations) of the places where the robot
        reached for an object of ``kind`` in motor plane ``plane``."""
        total = weight = 0.0
        for g in sorted(self._target_fields.get(kind, ())):
            if self.cfg.same_motor_plane and self._reach_plane(g) != plane:
                continue
            gs = self._reach_schema(kind, g)
            if gs is not None:
                total += gs.activations * self._specific_value(gs, depth)
                weight += gs.activations
        return total, weight

    def _general_value(self, kind: str, f: int) -> float:
        pre, act = self.reach_context(kind, f)
        best = 0.0
        for m in self.memory.applicable(pre):
            if m.is_general and m.action == act:
                best = max(best, m.schema.mean_reward)
        return best

    def _presence_prior(self, kind: str, f: int, depth: int) -> float | None:
        """For a robot that sees who is there, the prior of a place no nearby place informs
        (instead of the general schema's value, which is mostly its touches).

        Whether who is there matters is itself learnt, from the robot's own reaches into the
        place's plane of its motor space (every kind of object): with these people there
        (``kind``'s presence) against with others there. When the two differ by more than
        ``presence_z`` standard errors, the situation counts: the prior is what reaches into
        that plane brought in it, pulled towards nothing (``plane_weight``
        pseudo-activations: little seen of a situation that matters says little comes of
        it). Otherwise — or never seen with these people there — the place is worth what
        it is worth with others there (weighted by what the robot knows of each); None if
        it knows neither.
        """
        plane = self._reach_plane(f) if self.cfg.same_motor_plane else None
        tag = kind.partition("@")[2]
        own_t = own_w = other_t = other_w = 0.0
        for k in sorted(self._target_fields):
            t, w = self._plane_pool(k, plane, depth)
            if k.partition("@")[2] == tag:
                own_t, own_w = own_t + t, own_w + w
            else:
                other_t, other_w = other_t + t, other_w + w
        if own_w and other_w:
            own, other = own_t / own_w, other_t / other_w
            p = min(max(other_t + own_t, 0.0) / (own_w + other_w), 1.0)
            se = math.sqrt(max(p * (1.0 - p), 1e-6) * (1.0 / own_w + 1.0 / other_w))
            if abs(own - other) > self.cfg.presence_z * se:
                return own_t / (own_w + self.cfg.plane_weight)
        name = kind.partition("@")[0]
        total = weight = 0.0
        for other_key in sorted(self._target_fields):
            if other_key == kind or other_key.partition("@")[0] != name:
                continue
            near = self._neighbour_value(other_key, f, depth)
            s = self._reach_schema(other_key, f)
            w = (near[1] if near is not None else 0.0) + (s.activations if s is not None else 0)
            if w > 0:
                total += w * self.target_value(other_key, f, depth, across=False)
                weight += w
        if weight:
            return total / weight
        return own_t / (own_w + self.cfg.plane_weight) if own_w else None

    def target_value(self, kind: str, f: int, depth: int = 1, *, across: bool = True) -> float:
        """Predicted (chained) reward of reaching for an object of ``kind`` in field ``f``.

        The prior is what the robot knows of nearby places: the mean value of the nearest
        fields with a specific schema (within ``neighbour_radius``), pulled towards the mean
        of every such place in the same plane of the robot's motor space with
        ``plane_weight`` pseudo-activations; where no nearby place was tried, the general
        ``$x`` schema's value. A specific schema for ``f`` itself moves the estimate away
        from the prior as its activations accumulate: ``(n v + n0 prior) / (n + n0)`` with
        ``n0 = prior_weight + neighbour_evidence * N`` (``N``: the nearby places'
        activations), so one unlucky failure (the caregiver took the object away mid-reach)
        does not condemn a place for ever, while repeated ones do.

        For a robot that sees who is there (``kind`` a :func:`subject_key`), a place with no
        nearby place tried takes :meth:`_presence_prior` when it has one (``across``: may
        it look at the place with others there; False inside that look).

        Values are memoised until a schema other than a motor schema or the motor-vision
        map next changes (a value is made of target and general schemas, and of which plane
        of its motor space the robot reaches a place in).
        """
        memo = self._target_memo()
        key = (kind, f, depth) if across else (kind, f, depth, False)
        hit = memo.get(key)
        if hit is not None:
            return hit
        near = self._neighbour_value(kind, f, depth)
        w = self.cfg.plane_weight
        evidence = 0.0
        if near is None:
            prior = None
            if self.staging.cfg.see_presence and across:
                prior = self._presence_prior(kind, f, depth)
            if prior is None:
                prior = self._general_value(kind, f)
        else:
            v, evidence = near
            prior = v
            if w > 0:
                plane = self._plane_value(kind, self._reach_plane(f) if self.cfg.same_motor_plane
                                          else None, depth)
                if plane is not None:
                    prior = (evidence * v + w * plane) / (evidence + w)
        s = self._reach_schema(kind, f)
        if s is None:
            value = prior
        else:
            n, n0 = s.activations, self.cfg.prior_weight + self.cfg.neighbour_evidence * evidence
            value = (n * self._specific_value(s, depth) + n0 * prior) / (n + n0)
        memo[key] = value
        return value

    # -- choosing -----------------------------------------------------------------------

    def _targets(self, percept: Percept, *, learn: bool, current: int | None,
                 task: bool = False) -> list[Choice]:
        """Target actions toward the objects seen (with their excitement)."""
        if "vision" in self.staging.constrained or not self._eff_map:
            return []
        if "others" not in self.staging.constrained:
            return self._social_targets(percept, learn=learn, current=current, task=task)
        cfg = self.cfg
        out = []
        presence = _presence_of(percept.conditions)
        for name, f in percept.objects:
            kind = subject_key(name, presence)
            pre, act = self.reach_context(kind, f)
            k = self.resolve(f)
            if k is None or k == current:
                continue          # nothing to reach: the effector is already there
            s = self.memory.find(pre, act)
            novel = learn and self.memory.would_be_new(pre, act)
            value = self.target_value(kind, f)
            out.append(Choice("target", k, pre, act, novel, value, 0 if s is None else s.activations,
                              cfg.novelty_weight * novel + cfg.reward_weight * value))
        return out

    def _motor_novelty(self, learn: bool) -> np.ndarray:
        """Per motor field: would running it be novel? An unknown motor schema is; just after
        vision is switched on, every motor schema promises new (visual) post-conditions until
        it has been re-run ``min_motor_samples`` times, and while its effector outcome is
        ambiguous up to ``max_motor_samples`` times; later lifts bring new contexts instead."""
        if not learn:
            return np.zeros(self.n_motor_fields, dtype=bool)
        rerun = "vision" not in self.staging.constrained and self.staging.lifted[-1][0] == "vision"
        if not rerun:
            return ~self._m_known
        cfg = self.cfg
        more = (self._tested < cfg.min_motor_samples) | (
            (self._tested < cfg.max_motor_samples) & self._m_ambiguous)
        return ~self._m_known | more

    def _choose(self, percept: Percept, *, mode: str, learn: bool, current: int | None) -> Choice:
        """Choose the next action. Motor candidates are valued in bulk (arrays kept up to
        date as motor schemas change), target candidates one by one (a few objects)."""
        targets = self._targets(percept, learn=learn, current=current, task=mode == "task")
        if "voice" not in self.staging.constrained:
            self._next_values = {}
            for c in targets:
                o = _object_of(c.pre)
                self._next_values[o] = max(c.value, self._next_values.get(o, -math.inf))
            targets = targets + self._sentences(percept, learn=learn, task=mode == "task")
        if mode == "task":
            best = max(targets, key=lambda c: c.value, default=None)
            if best is None or best.value < self.cfg.min_task_value:
                return Choice("stay", None)
            ties = [c for c in targets if c.value >= best.value - 1e-9]
            return self._voiced(ties[int(self.rng.integers(len(ties)))], mode)
        cfg = self.cfg
        novel = self._motor_novelty(learn)
        exc = cfg.novelty_weight * novel + cfg.reward_weight * self._m_value
        acts = self._m_acts
        if targets:
            exc = np.concatenate([exc, [c.excitement for c in targets]])
            novel = np.concatenate([novel, [c.novel for c in targets]])
            acts = np.concatenate([acts, [c.activations for c in targets]])
        top = float(exc.max())
        floor = min(self.excitation, top) - cfg.excitation_threshold
        eligible = np.flatnonzero(exc >= floor)
        e_exc, e_novel = exc[eligible], novel[eligible]
        scores = e_exc + np.where(e_novel, 0.0, cfg.activation_bonus / (1.0 + acts[eligible]))
        z = (scores - scores.max()) / cfg.temperature
        p = np.exp(z)
        p /= p.sum()
        i = int(eligible[int(self.rng.choice(len(eligible), p=p))])
        if i < self.n_motor_fields:
            choice = Choice("motor", i, _NO_PRE, MotorAction(i), bool(novel[i]),
                            float(self._m_value[i]), int(acts[i]), float(exc[i]))
        else:
            choice = targets[i - self.n_motor_fields]
            if learn and "objects" not in self.staging.constrained and choice.kind == "target":
                kind, f = _key_of(choice.pre)
                choice = replace(choice, expected=self.target_value(kind, f, 0))
        if learn:
            self.excitation += cfg.excitation_rate * (choice.excitement - self.excitation)
        return self._voiced(choice, mode)

    def _voice_context(self, k: int | None) -> str | None:
        """The context of an utterance: the motor plane of the reach it goes with ("raised"
        or "table", from the robot's own joints; None if it never ran it)."""
        if k is None or k not in self.joints:
            return None
        return "raised" if self.joints[k][2] > LIFT_FELT else "table"

    def name_of(self, kind: str) -> str | None:
        """Its own word for objects of ``kind`` (stage 7): the word of its lexicon that its
        experience most reliably goes with reaches for that kind (``word_goal``: its share
        among the kinds, counted only past ``word_reliability``), None if no word does."""
        best, share = None, 0.0
        for w in self.voice.lexicon:
            g = self.word_goal(kind, frozenset({heard(w)}))
            if g > share:
                best, share = w, g
        return best

    def _sentences(self, percept: Percept, *, learn: bool, task: bool) -> list[Choice]:
        """Stage 7: for each object seen that it has a name for, saying a sentence about it
        with the arm kept still — a word of its lexicon, then its own name for the object
        ("<word> $x"). What each such sentence brought is pooled over every object and
        place, by the plane it would reach the object in (``voice.ALONE``). In play it
        babbles one sentence per object (a word drawn at random), novel until said
        ``sentence_samples`` times in that plane; in task mode it says, of the sentences
        whose outcomes beat those of a reach said with its best word there by
        ``word_reliability`` standard errors, the best one — worth the reach's value plus
        the difference."""
        if "sentences" in self.staging.constrained or not self.voice.lexicon:
            return []
        cfg = self.cfg
        out = []
        for kind, f in percept.objects:
            name = self.name_of(kind)
            plane = self._voice_context(self.resolve(f))
            if name is None or plane is None:
                continue
            context = ALONE[plane]
            if task:
                word = self.voice.best(plane, reliability=cfg.word_reliability)
                sentence, best = None, -math.inf
                for u in self.voice.sentences():
                    mean, _ = self.voice.outcome(context, u)
                    z = self.voice.reliability(context, u, against=(plane, word))
                    if z >= cfg.word_reliability and z > 0 and mean > best:
                        sentence, best = u, mean
                if sentence is None:
                    continue
                value = (self._next_values.get((kind, f), 0.0) + best
                         - self.voice.outcome(plane, word)[0])
                n = self.voice.outcome(context, sentence)[1]
                novel = False
            else:
                options = self.voice.sentences()
                sentence = options[int(self.rng.integers(len(options)))]
                value, n = self.voice.outcome(context, sentence)
                novel = learn and n < cfg.sentence_samples
            say = tuple(self.perception.words.index(w) for w in (sentence[0], name))
            out.append(Choice("speak", None, frozenset({obj(kind, f)}), None, novel, value, n,
                              cfg.novelty_weight * novel + cfg.reward_weight * value,
                              say=say, words=sentence, spoken_in=context))
        return out

    def _voiced(self, choice: Choice, mode: str) -> Choice:
        """A target action with what it says once the voice lifts (stage 6): a word
        babbled in play, in task mode the one whose outcomes reliably beat the rest's."""
        if choice.kind != "target" or "voice" in self.staging.constrained:
            return choice
        if mode == "play":
            words = self.voice.babble(self.rng)
        else:
            words = self.voice.best(self._voice_context(choice.motor),
                                    reliability=self.cfg.word_reliability)
        words = words[:self.utterance_slots]
        said = words
        if self.names_objects:                 # (what it learns about is still ``words``)
            name = self.name_of(_object_of(choice.pre)[0])
            if name is not None and name not in words and len(words) < self.utterance_slots:
                said = (*words, name)
        say = tuple(self.perception.words.index(w) for w in said)
        return replace(choice, say=say, words=words)

    # -- the policy protocol's optional members ----------------------------------------------

    @property
    def lifts(self) -> list[tuple[str, int]]:
        """(constraint, step) of every lift so far."""
        return list(self.staging.lifted)

    @property
    def constrained(self) -> frozenset[str]:
        """LCAS input constraints still in force."""
        return self.staging.constrained

    @property
    def stage(self) -> int:
        """Current developmental stage (1 + the constraints lifted)."""
        return self.staging.stage

    def tally(self, state: EpisodeState) -> dict[str, Any]:
        """Cheap per-step counts for the timeline."""
        return {"stage": self.staging.stage, "schemas": len(self.memory),
                "visual_fields": len(self.memory.visual_fields),
                "choice": state.choice.kind if state.choice is not None else "stay"}

    def object_value(self, observation: Mapping[str, np.ndarray]) -> float | None:
        """The robot's own value of reaching for what it sees: the mean chained value of the
        target actions toward the objects in ``observation`` (None if it sees none).
        Read-only: no memory, field or generator changes."""
        percept = self.perception.perceive(observation, constrained=self.staging.constrained,
                                           learn=False)
        if not percept.objects:
            return None
        presence = _presence_of(percept.conditions)
        return float(np.mean([self.target_value(subject_key(kind, presence), f)
                              for kind, f in percept.objects]))

    def candidate_actions(self, observation: Mapping[str, np.ndarray]) -> list[int]:
        """The motor fields of the target actions it would weigh in task mode at an episode's
        start, seeing ``observation`` (reaching for each object it sees, or once others are
        seen also moving beside one first), sorted. Read-only: no memory, field or
        generator changes."""
        percept = self.perception.perceive(observation, constrained=self.staging.constrained,
                                           learn=False)
        choices = self._targets(percept, learn=False, current=None, task=True)
        return sorted({c.motor for c in choices if c.motor is not None})

    def reach_fields(self) -> list[int]:
        """Visual fields its motor-vision map can put the effector in (sorted)."""
        return sorted(self._eff_map)

    def effector_field(self, observation: Mapping[str, np.ndarray]) -> int | None:
        """The visual field its own effector is seen in (frozen: no new fields)."""
        return self.perception.perceive(observation, constrained=frozenset(),
                                        learn=False).effector_field

    def effector_in(self, observation: Mapping[str, np.ndarray], field: int) -> bool:
        """Whether its own effector is seen inside visual field ``field`` (within the field's
        radius of its centre; fields overlap, so this is not always the one field the
        effector's condition names)."""
        uv = self.perception.perceive(observation, constrained=frozenset(), learn=False).effector_uv
        if uv is None:
            return False
        vf = self.memory.visual_fields
        cu, cv = vf.centre(field)
        return (uv[0] - cu) ** 2 + (uv[1] - cv) ** 2 <= vf.radius ** 2

    # -- saving and restoring (the agent file) ---------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Everything the robot has learnt and the state of its generator, JSON-ready.

        With the same constructor arguments, :meth:`load_state_dict` of this gives an agent
        that acts bit for bit as this one (see :mod:`socialpoint.agents.agent_file`).
        """
        from socialpoint.agents.persistence import memory_to_dict

        return {
            "memory": memory_to_dict(self.memory),
            "memory_pending": self.memory.pending_generalisation(),
            "staging": self.staging.to_dict(),
            "steps": self.steps,
            "excitation": self.excitation,
            "max_reward": self.max_reward,
            "runs_since_lift": [int(x) for x in self._tested],
            "effector_samples": [[float(x), float(y), int(c)]
                                 for (x, y), c in zip(self._uv_sum, self._uv_n, strict=True)],
            "joints": [[k, list(q)] for k, q in self.joints.items()],
            "landings": {"n": self._landings, "sq": [float(x) for x in self._landing_sq]},
            "motor_vision_map": [[f, k, p] for f, (k, p) in self._eff_map.items()],
            "map_order": [int(f) for f in self._eff_fields],
            "motor_places": [[k, f, float(self._motor_dist[k])] for k, f in self._motor_field.items()],
            "target_fields": {kind: sorted(fs) for kind, fs in self._target_fields.items()},
            "approaches": {kind: [[a, e, None if o is None else [o.kind, int(o.args[0])]]
                                  for a, e, o in rows] for kind, rows in self._approaches.items()},
            # where it reckons its body puts the finger (kept per motor-vision map, so not
            # always from its latest samples): what a move's way passes, as it last reckoned
            "body_reckoned": self._body_reckoned(),
            "plane_pool": {"epoch": (-1 if self._plane_values.version is None
                                     else self._plane_values.version),
                           "values": [[k[1], k[2], k[3], v] for k, v in self._plane_values.items()]},
            "rng": generator_state(self.rng),
            **({} if self.voice.empty else {"voice": self.voice.to_dict()}),
            **({} if not self._watched and self._watch_pending is None else {"watched": {
                "outcomes": [[kind, i, total, weight]
                             for (kind, i), (total, weight) in self._watched.items()],
                "pending": None if self._watch_pending is None else list(self._watch_pending)}}),
        }

    def _body_reckoned(self) -> dict[str, list] | None:
        """The body its sweeping checks reckon from now, if it has reckoned it for the
        present motor-vision map (:meth:`SocialValues._body_arrays`), JSON-ready."""
        got = self._body.get("body") if self._body.version == self._map_version else None
        if got is None:
            return None
        joints, uv = got
        return {"joints": joints.tolist(), "uv": uv.tolist()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore what :meth:`state_dict` saved.

        Raises:
            ValueError / TypeError / KeyError: The state is damaged (the message names the part).
        """
        from socialpoint.agents.persistence import memory_from_dict

        if not isinstance(state, Mapping):
            raise TypeError(f"state must be an object, got {type(state).__name__}")
        problem = parts_problem(state, sorted(_STATE_KEYS), "a developmental robot's state")
        if problem:
            raise ValueError(problem)
        _check_shapes(state)
        n_land, land_sq = _landings_from(state.get("landings", {"n": 0, "sq": [0.0, 0.0, 0.0]}))
        memory = memory_from_dict(state["memory"])
        memory.set_pending_generalisation(state["memory_pending"])
        if memory.visual_fields.radius != self.memory.visual_fields.radius:
            raise ValueError(f"memory's visual-field radius {memory.visual_fields.radius} does "
                             f"not fit this camera ({self.memory.visual_fields.radius})")
        staging = Staging.from_dict(state["staging"], self.cfg.staging)
        eff = [(integer(f"motor_vision_map[{i}] visual field", f),
                 integer(f"motor_vision_map[{i}] motor field", k),
                 probability(f"motor_vision_map[{i}] probability", p))
               for i, (f, k, p) in enumerate(state["motor_vision_map"])]
        for f, k, _ in eff:
            if not 0 <= k < self.n_motor_fields or not 0 <= f < len(memory.visual_fields):
                raise ValueError(f"motor_vision_map entry ({f}, {k}) is out of range")
        joints = {integer("joints motor field", k, lo=0, hi=self.n_motor_fields - 1):
                  tuple(number(f"joints of motor field {k}", x) for x in q)
                  for k, q in state["joints"]}
        steps, excitation = state["steps"], state["excitation"]
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
        number("excitation", excitation)
        rng = generator_from_state(state["rng"])
        self.memory = memory
        self.perception = Perception(fields=memory.visual_fields, words=self.words)
        self.staging = staging
        self.steps = steps
        self.excitation = float(excitation)
        self.max_reward = number("max_reward", state.get("max_reward", 0.0), lo=0.0)
        runs = [integer(f"runs_since_lift[{i}]", x)
                for i, x in enumerate(state["runs_since_lift"])]
        if len(runs) != self.n_motor_fields or min(runs, default=0) < 0:
            raise ValueError(f"runs_since_lift must hold {self.n_motor_fields} counts >= 0")
        self.joints = joints
        self._landings, self._landing_sq = n_land, land_sq
        self._eff_map = {f: (k, p) for f, k, p in eff}
        self._eff_fields = np.array([f for f, _, _ in eff], dtype=np.int64)
        self._eff_centres = (np.array([memory.visual_fields.centre(f) for f, _, _ in eff])
                             if eff else np.zeros((0, 2)))
        self._target_fields = {str(kind): {int(f) for f in fs}
                               for kind, fs in state["target_fields"].items()}
        self.rng = rng
        self._approaches, self._approach_seen = {}, {}
        for kind, rows in state.get("approaches", {}).items():
            for a, e, o in rows:
                other = None if o is None else Condition(str(o[0]), (int(o[1]),))
                if other is not None and other.kind not in _OTHERS:
                    raise ValueError(f"approaches: {o!r} is not a hand or other effector")
                self._remember_approach(str(kind), (int(a), int(e), other))
        watched = state.get("watched", {"outcomes": [], "pending": None})
        self._watched = {}
        for kind, i, total, weight in watched["outcomes"]:
            if not 0 <= int(i) < len(self._approaches.get(str(kind), ())):
                raise ValueError(f"watched: no remembered reach {i!r} for {kind!r}")
            self._watched[(str(kind), int(i))] = [number(f"watched {kind!r} {i} total", total),
                                                  number(f"watched {kind!r} {i} weight", weight)]
        p = watched["pending"]
        self._watch_pending = None if p is None else (str(p[0]), int(p[1]), int(p[2]))
        self.voice = Voice.from_dict(state["voice"]) if "voice" in state else Voice()
        if not self.voice.empty and "voice" in staging.constrained:
            raise ValueError("voice: a lexicon and outcomes saved by a robot whose voice has "
                             "not lifted")
        unknown = [w for w in self.voice.lexicon if w not in self.perception.words]
        if unknown:
            raise ValueError(f"voice: word {unknown[0]!r} of its lexicon is not a word of "
                             f"this table ({list(self.perception.words[1:])})")
        samples = state["effector_samples"]
        if len(samples) != self.n_motor_fields:
            raise ValueError(f"effector_samples must hold {self.n_motor_fields} entries")
        self._uv_sum = np.array([[number(f"effector_samples[{k}] u sum", x),
                                  number(f"effector_samples[{k}] v sum", y)]
                                 for k, (x, y, _) in enumerate(samples)]).reshape(-1, 2)
        self._uv_n = np.array([integer(f"effector_samples[{k}] count", c, lo=0)
                               for k, (_, _, c) in enumerate(samples)], dtype=np.int64)
        self._init_caches()
        self._tested[:] = runs
        pool = state.get("plane_pool", {"epoch": -1, "values": []})
        epoch = integer("plane_pool epoch", pool["epoch"], lo=-1)
        self._plane_values.fresh(None if epoch == -1 else epoch)
        for kind, plane, depth, value in pool["values"]:
            if (not isinstance(kind, str) or plane not in (True, False, None)
                    or isinstance(depth, bool) or not isinstance(depth, int)
                    or not (value is None or (isinstance(value, int | float)
                                              and not isinstance(value, bool)
                                              and math.isfinite(value)))):
                raise ValueError(f"plane_pool entry {[kind, plane, depth, value]!r} is not "
                                 f"[kind, plane, depth, value]")
            self._plane_values[("plane", kind, plane, depth)] = (None if value is None
                                                                 else float(value))
        for k, f, dist in state["motor_places"]:
            k, f = int(k), int(f)
            if not 0 <= k < self.n_motor_fields or not 0 <= f < len(memory.visual_fields):
                raise ValueError(f"motor_places entry ({k}, {f}) is out of range")
            self._motor_field[k] = f
            self._motor_dist[k] = number(f"motor_places distance of motor field {k}", dist, lo=0.0)
            self._field_members.setdefault(f, set()).add(k)
        order = [int(f) for f in state["map_order"]]
        if sorted(order) != sorted(self._eff_map):
            raise ValueError("map_order must list the motor-vision map's fields")
        self._eff_fields = np.array(order, dtype=np.int64)
        self._eff_centres = (np.array([memory.visual_fields.centre(f) for f in order]) if order
                             else np.zeros((0, 2)))
        body = state.get("body_reckoned")
        if body is not None:                  # its body as it last reckoned it (see state_dict)
            joints = np.array(body["joints"], dtype=np.float64).reshape(-1, 3)
            uv = np.array(body["uv"], dtype=np.float64).reshape(-1, 2)
            if len(joints) != len(uv) or not (np.isfinite(joints).all() and np.isfinite(uv).all()):
                raise ValueError("body_reckoned must hold as many finite joint triples as "
                                 "image places")
            self._body.fresh(self._map_version)["body"] = (joints, uv)

    def summary(self) -> dict[str, Any]:
        """Counts for reports."""
        mem = self.memory
        motor = [s for s in mem.specific_schemas() if isinstance(s.action, MotorAction)
                 and not s.pre]
        return {
            "stage": self.staging.stage,
            "steps": self.steps,
            "schemas": len(mem),
            "motor_schemas": len(motor),
            "motor_fields_mapped": len(self._eff_map),
            "visual_fields": len(mem.visual_fields),
            "general_schemas": len(mem.general_schemas()),
            "counter_examples": sum(1 for s in mem.specific_schemas()
                                    if s.counter_example_of is not None),
            "lifts": {name: step for name, step in self.staging.lifted},
            "excitation": self.excitation,
        }



def _object_of(pre: frozenset[Condition]) -> tuple[str, int]:
    """The object a target action's context is about: (its kind, its visual field)."""
    return next((str(c.args[0]), int(c.args[1])) for c in pre if c.kind == "object")


#: The parts of :meth:`DevelopmentalAgent.state_dict` (what :meth:`load_state_dict` reads).
_STATE_KEYS = frozenset({
    "memory", "memory_pending", "staging", "steps", "excitation", "max_reward",
    "runs_since_lift", "effector_samples", "joints", "landings", "motor_vision_map",
    "map_order", "motor_places", "target_fields", "approaches", "body_reckoned", "plane_pool",
    "rng", "voice", "watched"})


#: The shape of the state's parts that are read by unpacking: a list of rows of that many
#: items (an int), a list of integers ("ints"), or an object ("object").
_STATE_SHAPES: dict[str, int | str] = {
    "motor_vision_map": 3, "joints": 2, "effector_samples": 3, "motor_places": 3,
    "map_order": "ints", "runs_since_lift": "ints", "target_fields": "object",
    "approaches": "object", "plane_pool": "object", "watched": "object"}


def _check_shapes(state: Mapping[str, Any]) -> None:
    """Each part of :data:`_STATE_SHAPES` that ``state`` has is of its shape.

    Raises:
        ValueError: Naming the part, its shape and the first item that is not.
    """
    for name, shape in _STATE_SHAPES.items():
        if name not in state:
            continue
        value = state[name]
        if shape == "object":
            if not isinstance(value, Mapping):
                raise ValueError(f"{name} must be an object, got {value!r:.60}")
            continue
        if isinstance(value, str | bytes | Mapping) or not isinstance(value, list | tuple):
            raise ValueError(f"{name} must be a list, got {value!r:.60}")
        for i, item in enumerate(value):
            if shape == "ints":
                integer(f"{name}[{i}]", item)
            elif not isinstance(item, list | tuple) or len(item) != shape:
                raise ValueError(f"{name}[{i}] must be a row of {shape} items, got {item!r:.60}")


def _landings_from(landings: Any) -> tuple[int, np.ndarray]:
    """(count, per-joint sum of squares) of a saved ``landings`` entry, checked."""
    if not isinstance(landings, Mapping) or set(landings) != {"n", "sq"}:
        raise ValueError(f"landings must be {{'n': count, 'sq': 3 numbers}}, got {landings!r}")
    sq = landings["sq"]
    if not isinstance(sq, list | tuple) or len(sq) != 3:
        raise ValueError(f"landings sq must be 3 numbers, got {sq!r}")
    n = integer("landings n", landings["n"], lo=0)
    return n, np.array([number(f"landings sq[{i}]", x, lo=0.0) for i, x in enumerate(sq)])


def _surprised(choice: Choice, reward: float) -> bool:
    """Whether a target action brought what the robot did not expect of this very step:
    rewarded when it expected less than even odds, or unrewarded when it expected more.
    Once objects are on the table every new place is a new schema, so a stage with objects
    saturates on *prediction* instead of creation: when what the robot expects of its
    reaches (from that place's schema or from nearby places) foretells what they bring, at
    most ``max_novel`` surprises in the window, it has habituated to the stage. Motor
    babbling was learnt in stage 1 and surprises nobody."""
    if choice.expected is None:
        return False
    return (reward > 0) != (choice.expected >= 0.5)


def _changed(before: Schema | None, after: Schema, threshold: float | None) -> bool:
    """Whether a schema's post-condition probabilities moved by more than ``threshold``
    (an existing schema that learnt something without a new post-condition)."""
    if threshold is None or before is None or before.id != after.id:
        return False
    for st in after.post:
        old = before.stats(st.condition)
        if old is not None and abs(st.probability - old.probability) > threshold:
            return True
    return False
