"""Agent files: a whole trained robot, saved and brought back (JSON, versioned, atomic).

An agent file holds everything a policy is — for the developmental robot its schema
memory, motor-vision map, target fields, LCAS staging, excitation level and the state
of its random generator — plus what is needed to make it again (the registered policy
name, its parameters and the seat's sizes) and free-form metadata from whoever saved it
(e.g. the development run that trained it)::

    {
      "format_version": 6,
      "kind": "socialpoint.agent",
      "policy": "developmental",
      "params": {...},                       # the factory's params
      "context": {"n_motor_fields": 342, "image_width": 780, "image_height": 580,
                  "utterance_slots": 2, "agent_id": "arm_0"},
      "state": {...},                        # policy.state_dict()
      "meta": {...}
    }

:func:`load_agent` makes the policy through the registry and hands it the saved state:
the restored policy acts bit for bit as the saved one did (same observations, same
actions, learning included). Any policy can be saved if it implements
``state_dict() -> dict`` and ``load_state_dict(dict)``.

A damaged, truncated or wrong-version file raises :class:`AgentFileError` naming the
file and the problem.

Version history: 2 added the developmental robot's ``plane_weight``,
``neighbour_evidence``, ``kind_weight`` and ``landing_surprise`` (with
``landing_resolution_deg``, which acts only through it, and its state's ``landings``); 3
its ``approach_anywhere`` (on by default since); 4 its ``sweep_radius`` (25 px by default since); 5 its
``approach_task_prior`` (``"per_object"`` by default since); 6 its ``word_goal_discounted``
(off by default since: a heard word counts the same for every way of acting on the kind it
names). An older file
still loads: a developmental parameter it does not name, among those added since its
version, takes the value that switches its feature off (:data:`ADDED_SINCE`), so the robot
acts as it did when it was saved.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from socialpoint.agents.policy import PolicyContext, get_policy, make_policy
from socialpoint.io import json_default, jsonable, write_text_atomic
from socialpoint.validation import parts_problem

__all__ = ["AGENT_FORMAT_VERSION", "AgentFileError", "SavedAgent", "agent_document", "load_agent",
           "restore_agent", "save_agent"]

#: Version of the agent-file format written by :func:`save_agent`.
AGENT_FORMAT_VERSION = 6
#: Developmental parameters added since format version 1, each with the value that switches
#: its feature off (what a robot saved without it did).
ADDED_SINCE_VERSION_1: dict[str, Any] = {"plane_weight": 0.0, "neighbour_evidence": 0.0,
                                         "kind_weight": 0.0, "landing_surprise": 0.0}
#: Developmental parameters added since format version 2, likewise.
ADDED_SINCE_VERSION_2: dict[str, Any] = {"approach_anywhere": False}
#: Developmental parameters added since format version 3, likewise.
ADDED_SINCE_VERSION_3: dict[str, Any] = {"sweep_radius": 0.0}
#: Developmental parameters added since format version 4, likewise.
ADDED_SINCE_VERSION_4: dict[str, Any] = {"approach_task_prior": "pooled"}
#: Developmental parameters added since format version 5, likewise (what a robot saved
#: before did: a heard word discounted on a move beside).
ADDED_SINCE_VERSION_5: dict[str, Any] = {"word_goal_discounted": True}
#: Format version -> the developmental parameters a file of it may lack, with their "off".
ADDED_SINCE: dict[int, dict[str, Any]] = {
    1: {**ADDED_SINCE_VERSION_1, **ADDED_SINCE_VERSION_2, **ADDED_SINCE_VERSION_3,
        **ADDED_SINCE_VERSION_4, **ADDED_SINCE_VERSION_5},
    2: {**ADDED_SINCE_VERSION_2, **ADDED_SINCE_VERSION_3, **ADDED_SINCE_VERSION_4,
        **ADDED_SINCE_VERSION_5},
    3: {**ADDED_SINCE_VERSION_3, **ADDED_SINCE_VERSION_4, **ADDED_SINCE_VERSION_5},
    4: {**ADDED_SINCE_VERSION_4, **ADDED_SINCE_VERSION_5},
    5: ADDED_SINCE_VERSION_5}
_KIND = "socialpoint.agent"
_KEYS = ("format_version", "kind", "policy", "params", "context", "state", "meta")


class AgentFileError(ValueError):
    """An agent file (or document) that cannot be loaded; the message names the problem."""


@dataclass
class SavedAgent:
    """A policy brought back from an agent file.

    Attributes:
        policy: The restored policy.
        name: Its registered policy name.
        params: Its factory parameters.
        context: The seat it was made for.
        meta: The metadata saved with it.
    """

    policy: Any
    name: str
    params: dict[str, Any]
    context: PolicyContext
    meta: dict[str, Any] = field(default_factory=dict)


def agent_document(policy: Any, *, name: str, params: Mapping[str, Any], context: PolicyContext,
                   meta: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON-ready agent document of ``policy``.

    Args:
        policy: A policy with ``state_dict()``.
        name: The registered name that makes it (``socialpoint.policies``).
        params: The parameters its factory was given.
        context: The seat it was made for.
        meta: Anything JSON-ready to keep with it.

    A saved robot in a seat (:class:`~socialpoint.agents.saved.SavedRobot`) is saved as the
    robot itself — its own policy name and params, not the seat's — so that the document
    needs no other file to come back.

    Raises:
        TypeError: The policy cannot be saved (no ``state_dict``).
    """
    from socialpoint.agents.saved import SavedRobot

    if isinstance(policy, SavedRobot):
        return agent_document(policy.policy, name=policy.name, params=policy.params,
                              context=context, meta=meta)
    if not callable(getattr(policy, "state_dict", None)) or not callable(
            getattr(policy, "load_state_dict", None)):
        raise TypeError(f"policy {name!r} ({type(policy).__name__}) cannot be saved: it has no "
                        "state_dict() / load_state_dict()")
    return {
        "format_version": AGENT_FORMAT_VERSION,
        "kind": _KIND,
        "policy": name,
        "params": jsonable(dict(params)),
        "context": {k: (list(v) if isinstance(v, tuple) else v)
                    for k, v in asdict(context).items() if v is not None or k != "words"},
        "state": policy.state_dict(),
        "meta": jsonable(dict(meta or {})),
    }


