"""What ``socialpoint develop`` writes: report, memory, figures, tables, episodes (Figs. 3
and 4 are drawn by :mod:`socialpoint.development_figures`, which needs no simulator)."""

from __future__ import annotations

import io
from dataclasses import replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from socialpoint.agents.actions import MotorAction, TargetAction  # noqa: E402
from socialpoint.agents.conditions import Condition, condition_sort_key  # noqa: E402
from socialpoint.agents.developmental import subject_key  # noqa: E402
from socialpoint.agents.perception import PRESENCE_CONDITION_KINDS  # noqa: E402
from socialpoint.agents.persistence import memory_from_dict  # noqa: E402
from socialpoint.agents.planning import plan  # noqa: E402
from socialpoint.agents.schema import Schema  # noqa: E402
from socialpoint.agents.tables import format_schema  # noqa: E402
from socialpoint.curriculum import PRESENCE_POINTING  # noqa: E402
from socialpoint.develop.training import TrainingResult  # noqa: E402
from socialpoint.figures import png_bytes as _png  # noqa: E402
from socialpoint.io import write_bytes_atomic  # noqa: E402


def teaching_png(report: dict[str, Any], *, main_label: str = "helpful caregiver") -> bytes:
    """What the caregiver teaches: for the run and its control, the frozen first action
    (pointing at a lone far object in task mode), pointing during play at the end of
    training, and the robot's own value of reaching a far object."""
    keys = [("pointing_rate_far", "pointing at a far object\n(frozen, first action)"),
            ("pointing_rate_play", "pointing in play\n(last 20% of training)"),
            ("far_reach_value", "its own value of\nreaching a far object")]
    keys = [(k, t) for k, t in keys if report.get(k) is not None]
    control = report.get("control", {}).get("removes")
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    x = np.arange(len(keys))
    main = [report[k] for k, _ in keys]
    ax.bar(x - 0.18, main, width=0.36, color="tab:blue", label=main_label)
    if control:                 # a measure its control does not take says so, not 0
        ctl = [report.get(f"{k}_control") for k, _ in keys]
        ax.bar(x + 0.18, [0.0 if v is None else v for v in ctl], width=0.36, color="tab:red",
               label=control)
    for xi, v in zip(x, main, strict=True):
        ax.text(xi - 0.18, v + 0.02, f"{v:.2f}", ha="center", fontsize=8)
    if control:
        for xi, v in zip(x, ctl, strict=True):
            ax.text(xi + 0.18, (v or 0.0) + 0.02, "n/a" if v is None else f"{v:.2f}",
                    ha="center", fontsize=8)
    ax.set_xticks(x, [t for _, t in keys], fontsize=8)
    ax.set_ylim(0, 1.25)
    ax.set_title(f"What the caregiver teaches (seed {report.get('seed')})", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", ncol=2, frameon=False)
    return _png(fig)


#: How :func:`presence_png` names the caregiver's states (``PRESENCE_STATES``' order).
PRESENCE_LABELS = ("she is there\nand attending", "she is there,\nturned away", "she is away")


def presence_png(report: dict[str, Any], *, main_label: str) -> bytes:
    """When the robot points (a lone far object, frozen, first action in task mode): with
    the caregiver attending, at her seat but turned away, and away — for the run, and for
    the same development with a caregiver who is always there (``_always_present``)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    x = np.arange(len(PRESENCE_POINTING))
    series = [(main_label, "", "tab:blue")]
    if report.get(PRESENCE_POINTING[0] + "_always_present") is not None:
        series.append(("caregiver always there", "_always_present", "tab:gray"))
    width = 0.8 / len(series)
    for j, (label, suffix, colour) in enumerate(series):
        got = [report.get(k + suffix) for k in PRESENCE_POINTING]
        xs = x + (j - (len(series) - 1) / 2) * width
        ax.bar(xs, [0.0 if v is None else v for v in got], width=width, color=colour,
               label=label)
        for xi, v in zip(xs, got, strict=True):          # a measure not taken says so
            ax.text(xi, (v or 0.0) + 0.02, "n/a" if v is None else f"{v:.2f}", ha="center",
                    fontsize=8)
    ax.set_xticks(x, PRESENCE_LABELS, fontsize=8)
    ax.set_ylim(0, 1.25)
    ax.set_ylabel("pointing at a far object", fontsize=8)
    ax.set_title(f"When it points: who is there (seed {report.get('seed')})", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", ncol=2, frameon=False)
    return _png(fig)


def _pick(schemas: list[Schema], key) -> Schema | None:
    return max(schemas, key=key, default=None)


def _trimmed(s: Schema, floor: float) -> tuple[Schema, int]:
    """The schema with post-conditions below ``floor`` left out (for printing)."""
    keep = tuple(p for p in s.post if p.probability >= floor)
    return replace(s, post=keep), len(s.post) - len(keep)


def _clean_general(s: Schema) -> bool:
    """A general schema whose post-conditions all involve $x or no field at all."""
    for p in s.post:
        c = p.condition
        fields = [a for a in c.args if isinstance(a, int)]
        if fields:
            return False
    return True


def schema_tables(result: TrainingResult, *, floor: float = 0.2) -> str:
    """Representative schemas in the paper's table form (§V), with a chained plan.

    Post-conditions with probability below ``floor`` (side effects such as where a
    pushed object happened to roll) are left out and counted.
    """
    agent = result.agent
    mem = agent.memory
    parts: list[str] = [
        "Representative schemas of one robot, in the paper's table form (Sheldon & Lee §V).",
        f"Post-conditions with probability below {floor:g} are omitted (their number is given "
        "where any are).",
        "",
    ]

    def section(title: str, s: Schema | None, note: str = "") -> None:
        parts.append(f"## {title}\n")
        if s is None:
            parts.append("(none in this memory)\n")
            return
        if note:
            parts.append(note + "\n")
        t, hidden = _trimmed(s, floor)
        parts.append(format_schema(t, probabilities=True))
        parts.append(f"({hidden} rarer post-conditions omitted)\n" if hidden else "")

    def motor_schemas(memory: Any) -> list[Schema]:
        return [s for s in memory.specific_schemas() if isinstance(s.action, MotorAction)
                and not s.pre]

    def memory_at_end_of(stage: int) -> Any:
        snap = result.snapshots.get(stage)
        return None if snap is None or snap.memory is None else memory_from_dict(snap.memory)

    snap1 = memory_at_end_of(1)
    section("A. Motor babbling (memory at the end of stage 1)",
            None if snap1 is None else _pick(motor_schemas(snap1), lambda s: (-s.id,)))
    snap2 = memory_at_end_of(2)
    early = snap2 if snap2 is not None else mem
    section("B. Motor vision mapping (memory at the end of stage 2)" if snap2 is not None
            else "B. Motor vision mapping (stage 2 not ended: memory at the end of training)", _pick(
        motor_schemas(early), lambda s: (max((p.probability for p in s.post
                                              if p.condition.kind == "effector"), default=0),
                                         -s.id)))
    specific = mem.specific_schemas()
    # reaches for an object in a field (stage 3's contexts; stage 4's name the finger and
    # the other's hand too, and are left to the memory's own tables)
    # (a robot that sees who is there keeps them in the context: those are reaches too)
    targets = [s for s in specific if isinstance(s.action, TargetAction) and s.pre
               and all(c.kind == "object" or c.kind in PRESENCE_CONDITION_KINDS for c in s.pre)
               and any(c.kind == "object" for c in s.pre)]
    touching = [s for s in targets if s.reward_probability > 0 and s.counter_example_of is None]
    section("C. Touching an object", _pick(touching, lambda s: (s.reward_probability,
                                                                 s.activations, -s.id)))
    general = [g for g in mem.general_schemas() if g.reward_probability > 0]
    clean = [g for g in general if _clean_general(g)] or general
    section("C'. Generalised touching ($x)", _pick(clean, lambda s: (
        s.activations, s.reward_probability, -s.id)))
    counters = [s for s in targets if s.counter_example_of is not None]

    def reached(s: Schema) -> Any:           # the object condition of its context
        return next(c for c in sorted(s.pre, key=condition_sort_key) if c.kind == "object")

    def key_of(s: Schema) -> str:            # its kind, and who is there (subject_key)
        presence = frozenset(c for c in s.pre if c.kind in PRESENCE_CONDITION_KINDS)
        return subject_key(str(reached(s).args[0]), presence)

    def chain_value(s: Schema) -> float:
        return agent.target_value(key_of(s), int(reached(s).args[1]))

    def fetched(s: Schema) -> bool:          # no reward on the spot, the same kind came near
        kind = reached(s).args[0]
        return s.reward_probability == 0 and any(
            p.condition.kind == "object" and p.condition not in s.pre and p.probability >= 0.5
            and p.condition.args[0] == kind for p in s.post)

    def pointed(s: Schema) -> bool:          # a reach into the raised plane (a point)
        plane = getattr(agent, "reach_plane", None)
        return plane is not None and plane(int(reached(s).args[1])) is True

    def attended(s: Schema) -> bool:         # fetched only while someone attends
        return not any(c.kind in PRESENCE_CONDITION_KINDS for c in s.pre) or any(
            c.kind == "attending" for c in s.pre)

    pool = ([s for s in counters if fetched(s) and pointed(s) and attended(s)]
            or [s for s in counters if fetched(s)] or counters)
    best = _pick(pool, lambda s: (s.activations, round(chain_value(s), 3), -s.id))
    section("D. Counter-example of the generalised schema (pointing plane)", best,
            "The general touch schema failed here: no touch. What follows instead is the "
            "caregiver's doing: the object reappears near the robot (an object condition "
            "elsewhere) when they fetch it.")
    parts.append("## E. Chaining: point -> fetch -> touch (paper Fig. 2, §IV.B)\n")
    if best is None:
        parts.append("(no counter-example in this memory)\n")
    else:
        outcomes = sorted((p for p in best.post if p.condition.kind == "object"
                           and p.condition not in best.pre), key=lambda p: -p.probability)
        parts.append(f"Value of the counter-example's action (discounted, chained): "
                     f"{chain_value(best):.2f}; its reward on the spot: "
                     f"{best.reward_probability:.2f}.\n")
        presence = frozenset(c for c in best.pre if c.kind in PRESENCE_CONDITION_KINDS)
        for p in outcomes[:2]:
            kind, f = subject_key(str(p.condition.args[0]), presence), int(p.condition.args[1])
            pre, act = agent.reach_context(kind, f)
            nxt = mem.find(pre, act)
            parts.append(f"then, with p={p.probability:.2f}: {p.condition} -> reach it, "
                         f"value {agent.target_value(kind, f, 0):.2f}")
            if nxt is not None:
                t, hidden = _trimmed(nxt, floor)
                parts.append(format_schema(t, probabilities=True))
        lib = plan(mem, set(best.pre), to_reward=True, max_depth=3)
        if lib is not None:
            parts.append(f"\nThe schema memory's planner (most reliable chain to reward from "
                         f"{state_text(best.pre)}): {len(lib.steps)} step(s), reliability "
                         f"{lib.reliability:.2f}: " + " -> ".join(str(st.action) for st in lib.steps))
    return "\n".join(parts) + "\n"


def state_text(conditions: frozenset[Condition]) -> str:
    """A set of conditions as text, in their sort order (never the set's own order, which
    follows string hashing and so differs between processes)."""
    return "{" + ", ".join(str(c) for c in sorted(conditions, key=condition_sort_key)) + "}"


def write_gif(path: Path, frames: list[np.ndarray], *, fps: float = 8.0) -> None:
    """An animated GIF of RGB uint8 frames (written atomically)."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=False)
    write_bytes_atomic(path, buf.getvalue())
