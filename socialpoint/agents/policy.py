"""The policy protocol and the registry of policies found by name.

A *policy* is whatever sits in a robot's seat. It sees only its own observation
and carries its per-episode state explicitly (Melting Pot style)::

    state = policy.initial_state()                  # reset, at the start of every episode
    action, state = policy.step(obs, reward, state, learn=True, mode="play")
    ...
    policy.observe_outcome(obs, reward, state)      # the episode's last outcome

Required members (:class:`Policy`):

* ``initial_state() -> state`` — the state at the start of an episode (the reset);
* ``step(observation, reward, state, *, learn=True, mode="play") -> (action, state)`` —
  ``reward`` is the reward of the previous action; ``learn=False`` means frozen (no
  memory change); ``mode`` is ``"play"`` (training) or ``"task"`` (seek reward, used by
  the evaluation); ``action`` is the env's ``int64`` array (motor field + tokens);
* ``observe_outcome(observation, reward, state)`` — learn from an episode's last action.
  An episode the experimenter ends early to change the scene, because the student's stage
  has just changed (``socialpoint.develop.training.train``), ends without it: that last
  action's outcome reaches no seat. (Passing it would change every development's memory
  and every figure measured so far; left so, on purpose.)

Optional members, read through the helpers below (a policy without them is a
non-developmental learner: every sensory constraint is lifted from the start). The
developmental agent implements every one of them, and nothing in socialpoint asks a
policy for its type, so a plug-in that implements them can do all it does:

* ``constrained: frozenset[str]`` — LCAS constraints still in force; the experimenter
  arranges the table for the student's current stage (``socialpoint.curriculum``);
* ``lifts: list[tuple[str, int]]`` — (constraint, step) of every lift;
* ``stage: int`` — its developmental stage;
* ``memory`` — a :class:`~socialpoint.agents.memory.SchemaMemory` (checkpointed per stage);
* ``tally(state) -> dict`` — cheap per-step counts (``stage``, ``schemas``,
  ``visual_fields``, ``choice``) for the timeline;
* ``summary() -> dict`` — counts for the final report;
* ``object_value(observation) -> float | None`` — its own value of reaching for what it
  sees (the report's ``far_reach_value``);
* ``reach_fields() -> list[int]``, ``resolve(field) -> int | None``,
  ``effector_in(observation, field) -> bool`` — a motor-vision map (visual fields its
  effector can be sent to, the motor field that does it, whether its effector is seen in a
  field): the report's ``reach_accuracy``;
* ``state_dict() -> dict`` and ``load_state_dict(dict)`` — everything it has learnt, for
  agent files (:mod:`socialpoint.agents.agent_file`).

Actions carry an utterance: ``action[1:]`` are token ids (0 = silence).

Policies are made by *factories* registered under a name::

    def make(*, context: PolicyContext, rng: numpy.random.Generator, params: dict) -> Policy

Built-in names are registered here; plug-ins declare a factory in the
``socialpoint.policies`` entry-point group of their package::

    [project.entry-points."socialpoint.policies"]
    my-policy = "my_package.module:make"

Bad ``params`` raise ``ValueError`` naming the parameter.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from importlib.metadata import entry_points
from typing import Any, Protocol, runtime_checkable

import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
from socialpoint.agents.staging import StagingConfig
from socialpoint.contract import DEFAULT_WORDS, MAX_MOTOR_FIELDS
from socialpoint.curriculum import LAST_STAGE
from socialpoint.validation import integer

ENTRY_POINT_GROUP = "socialpoint.policies"


@runtime_checkable
class Policy(Protocol):
    """What sits in a robot's seat (see the module docstring)."""

    def initial_state(self) -> Any:
        """State at the start of an episode."""

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: Any, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, Any]:
        """Learn from the previous outcome, choose the next action."""

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: Any) -> None:
        """Learn from the last action of an episode."""



