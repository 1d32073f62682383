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
    """Whether SIGINT was ignored from the worker's start, and what one sent to the worker
    itself (a Ctrl-C reaches the whole process group) then did."""
    import os
    import signal
    import time

    ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.3)
    except KeyboardInterrupt:
        return ignored, "interrupted"
    return ignored, "slept"
