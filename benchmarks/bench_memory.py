"""Benchmark: resident memory over a long development (is anything growing without bound?).

Trains one robot for ``--steps`` steps (default 8000: stages 1-3 and a long stage 3) and
samples, every ``--every`` steps, the process's resident set size (RSS, from
/proc/self/statm) and the size of the robot's schema memory (its JSON document, the
memory's own growth). After the first 1,000 steps RSS should grow by no more than the
schema memory adds (the same memory loaded alone in a fresh process). The run is made twice
(same seed, same bytes): once sampling RSS alone, so that measuring allocates nothing that
would raise the high-water mark it measures, and once saving the memory at the same steps.

    python benchmarks/bench_memory.py [--steps 8000] [--every 500] [--seed 0] [--json FILE]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import time

from socialpoint.agents.persistence import save_memory
from socialpoint.develop import DevelopConfig
from socialpoint.develop.training import train


def deep_mb(root: object) -> float:
    """Bytes (MB) of every object reachable from ``root`` (each counted once; modules,
    types and functions excluded)."""
    import sys
    import types

    seen: set[int] = set()
    stack = [root]
    total = 0
    skip = (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType)
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, skip):
            continue
        seen.add(id(obj))
        total += sys.getsizeof(obj)
        stack.extend(gc.get_referents(obj))
    return total / 2**20


def rss_mb() -> float:
    """Resident set size of this process (MB)."""
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def memory_alone_mb(path: str) -> float:
    """Resident memory (MB) a saved schema memory takes when loaded alone in a fresh process."""
    import subprocess
    import sys

    code = ("import gc, os; from socialpoint.agents.persistence import load_memory\n"
            "def rss(): return int(open('/proc/self/statm').read().split()[1]) * "
            "os.sysconf('SC_PAGE_SIZE') / 2**20\n"
            f"gc.collect(); r0 = rss(); m = load_memory({path!r}); gc.collect(); print(rss() - r0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def _train(cfg: DevelopConfig, on_step) -> None:
    """Train ``cfg``, calling ``on_step(step, agent)``: the agent is made inside train(), so
    it is grabbed through the policy registry's factory."""
    from socialpoint.agents import policy as registry

    holder: dict[str, object] = {}
    original = registry.make_developmental

    def grabbing(**kw):
        agent = original(**kw)
        holder.setdefault("agent", agent)
        return agent

    registry.register_policy("developmental", grabbing, replace=True)
    try:
        train(cfg, on_step=lambda step: on_step(step, holder.get("agent")))
    finally:
        registry.register_policy("developmental", original, replace=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=8000)
    parser.add_argument("--every", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    parser.add_argument("--scratch", default="/tmp", help="where the sampled memories are saved")
    args = parser.parse_args()
    cfg = DevelopConfig(seed=args.seed, steps=args.steps)

    # pass 1: resident memory alone (nothing else allocated at the samples, so that the
    # measuring does not raise the high-water mark it measures)
    rss: dict[int, float] = {}
    t0 = time.perf_counter()

    def sample_rss(step: int, agent: object) -> None:
        if step % args.every == 0:
            gc.collect()
            rss[step] = rss_mb()

    _train(cfg, sample_rss)
    wall = time.perf_counter() - t0

    # pass 2: the same run (same seed, same bytes), its schema memory saved at the samples
    samples: list[dict[str, float]] = []

    def sample_memory(step: int, agent) -> None:
        if step % args.every == 0 and agent is not None:
            memory = agent.memory
            path = f"{args.scratch}/memory-{step}.json"
            save_memory(memory, path)
            samples.append({"step": step, "rss_mb": rss[step],
                            "memory_json_mb": os.path.getsize(path) / 2**20,
                            "memory_objects_mb": deep_mb(memory), "agent_objects_mb": deep_mb(agent),
                            "schemas": len(memory)})
            s = samples[-1]
            print(f"step {step:6d}: RSS {s['rss_mb']:7.1f} MB; schema memory {s['schemas']:6d} "
                  f"schemas, {s['memory_objects_mb']:.1f} MB in objects ({s['memory_json_mb']:.2f} MB "
                  f"as JSON); the whole agent {s['agent_objects_mb']:.1f} MB", flush=True)

    _train(cfg, sample_memory)
    print(f"(training alone: {wall:.1f} s)")
    after = [s for s in samples if s["step"] >= 1000]
    if len(after) >= 2:
        first, last = after[0], after[-1]
        grew = last["rss_mb"] - first["rss_mb"]
        mem = last["memory_objects_mb"] - first["memory_objects_mb"]
        agent = last["agent_objects_mb"] - first["agent_objects_mb"]
        alone = [memory_alone_mb(f"{args.scratch}/memory-{s['step']}.json") for s in (first, last)]
        print(f"from step {first['step']} to {last['step']}: RSS +{grew:.1f} MB; the schema "
              f"memory's objects +{mem:.1f} MB, the whole agent's +{agent:.1f} MB")
        print(f"the schema memory alone (loaded in a fresh process): {alone[0]:.1f} MB at step "
              f"{first['step']}, {alone[1]:.1f} MB at step {last['step']} "
              f"(+{alone[1] - alone[0]:.1f} MB, against RSS +{grew:.1f} MB: "
              f"{'within' if grew <= alone[1] - alone[0] else 'OVER'} the target)")
        for s, a in zip((first, last), alone, strict=True):
            s["memory_alone_mb"] = a
    if args.json:
        tmp = f"{args.json}.tmp"
        with open(tmp, "w") as fh:
            json.dump(samples, fh, indent=2)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
