"""The developmental curriculum: the paper's stages as values, in one list.

Paper §I.A, §II.C, §IV.F. A :class:`Stage` says

* which input constraint its start lifts (LCAS: the robot's own controller decides *when*,
  on saturation; the curriculum says *what* comes next);
* what the experimenter changes when it starts (:class:`Setup`: objects on the table,
  which caregiver behaviours switch on);
* what the robot experiences as success there — a function of its own observations
  only (:data:`SUCCESS`), never of ground truth;
* its frozen evaluation measures (names implemented by ``socialpoint.develop.evaluation``)
  and the *control* that removes the stage's social ingredient.

Training (``socialpoint.develop.training``), evaluation, the report, the population layer,
the robot's LCAS staging (``socialpoint.agents.staging``) and the plots all read
:data:`CURRICULUM`; adding a stage is adding one entry here and its measures there.

This module imports nothing from the simulator (the agents package reads it); it reads
observations through :mod:`socialpoint.contract`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from socialpoint.contract import KINDS, NOMINAL_WIDTH, OBJECT_KINDS, OWNERS

#: Caregiver behaviours a stage can switch on (fields of ``world.config.HumanConfig``).
BEHAVIOURS: frozenset[str] = frozenset({"present", "fetch", "request", "speak", "demonstrate",
                                        "expect_asking", "expect_sentences", "words_only"})
#: Stage 7's caregiver (behaviour ``words_only``): the share of her requests made in words
#: alone ("<request> <kind>", an open hand held out to the robot's objects, pointing at
#: none; ``HumanConfig.p_words_only``) — the words replacing the gesture (paper §I.A.7).
WORDS_ONLY_SHARE: float = 0.5


def touch_success(before: Mapping[str, np.ndarray] | None, after: Mapping[str, np.ndarray], *,
                  image_width: int = NOMINAL_WIDTH) -> float:
    """1.0 when any of the finger's touch sensors fired during the step (paper §IV.F: "a
    reward for successfully touching an object"), else 0.0.

    Args:
        before: The robot's observation before its action (unused; None at an episode start).
        after: Its observation after the action.
        image_width: Width of its camera image (px; unused).
    """
    return 1.0 if np.any(after["touch"]) else 0.0


#: Object kinds as ``det_kind`` codes them (1 + index in KINDS).
_OBJECT_KIND_IDS = tuple(1 + KINDS.index(k) for k in OBJECT_KINDS)
#: Owners of others' hands and effectors as ``det_owner`` codes them (1 + index in OWNERS).
_OTHER_OWNER_IDS = tuple(1 + OWNERS.index(o) for o in ("robot", "human"))


def _object_kinds_seen(obs: Mapping[str, np.ndarray]) -> set[int]:
    kinds = np.asarray(obs["det_kind"])[np.asarray(obs["det_mask"]).astype(bool)]
    return {int(k) for k in kinds if int(k) in _OBJECT_KIND_IDS}


#: How near (px at the paper's 780 px image width) to someone's hand an object must be
#: seen for its leaving the table to count as given to them.
GIVE_RADIUS = 150.0


def _taken_from_near_a_hand(before: Mapping[str, np.ndarray], after: Mapping[str, np.ndarray],
                            radius: float) -> bool:
    """Some object kind was seen within ``radius`` px of a hand (or another robot's
    effector) before, and is not seen at all after."""
    mask = np.asarray(before["det_mask"]).astype(bool)
    kinds = np.asarray(before["det_kind"])[mask]
    owners = np.asarray(before["det_owner"])[mask]
    uv = np.asarray(before["det_uv"], dtype=np.float64)[mask]
    hands = uv[np.isin(owners, _OTHER_OWNER_IDS)]
    if not len(hands):
        return False
    gone = _object_kinds_seen(before) - _object_kinds_seen(after)
    for k, p in zip(kinds, uv, strict=True):
        if int(k) in gone and np.min(np.hypot(*(hands - p).T)) <= radius:
            return True
    return False


def given_success(before: Mapping[str, np.ndarray] | None, after: Mapping[str, np.ndarray], *,
                  image_width: int = NOMINAL_WIDTH) -> float:
    """Stage 4's success: a touch (stage 3's reward, still 1.0) plus 1.0 when an object the
    robot saw near someone's hand (within :data:`GIVE_RADIUS`, scaled to its image width)
    before its action is no longer seen after it — it went to the hand and left the table:
    a requester who is given an object takes it and puts it away. So a give that touches is
    worth 2.0, and what the robot learnt of touching keeps its worth. What the robot sees
    only — its camera's detections and its touch sensors; a missed detection can fool it
    now and then, as it would a child.

    Args:
        before: The robot's observation before its action (None at an episode start).
        after: Its observation after the action.
        image_width: Width of its camera image (px).
    """
    radius = GIVE_RADIUS * image_width / NOMINAL_WIDTH
    given = before is not None and _taken_from_near_a_hand(before, after, radius)
    return touch_success(before, after) + (1.0 if given else 0.0)


#: Success signals by name: ``f(observation before, observation after, *, image_width)
#: -> reward``. Each reads only what the robot itself observes.
SUCCESS: Mapping[str, Callable[..., float]] = (
    MappingProxyType({"touch": touch_success, "given": given_success}))


@dataclass(frozen=True, kw_only=True)
class Setup:
    """What the experimenter arranges while a stage lasts.

    Attributes:
        objects: Objects are on the table (else it is empty).
        caregiver: Caregiver behaviours switched on (a subset of :data:`BEHAVIOURS`);
            the others are off.
    """

    objects: bool = False
    caregiver: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        unknown = sorted(set(self.caregiver) - BEHAVIOURS)
        if unknown:
            raise ValueError(f"unknown caregiver behaviour {unknown[0]!r}; "
                             f"choose from {sorted(BEHAVIOURS)}")


@dataclass(frozen=True, kw_only=True)
class Control:
    """The control run of a stage: the same seed and development without its social
    ingredient. It must fail for that reason.

    Attributes:
        name: What the control removes, for reports and plots.
        changes: Fields of the development run (``DevelopConfig``) replaced in the control.
        measures: The stage's measures reported for the control as ``<measure>_control``.
    """

    name: str
    changes: Mapping[str, Any]
    measures: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class Stage:
    """One developmental stage.

    Attributes:
        number: 1-based stage number (paper §I.A).
        name: Short name.
        paper: Where the paper describes it.
        lifts: The input constraint lifted when the stage starts (None for stage 1).
        setup: What the experimenter arranges during the stage.
        success: Name of the success signal in :data:`SUCCESS`.
        measures: Frozen-evaluation measures of the stage (in the order they run).
        training_measures: Measures taken from the training record (not re-evaluable
            from a saved robot), e.g. behaviour during play.
        control: The stage's control, or None.
        more_controls: Further controls, each removing another social ingredient of the
            stage (a measure is reported for one control only).
        saturates: How the robot's LCAS staging decides the stage is over: ``"novelty"``
            (few of the last steps learnt something) or ``"plateau"`` (its rate of
            surprises stopped falling; ``agents.staging``).
    """

    number: int
    name: str
    paper: str
    lifts: str | None
    setup: Setup
    success: str = "touch"
    measures: tuple[str, ...] = ()
    training_measures: tuple[str, ...] = ()
    control: Control | None = None
    more_controls: tuple[Control, ...] = ()
    label: str = field(default="")
    saturates: str = "novelty"

    def __post_init__(self) -> None:
        if self.saturates not in ("novelty", "plateau"):
            raise ValueError(f"stage {self.number}: saturates must be 'novelty' or 'plateau', "
                             f"got {self.saturates!r}")
        if self.success not in SUCCESS:
            raise ValueError(f"stage {self.number}: unknown success signal {self.success!r}")
        if self.more_controls and self.control is None:
            raise ValueError(f"stage {self.number}: more_controls without a control")
        reported = [m for c in self.controls for m in c.measures]
        if len(set(reported)) < len(reported):
            raise ValueError(f"stage {self.number}: a measure is reported for two controls "
                             f"({sorted(m for m in set(reported) if reported.count(m) > 1)})")
        if not self.label:
            what = self.lifts if self.lifts is not None else "start"
            object.__setattr__(self, "label", f"{what} (stage {self.number})")

    @property
    def controls(self) -> tuple[Control, ...]:
        """Every control of the stage, its ``control`` first (empty if none)."""
        return () if self.control is None else (self.control, *self.more_controls)


#: The stages on main, in order. Stage k + 1 begins when the robot's controller lifts
#: ``CURRICULUM[k].lifts``.
CURRICULUM: tuple[Stage, ...] = (
    Stage(number=1, name="motor babbling", paper="§I.A.1, §V.A, §VI", lifts=None,
          setup=Setup(objects=False), label="motor babbling (stage 1)"),
    Stage(number=2, name="motor-vision mapping", paper="§I.A.2, §V.B, §VI, Fig. 4", lifts="vision",
          setup=Setup(objects=False), measures=("reach_accuracy",),
          label="vision on (stage 2)"),
    Stage(number=3, name="failed reaching becomes pointing", paper="§I.A.3, §V.C-D, §VI",
          lifts="objects", setup=Setup(objects=True, caregiver=frozenset({"present", "fetch"})),
          measures=("touch_success_in_reach", "pointing_rate_far", "far_reach_value"),
          training_measures=("pointing_rate_play",),
          control=Control(name="caregiver never fetches", changes={"p_help": 0.0},
                          measures=("touch_success_in_reach", "pointing_rate_far",
                                    "far_reach_value", "pointing_rate_play")),
          label="objects (stage 3)"),
    Stage(number=4, name="recognising pointing in others and giving", paper="§I.A.4, §II.B, §IV.E",
          lifts="others",
          setup=Setup(objects=True,
                      caregiver=frozenset({"present", "fetch", "request", "demonstrate"})),
          success="given",
          measures=("giving_success", "giving_wrong_object", "perceptual_schemas", "mirror_links",
                    "giving_success_robot_requester"),
          control=Control(name="others never lifted", changes={"held": ("others",)},
                          measures=("giving_success", "giving_wrong_object",
                                    "giving_success_robot_requester")),
          label="others (stage 4)", saturates="plateau"),
    Stage(number=5, name="complementary one-word speech with pointing", paper="§I.A.5",
          lifts="words",
          setup=Setup(objects=True, caregiver=frozenset({"present", "fetch", "request",
                                                         "demonstrate", "speak"})),
          success="given",
          measures=("word_comprehension", "chance_level"),
          control=Control(name="words shuffled", changes={"shuffle_words": True},
                          measures=("word_comprehension",)),
          label="words (stage 5)", saturates="plateau"),
    Stage(number=6, name="supplementary one-word speech with pointing", paper="§I.A.6",
          lifts="voice",
          setup=Setup(objects=True, caregiver=frozenset({"present", "fetch", "request",
                                                         "demonstrate", "speak",
                                                         "expect_asking"})),
          success="given",
          measures=("asks_when_pointing",),
          control=Control(name="asking never heeded", changes={"heed_asking": False},
                          measures=("asks_when_pointing",)),
          label="voice (stage 6)", saturates="plateau"),
    Stage(number=7, name="two-word sentences", paper="§I.A.7", lifts="sentences",
          setup=Setup(objects=True, caregiver=frozenset({"present", "fetch", "request",
                                                         "demonstrate", "speak",
                                                         "expect_sentences", "words_only"})),
          success="given",
          measures=("speech_requests", "word_production", "give_comprehension",
                    "give_comprehension_named_first"),
          control=Control(name="words never heeded", changes={"heed_asking": False},
                          measures=("speech_requests", "word_production")),
          more_controls=(Control(name="words shuffled", changes={"shuffle_words": True},
                                 measures=("give_comprehension",
                                           "give_comprehension_named_first")),),
          label="sentences (stage 7)"),
)

#: The constraints in the order the curriculum lifts them.
LIFT_ORDER: tuple[str, ...] = tuple(s.lifts for s in CURRICULUM if s.lifts is not None)
#: The highest stage on main.
LAST_STAGE: int = CURRICULUM[-1].number
#: The stages a development runs by default: those whose targets hold on main. Stages 4
#: (giving), 5 (object words), 6 (the request word) and 7 (two-word sentences) are there
#: to be developed and measured (``stages = 4`` to ``7``) but stage 4 does not yet meet its
#: targets (see docs/stages.md).
DEFAULT_STAGES: int = 3

#: The caregiver's states of the presence measures (a table that shows who is there, from
#: stage 3): (p_present, p_attending) of an idle caregiver who stays so for a whole trial.
PRESENCE_STATES: Mapping[str, tuple[float, float]] = MappingProxyType({
    "attended": (1.0, 1.0), "unattended": (1.0, 0.0), "absent": (0.0, 0.0)})
#: Their report keys, in that order: pointing at a lone far object in each state, and the
#: robot's own value of reaching it.
PRESENCE_POINTING: tuple[str, ...] = tuple(f"pointing_rate_far_{s}" for s in PRESENCE_STATES)
PRESENCE_VALUES: tuple[str, ...] = tuple(f"far_reach_value_{s}" for s in PRESENCE_STATES)


#: Constraints a run may not hold in force: their lifts also change how the robot counts a
#: stage's saturation (``vision`` re-runs landings, ``objects`` saturates on prediction).
UNHOLDABLE: tuple[str, ...] = ("vision", "objects")


def check_held(held: Any, stages: int) -> tuple[str, ...]:
    """Constraints a run of stages 1..``stages`` may hold in force (``DevelopConfig.held``):
    each lifted by one of those stages, and not one of :data:`UNHOLDABLE`.

    Raises:
        ValueError: Naming the value and what may be held.
    """
    if isinstance(held, str) or not isinstance(held, tuple | list) \
            or not all(isinstance(c, str) for c in held):
        raise ValueError(f"held must be a list of constraint names, got {held!r}")
    lifted = LIFT_ORDER[:stages - 1]
    twice = next((c for i, c in enumerate(held) if c in held[:i]), None)
    if twice is not None:
        raise ValueError(f"held: {twice!r} is named twice")
    for c in held:
        if c not in lifted:
            raise ValueError(f"held: {c!r} is not lifted by stages 2-{stages} (they lift "
                             f"{', '.join(lifted) or 'nothing'})")
        if c in UNHOLDABLE:
            raise ValueError(f"held: {c!r} cannot be held (it also decides how the robot's "
                             f"stages saturate, so holding it would remove more than an "
                             f"input); hold one of {', '.join(LIFT_ORDER[len(UNHOLDABLE):])}")
    return tuple(held)


def stage(number: int) -> Stage:
    """The stage numbered ``number`` (1-based).

    Raises:
        ValueError: No such stage on main.
    """
    if isinstance(number, bool) or not isinstance(number, int | np.integer) \
            or not 1 <= number <= LAST_STAGE:
        raise ValueError(f"no stage {number!r}; the curriculum has stages 1-{LAST_STAGE}")
    return CURRICULUM[int(number) - 1]


def stage_lifting(constraint: str) -> Stage:
    """The stage whose start lifts ``constraint``.

    Raises:
        KeyError: No stage lifts it.
    """
    for s in CURRICULUM:
        if s.lifts == constraint:
            return s
    raise KeyError(f"no stage of the curriculum lifts {constraint!r} (it lifts {list(LIFT_ORDER)})")


def stage_after(lifted: int) -> Stage:
    """The stage a robot is in once ``lifted`` constraints have been lifted."""
    return CURRICULUM[min(lifted, len(CURRICULUM) - 1)]


def up_to(last: int) -> tuple[Stage, ...]:
    """Stages 1..``last``."""
    stage(last)
    return CURRICULUM[:last]
