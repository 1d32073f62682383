"""A small progress bar on stderr (a live bar on a terminal, sparse lines otherwise)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Progress over ``total`` units of work.

    Args:
        total: Units of work expected.
        label: Shown before the bar.
        stream: Where to write (stderr by default).
        enabled: False silences it (e.g. in worker processes).
    """

    def __init__(self, *, total: int, label: str, stream: TextIO | None = None,
                 enabled: bool = True) -> None:
        self.total = max(1, int(total))
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.done = 0
        self._t0 = time.perf_counter()
        self._last_draw = 0.0
        self._last_decile = -1
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, n: int = 1, note: str = "") -> None:
        """Record ``n`` more units done."""
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._tty:
            if now - self._last_draw > 0.1 or self.done >= self.total:
                self._last_draw = now
                self._draw(now, note, end="\r")
        else:
            decile = min(10, self.done * 10 // self.total)
            if decile > self._last_decile:
                self._last_decile = decile
                self._draw(now, note, end="\n")

    def _draw(self, now: float, note: str, end: str) -> None:
        frac = min(1.0, self.done / self.total)
        width = 28
        filled = int(frac * width)
        elapsed = now - self._t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else 0.0
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"{self.label} [{bar}] {self.done}/{self.total} "
                          f"{elapsed:5.1f}s eta {eta:5.1f}s {note}{end}")
        self.stream.flush()

    def close(self) -> None:
        """Finish the line."""
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()