def save_agent(policy: Any, path: str | os.PathLike[str], *, name: str, params: Mapping[str, Any],
               context: PolicyContext, meta: Mapping[str, Any] | None = None) -> Path:
    """Write ``policy``'s agent file at ``path`` atomically (temporary file, then rename).

    Returns:
        The path written.
    """
    doc = agent_document(policy, name=name, params=params, context=context, meta=meta)
    return write_text_atomic(path, json.dumps(doc, allow_nan=False, separators=(",", ":"),
                                              default=json_default))


def restore_agent(doc: Any, *, where: str = "<agent>") -> SavedAgent:
    """Make the policy of an agent document and restore its state.

    Raises:
        AgentFileError: Naming ``where`` and what is wrong.
    """
    def fail(problem: str) -> AgentFileError:
        return AgentFileError(f"{where}: {problem}")

    if not isinstance(doc, dict):
        raise fail(f"not an agent file (expected a JSON object, got {type(doc).__name__})")
    if doc.get("kind") != _KIND:
        raise fail(f"not an agent file ('kind' is {doc.get('kind')!r}, expected {_KIND!r})")
    version = doc.get("format_version")
    if type(version) is not int or version not in range(1, AGENT_FORMAT_VERSION + 1):
        raise fail(f"unsupported agent format_version {version!r} (this version reads 1 to "
                   f"{AGENT_FORMAT_VERSION})")
    missing = [k for k in _KEYS if k not in doc]
    if missing:
        raise fail(f"missing {missing[0]!r}")
    problem = parts_problem(doc, _KEYS, "an agent file")
    if problem:
        raise fail(problem)
    name, params, ctx, meta = doc["policy"], doc["params"], doc["context"], doc["meta"]
    if not isinstance(name, str) or not isinstance(params, dict) or not isinstance(meta, dict):
        raise fail("'policy' must be a string, 'params' and 'meta' objects")
    try:
        bad = _not_finite(meta, "meta")
    except RecursionError:
        raise fail("'meta' is nested too deeply") from None
    if bad is not None:          # (Python's json reads NaN and Infinity; no strict reader does)
        raise fail(f"{bad[0]} must be a finite number (strict JSON has no {bad[1]!r})")
    if name == "developmental" and version in ADDED_SINCE:
        params = {**ADDED_SINCE[version], **params}
    try:
        context = PolicyContext(**ctx)
    except (TypeError, ValueError) as exc:
        raise fail(f"bad 'context': {exc}") from None
    try:
        get_policy(name)
    except KeyError as exc:
        raise fail(str(exc.args[0]) if exc.args else "unknown policy") from None
    except (TypeError, ValueError) as exc:         # a plug-in that cannot be loaded
        raise fail(str(exc)) from None
    try:
        policy = make_policy(name, context=context, rng=np.random.Generator(np.random.PCG64(0)),
                             params=params)
    except (KeyError, TypeError, ValueError) as exc:   # (a factory's own KeyError too)
        raise fail(f"policy {name!r}: {exc}") from None
    if not callable(getattr(policy, "load_state_dict", None)):
        raise fail(f"policy {name!r} cannot be restored (no load_state_dict)")
    try:
        policy.load_state_dict(doc["state"])
    except (KeyError, IndexError) as exc:
        raise fail(f"damaged state: missing {exc}") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise fail(f"damaged state: {exc}") from None
    return SavedAgent(policy=policy, name=name, params=dict(params), context=context, meta=dict(meta))


