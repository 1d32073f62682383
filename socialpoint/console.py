"""The ``socialpoint`` console script: the command line (:func:`socialpoint.cli.main`),
with a Ctrl-C that comes while the command line is still being imported (its first few
tenths of a second: numpy, OpenCV, the package) told as one line, exit 130, like any other
interrupt — not a traceback from inside an import."""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> int:
    """Import and run the command line; returns the exit code."""
    try:
        from socialpoint.cli import main as run
    except KeyboardInterrupt:
        print("socialpoint: interrupted", file=sys.stderr)
        return 130
    return run()
