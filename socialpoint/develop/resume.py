"""Resuming ``socialpoint develop``: each development of a run (the run itself, each
control, the caregiver always there) is kept in ``DIR/.develop/`` as soon as it has been
trained and evaluated, and ``socialpoint develop ... --resume`` takes the kept ones
instead of running them again. A run killed half-way thus loses at most the development
it was in, and finishes with the same files as a run never interrupted (its wall times
aside): a kept development is the robot as it was after its evaluation (its generator
included), its evaluation's figures, its training record and its stage checkpoints.

The kept files are written atomically and removed once the run's own files are written;
a directory holding some is an unfinished run, which ``develop`` without ``--resume``
refuses to write over. Each holds the SHA-256 of its contents: a kept file changed since
it was written (an edit, a damaged disk) is refused, naming it, instead of being taken.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from socialpoint.agents.agent_file import AgentFileError, restore_agent
from socialpoint.develop.timeline import Timeline
from socialpoint.develop.training import Checkpoint, DevelopConfig, TrainingResult
from socialpoint.io import json_default, jsonable, write_json_atomic

#: The directory (in the output directory) that keeps the finished developments.
PARTIAL_DIR = ".develop"
_KIND = "socialpoint.develop_partial"
#: 2 added ``digest`` (a kept file of format 1 is taken unchecked).
_FORMAT = 2


class ResumeError(ValueError):
    """An output directory that cannot be resumed, or must not be written over (one line
    naming the directory and why)."""


def kept_labels(out: Path) -> list[str]:
    """The developments kept in ``out`` by an unfinished run (sorted)."""
    d = out / PARTIAL_DIR
    return sorted(p.stem for p in d.glob("*.json")) if d.is_dir() else []


def check_fresh(out: Path) -> None:
    """Refuse to start a run over an unfinished one.

    Raises:
        ResumeError: ``out`` keeps developments of an unfinished run.
    """
    kept = kept_labels(out)
    if kept:
        raise ResumeError(f"{out} holds an unfinished develop run ({len(kept)} development(s) "
                          f"kept: {', '.join(kept)}): pass --resume to finish it, or choose "
                          "another --out")


def keep(out: Path, label: str, outcome: Any) -> bool:
    """Keep a finished development (a :class:`~socialpoint.develop.run.DevelopmentOutcome`)
    under ``label``; False (nothing kept: a resumed run runs it again) if its robot cannot
    be saved."""
    training = outcome.training
    now = training.agent_document()
    if now is None:
        return False
    doc = {
        "kind": _KIND, "format": _FORMAT, "label": label,
        "config": outcome.config.to_dict(),
        "agent_document": outcome.agent_document,
        # the robot as it is now, if its evaluation moved it on (its generator): else null
        "agent_after_evaluation": None if _same_robot(now, outcome.agent_document) else now,
        "metrics": jsonable(outcome.metrics),
        "timeline": [jsonable(r) for r in training.timeline],
        "lifts": [[name, int(step)] for name, step in training.lifts],
        "wall_seconds": training.wall_seconds,
        "timing": jsonable(training.timing),
        "student": training.student,
        "checkpoints": {str(s): {"memory": ck.memory, "agent": ck.agent}
                        for s, ck in sorted(training.snapshots.items())},
    }
    doc = json.loads(json.dumps(doc, default=json_default))   # as it will read back
    doc["digest"] = _digest(doc)
    (out / PARTIAL_DIR).mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / PARTIAL_DIR / f"{label}.json", doc)
    return True


def _digest(doc: Mapping[str, Any]) -> str:
    """SHA-256 of a kept document's contents (its ``digest`` aside), in canonical JSON."""
    body = {k: v for k, v in doc.items() if k != "digest"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _same_robot(a: Mapping[str, Any], b: Mapping[str, Any] | None) -> bool:
    """Whether two agent documents hold the same robot (what they say of its run aside)."""
    return b is not None and {k: v for k, v in a.items() if k != "meta"} == {
        k: v for k, v in b.items() if k != "meta"}


def kept(out: Path, label: str, cfg: DevelopConfig) -> Any | None:
    """The development kept under ``label`` as a
    :class:`~socialpoint.develop.run.DevelopmentOutcome`, or None if none is kept.

    Raises:
        ResumeError: It was made by another run than ``cfg`` (naming the first setting
            that differs), or its file is damaged.
    """
    from socialpoint.develop.run import DevelopmentOutcome

    path = out / PARTIAL_DIR / f"{label}.json"
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ResumeError(f"{path}: damaged ({exc}); remove it to run that development again") from None
    if not isinstance(doc, Mapping) or doc.get("kind") != _KIND or doc.get("format") not in (
            1, _FORMAT):
        raise ResumeError(f"{path}: not a kept development of this version")
    if doc.get("format") == _FORMAT and doc.get("digest") != _digest(doc):
        raise ResumeError(f"{path}: damaged (its contents have changed since it was written); "
                          "remove it to run that development again")
    want = cfg.to_dict()
    if doc.get("config") != want:
        got = doc.get("config") if isinstance(doc.get("config"), Mapping) else {}
        key = next((k for k in sorted(set(want) | set(got)) if got.get(k) != want.get(k)), "?")
        raise ResumeError(f"{out}: the unfinished run was made with {key} = {got.get(key)!r}, "
                          f"this command has {want.get(key)!r}; run it as it was, or choose "
                          "another --out")
    try:
        saved = restore_agent(doc["agent_after_evaluation"] or doc["agent_document"],
                              where=str(path))
        student = str(doc["student"])
        timeline = Timeline(doc["timeline"])
        training = TrainingResult(
            agent=saved.policy, timeline=timeline,
            lifts=[(str(n), int(s)) for n, s in doc["lifts"]],
            wall_seconds=float(doc["wall_seconds"]),
            policies={student: saved.policy}, timelines={student: timeline},
            checkpoints={student: {int(s): Checkpoint(memory=ck["memory"], agent=ck["agent"])
                                   for s, ck in doc["checkpoints"].items()}},
            seats={student: (saved.name, saved.params)},
            contexts={student: saved.context}, student=student,
            timing=dict(doc["timing"]))
        return DevelopmentOutcome(cfg, training, dict(doc["metrics"]), doc["agent_document"])
    except AgentFileError as exc:
        raise ResumeError(f"{exc}; remove it to run that development again") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ResumeError(f"{path}: damaged ({exc!r}); remove it to run that development "
                          "again") from None


def finish(out: Path) -> None:
    """The run's files are written: forget the kept developments."""
    shutil.rmtree(out / PARTIAL_DIR, ignore_errors=True)