def _not_finite(x: Any, where: str) -> tuple[str, float] | None:
    """(where, value) of the first number in ``x`` that is not finite, or None."""
    if isinstance(x, float):
        return None if math.isfinite(x) else (where, x)
    if isinstance(x, dict):
        items = ((f"{where}.{k}", v) for k, v in x.items())
    elif isinstance(x, list):
        items = ((f"{where}[{i}]", v) for i, v in enumerate(x))
    else:
        return None
    for at, v in items:
        got = _not_finite(v, at)
        if got is not None:
            return got
    return None


def load_agent(path: str | os.PathLike[str]) -> SavedAgent:
    """Load an agent file written by :func:`save_agent`.

    Raises:
        AgentFileError: No such file, not readable, truncated or damaged JSON, wrong
            version or damaged content (one line naming the file and the problem).
    """
    return restore_agent(read_agent_document(path), where=str(Path(path)))


def read_agent_document(path: str | os.PathLike[str]) -> Any:
    """The JSON document of an agent file, read but not yet checked (:func:`restore_agent`
    checks it).

    Raises:
        AgentFileError: No such file, not readable, empty, not text, truncated or damaged
            JSON (one line naming the file and the problem).
    """
    if not os.fspath(path).strip():
        raise AgentFileError(f"{os.fspath(path)!r} names no agent file")
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise AgentFileError(f"{p}: no such agent file") from None
    except OSError as exc:
        raise AgentFileError(f"{p}: cannot read it: {exc.strerror or exc}") from None
    if not raw:
        raise AgentFileError(f"{p}: empty file (not an agent file)")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise AgentFileError(f"{p}: not text (not an agent file)") from None
    except json.JSONDecodeError as exc:
        raise AgentFileError(f"{p}: truncated or damaged JSON ({exc.msg}: line {exc.lineno} "
                             f"column {exc.colno})") from None
    except RecursionError:
        raise AgentFileError(f"{p}: damaged JSON (nested too deeply)") from None
    return doc

