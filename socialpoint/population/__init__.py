"""Population experiments: experiment files, jobs, backends, the results store, analysis.

::

    from socialpoint.population import load_experiment, run_experiment, load_run

    exp = load_experiment("populations/default.toml")
    run_experiment(exp, "runs/default", backend="process", workers=2)
    run = load_run("runs/default")
    run.final()

Nothing here imports pybullet or the world: jobs run through :mod:`socialpoint.develop`.
See ``docs/populations.md``.
"""

from socialpoint.population.api import Run, RunError, load_run
from socialpoint.population.backends import BACKENDS, BackendError, execute
from socialpoint.population.experiment import (
    Condition,
    Experiment,
    ExperimentError,
    RobotSeat,
    Table,
    Teacher,
    load_experiment,
    loads_experiment,
)
from socialpoint.population.jobs import JobError, JobResult, JobSpec, job_specs, run_job
from socialpoint.population.runner import RunSummary, run_experiment, write_outputs
from socialpoint.population.store import Store, StoreError

__all__ = [
    "BACKENDS", "BackendError", "Condition", "Experiment", "ExperimentError", "JobError",
    "JobResult", "JobSpec",
    "RobotSeat", "Run", "RunError", "RunSummary", "Store", "StoreError", "Table", "Teacher", "execute",
    "job_specs", "load_experiment", "load_run", "loads_experiment", "run_experiment", "run_job",
    "write_outputs",
]
