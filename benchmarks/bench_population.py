"""Population benchmark: wall time of the default experiment, and the speed-up of the process
and Ray backends over serial on 8 independent seeds and on 4 independent lineages of 3
generations.

    python benchmarks/bench_population.py [--workers 2] [--steps 2000] [--json FILE] [--skip-default]
        [--skip-eight] [--skip-lineages] [--lineage-steps 1500]

Targets: ``populations/default.toml`` <= 5 minutes on 2 cores (with ``--backend process``,
as the README runs it); process and Ray with 2 workers >= 1.7x over serial on 8 seeds (issue
5) and on 4 lineages x 3 generations (issue 11: a generation's job waits for its teacher's,
so the backends run the teaching graph). Figures, not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from socialpoint.io import write_json_atomic
from socialpoint.population import load_experiment, loads_experiment, run_experiment
from socialpoint.population.store import FILENAME, RESULT_TABLES, Store

ROOT = Path(__file__).resolve().parents[1]

EIGHT = """
name = "eight-seeds"
seeds = 8
steps = {steps}
eval_trials = 10
[teachers.helpful]
p_help = 1.0
[[conditions]]
name = "helpful"
teacher = "helpful"
"""


LINEAGES = """
name = "four-lineages"
seeds = 4
steps = {steps}
eval_trials = 10
[teachers.helpful]
p_help = 1.0
[[conditions]]
name = "gen-0"
teacher = "helpful"
[[conditions]]
name = "gen-1"
taught_by = "gen-0"
[[conditions]]
name = "gen-2"
taught_by = "gen-1"
"""


def _speedups(figures: dict, key: str, label: str, exp, workers: int) -> None:
    """Serial, process and Ray wall times of ``exp``, each backend's speed-up over serial and
    whether its result tables are the serial run's."""
    ref = None
    for backend in ("serial", "process", "ray"):
        wall, tables = _timed(exp, backend, workers)
        figures[f"{key}_{backend}_seconds"] = round(wall, 1)
        if ref is None:
            ref = tables
        figures[f"{key}_{backend}_identical_to_serial"] = tables == ref
        speed = figures[f"{key}_serial_seconds"] / wall
        figures[f"{key}_{backend}_speedup"] = round(speed, 2)
        print(f"{label}, {backend} ({workers} workers): {wall:.1f} s, {speed:.2f}x serial, "
              f"identical: {tables == ref}", flush=True)


def _timed(exp, backend: str, workers: int) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_experiment(exp, tmp, backend=backend, workers=workers, progress=False)
        wall = time.perf_counter() - t0
        with Store(Path(tmp) / FILENAME) as store:
            tables = {t: store.dump(t) for t in RESULT_TABLES}
    return wall, tables


def main() -> None:
    ap = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--steps", type=int, default=2000, help="steps per job of the 8-seed run")
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--skip-default", action="store_true")
    ap.add_argument("--skip-eight", action="store_true")
    ap.add_argument("--skip-lineages", action="store_true")
    ap.add_argument("--lineage-steps", type=int, default=1500,
                    help="steps per job of the 4-lineage run")
    args = ap.parse_args()
    figures: dict = {"cpus": len(os.sched_getaffinity(0)), "workers": args.workers}
    if not args.skip_default:
        exp = load_experiment(ROOT / "populations" / "default.toml")
        for backend in ("process", "serial"):
            wall, _ = _timed(exp, backend, args.workers)
            figures[f"default_{backend}_seconds"] = round(wall, 1)
            print(f"default.toml ({len(exp.conditions) * len(exp.seeds)} jobs x {exp.steps} steps), "
                  f"{backend}: {wall:.1f} s", flush=True)
    if not args.skip_eight:
        _speedups(figures, "eight", f"8 seeds x {args.steps} steps",
                  loads_experiment(EIGHT.replace("{steps}", str(args.steps))), args.workers)
    if not args.skip_lineages:
        _speedups(figures, "lineages", f"4 lineages x 3 generations x {args.lineage_steps} steps",
                  loads_experiment(LINEAGES.replace("{steps}", str(args.lineage_steps))),
                  args.workers)
    print(json.dumps(figures, indent=2))
    if args.json:
        write_json_atomic(args.json, figures)


if __name__ == "__main__":
    main()
