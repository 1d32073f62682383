"""Jobs for the backend tests, importable by a spawned worker (a spec is a string here)."""

from __future__ import annotations

import time
from pathlib import Path

from socialpoint.population.jobs import JobError


def sleep_or_fail(spec: str) -> str:
    """``"fails DIR"``: a job that cannot run (it leaves ``DIR/failed`` first); ``"waits
    DIR"``: a job still running when that happens — it ends 1.5 s after ``DIR/failed``
    appears (time for the failure to reach the runner), ``"waits"``, or after 60 s without
    it, ``"waited alone"``; otherwise sleep ``float(spec)`` s."""
    what, _, where = spec.partition(" ")
    if what == "fails":
        time.sleep(0.2)
        (Path(where) / "failed").touch()
        raise JobError("job fails: it cannot take its seat")
    if what == "waits":
        deadline = time.monotonic() + 60.0
        while not (Path(where) / "failed").exists():
            if time.monotonic() > deadline:
                return "waited alone"
            time.sleep(0.02)
        time.sleep(1.5)
        return what
    time.sleep(float(spec))
    return spec


def interrupt_self(spec: str) -> tuple[bool, str]:
    """Whether SIGINT was ignored from the worker's start, and what one sent to the worker
    itself (a Ctrl-C reaches the whole process group) then did: ``"slept"`` through it or
    ``"interrupted"``."""
    import os
    import signal

    ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.3)
    except KeyboardInterrupt:
        return ignored, "interrupted"
    return ignored, "slept"
