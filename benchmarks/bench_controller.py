"""Benchmark: what the developmental controller's decision costs, and how it grows.

Times, in place during a development, every call of the controller's decision
(``DevelopmentalAgent._choose``: candidates valued, one chosen) and of its whole ``step``
(perception, learning, generalisation, decision), and reports medians by stretch of
training together with the number of schemas. Then, for growth, times decisions of the
trained robot with its memory inflated (copies of its specific schemas at fields it
never saw, up to ``--schemas``) and with more motor fields (a 5° arm: 1,369 fields).

Target (issue: development at the speed of its physics): the decision <= 1 ms median on
one core at 342 motor fields and a few thousand schemas, growing no worse than linearly.

    python benchmarks/bench_controller.py [--seed 101] [--steps 2500] [--stages 3] [--json FILE]

``--stages 4 --steps 3500`` times stage 4's decisions too (giving: the values of reaches
for objects near others, and of moving beside them first), by stretch as before; growth
is measured on a stage-3 robot only (``--stages 3``).
"""

from __future__ import annotations

import argparse
import time
from statistics import median

import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent
from socialpoint.develop import DevelopConfig
from socialpoint.develop.training import make_env, train
from socialpoint.io import write_json_atomic


def _timed(method_name: str, sink: list[tuple[int, float, int]]):
    original = getattr(DevelopmentalAgent, method_name)

    def timed(self, *args, **kwargs):
        t0 = time.perf_counter()
        out = original(self, *args, **kwargs)
        sink.append((self.steps, time.perf_counter() - t0, len(self.memory)))
        return out

    return original, timed


def in_training(seed: int, steps: int, stages: int = 3) -> tuple[dict, DevelopmentalAgent]:
    """Decision and step times during one development, by stretch of training."""
    choose: list[tuple[int, float, int]] = []
    whole: list[tuple[int, float, int]] = []
    orig_choose, timed_choose = _timed("_choose", choose)
    orig_step, timed_step = _timed("step", whole)
    DevelopmentalAgent._choose, DevelopmentalAgent.step = timed_choose, timed_step
    try:
        result = train(DevelopConfig(seed=seed, steps=steps, stages=stages))
    finally:
        DevelopmentalAgent._choose, DevelopmentalAgent.step = orig_choose, orig_step
    stretches = {}
    edges = [0, *[s for _, s in result.lifts], steps]
    for a, b in zip(edges, edges[1:], strict=False):
        c = [t for s, t, _ in choose if a <= s < b]
        w = [t for s, t, _ in whole if a <= s < b]
        n = [m for s, _, m in choose if a <= s < b]
        if c:
            stretches[f"steps {a}-{b}"] = {"decision_ms_median": 1000 * median(c),
                                           "step_ms_median": 1000 * median(w),
                                           "schemas_at_end": n[-1]}
    return {"stretches": stretches,
            "decision_ms_median": 1000 * median(t for _, t, _ in choose),
            "step_ms_median": 1000 * median(t for _, t, _ in whole),
            "schemas": len(result.agent.memory)}, result.agent


def decisions(agent: DevelopmentalAgent, cfg: DevelopConfig, n: int = 200) -> float:
    """Median ms of play-mode decisions on fresh stage-3 observations, every value worked out
    afresh (as after a learning step; the memory itself is left unchanged)."""
    env = make_env(cfg)
    obs, _ = env.reset(seed=12345)
    rng = np.random.Generator(np.random.PCG64(0))
    times = []
    state = agent.initial_state()
    for _ in range(n):
        percept = agent.perception.perceive(obs["arm_0"], constrained=agent.staging.constrained,
                                            learn=False)
        agent._values_version = -1            # as after learning: values are worked out afresh
        t0 = time.perf_counter()
        agent._choose(percept, mode="play", learn=False, current=None)
        times.append(time.perf_counter() - t0)
        obs, *_ = env.step({"arm_0": np.array([int(rng.integers(env.stay)), 0, 0])})
        if not env.agents:
            obs, _ = env.reset()
    env.close()
    del state
    return 1000 * median(times)


def fields_decision(n_fields: int, n: int = 300) -> float:
    """Median ms of a play-mode decision of a robot that has babbled each of ``n_fields``
    motor fields once (stage 1)."""
    from socialpoint.agents.actions import MotorAction

    agent = DevelopmentalAgent(n_motor_fields=n_fields, image_width=780, utterance_slots=2,
                               rng=np.random.Generator(np.random.PCG64(0)))
    for k in range(n_fields):
        agent.memory.record([], MotorAction(k), [])
        agent._refresh_motor(k)
    obs = {"touch": np.zeros(4, np.int8), "det_mask": np.zeros(2, np.int8),
           "det_kind": np.zeros(2, np.int64), "det_owner": np.zeros(2, np.int64),
           "det_uv": np.zeros((2, 2), np.float32), "heard": np.zeros(2, np.int64)}
    percept = agent.perception.perceive(obs, constrained=agent.staging.constrained, learn=False)
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        agent._choose(percept, mode="play", learn=True, current=None)
        times.append(time.perf_counter() - t0)
    return 1000 * median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=101)
    parser.add_argument("--steps", type=int, default=2500)
    parser.add_argument("--stages", type=int, default=3, choices=range(1, 8), metavar="1-7")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    figures, agent = in_training(args.seed, args.steps, args.stages)
    for name, row in figures["stretches"].items():
        print(f"{name:>16}: decision {row['decision_ms_median']:.3f} ms, whole step "
              f"{row['step_ms_median']:.3f} ms (median), {row['schemas_at_end']} schemas")
    print(f"all steps: decision {figures['decision_ms_median']:.3f} ms median "
          f"(target <= 1 ms: {'met' if figures['decision_ms_median'] <= 1 else 'MISSED'}), "
          f"whole step {figures['step_ms_median']:.3f} ms")
    if args.stages != 3:                 # growth is measured on the stage-3 robot
        if args.json:
            write_json_atomic(args.json, figures)
        return
    # growth with schemas: the trained robot with its memory inflated
    cfg = DevelopConfig(seed=args.seed, steps=args.steps)
    growth = {len(agent.memory): decisions(agent, cfg)}
    from socialpoint.agents.actions import MotorAction
    from socialpoint.agents.conditions import effector, obj

    base = len(agent.memory)
    for target in (2 * base, 4 * base):
        k = 0
        while len(agent.memory) < target:
            f = 10_000 + k                       # fields it never sees: inert, but indexed
            agent.memory.record([obj("block", f)], MotorAction(k % agent.n_motor_fields),
                                [effector(f)])
            k += 1
        growth[len(agent.memory)] = decisions(agent, cfg)
    for n_schemas, ms in growth.items():
        print(f"decision with {n_schemas} schemas: {ms:.3f} ms median")
    figures["growth_schemas_ms"] = growth
    # growth with motor fields: robots babbling over more fields (finer joint grids)
    figures["growth_fields_ms"] = {}
    for n_fields in (342, 1369, 5476):
        ms = fields_decision(n_fields)
        figures["growth_fields_ms"][n_fields] = ms
        print(f"decision with {n_fields} motor fields (each babbled once): {ms:.3f} ms median")
    if args.json:
        write_json_atomic(args.json, figures)


if __name__ == "__main__":
    main()
