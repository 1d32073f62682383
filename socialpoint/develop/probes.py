"""Behavioural probes: what a robot does when asked, comparable across robots.

A lineage asks whether a student behaves like its teacher, and like the first robot of its
lineage. Every robot of one seed is asked the same requests: the probe table is the run's
table with only its first robot's seat (the student's) and the humans — every robot asked,
the student, its teacher (who sat beside it, or at a table of its own) and a second
learning robot of the table alike, sits there, so that their answers are to the same
requests at the same place — and the
probe generator is a child of the run's evaluation seed (so every generation of a seed
gets the same scenes). Each probe is a fresh request from the evaluation caregiver for one
of the objects within the robot's reach (:func:`socialpoint.develop.evaluation.request_trial`:
her hand goes towards it while the robot's finger goes to a random field, then the robot,
frozen, acts in task mode for ``GIVE_STEPS`` steps).

A probe's *answer* is what the robot did with the objects, read from ground truth here
(evaluation code), never by a policy: ``gave:<object>`` (she took it), else
``moved:<object>`` (it came ``TAKE_DISTANCE`` nearer to her, the asked one first), else
``touched:<object>`` (the first one its finger touched), else :data:`NO_ANSWER`. Two
robots *agree* on a probe when they give the same answer
(:func:`socialpoint.population.lineages.agreement`: the share of probes they agree on).

Probes run on a robot restored from its agent file (its generator as it was saved), so a
robot's answers are a function of its file and the run's seed: a teacher probed in its
student's job answers as it did in its own.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from socialpoint.agents.agent_file import restore_agent
from socialpoint.develop.evaluation import GIVE_STEPS, request_trial, requesting
from socialpoint.develop.training import DevelopConfig, make_env, object_names, seeds, table_seats
from socialpoint.world.config import Placement

#: The answer of a probe in which the robot moved, gave and touched nothing.
NO_ANSWER = "none"


def probe_config(cfg: DevelopConfig) -> DevelopConfig:
    """The probe table of a run: the student's seat and the humans' seats, no other robot."""
    robots, humans = table_seats(robots=cfg.robots, humans=cfg.humans, seats=cfg.seats,
                                 seating=cfg.seating)
    return replace(cfg, robots=1, seating=(robots[0], *humans),
                   policies=None if cfg.policies is None else cfg.policies[:1],
                   far_reachable_by=None, present_through=None)


def probe_generator(cfg: DevelopConfig) -> np.random.Generator:
    """The probe generator of a run: a child of its evaluation seed (the same for every
    generation of one seed)."""
    return np.random.Generator(np.random.PCG64(seeds(cfg)["eval"].spawn(1)[0]))


def answer_of(trial: Any) -> str:
    """What the robot did in a request trial (see the module docstring)."""
    if trial.took:
        return f"gave:{trial.took[0]}"
    moved = sorted(trial.moved_to_her(), key=lambda n: n != trial.asked)
    if moved:
        return f"moved:{moved[0]}"
    return f"touched:{trial.touched[0]}" if trial.touched else NO_ANSWER


def request_answers(robot: Any, cfg: DevelopConfig, *, probes: int | None = None
                    ) -> list[tuple[int, str, str]]:
    """The answers of a robot to the run's probes.

    Args:
        robot: Its agent document (``agent_file.agent_document``; restored afresh) or a
            policy (used as it is: restore it from its file for answers that depend on the
            file alone).
        cfg: The run whose table and seed make the probes.
        probes: Probes to ask (default: ``cfg.eval_trials``).

    Returns:
        (probe index, asked object, answer) per probe.
    """
    n = cfg.eval_trials if probes is None else probes
    if cfg.humans == 0:
        return []                                     # nobody to ask
    pcfg = probe_config(cfg)
    policy = restore_agent(robot).policy if isinstance(robot, dict) else robot
    rng = probe_generator(cfg)
    env = make_env(pcfg, max_cycles=1 + GIVE_STEPS)
    agent = env.possible_agents[0]
    layout = dict.fromkeys(object_names(pcfg), Placement("in_reach", robot=0))
    out: list[tuple[int, str, str]] = []
    try:
        env.reset(seed=int(rng.integers(2**31)),
                  options={"human": requesting(pcfg.humans), "layout": dict.fromkeys(layout, "off")})
        for _ in range(4 * n):
            if len(out) == n:
                break
            trial = request_trial(env, policy, agent, 0, layout, rng)
            if trial.asked is not None:
                out.append((len(out), trial.asked, answer_of(trial)))
    finally:
        env.close()
    return out


__all__ = ["NO_ANSWER", "answer_of", "probe_config", "probe_generator",
           "request_answers"]
