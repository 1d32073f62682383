"""Benchmark the schema memory at 10^5 schemas (a script, not a test).

Run::

    python benchmarks/bench_schema.py            # full size, 100 000 schemas
    python benchmarks/bench_schema.py --schemas 20000 --seed 3

Builds a synthetic but realistic memory with a seeded ``numpy.random.Generator``
(by *recording experiences*, not by constructing schemas directly):

* hundreds of context-free motor schemas (motor babbling + motor-vision
  mapping, with some noise);
* for every object kind and every reachable visual field, the touching
  schema plus many non-touching motor schemas in that context (the bulk),
  some two-object and heard-word contexts;
* general ``$x`` touching schemas (by generalisation with lifted motor
  actions), pointing counter-examples for far fields (a helper brings the
  object to one of a few drop fields), general pointing schemas, and push
  schemas that bring objects from "mid" fields into reach (3-step chains).

Then it reports median timings of the queries a developmental controller
makes, against the targets of issue 3.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

from socialpoint.agents import (
    MotorAction,
    SchemaMemory,
    TargetAction,
    effector,
    heard,
    obj,
    touching,
)

KINDS = ("block", "ball", "cup", "duck")
SENSORS = ("front", "back", "left", "right")
WORDS = ("ball", "block", "give", "cup")
N_NEAR = 300  # reachable visual fields 0..299, motor field k reaches field k
FAR = range(300, 600)  # far fields: pointing
MID = range(600, 650)  # mid fields: a push brings the object into reach
DROP = (5, 17, 42, 101, 150)  # where helpers put objects they fetch


def build(n_schemas: int, seed: int) -> tuple[SchemaMemory, dict[str, object]]:
    """Build a memory of about ``n_schemas`` schemas by recording experiences."""
    rng = np.random.default_rng(seed)
    m = SchemaMemory()
    motors = [MotorAction(k) for k in range(N_NEAR)]
    # motor babbling with vision off, then motor-vision mapping (some noise)
    for a in motors:
        m.record([], a, [])
    for a in motors:
        for _ in range(4):
            f = a.field if rng.random() < 0.9 else int(rng.integers(N_NEAR))
            m.record([], a, [effector(f)])
    # touching each object kind in each reachable field
    for kind in KINDS:
        for f in range(N_NEAR):
            s = SENSORS[int(rng.integers(4))]
            m.record([obj(kind, f)], motors[f], [obj(kind, f), effector(f), touching(s)], reward=1.0)
    m.generalise()  # general $x touching schemas (motor actions lifted)
    # pointing at far objects: the general touch fails -> counter-examples;
    # helpers bring the object to a drop field (or, for some, only to a mid field)
    three_step = []
    for kind in KINDS:
        for F in FAR:
            pre = [obj(kind, F)]
            act = TargetAction({effector(F)})
            if rng.random() < 0.2:
                M = int(rng.choice(MID))
                three_step.append((kind, F))
                for _ in range(3):
                    m.record(pre, act, [effector(F), obj(kind, M)])
            else:
                N = int(rng.choice(DROP))
                for _ in range(int(rng.integers(3, 6))):
                    where = N if rng.random() < 0.8 else F
                    m.record(pre, act, [effector(F), obj(kind, where)])
    m.generalise()  # general pointing schemas per (kind, drop field)
    # pushing from mid fields into reach
    for kind in KINDS:
        for M in MID:
            N = int(rng.choice(DROP))
            a = motors[int(rng.integers(N_NEAR))]
            for _ in range(4):
                where = N if rng.random() < 0.75 else M
                m.record([obj(kind, M)], a, [effector(a.field), obj(kind, where)])
    # the bulk: non-touching motor schemas in object contexts, plus some
    # two-object and heard-word contexts
    contexts = [(k, f) for k in KINDS for f in range(N_NEAR)]
    while len(m) < n_schemas:
        r = rng.random()
        kind, f = contexts[int(rng.integers(len(contexts)))]
        k = int(rng.integers(N_NEAR))
        if k == f:
            continue
        post = [obj(kind, f), effector(k)]
        if r < 0.9:
            pre = [obj(kind, f)]
        elif r < 0.96:
            kind2, f2 = contexts[int(rng.integers(len(contexts)))]
            pre = [obj(kind, f), obj(kind2, f2)]
            post.append(obj(kind2, f2))
        else:
            pre = [obj(kind, f), heard(WORDS[int(rng.integers(4))])]
        m.record(pre, motors[k], post)
    t0 = time.perf_counter()
    m.generalise()
    info = {
        "three_step": three_step,
        "contexts": contexts,
        "generalise_full_s": time.perf_counter() - t0,
    }
    return m, info


def median_us(fn: Callable[[int], object], n: int) -> float:
    """Median wall time of ``fn(i)`` over ``i in range(n)``, in microseconds."""
    times = []
    for i in range(n):
        t0 = time.perf_counter_ns()
        fn(i)
        times.append(time.perf_counter_ns() - t0)
    return statistics.median(times) / 1000.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--schemas", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=2000)
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    m, info = build(args.schemas, args.seed)
    build_s = time.perf_counter() - t0
    n_general = len(m.general_schemas())
    n_context_free = sum(1 for s in m.specific_schemas() if not s.pre)
    n_counter = sum(1 for s in m.specific_schemas() if s.counter_example_of is not None)
    print(
        f"memory: {len(m)} schemas ({n_context_free} context-free motor, {n_general} general, "
        f"{n_counter} counter-examples), built in {build_s:.1f} s by recording"
    )

    rng = np.random.default_rng(args.seed + 1)
    contexts = info["contexts"]
    n = args.repeats
    states = []
    for _ in range(n):
        kind, f = contexts[int(rng.integers(len(contexts)))]
        st = [obj(kind, f), effector(int(rng.integers(N_NEAR)))]
        if rng.random() < 0.3:
            st.append(obj(KINDS[int(rng.integers(4))], int(rng.choice(FAR))))
        states.append(st)
    goals = [[touching()] if i % 2 else [effector(int(rng.integers(N_NEAR)))] for i in range(n)]

    sizes = [len(m.applicable(s)) for s in states[:200]]
    results = []
    results.append(
        ("applicable schemas for a state", median_us(lambda i: m.applicable(states[i]), n), 100.0)
    )
    results.append(
        ("best schema for a goal", median_us(lambda i: m.best_for_goal(states[i], goals[i]), n), 100.0)
    )
    three = info["three_step"]
    plan_states = [[obj(kind, F)] for kind, F in three]
    p0 = m.plan(plan_states[0], to_reward=True, max_depth=4)
    assert p0 is not None and len(p0) >= 3, p0          # (a seed's chain may take one more)
    n_plan = min(len(plan_states), 300)
    results.append(
        (
            "3-step plan to reward (depth 4)",
            median_us(lambda i: m.plan(plan_states[i % len(plan_states)], to_reward=True), n_plan),
            10_000.0,
        )
    )
    results.append(
        (
            "3-step plan to a goal (depth 4)",
            median_us(
                lambda i: m.plan(plan_states[i % len(plan_states)], goal=[touching()]), n_plan
            ),
            10_000.0,
        )
    )
    # recording: updates of existing contexts and new contexts, interleaved
    rec = []
    for i in range(n):
        kind, f = contexts[int(rng.integers(len(contexts)))]
        k = int(rng.integers(N_NEAR))
        if i % 4 == 0:
            pre = [obj(kind, f), heard(f"w{i}")]  # a new context
        else:
            pre = [obj(kind, f)]
        rec.append((frozenset(pre), MotorAction(k), frozenset([obj(kind, f), effector(k)])))
    results.append(
        ("record one experience", median_us(lambda i: m.record(*rec[i]), n), 50.0)
    )
    t0 = time.perf_counter()
    m.generalise()
    gen_s = time.perf_counter() - t0

    print(f"applicable() returns {statistics.median(sizes):.0f} schemas (median) for these states")
    print()
    w = max(len(r[0]) for r in results)
    print(f"{'query':<{w}} | {'median':>10} | {'target':>10} | ok")
    print(f"{'-' * w}-+-{'-' * 10}-+-{'-' * 10}-+---")
    ok_all = True
    for name, us, target in results:
        ok = us <= target
        ok_all &= ok
        print(f"{name:<{w}} | {us:>7.1f} us | {target:>7.0f} us | {'yes' if ok else 'NO'}")
    print()
    print(
        f"generalise(): {info['generalise_full_s'] * 1000:.0f} ms after the bulk build, "
        f"{gen_s * 1000:.0f} ms after {n} more records (incremental)"
    )
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
