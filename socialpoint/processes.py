"""Worker processes that do not outlive the run that started them.

A run killed with SIGKILL cannot stop its pool's workers: they would go on developing and
writing into its directory, beside a ``--resume`` of it. Each worker (and a manager's
server) is started with :func:`exit_with_parent` as its initializer and exits as soon as
its parent is gone. Workers leave interrupts to the run (:func:`start_worker`): a Ctrl-C
at the terminal reaches every process of its group, and the run, not each worker, decides
what it stops (:func:`stop_workers`); processes are started inside :func:`spawning`, so
that they ignore it from their first instruction, before the initializer runs.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

__all__ = ["PARENT_CHECK_S", "exit_with_parent", "spawning", "start_worker", "stop_workers"]

#: Seconds between a worker's looks at whether its parent is still there.
PARENT_CHECK_S = 0.5


def exit_with_parent(parent: int) -> None:
    """In a worker process (a pool's initializer): exit at once when process ``parent``,
    the run that started it, is gone (a watching daemon thread; nothing else changes)."""

    def watch() -> None:
        while True:
            time.sleep(PARENT_CHECK_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="exit-with-the-run", daemon=True).start()


def start_worker(parent: int) -> None:
    """A worker's (or a manager server's) initializer: it ignores SIGINT — a Ctrl-C reaches
    the whole process group, and a worker interrupted while it imports or waits printed a
    traceback of its own beside the run's one line — and exits when process ``parent`` is
    gone (:func:`exit_with_parent`). The run stops it (:func:`stop_workers`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent)


def stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes now (an interrupted run; their jobs are lost)."""
    stop = getattr(pool, "terminate_workers", None)     # (Python 3.14's own)
    if stop is not None:
        stop()
        return
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()


@contextmanager
def spawning() -> Iterator[None]:
    """Start processes inside (a manager's ``start``, a pool's ``submit``): SIGINT is ignored
    meanwhile, so a spawned process ignores it from its start (an ignored signal stays
    ignored across ``exec``, and Python then installs no KeyboardInterrupt) — a Ctrl-C while
    it unpickles its first job or imports the package printed a traceback of its own. A
    Ctrl-C in the few milliseconds of a spawn is lost. Outside the main thread (where signal
    handlers cannot be changed) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
