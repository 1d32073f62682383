"""Jobs for the backend tests, importable by a spawned worker (a spec is a string here)."""

from __future__ import annotations

import time

from socialpoint.population.jobs import JobError


def sleep_or_fail(spec: str) -> str:
    """``"fails"``: a job that cannot run (after 0.2 s); otherwise sleep ``float(spec)`` s."""
    if spec == "fails":
        time.sleep(0.2)
        raise JobError("job fails: it cannot take its seat")
    time.sleep(float(spec))
    return spec
