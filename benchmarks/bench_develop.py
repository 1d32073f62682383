"""Benchmark: one robot through stages 1-3 (``project`` vision, one process, one core).

Target (issue: development stages 1-3): <= 60 s wall for the 2500-step run.
Prints the wall time of training, of the frozen evaluation, and where the time goes
(physics vs the rest), for a few seeds.

    python benchmarks/bench_develop.py [--seeds 0 1 2] [--steps 2500]
"""

from __future__ import annotations

import argparse
import time

from socialpoint.develop import DevelopConfig, evaluate, train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=2500)
    args = parser.parse_args()
    print(f"{'seed':>4} | {'train s':>8} | {'steps/s':>8} | {'eval s':>7} | stage 3 at")
    for seed in args.seeds:
        cfg = DevelopConfig(seed=seed, steps=args.steps)
        t0 = time.perf_counter()
        result = train(cfg)
        t_train = time.perf_counter() - t0
        t0 = time.perf_counter()
        evaluate(result.agent, cfg)
        t_eval = time.perf_counter() - t0
        lift = dict(result.lifts).get("objects")
        print(f"{seed:>4} | {t_train:8.1f} | {args.steps / t_train:8.1f} | {t_eval:7.1f} | {lift}")


if __name__ == "__main__":
    main()
