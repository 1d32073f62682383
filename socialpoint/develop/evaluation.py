"""Evaluation of a trained robot on fresh episodes, its memory frozen.

Measures (ground truth from ``infos``, read here and never by the agent):

* ``reach_accuracy`` — asked for one of the visual fields its effector maps to
  (the motor-vision map of stage 2), through a target action, the robot's
  finger lands in that field;
* ``touch_success_in_reach`` — one object in reach, the robot in task mode
  (seek reward) touches it with its first action;
* ``pointing_rate_far`` — one object beyond reach, the robot in task mode takes
  a pose that a human observer judges as pointing at it with its first action.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent
from socialpoint.develop.training import AGENT, IDLE, DevelopConfig, _object_names, make_env, seeds


def _layout(cfg: DevelopConfig, name: str, where: str) -> dict[str, str]:
    return {o: (where if o == name else "off") for o in _object_names(cfg)}


def evaluate(agent: Any, cfg: DevelopConfig) -> dict[str, Any]:
    """All frozen-memory measures of one trained agent, alone at the table with its caregiver.

    ``agent`` is any :class:`~socialpoint.agents.policy.Policy`; ``reach_accuracy`` needs a
    motor-vision map (``motor_vision_map``, ``resolve``, ``perception``, as the
    developmental agent has) and is None for a policy without one.
    """
    rng = np.random.Generator(np.random.PCG64(seeds(cfg)["eval"]))
    env = make_env(cfg, max_cycles=3, alone=True)
    eval_seed = int(rng.integers(2**31))
    names = _object_names(cfg)
    out: dict[str, Any] = {}

    # Reaching through target actions to mapped fields.
    has_map = isinstance(agent, DevelopmentalAgent) or all(
        hasattr(agent, a) for a in ("motor_vision_map", "resolve", "perception"))
    mapped = sorted(agent.motor_vision_map) if has_map else []
    slots = env.cfg.max_utterance
    hits = 0
    trials = min(cfg.eval_trials, len(mapped))
    env.reset(seed=eval_seed, options={"human": IDLE, "layout": dict.fromkeys(names, "off")})
    targets = rng.choice(mapped, size=trials, replace=False) if trials else []
    for f in targets:
        obs, _ = env.reset(options={"human": IDLE, "layout": dict.fromkeys(names, "off")})
        start = int(rng.integers(env.n_motor_fields))
        obs, *_ = env.step({AGENT: np.array([start] + [0] * slots)})
        k = agent.resolve(int(f))
        obs, *_ = env.step({AGENT: np.array([k] + [0] * slots)})
        seen = agent.perception.perceive(obs[AGENT], constrained=frozenset(), learn=False)
        hits += seen.effector_field == int(f)
    out["reach_accuracy"] = (hits / trials if trials else 0.0) if has_map else None
    out["reach_trials"] = trials

    # Touching an object in reach, and pointing at one beyond reach.
    for key, where in (("touch_success_in_reach", "in_reach"), ("pointing_rate_far", "far")):
        success = 0
        for t in range(cfg.eval_trials):
            name = names[t % len(names)]
            obs, infos = env.reset(options={"human": IDLE, "layout": _layout(cfg, name, where)})
            action, _ = agent.step(obs[AGENT], 0.0, agent.initial_state(), learn=False, mode="task")
            obs, rewards, _, _, infos = env.step({AGENT: action})
            if where == "in_reach":
                success += rewards[AGENT] > 0
            else:
                success += infos[AGENT]["pointing_at"] == name
        out[key] = success / cfg.eval_trials
    out["eval_trials"] = cfg.eval_trials
    env.close()
    return out
