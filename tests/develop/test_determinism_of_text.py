"""Text written from sets of conditions is the same in every process, whatever its string
hashing (``PYTHONHASHSEED``): what schemas.txt prints of a state was the set's first element,
which differed between a population run's workers once presence conditions joined a context."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = """
from socialpoint.agents.conditions import attending, obj, present
from socialpoint.develop.report import state_text
print(state_text(frozenset({obj("block", 330), present(), attending()})))
"""


def test_a_state_prints_alike_under_every_hash_seed():
    outs = set()
    for seed in ("0", "1", "2", "3"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        outs.add(subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                                text=True, check=True).stdout)
    assert len(outs) == 1
    (text,) = outs
    assert text.startswith("{") and "block" in text and "present" in text.lower()
    # the check can fail: a set's own order does differ between these hash seeds
    raw = set()
    for seed in ("0", "1", "2", "3"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        raw.add(subprocess.run([sys.executable, "-c", SCRIPT.replace(
            "print(state_text(", "print(next(iter(").replace("})))", "}))))")], env=env,
            capture_output=True, text=True, check=True).stdout)
    assert len(raw) > 1
