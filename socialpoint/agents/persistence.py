"""Saving and loading schema memories (JSON) and exporting the chaining graph.

The JSON document::

    {
      "format_version": 1,
      "kind": "socialpoint.schema_memory",
      "config": {"min_examples": 3, ...},
      "next_id": 42,
      "visual_fields": {"radius": 10.0, "centres": [[u, v], ...]},
      "schemas": [
        {"id": 0, "pre": [["object", "block", 3]],
         "action": {"motor": 12, "joints": [0.23, 0.43, 0.0]},
         "post": [[["effector", 3], 4, 5]],
         "activations": 5, "total_reward": 0.0, "rewarded": 0,
         "origin": "experience", "counter_example_of": null,
         "failures": 0, "examples": []},
        ...
      ],
      "mirror_links": [[perceptual_id, own_id], ...]
    }

A condition is ``[kind, *args]``; a variable argument is ``{"var": "x"}``. An
action is ``null`` (perceptual), ``{"motor": field, "joints": [...] | null}``
or ``{"target": [condition, ...]}``. Post-conditions are
``[condition, successes, trials]``. Floats round-trip exactly (JSON uses
``repr``).

Saving writes a temporary file in the target directory and then
``os.replace`` s it over the target, so a failed save never leaves a
half-written file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import networkx as nx

from socialpoint.agents.actions import Action, MotorAction, TargetAction
from socialpoint.agents.conditions import Condition, Var, condition_sort_key
from socialpoint.agents.memory import SchemaMemory
from socialpoint.agents.schema import Origin, PostConditionStats, Schema
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.io import atomic_open
from socialpoint.validation import integer_problem, parts_problem

__all__ = [
    "FORMAT_VERSION",
    "SchemaFormatError",
    "export_graphml",
    "load_memory",
    "memory_from_dict",
    "memory_to_dict",
    "save_memory",
]

#: Version of the JSON format written by :func:`save_memory`.
FORMAT_VERSION = 1
_KIND = "socialpoint.schema_memory"


#: The parts of a saved memory besides its format_version and kind.
_MEMORY_KEYS = ("config", "next_id", "visual_fields", "schemas", "mirror_links")


class SchemaFormatError(ValueError):
    """A saved memory is corrupted, of a wrong version or otherwise invalid."""


# --- encoding ----------------------------------------------------------------


def _enc_cond(c: Condition) -> list[Any]:
    return [c.kind, *({"var": a.name} if isinstance(a, Var) else a for a in c.args)]


def _enc_conds(conds: Any) -> list[list[Any]]:
    return [_enc_cond(c) for c in sorted(conds, key=condition_sort_key)]


def _enc_action(a: Action) -> Any:
    if a is None:
        return None
    if isinstance(a, MotorAction):
        return {"motor": a.field, "joints": None if a.joints is None else list(a.joints)}
    return {"target": _enc_conds(a.conditions)}


def _enc_schema(s: Schema) -> dict[str, Any]:
    return {
        "id": s.id,
        "pre": _enc_conds(s.pre),
        "action": _enc_action(s.action),
        "post": [[_enc_cond(p.condition), p.successes, p.trials] for p in s.post],
        "activations": s.activations,
        "total_reward": s.total_reward,
        "rewarded": s.rewarded,
        "origin": s.origin.value,
        "counter_example_of": s.counter_example_of,
        "failures": s.failures,
        "examples": list(s.examples),
    }


def _check_memory(memory: object) -> SchemaMemory:
    if not isinstance(memory, SchemaMemory):
        raise TypeError(f"expected a SchemaMemory, got {memory!r} ({type(memory).__name__})")
    return memory


def memory_to_dict(memory: SchemaMemory) -> dict[str, Any]:
    """The JSON-ready document for ``memory`` (see module docstring).

    Raises:
        TypeError: ``memory`` is not a SchemaMemory.
    """
    _check_memory(memory)
    return {
        "format_version": FORMAT_VERSION,
        "kind": _KIND,
        "config": memory.config(),
        "next_id": memory.next_id,
        "visual_fields": memory.visual_fields.to_dict(),
        "schemas": [_enc_schema(s) for s in memory.schemas()],
        "mirror_links": [list(link) for link in sorted(memory.mirror_links())],
    }


# --- decoding ----------------------------------------------------------------


def _dec_cond(x: Any) -> Condition:
    if not isinstance(x, list) or not x or not isinstance(x[0], str):
        raise SchemaFormatError(f"a condition must be [kind, *args], got {x!r}")
    args = []
    for a in x[1:]:
        if isinstance(a, dict):
            if set(a) != {"var"}:
                raise SchemaFormatError(f"a variable must be {{'var': name}}, got {a!r}")
            args.append(Var(a["var"]))
        else:
            args.append(a)
    return Condition(x[0], tuple(args))


def _dec_conds(x: Any, what: str) -> frozenset[Condition]:
    if not isinstance(x, list):
        raise SchemaFormatError(f"{what} must be a list, got {x!r}")
    return frozenset(_dec_cond(c) for c in x)


def _dec_action(x: Any) -> Action:
    if x is None:
        return None
    if isinstance(x, dict) and set(x) == {"motor", "joints"}:
        joints = x["joints"]
        if joints is not None and not isinstance(joints, list):
            raise SchemaFormatError(f"motor joints must be a list or null, got {joints!r}")
        return MotorAction(x["motor"], joints=None if joints is None else tuple(joints))
    if isinstance(x, dict) and set(x) == {"target"}:
        return TargetAction(_dec_conds(x["target"], "target action"))
    raise SchemaFormatError(f"unknown action encoding {x!r}")


_SCHEMA_KEYS = {
    "id",
    "pre",
    "action",
    "post",
    "activations",
    "total_reward",
    "rewarded",
    "origin",
    "counter_example_of",
    "failures",
    "examples",
}


def _int(x: Any, what: str, *, none: bool = False) -> Any:
    if none and x is None:
        return None
    if isinstance(x, bool) or not isinstance(x, int) or x < 0:
        raise SchemaFormatError(f"{what} must be a non-negative int, got {x!r}")
    return x


def _dec_schema(x: Any) -> Schema:
    if not isinstance(x, dict):
        raise SchemaFormatError(f"a schema must be an object, got {type(x).__name__}")
    keys = set(x)
    if keys != _SCHEMA_KEYS:
        missing = sorted(_SCHEMA_KEYS - keys)
        extra = sorted(keys - _SCHEMA_KEYS)
        raise SchemaFormatError(f"schema keys wrong: missing {missing}, unexpected {extra}")
    post = []
    if not isinstance(x["post"], list):
        raise SchemaFormatError(f"post must be a list, got {x['post']!r}")
    for p in x["post"]:
        if not isinstance(p, list) or len(p) != 3:
            raise SchemaFormatError(f"a post-condition must be [condition, successes, trials], got {p!r}")
        post.append(
            PostConditionStats(_dec_cond(p[0]), _int(p[1], "successes"), _int(p[2], "trials"))
        )
    try:
        origin = Origin(x["origin"])
    except ValueError:
        raise SchemaFormatError(f"unknown origin {x['origin']!r}") from None
    tr = x["total_reward"]
    if isinstance(tr, bool) or not isinstance(tr, (int, float)):
        raise SchemaFormatError(f"total_reward must be a number, got {tr!r}")
    if not isinstance(x["examples"], list):
        raise SchemaFormatError(f"examples must be a list, got {x['examples']!r}")
    return Schema(
        id=_int(x["id"], "id"),
        pre=_dec_conds(x["pre"], "pre"),
        action=_dec_action(x["action"]),
        post=tuple(post),
        activations=_int(x["activations"], "activations"),
        total_reward=float(tr),
        rewarded=_int(x["rewarded"], "rewarded"),
        origin=origin,
        counter_example_of=_int(x["counter_example_of"], "counter_example_of", none=True),
        failures=_int(x["failures"], "failures"),
        examples=tuple(_int(e, "example id") for e in x["examples"]),
    )


def memory_from_dict(data: Any) -> SchemaMemory:
    """Rebuild a memory from :func:`memory_to_dict` output.

    Raises:
        SchemaFormatError: Naming what is wrong (missing or unsupported
            ``format_version``, unknown condition kind, bad counts, ...).
    """
    if not isinstance(data, dict):
        raise SchemaFormatError(f"a saved memory must be a JSON object, got {type(data).__name__}")
    if "format_version" not in data:
        raise SchemaFormatError("missing 'format_version' (not a saved schema memory?)")
    version = data["format_version"]
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise SchemaFormatError(
            f"unsupported format_version {version!r} (this version reads {FORMAT_VERSION})"
        )
    if data.get("kind") != _KIND:
        raise SchemaFormatError(f"'kind' must be {_KIND!r}, got {data.get('kind')!r}")
    for key in _MEMORY_KEYS:
        if key not in data:
            raise SchemaFormatError(f"missing {key!r}")
    problem = parts_problem(data, ("format_version", "kind", *_MEMORY_KEYS), "a saved memory")
    if problem:
        raise SchemaFormatError(problem)
    config = data["config"]
    if not isinstance(config, dict):
        raise SchemaFormatError("'config' must be an object")
    try:
        vf = VisualFields.from_dict(data["visual_fields"])
    except (TypeError, ValueError) as e:
        raise SchemaFormatError(f"visual_fields: {e}") from None
    try:
        memory = SchemaMemory(visual_fields=vf, **config)
    except (TypeError, ValueError) as e:
        raise SchemaFormatError(f"config: {e}") from None
    schemas = data["schemas"]
    if not isinstance(schemas, list):
        raise SchemaFormatError("'schemas' must be a list")
    decoded = []
    for i, raw in enumerate(schemas):
        sid = raw.get("id") if isinstance(raw, dict) else None
        try:
            decoded.append(_dec_schema(raw))
        except (TypeError, ValueError) as e:
            raise SchemaFormatError(f"schema #{i} (id {sid!r}): {e}") from None
    next_id = _int(data["next_id"], "next_id")
    try:
        memory.restore(decoded, next_id=next_id)
    except (TypeError, ValueError) as e:
        raise SchemaFormatError(str(e)) from None
    links = data["mirror_links"]
    if not isinstance(links, list) or not all(
        isinstance(link, list)
        and len(link) == 2
        and all(isinstance(i, int) and not isinstance(i, bool) for i in link)
        for link in links
    ):
        raise SchemaFormatError("'mirror_links' must be a list of [perceptual_id, own_id] (ints)")
    saved = {(link[0], link[1]) for link in links}
    if len(saved) != len(links):
        raise SchemaFormatError("'mirror_links' lists a link twice (file edited or corrupted)")
    if saved != set(memory.mirror_links()):
        raise SchemaFormatError(
            "mirror_links do not match the schemas (file edited or corrupted): "
            f"{sorted(saved ^ set(memory.mirror_links()))[:5]}"
        )
    return memory


# --- files ---------------------------------------------------------------------


def _atomic_write(path: Path, write: Callable[[IO[str]], None]) -> None:
    with atomic_open(path, "w") as f:
        write(f)


def save_memory(memory: SchemaMemory, path: str | os.PathLike[str], *, indent: int | None = None) -> None:
    """Save ``memory`` as JSON at ``path``, atomically.

    Args:
        memory: The memory.
        path: Target file; its directory must exist.
        indent: JSON indentation: None for compact, spaces per level (an integer in
            [0, 100]) or a string of spaces and tabs.

    Raises:
        TypeError: ``memory`` is not a SchemaMemory (nothing is written).
        ValueError: A bad ``indent`` (nothing is written).
    """
    data = memory_to_dict(memory)
    if (indent is not None and not (isinstance(indent, str) and not indent.strip(" \t"))
            and integer_problem(indent, lo=0, hi=100)):
        raise ValueError("indent must be None, an integer in [0, 100] or a string of spaces "
                         f"and tabs, got {indent!r}")
    _atomic_write(Path(path), lambda f: json.dump(data, f, indent=indent, allow_nan=False))


def load_memory(path: str | os.PathLike[str]) -> SchemaMemory:
    """Load a memory saved by :func:`save_memory`.

    Raises:
        FileNotFoundError: No such file (other ``OSError``: not readable).
        SchemaFormatError: Not UTF-8 text, not valid JSON (or nested too
            deeply), wrong or missing version, or invalid content; the
            message names the file and the problem.
    """
    p = Path(path)
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SchemaFormatError(f"{p}: not UTF-8 text ({e})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise SchemaFormatError(f"{p}: not valid JSON ({e})") from None
    except RecursionError:
        raise SchemaFormatError(f"{p}: not valid JSON (nested too deeply)") from None
    try:
        return memory_from_dict(data)
    except SchemaFormatError as e:
        raise SchemaFormatError(f"{p}: {e}") from None


def export_graphml(memory: SchemaMemory, path: str | os.PathLike[str]) -> None:
    """Write the chaining graph of ``memory`` as GraphML (atomically).

    Node and edge attributes are strings, numbers and bools (see
    :func:`socialpoint.agents.planning.chaining_graph`).

    Raises:
        TypeError: ``memory`` is not a SchemaMemory (nothing is written).
    """
    graph = _check_memory(memory).chaining_graph()

    def write(f: IO[str]) -> None:
        for line in nx.generate_graphml(graph):
            f.write(line)
            f.write("\n")

    _atomic_write(Path(path), write)


def graph_attributes_ok(graph: nx.DiGraph) -> bool:
    """True if every node/edge attribute is a str, int, float or bool."""
    ok = (str, int, float, bool)
    return all(
        isinstance(v, ok) for _, d in graph.nodes(data=True) for v in d.values()
    ) and all(isinstance(v, ok) for _, _, d in graph.edges(data=True) for v in d.values())

