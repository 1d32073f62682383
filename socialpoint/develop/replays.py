"""Replayed requests: how good could a robot's first answer have been?

A giving trial (the protocol of ``giving_success``, or of ``give_comprehension`` with
``words``: :func:`socialpoint.develop.evaluation.request_trial`) is started here from a
seeded reset — the same objects, the same request, the same random start of the robot's
finger — so it can be run again exactly. Each trial runs once as the robot answers it,
once more the same way (whether the replay holds: ``agreement``), and then once for every
first action the robot could have taken instead (its own candidates,
:func:`~socialpoint.agents.policy.candidate_actions_of`, else every motor field), the robot
choosing its own later actions each time. ``own`` is the share of requests it answered
(she took what she asked for), ``hindsight`` the share in which some first action did.

The gap between the two is how much a better choice of first action could give in this
world; ``hindsight`` is an upper bound that includes luck (the best of many tries), not a
target. Ground truth — her request, what she took — is read here, in evaluation code only.
The robot is frozen (``learn=False``); its generator (``policy.rng``, when it has one) is
put back before every run of a trial, so a replay differs from the first run only where
the physics does.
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
    requesting,
)
from socialpoint.develop.training import DevelopConfig, make_env, object_names
from socialpoint.validation import integer
from socialpoint.world.config import Placement

#: Columns of :attr:`ReplayResult.rows`.
COLUMNS = ("trial", "asked", "first", "given")


@dataclass(frozen=True)
class ReplayResult:
    """Replayed requests of one robot (see the module docstring).

    Attributes:
        trials: Requests replayed.
        own: Share of them the robot answered (she took what she asked for).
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
                    words: bool = False, agent: str | None = None, env: Any = None,
                    on_trial: Callable[[int], None] | None = None) -> ReplayResult:
    """Replay ``trials`` fresh requests for one of the objects in the robot's reach, each
    with every first action the robot could have taken.

    Args:
        policy: The robot (frozen here): any policy; a ``candidate_actions`` method, when it
            has one, names its first actions to try, else every motor field is tried.
        cfg: The development run it was trained in (its table).
        trials: Requests to replay (at most four times as many are started: a request
            for another robot, or one the random start itself answered, does not count).
        seed: Seeds the requests (the resets and the random starts).
        words: Ask in words alone ("<request> <kind>", her open hand held out), as
            ``give_comprehension`` does, instead of with her hand towards the object.
        agent: The robot's agent id at that table (default: the run's student).
        env: The table to use (default: the run's, ``GIVE_STEPS`` + 1 steps an episode);
            it is closed either way.
        on_trial: Called with the number of requests replayed so far (progress).

    Raises:
        ValueError: ``trials`` or ``seed`` out of range, no such robot at the table, or
            no request for it in all the tries.
    """
    integer("trials", trials, lo=1, hi=100_000)
    integer("seed", seed, lo=0)
    agent = agent or cfg.student_id
    env = env if env is not None else make_env(cfg, max_cycles=1 + GIVE_STEPS)
    try:
        if agent not in env.possible_agents:
            raise ValueError(f"no robot {agent!r} at this table (robots: {env.possible_agents})")
        return _replay(env, policy, cfg, agent, trials=trials, seed=seed, words=words,
                       on_trial=on_trial)
    finally:
        env.close()


def _replay(env: Any, policy: Any, cfg: DevelopConfig, agent: str, *, trials: int, seed: int,
            words: bool, on_trial: Callable[[int], None] | None) -> ReplayResult:
    index = env.possible_agents.index(agent)
    layout = dict.fromkeys(object_names(cfg), Placement("in_reach", robot=index))
    human = requesting(env.cfg.humans, WORD_REQUESTER if words else REQUESTER)
    rng = np.random.Generator(np.random.PCG64(seed))
    generator = getattr(policy, "rng", None)
    kept = generator.bit_generator.state if isinstance(generator, np.random.Generator) else None
    silence = [0] * env.cfg.max_utterance

    def run(reset_seed: int, start: int, first: int | None) -> tuple[str | None, bool, list[int]]:
        """One run of a trial: (object asked for or None, given, the robot's candidates)."""
        if kept is not None:
            generator.bit_generator.state = kept
        env.reset(seed=reset_seed, options={"human": human, "layout": layout})
        obs, _, _, _, infos = env.step({agent: np.array([start, *silence])})
        asked = next((e["object"] for e in infos[agent]["events"]
                      if e["event"] == "request" and e["robot"] == index), None)
        if asked is None or any(e["event"] == "took" for e in infos[agent]["events"]):
            return None, False, []
        state = policy.initial_state()
        candidates: list[int] = []
        for t in range(GIVE_STEPS):
            if not env.agents:
                break
            if t == 0:
                offered = candidate_actions_of(policy, obs[agent])
                candidates = list(range(env.n_motor_fields)) if offered is None else offered
            action, state = policy.step(obs[agent], 0.0, state, learn=False, mode="task")
            if t == 0 and first is not None:
                action = np.array([first, *silence])
            obs, _, _, _, infos = env.step({agent: action})
            if any(e["event"] == "took" and e["object"] == asked
                   for e in infos[agent]["events"]):
                return asked, True, candidates
        return asked, False, candidates

    rows: list[dict[str, Any]] = []
    done = own = hindsight = agree = replays = 0
    for _ in range(4 * trials):
        if done == trials:
            break
        reset_seed, start = int(rng.integers(2**31)), int(rng.integers(env.n_motor_fields))
        asked, given, candidates = run(reset_seed, start, None)
        if asked is None:
            continue
        again = run(reset_seed, start, None)
        agree += again[:2] == (asked, given)
        rows.append({"trial": done, "asked": asked, "first": -1, "given": given})
        best = given
        for k in sorted(set(candidates)):
            got = run(reset_seed, start, k)
            rows.append({"trial": done, "asked": asked, "first": k, "given": got[1]})
            best |= got[1]
        replays += len(set(candidates))
        own += given
        hindsight += best
        done += 1
        if on_trial is not None:
            on_trial(done)
    if not done:
        raise ValueError(f"no request for {agent} answered in {4 * trials} tries: its "
                         f"caregiver asked another robot, or its random start gave it every time")
    return ReplayResult(trials=done, own=own / done, hindsight=hindsight / done,
                        agreement=agree / done, replays=replays, candidates=replays / done,
                        rows=tuple(rows))
