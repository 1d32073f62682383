"""Replayed requests: how good could a robot's first answer have been?

A giving trial (the protocol of ``giving_success``, of ``give_comprehension`` with
``words``, or of ``giving_success_robot_requester`` with a ``requester``:
:mod:`socialpoint.develop.evaluation`) is started here from a seeded reset — the same
objects, the same request, the same random start of the robot's finger — so it can be run
again exactly. Each trial runs once as the robot answers it, once more the same way
(whether the replay holds: ``agreement``), and then once for every first action the robot
could have taken instead (its own candidates,
:func:`~socialpoint.agents.policy.candidate_actions_of`, else every motor field), the robot
choosing its own later actions each time. ``own`` is the share of requests it answered
(she took what she asked for; a requesting robot touched it), ``hindsight`` the share in
which some first action did.

The gap between the two is how much a better choice of first action could give in this
world; ``hindsight`` is an upper bound that includes luck (the best of many tries), not a
target. Ground truth — her request, what she took, what a requesting robot pointed at and
touched — is read here, in evaluation code only. The robots are frozen (``learn=False``);
their generators (``policy.rng``, when they have one) are put back before every run of a
trial, so a replay differs from the first run only where the physics does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from socialpoint.agents.policy import candidate_actions_of
from socialpoint.develop.evaluation import (
    GIVE_STEPS,
    REQUESTER,
    WORD_REQUESTER,
    request_trial,
    requester_seating,
    robot_request_trial,
)
from socialpoint.develop.training import IDLE, DevelopConfig, make_env, object_names
from socialpoint.validation import integer
from socialpoint.world.config import Placement
from socialpoint.world.world import NoSpotError

#: Columns of :attr:`ReplayResult.rows`.
COLUMNS = ("trial", "asked", "first", "given")


@dataclass(frozen=True)
class ReplayResult:
    """Replayed requests of one robot (see the module docstring).

    Attributes:
        trials: Requests replayed.
        own: Share of them the robot answered (she took what she asked for; a requesting
            robot touched the object).
        hindsight: Share in which some first action, then the robot's own, answered.
        agreement: Share of requests whose second run of the robot's own answer ended as the
            first did (1.0: the replays are exact).
        replays: Runs of a trial with another first action.
        candidates: Mean number of first actions tried per request.
        rows: One per run: ``trial`` (index), ``asked`` (object), ``first`` (motor field of
            the first action; -1 for the robot's own answer) and ``given`` (bool).
    """

    trials: int
    own: float
    hindsight: float
    agreement: float
    replays: int
    candidates: float
    rows: tuple[dict[str, Any], ...]

    def summary(self) -> dict[str, Any]:
        """Everything but the rows (JSON-ready)."""
        return {"trials": self.trials, "own": self.own, "hindsight": self.hindsight,
                "agreement": self.agreement, "replays": self.replays,
                "candidates": self.candidates}


def replay_requests(policy: Any, cfg: DevelopConfig, *, trials: int, seed: int = 0,
                    words: bool = False, requester: Any = None, agent: str | None = None,
                    env: Any = None, on_trial: Callable[[int], None] | None = None
                    ) -> ReplayResult:
    """Replay ``trials`` fresh requests, each with every first action the robot could have
    taken.

    Args:
        policy: The robot (frozen here): any policy; a ``candidate_actions`` method, when it
            has one, names its first actions to try, else every motor field is tried.
        cfg: The development run it was trained in (its table).
        trials: Requests to replay (at most four times as many are started: a request
            for another robot, one the random start itself answered, or a requesting robot
            that did not point at the object does not count).
        seed: Seeds the requests (the resets and the random starts).
        words: Ask in words alone ("<request> <kind>", her open hand held out), as
            ``give_comprehension`` does, instead of with her hand towards the object.
        requester: A saved stage-3 robot (a policy) that asks instead, by pointing, as in
            ``giving_success_robot_requester``: seated beside the robot, one object beyond
            its reach and within the robot's; answered when it touches the object. Its
            generator is put back before every run too.
        agent: The robot's agent id at that table (default: the run's student).
        env: The table to use (default: the run's, with the requester beside the robot if
            there is one); it is closed either way.
        on_trial: Called with the number of requests replayed so far (progress).

    Raises:
        ValueError: ``trials`` or ``seed`` out of range, ``words`` with a requester, no such
            robot at the table or no free seat beside it, or no request in all the tries.
    """
    integer("trials", trials, lo=1, hi=100_000)
    integer("seed", seed, lo=0)
    if words and requester is not None:
        raise ValueError("words: a requesting robot asks by pointing; ask in words without "
                         "a requester")
    agent = agent or cfg.student_id
    if env is None:
        env = (make_env(cfg, max_cycles=1 + GIVE_STEPS) if requester is None
               else requester_table(cfg, agent))
    try:
        if agent not in env.possible_agents:
            raise ValueError(f"no robot {agent!r} at this table (robots: {env.possible_agents})")
        run = (_human_runs(env, policy, cfg, agent, words=words) if requester is None
               else _robot_runs(env, policy, cfg, agent, requester))
        return _replay(run, trials=trials, seed=seed, n_motor=env.n_motor_fields,
                       agent=agent, on_trial=on_trial)
    finally:
        env.close()


#: A run of a trial: ``run(tries, reset seed, start field, first action or None)`` ->
#: (object asked for or None, given, the robot's first-action candidates).
Run = Callable[[int, int, int, "int | None"], tuple["str | None", bool, list[int]]]


def requester_table(cfg: DevelopConfig, agent: str) -> Any:
    """The run's table with a requesting robot (the last robot) on a free seat beside
    ``agent`` and every human idle (as ``giving_success_robot_requester``'s)."""
    base = make_env(cfg, max_cycles=1)
    try:
        seating = requester_seating(base, base.possible_agents.index(agent))
    finally:
        base.close()
    if seating is None:
        raise ValueError(f"no free seat beside {agent} for a requesting robot")
    return make_env(cfg, max_cycles=2 + GIVE_STEPS, robots=cfg.robots + 1, seating=seating,
                    human=IDLE)


def _keeper(policy: Any) -> Callable[[], None]:
    """A function that puts ``policy.rng`` (if it is a Generator) back as it is now."""
    generator = getattr(policy, "rng", None)
    if not isinstance(generator, np.random.Generator):
        return lambda: None
    kept = generator.bit_generator.state

    def put_back() -> None:
        generator.bit_generator.state = kept

    return put_back


class _Answering:
    """The robot as a trial sees it: its first action replaced by motor field ``first``
    (None: its own; the robot still chooses it, so its generator moves as it would, and a
    policy with ``forced(state, action)`` is then given the state of having taken
    ``first``), and the first actions it could have taken noted (:attr:`candidates`)."""

    def __init__(self, policy: Any, first: int | None, *, n_motor: int, silence: list[int]
                 ) -> None:
        self.policy, self.first, self.n_motor, self.silence = policy, first, n_motor, silence
        self.candidates: list[int] = []

    def initial_state(self) -> tuple[Any, bool]:
        return self.policy.initial_state(), True

    def step(self, observation: Any, reward: float, state: tuple[Any, bool], **kw: Any
             ) -> tuple[Any, tuple[Any, bool]]:
        inner, opening = state
        if opening:
            offered = candidate_actions_of(self.policy, observation)
            self.candidates = list(range(self.n_motor)) if offered is None else offered
        action, inner = self.policy.step(observation, reward, inner, **kw)
        if opening and self.first is not None:
            action = np.array([self.first, *self.silence])
            forced = getattr(self.policy, "forced", None)     # (optional: told what it did)
            if callable(forced):
                inner = forced(inner, action)
        return action, (inner, False)


def _human_runs(env: Any, policy: Any, cfg: DevelopConfig, agent: str, *, words: bool) -> Run:
    """Runs of :func:`~socialpoint.develop.evaluation.request_trial`."""
    index = env.possible_agents.index(agent)
    layout = dict.fromkeys(object_names(cfg), Placement("in_reach", robot=index))
    requester = WORD_REQUESTER if words else REQUESTER
    put_back = _keeper(policy)

    def run(_tries: int, reset_seed: int, start: int, first: int | None
            ) -> tuple[str | None, bool, list[int]]:
        put_back()
        answering = _Answering(policy, first, n_motor=env.n_motor_fields,
                               silence=[0] * env.cfg.max_utterance)
        trial = request_trial(env, answering, agent, index, layout, None,
                              requester=requester, seed=reset_seed, start=start)
        return trial.asked, trial.given, answering.candidates

    return run


def _robot_runs(env: Any, policy: Any, cfg: DevelopConfig, agent: str, requester: Any) -> Run:
    """Runs of :func:`~socialpoint.develop.evaluation.robot_request_trial`."""
    index = env.possible_agents.index(agent)
    r = len(env.possible_agents) - 1                # the requester: the last robot
    names = object_names(cfg)
    put_back, put_back_requester = _keeper(policy), _keeper(requester)

    def run(tries: int, reset_seed: int, start: int, first: int | None
            ) -> tuple[str | None, bool, list[int]]:
        put_back()
        put_back_requester()
        answering = _Answering(policy, first, n_motor=env.n_motor_fields,
                               silence=[0] * env.cfg.max_utterance)
        name = names[tries % len(names)]
        try:
            given = robot_request_trial(env, answering, agent, index, requester, r, name,
                                        names, None, seed=reset_seed, start=start)
        except NoSpotError:
            return None, False, []                  # the two reaches share no free spot
        return (None, False, []) if given is None else (name, given, answering.candidates)

    return run


def _replay(run: Run, *, trials: int, seed: int, n_motor: int, agent: str,
            on_trial: Callable[[int], None] | None) -> ReplayResult:
    rng = np.random.Generator(np.random.PCG64(seed))
    rows: list[dict[str, Any]] = []
    done = own = hindsight = agree = replays = 0
    for tries in range(4 * trials):
        if done == trials:
            break
        reset_seed, start = int(rng.integers(2**31)), int(rng.integers(n_motor))
        asked, given, candidates = run(tries, reset_seed, start, None)
        if asked is None:
            continue
        again = run(tries, reset_seed, start, None)
        agree += again[:2] == (asked, given)
        rows.append({"trial": done, "asked": asked, "first": -1, "given": given})
        best = given
        for k in sorted(set(candidates)):
            got = run(tries, reset_seed, start, k)
            rows.append({"trial": done, "asked": asked, "first": k, "given": got[1]})
            best |= got[1]
        replays += len(set(candidates))
        own += given
        hindsight += best
        done += 1
        if on_trial is not None:
            on_trial(done)
    if not done:
        raise ValueError(f"no request for {agent} to answer in {4 * trials} tries: the "
                         f"caregiver asked another robot, the random start gave it every time, "
                         f"or the requesting robot never pointed at the object")
    return ReplayResult(trials=done, own=own / done, hindsight=hindsight / done,
                        agreement=agree / done, replays=replays, candidates=replays / done,
                        rows=tuple(rows))
