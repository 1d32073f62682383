"""Small experiments and a shared small run for the population tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from socialpoint.population import load_run, loads_experiment, run_experiment

#: Reaches stage 3 (objects) near step 765 — the noise-free world and the noise-free
#: controller's single look at each motor field: long enough for every stage's checkpoint,
#: short enough for the default suite.
NOISE_FREE = "{min_motor_samples = 1, max_motor_samples = 1}"
SMALL = """
name = "small"
seeds = [0, 1]
steps = 950
eval_trials = 3
window = 150
world = "ideal"

[[table.robots]]
params = """ + NOISE_FREE + """

[teachers.helpful]
p_help = 1.0
[teachers.never-fetches]
p_help = 0.0

[[conditions]]
name = "helpful"
teacher = "helpful"
[[conditions]]
name = "never-fetches"
teacher = "never-fetches"
"""

#: Seconds per job: for backends and crash tests.
TINY = """
name = "tiny"
seeds = [0, 1, 2]
steps = {steps}
eval_trials = 2
camera = [390, 290]

[teachers.helpful]
p_help = 1.0
[teachers.never]
p_help = 0.0

[[conditions]]
name = "helpful"
teacher = "helpful"
[[conditions]]
name = "never"
teacher = "never"
"""


def tiny(steps: int = 100) -> str:
    """The tiny experiment's text."""
    return TINY.replace("{steps}", str(steps))


@pytest.fixture(scope="session")
def small_run(tmp_path_factory) -> Path:
    """A serial run of the small experiment (shared by the store, API and notebook tests)."""
    out = tmp_path_factory.mktemp("small_run")
    run_experiment(loads_experiment(SMALL, where="small.toml"), out, progress=False)
    return out


@pytest.fixture(scope="session")
def small(small_run):
    """The small run, loaded."""
    return load_run(small_run)


#: A small lineage with a noisy branch (for the lineage notebook): a few hundred steps, so
#: its robots barely act, but every table and figure of a lineage run is there.
SMALL_LINEAGE = """
name = "small-lineage"
seeds = [0, 1]
steps = 200
eval_trials = 3
world = "ideal"

[teachers.helpful]
p_help = 1.0
[teachers.noisy]
kind = "robot"
answer_p = 0.5

[[conditions]]
name = "gen-0"
teacher = "helpful"
[[conditions]]
name = "clean-1"
taught_by = "gen-0"
[[conditions]]
name = "noisy-1"
taught_by = "gen-0"
teacher = "noisy"
[[conditions]]
name = "noisy-2"
taught_by = "noisy-1"
teacher = "noisy"
"""


@pytest.fixture(scope="session")
def small_lineage_run(tmp_path_factory) -> Path:
    """A serial run of the small lineage."""
    out = tmp_path_factory.mktemp("small_lineage_run")
    run_experiment(loads_experiment(SMALL_LINEAGE, where="small-lineage.toml"), out, progress=False)
    return out
