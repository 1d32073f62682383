"""Schemas: pre-conditions / action / post-conditions, with per-item statistics.

Paper §II.C, §IV.A-C. A schema predicts that, in a state containing its
pre-conditions, its action makes its post-conditions hold. Each post-condition
has its own probability (§IV.C), not one probability per schema.

Probability estimator
---------------------
For each post-condition we keep ``successes`` (activations after which it was
observed) and ``trials`` (activations since it was *first* observed,
inclusive). ``probability = successes / trials``. A condition first seen late —
e.g. "End effector in field 7" once vision is switched on — starts at 1/1 and
is not penalised for activations before it could be seen. The price is an
optimistic first estimate; ``trials`` is exposed so a caller can demand more
evidence.

Reward is a number per activation, not a condition. A schema keeps the total,
the number of rewarded activations (reward > 0) and derives
``mean_reward`` and ``reward_probability`` (= rewarded / activations).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from types import MappingProxyType

from socialpoint.agents.actions import (
    Action,
    MotorAction,
    TargetAction,
    action_variables,
    substitute_action,
)
from socialpoint.agents.conditions import (
    Condition,
    UnknownVariableError,
    Value,
    condition_sort_key,
    ground_all,
    variables_of,
)

__all__ = ["EMPTY_BINDING", "Origin", "PostConditionStats", "Schema", "freeze_binding"]

#: The empty binding (shared, read-only).
EMPTY_BINDING: Mapping[str, Value] = MappingProxyType({})


def freeze_binding(binding: Mapping[str, Value] | None) -> Mapping[str, Value]:
    """A read-only copy of ``binding`` (the shared empty one if empty)."""
    if not binding:
        return EMPTY_BINDING
    return MappingProxyType(dict(binding))


class Origin(StrEnum):
    """How a schema came to be."""

    #: Created from the robot's own experience (``record``).
    EXPERIENCE = "experience"
    #: Made by generalisation over specific schemas (holds a variable).
    GENERALISED = "generalised"
    #: A specific schema recorded because a general schema's prediction failed.
    COUNTER_EXAMPLE = "counter_example"
    #: A perceptual schema (no action) from watching another agent.
    OBSERVATION = "observation"


@dataclass(frozen=True, slots=True)
class PostConditionStats:
    """Statistics of one post-condition of one schema.

    Attributes:
        condition: The post-condition (a pattern in general schemas).
        successes: Activations after which it held.
        trials: Activations since it was first observed, inclusive.
    """

    condition: Condition
    successes: int
    trials: int

    def __post_init__(self) -> None:
        if not isinstance(self.condition, Condition):
            raise TypeError(f"expected a Condition, got {self.condition!r}")
        for name in ("successes", "trials"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be a non-negative int, got {v!r}")
        if self.successes > self.trials or self.trials == 0:
            raise ValueError(
                f"need 0 <= successes <= trials and trials > 0, got "
                f"{self.successes}/{self.trials} for {self.condition!r}"
            )

    @property
    def probability(self) -> float:
        """``successes / trials``."""
        return self.successes / self.trials


@dataclass(frozen=True, slots=True, kw_only=True)
class Schema:
    """An immutable snapshot of one schema.

    The memory replaces the snapshot when the schema learns (copy on write),
    so a ``Schema`` you hold never changes under you.

    Attributes:
        id: Unique id within its memory (ids are given in creation order).
        pre: Pre-conditions (patterns if general).
        action: :class:`MotorAction`, :class:`TargetAction` or ``None``
            (perceptual schema).
        post: Post-condition statistics, sorted in print order.
        activations: Times the schema was activated (recorded / used to
            predict).
        total_reward: Sum of rewards over activations.
        rewarded: Activations with reward > 0.
        origin: How the schema came to be.
        counter_example_of: For a counter-example, the id of the general
            schema whose prediction it contradicts.
        failures: For a general schema, how often its prediction failed.
        examples: For a general schema, the specific schemas it was made from.
    """

    id: int
    pre: frozenset[Condition]
    action: Action
    post: tuple[PostConditionStats, ...] = ()
    activations: int = 0
    total_reward: float = 0.0
    rewarded: int = 0
    origin: Origin = Origin.EXPERIENCE
    counter_example_of: int | None = None
    failures: int = 0
    examples: tuple[int, ...] = ()
    _p: dict[Condition, PostConditionStats] = field(
        init=False, repr=False, compare=False, hash=False
    )
    _vars: frozenset[str] = field(init=False, repr=False, compare=False, hash=False)
    _var_order: tuple[str, ...] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.pre, frozenset):
            object.__setattr__(self, "pre", frozenset(self.pre))
        for c in self.pre:
            if not isinstance(c, Condition):
                raise TypeError(f"schema {self.id}: pre-condition {c!r} is not a Condition")
        if self.action is not None and not isinstance(self.action, (MotorAction, TargetAction)):
            raise TypeError(f"schema {self.id}: bad action {self.action!r}")
        if not isinstance(self.origin, Origin):
            object.__setattr__(self, "origin", Origin(self.origin))
        post = self.post
        if post and not (
            isinstance(post, tuple) and all(isinstance(s, PostConditionStats) for s in post)
        ):
            post = tuple(post)
            for s in post:
                if not isinstance(s, PostConditionStats):
                    raise TypeError(f"schema {self.id}: post entry {s!r} is not PostConditionStats")
        post = tuple(sorted(post, key=lambda s: condition_sort_key(s.condition)))
        object.__setattr__(self, "post", post)
        p = {s.condition: s for s in post}
        if len(p) != len(post):
            raise ValueError(f"schema {self.id}: duplicate post-condition")
        object.__setattr__(self, "_p", p)
        object.__setattr__(
            self,
            "_vars",
            variables_of(self.pre) | action_variables(self.action) | variables_of(p),
        )
        object.__setattr__(self, "_var_order", tuple(sorted(self._vars)))
        i, a, r, f, c = self.id, self.activations, self.rewarded, self.failures, self.counter_example_of
        if not (type(i) is int and type(a) is int and type(r) is int and type(f) is int
                and i >= 0 and f >= 0 and 0 <= r <= a
                and (c is None or (type(c) is int and c >= 0))):    # (the usual case, fast)
            self._check_counts()
        if not math.isfinite(self.total_reward):
            raise ValueError(f"schema {self.id}: total_reward must be finite")

    def _check_counts(self) -> None:
        """Refuse an id or a count that is not a non-negative int (as ``PostConditionStats``
        refuses its counts: never a bool, a float or a numpy integer) and rewarded
        activations beyond the activations."""
        for name in ("id", "activations", "rewarded", "failures", "counter_example_of"):
            v = getattr(self, name)
            if name == "counter_example_of" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"schema {self.id!r}: {name} must be a non-negative int, "
                                 f"got {v!r}")
        if self.rewarded > self.activations:
            raise ValueError(
                f"schema {self.id}: bad counts activations={self.activations} "
                f"rewarded={self.rewarded}"
            )

    # -- derived -------------------------------------------------------------

    @property
    def is_general(self) -> bool:
        """True if the schema holds a variable."""
        return bool(self.variables)

    @property
    def is_perceptual(self) -> bool:
        """True for schemas without an action (from watching others)."""
        return self.action is None

    @property
    def variables(self) -> frozenset[str]:
        """Names of all variables in pre, action and post."""
        return self._vars

    @property
    def post_conditions(self) -> frozenset[Condition]:
        """The post-conditions (without statistics)."""
        return frozenset(self._p)

    @property
    def mean_reward(self) -> float:
        """Mean reward per activation (0 if never activated)."""
        return self.total_reward / self.activations if self.activations else 0.0

    @property
    def reward_probability(self) -> float:
        """Fraction of activations that were rewarded."""
        return self.rewarded / self.activations if self.activations else 0.0

    def stats(self, condition: Condition) -> PostConditionStats | None:
        """Statistics of ``condition`` (as stored, i.e. a pattern if general)."""
        return self._p.get(condition)

    def probability(self, condition: Condition) -> float:
        """Probability of ``condition`` as a post-condition (0 if never seen)."""
        s = self._p.get(condition)
        return s.probability if s is not None else 0.0

    def reliability(self, conditions: Iterable[Condition]) -> float:
        """Product of the probabilities of ``conditions``."""
        r = 1.0
        p = self._p
        for c in conditions:
            s = p.get(c)
            if s is None:
                return 0.0
            r *= s.successes / s.trials
        return r

    def predicted(self, threshold: float = 0.5) -> frozenset[Condition]:
        """Post-conditions with probability >= ``threshold``."""
        return frozenset(s.condition for s in self.post if s.probability >= threshold)

    def instantiate(
        self, binding: Mapping[str, Value]
    ) -> tuple[frozenset[Condition], Action, dict[Condition, float]]:
        """Ground the schema under ``binding``.

        Returns:
            ``(pre, action, post)`` where ``post`` maps each grounded
            post-condition to its probability.

        Raises:
            UnboundVariableError: A variable of the schema is not bound.
            UnknownVariableError: ``binding`` names a variable the schema
                does not have.
        """
        own = self.variables
        extra = set(binding) - own
        if extra:
            raise UnknownVariableError(
                f"unknown variable ${sorted(extra)[0]} for schema {self.id} "
                f"(its variables: {sorted('$' + v for v in own)})"
            )
        if not own:
            return self.pre, self.action, {s.condition: s.probability for s in self.post}
        pre = ground_all(self.pre, binding)
        action = substitute_action(self.action, binding, ground=True)
        post = {s.condition.ground(binding): s.probability for s in self.post}
        return pre, action, post

    # -- learning (copy on write) -------------------------------------------

    def observed(
        self,
        outcome: frozenset[Condition],
        reward: float,
        binding: Mapping[str, Value] | None = None,
        *,
        add_new: bool = True,
    ) -> tuple[Schema, frozenset[Condition]]:
        """A new snapshot after one more activation with ``outcome``.

        Args:
            outcome: The ground post-state observed.
            reward: Reward of this activation.
            binding: For a general schema, the binding used for prediction;
                its patterns are compared after substitution.
            add_new: Add conditions of ``outcome`` not yet tracked (specific
                schemas only).

        Returns:
            ``(new_schema, new_conditions)``.
        """
        stats = []
        tracked: set[Condition] = set()
        for s in self.post:
            c = s.condition.substitute(binding) if binding else s.condition
            tracked.add(c)
            hit = c in outcome
            stats.append(PostConditionStats(s.condition, s.successes + hit, s.trials + 1))
        new: frozenset[Condition] = frozenset()
        if add_new:
            new = outcome.difference(tracked)
            stats.extend(PostConditionStats(c, 1, 1) for c in new)
        snap = Schema(
            id=self.id,
            pre=self.pre,
            action=self.action,
            post=tuple(stats),
            activations=self.activations + 1,
            total_reward=self.total_reward + reward,
            rewarded=self.rewarded + (reward > 0),
            origin=self.origin,
            counter_example_of=self.counter_example_of,
            failures=self.failures,
            examples=self.examples,
        )
        return snap, new

    def with_changes(self, *, failures: int | None = None, examples: tuple[int, ...] | None = None) -> Schema:
        """A copy with ``failures`` and/or ``examples`` replaced."""
        return replace(self, failures=self.failures if failures is None else failures,
                       examples=self.examples if examples is None else examples)

    def __str__(self) -> str:
        from socialpoint.agents.tables import format_schema

        return format_schema(self)
