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
        self._closed = False
        self._width = 0                         # of the line drawn last (a live bar: over it)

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
        line = f"{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s eta {eta:5.1f}s {note}"
        if end == "\r":                         # the rest of a longer line drawn before, blanked
            line, self._width = line.ljust(self._width), len(line)
        self.stream.write(line + end)
        self.stream.flush()

    def close(self) -> None:
        """Finish the line (once: closing it again does nothing)."""
        if self.enabled and self._tty and not self._closed:
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True


class Phases:
    """Progress over a list of phases of work, each named as it starts: a callable
    ``(name, done, total)`` (as :func:`socialpoint.develop.evaluation.evaluate`'s
    ``on_measure`` calls it) drawing a :class:`Progress` bar, opened at the first call.

    Args:
        label: Shown before the bar.
        stream: Where to write (stderr by default).
        enabled: False silences it.
        after: The bar of the work before these phases, closed as the first starts.
    """

    def __init__(self, *, label: str, stream: TextIO | None = None, enabled: bool = True,
                 after: Progress | None = None) -> None:
        self.label = label
        self.stream = stream
        self.enabled = enabled
        self.after = after
        self._bar: Progress | None = None

    def __call__(self, name: str, done: int, total: int) -> None:
        if self._bar is None:
            if self.after is not None:          # the bar of the work before: its line ends
                self.after.close()
            self._bar = Progress(total=total, label=self.label, stream=self.stream,
                                 enabled=self.enabled)
        self._bar.update(done - self._bar.done, note=name)

    def __enter__(self) -> Phases:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Finish the bar's line (if it was drawn)."""
        if self._bar is not None:
            self._bar.close()