@dataclass(frozen=True, kw_only=True)
class PolicyContext:
    """What a factory may know of the seat: sizes read from the env's spaces.

    Attributes:
        n_motor_fields: Motor fields of the arm (the action value ``n_motor_fields`` stays).
        image_width: Width of the robot's camera image (px).
        image_height: Height of the robot's camera image (px).
        utterance_slots: Token slots of the action after the motor field.
        agent_id: The env's agent id (``"arm_0"`` ...).
        words: The word of each token id it hears and may say (id 0: silence): the table's
            vocabulary without the meanings (None: the default vocabulary's).
    """

    n_motor_fields: int
    image_width: int
    image_height: int
    utterance_slots: int
    agent_id: str = "arm_0"
    words: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        # (as many as an arm may have: a 1-degree grid has 24,435)
        integer("n_motor_fields", self.n_motor_fields, lo=1, hi=MAX_MOTOR_FIELDS)
        integer("image_width", self.image_width, lo=8, hi=4096)       # a camera's bounds
        integer("image_height", self.image_height, lo=8, hi=4096)
        integer("utterance_slots", self.utterance_slots, lo=0, hi=8)      # the env's bound
        if not isinstance(self.agent_id, str) or not self.agent_id:
            raise ValueError(f"agent_id must be a non-empty string, got {self.agent_id!r}")
        if self.words is not None:
            if isinstance(self.words, str | bytes):
                raise ValueError(f"words must be a sequence of words, got the string {self.words!r}")
            if not isinstance(self.words, list | tuple):
                raise ValueError(f"words must be a sequence of words, got {self.words!r:.60}")
            words = tuple(self.words)
            if (len(words) < 2 or words[0] != DEFAULT_WORDS[0]
                    or not all(isinstance(w, str) and w for w in words)
                    or len(set(words)) != len(words)):
                raise ValueError(f"words must be {DEFAULT_WORDS[0]!r} followed by distinct "
                                 f"non-empty words, got {self.words!r}")
            object.__setattr__(self, "words", words)

    @property
    def heard_words(self) -> tuple[str, ...]:
        """The word of each token id (``words``, or the default vocabulary's)."""
        return DEFAULT_WORDS if self.words is None else self.words

    @classmethod
    def from_env(cls, env: Any, agent: str) -> PolicyContext:
        """Sizes of ``agent``'s seat, from the env's spaces, and the words it hears
        (``env.words``: the table's words by token id, without their meanings)."""
        nvec = env.action_space(agent).nvec
        high = env.observation_space(agent)["det_uv"].high[0]
        words = getattr(env, "words", None)
        if words is not None and tuple(words) == DEFAULT_WORDS:
            words = None                              # the default, as files before it say
        return cls(n_motor_fields=int(nvec[0]) - 1, image_width=int(high[0]),
                   image_height=int(high[1]), utterance_slots=len(nvec) - 1, agent_id=agent,
                   words=words)


PolicyFactory = Callable[..., Any]

_REGISTRY: dict[str, PolicyFactory] = {}


def register_policy(name: str, factory: PolicyFactory, *, replace: bool = False) -> None:
    """Register ``factory`` under ``name`` (``replace=False`` refuses a taken name).

    Raises:
        ValueError: ``name`` is not a non-empty string, or is taken.
        TypeError: ``factory`` is not callable.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"a policy name must be a non-empty string, got {name!r}")
    if not callable(factory):
        raise TypeError(f"policy {name!r}: the factory must be callable, got {factory!r:.80}")
    if name in _REGISTRY and not replace and _REGISTRY[name] is not factory:
        raise ValueError(f"a policy named {name!r} is already registered")
    _REGISTRY[name] = factory


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_policies() -> list[str]:
    """Names of every registered or installed policy, sorted."""
    return sorted(set(_REGISTRY) | set(_entry_points()))


def get_policy(name: str) -> PolicyFactory:
    """The factory registered (or installed as an entry point) under ``name``.

    Raises:
        KeyError: No policy of that name.
        ValueError: Its entry point cannot be loaded (the message names it and the error).
        TypeError: Its entry point is not callable.
    """
    if name in _REGISTRY:
        return _REGISTRY[name]
    eps = _entry_points()
    if name not in eps:
        raise KeyError(f"unknown policy {name!r}; available: {', '.join(available_policies())}")
    try:
        factory = eps[name].load()
    except Exception as exc:          # a broken plug-in: one line naming it, not a traceback
        raise ValueError(f"policy {name!r}: cannot load its entry point {eps[name].value!r} "
                         f"of {ENTRY_POINT_GROUP!r}: {type(exc).__name__}: {exc}") from None
    if not callable(factory):
        raise TypeError(f"entry point {name!r} of {ENTRY_POINT_GROUP!r} is not callable")
    _REGISTRY[name] = factory
    return factory


def make_policy(name: str, *, context: PolicyContext, rng: np.random.Generator,
                params: Mapping[str, Any] | None = None) -> Any:
    """Make the policy ``name`` for a seat; checks that it follows the protocol."""
    policy = get_policy(name)(context=context, rng=rng, params=dict(params or {}))
    if not isinstance(policy, Policy):
        raise TypeError(f"policy {name!r} does not implement initial_state/step/observe_outcome")
    _check_step(name, policy)
    return policy


def _check_step(name: str, policy: Any) -> None:
    """Refuse a policy whose ``step`` cannot be called as training and evaluation call it:
    ``step(observation, reward, state)`` and ``step(..., learn=False, mode="task")``.

    Raises:
        TypeError: Naming the policy and its step's signature.
    """
    try:
        sig = inspect.signature(policy.step)
    except (TypeError, ValueError):            # no signature to read (a builtin): on trust
        return
    try:
        sig.bind(None, 0.0, None, learn=False, mode="task")
    except TypeError:
        raise TypeError(f"policy {name!r}: step{sig} must take (observation, reward, state) "
                        "and the keywords learn and mode (or **kwargs)") from None


# -- reading the optional members ---------------------------------------------------------


def constraints_of(policy: Any) -> frozenset[str]:
    """LCAS constraints still in force (empty for a non-developmental policy)."""
    return frozenset(getattr(policy, "constrained", frozenset()))


def lifts_of(policy: Any) -> list[tuple[str, int]]:
    """(constraint, step) of every lift so far."""
    return list(getattr(policy, "lifts", []))


def stage_of(policy: Any, last: int = LAST_STAGE) -> int:
    """The policy's developmental stage, at most ``last`` (a run's last stage): its own
    ``stage``, else 1 + its lifts, and ``last`` for a policy that keeps no constraints at
    all."""
    if hasattr(policy, "stage"):
        return min(int(policy.stage), last)
    if not hasattr(policy, "constrained") and not hasattr(policy, "lifts"):
        return last
    return min(1 + len(lifts_of(policy)), last)


def memory_of(policy: Any) -> Any | None:
    """The policy's schema memory, if it has one."""
    return getattr(policy, "memory", None)


