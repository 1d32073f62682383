"""Worker processes that do not outlive the run that started them.

A run killed with SIGKILL cannot stop its pool's workers: they would go on developing and
writing into its directory, beside a ``--resume`` of it. Each worker (and a manager's
server) is started with :func:`exit_with_parent` as its initializer and exits as soon as
its parent is gone.
"""

from __future__ import annotations

import os
import threading
import time

__all__ = ["PARENT_CHECK_S", "exit_with_parent"]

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
