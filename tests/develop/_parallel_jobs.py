"""Jobs for ``develop_parallel``'s tests, importable by a spawned worker."""

from __future__ import annotations

from socialpoint.develop.run import _develop_job


def main_fails(label, cfg, stages, out, shared, ready, ticks):
    """The run itself cannot be developed; its controls are as ever (they wait for it)."""
    if label == "main":
        raise RuntimeError("the main development breaks")
    return _develop_job(label, cfg, stages, out, shared, ready, ticks)


def control_fails(label, cfg, stages, out, shared, ready, ticks):
    """A control cannot be developed; the run itself is as ever."""
    if label != "main":
        raise RuntimeError("the control breaks")
    return _develop_job(label, cfg, stages, out, shared, ready, ticks)


def interrupt_self(label, cfg, stages, out, shared, ready, ticks):
    """The population backends' :func:`interrupt_self` in a development's worker: whether
    SIGINT was ignored from the worker's start, and what one sent to the worker itself did."""
    from population._backend_jobs import interrupt_self as once

    return once(label)