def tally_of(policy: Any, state: Any) -> dict[str, Any]:
    """Per-step counts for the timeline: stage, schemas, visual_fields, choice."""
    if hasattr(policy, "tally"):
        return dict(policy.tally(state))
    return {"stage": stage_of(policy), "schemas": 0, "visual_fields": 0, "choice": "?"}


def summary_of(policy: Any) -> dict[str, Any]:
    """The policy's final counts (empty if it keeps none)."""
    return dict(policy.summary()) if hasattr(policy, "summary") else {}


def has_reach_map(policy: Any) -> bool:
    """Whether the policy exposes a motor-vision map (``reach_fields``, ``resolve``,
    ``effector_in``)."""
    return all(callable(getattr(policy, a, None)) for a in ("reach_fields", "resolve", "effector_in"))


def object_value_of(policy: Any, observation: Mapping[str, np.ndarray]) -> float | None:
    """The policy's own value of reaching for what it sees (None if it does not say)."""
    f = getattr(policy, "object_value", None)
    return None if f is None else f(observation)


def candidate_actions_of(policy: Any, observation: Mapping[str, np.ndarray]) -> list[int] | None:
    """The motor fields a policy would weigh as its next action in task mode, seeing
    ``observation`` at an episode's start (None if it does not say)."""
    f = getattr(policy, "candidate_actions", None)
    return None if f is None else [int(k) for k in f(observation)]


def can_save(policy: Any) -> bool:
    """Whether the policy can be written to an agent file."""
    return callable(getattr(policy, "state_dict", None)) and callable(
        getattr(policy, "load_state_dict", None))


# -- the developmental agent as a registered policy ----------------------------------------


def _take_params(cls: type, params: Mapping[str, Any], what: str) -> dict[str, Any]:
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ValueError(f"unknown {what} parameter {unknown[0]!r}; known: {', '.join(sorted(known))}")
    return dict(params)


def developmental_config(params: Mapping[str, Any]) -> DevelopmentalConfig:
    """A :class:`DevelopmentalConfig` from flat params (``staging`` as a nested table)."""
    p = _take_params(DevelopmentalConfig, params, "developmental")
    if "staging" in p:
        st = p["staging"]
        if not isinstance(st, Mapping):
            raise ValueError(f"developmental parameter 'staging' must be a table, got {st!r}")
        p["staging"] = StagingConfig(**_take_params(StagingConfig, st, "staging"))
    return DevelopmentalConfig(**p)


def with_last_stage(name: str, params: Mapping[str, Any], stages: int, *,
                    see_presence: bool = False, held: tuple[str, ...] = ()) -> dict[str, Any]:
    """A seat's params with the run's highest stage as a developmental agent's
    ``staging.last_stage`` (the run's ``stages`` wins over the params'), at a table
    that shows who is there ``staging.see_presence``, and the run's ``held`` constraints
    (a control's) as ``staging.held``; other policies' params unchanged."""
    p = dict(params)
    if name == "developmental":
        staging = p.get("staging", {})
        if not isinstance(staging, Mapping):
            return p                      # left for the factory to refuse, naming it
        p["staging"] = {**staging, "last_stage": stages}
        if see_presence:
            p["staging"]["see_presence"] = True
        if held:
            p["staging"]["held"] = list(held)
    return p


def make_developmental(*, context: PolicyContext, rng: np.random.Generator,
                       params: Mapping[str, Any]) -> DevelopmentalAgent:
    """The developmental agent (paper §IV.F) with optional :class:`DevelopmentalConfig` params."""
    return DevelopmentalAgent(n_motor_fields=context.n_motor_fields, image_width=context.image_width,
                              utterance_slots=context.utterance_slots, rng=rng,
                              config=developmental_config(params), words=context.words)


def _builtins() -> None:
    from socialpoint.agents.baselines import make_random_babbler, make_reaching_learner
    from socialpoint.agents.saved import make_saved

    register_policy("developmental", make_developmental)
    register_policy("saved", make_saved)
    register_policy("random-babbler", make_random_babbler)
    register_policy("reaching-learner", make_reaching_learner)


_builtins()
