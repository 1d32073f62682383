"""What ``socialpoint develop`` writes: report, memory, figures, tables, episodes."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from socialpoint.agents.actions import MotorAction, TargetAction  # noqa: E402
from socialpoint.agents.conditions import obj  # noqa: E402
from socialpoint.agents.developmental import DevelopmentalAgent  # noqa: E402
from socialpoint.agents.persistence import memory_from_dict  # noqa: E402
from socialpoint.agents.planning import plan  # noqa: E402
from socialpoint.agents.schema import Schema  # noqa: E402
from socialpoint.agents.tables import format_schema  # noqa: E402
from socialpoint.develop.training import TrainingResult  # noqa: E402
from socialpoint.io import write_bytes_atomic  # noqa: E402

STAGE_NAMES = {"vision": "vision on (stage 2)", "objects": "objects (stage 3)",
               "others": "other agents (stage 4)", "words": "words (stage 5)"}


def _png(fig: plt.Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def windowed(timeline: list[dict[str, Any]], key: str, *, given: str | None = None,
             window: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Rate of ``key`` over consecutive windows (optionally among steps where ``given``)."""
    xs, ys = [], []
    for a in range(0, len(timeline), window):
        w = timeline[a:a + window]
        if given is not None:
            w = [t for t in w if t[given]]
        if w:
            xs.append(a + window / 2)
            ys.append(float(np.mean([t[key] for t in w])))
    return np.array(xs), np.array(ys)


def schema_growth_png(runs: dict[str, TrainingResult]) -> bytes:
    """Fig. 3: schemas over time with stage lifts marked, one curve per condition;
    below it, the rate of pointing at far objects over time."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    colours = {"helpful caregiver": "tab:blue", "caregiver never fetches": "tab:red"}
    for label, res in runs.items():
        steps = [t["step"] for t in res.timeline]
        ax.plot(steps, [t["schemas"] for t in res.timeline], label=label,
                color=colours.get(label), lw=1.6)
        for name, step in res.lifts:
            ax.axvline(step, color=colours.get(label), ls=":", lw=1)
            ax.text(step, ax.get_ylim()[1] * 0.02 if False else 5, " " + STAGE_NAMES[name],
                    rotation=90, va="bottom", fontsize=7, color=colours.get(label))
        x, y = windowed(res.timeline, "pointing_far", given="far_present", window=150)
        bx.plot(x, y, marker="o", ms=3, color=colours.get(label), label=label)
    ax.set_ylabel("schemas")
    ax.set_title("Schema growth through the LCAS stages (paper Fig. 3)")
    ax.legend(loc="upper left", fontsize=8)
    bx.set_ylabel("pointing at far objects\n(fraction of steps with one)")
    bx.set_xlabel("step")
    bx.set_ylim(-0.02, 1.02)
    return _png(fig)


def visual_fields_png(agent: DevelopmentalAgent, image: np.ndarray | None,
                      size: tuple[int, int]) -> bytes:
    """Fig. 4: the robot's visual fields over its own view."""
    fields = agent.memory.visual_fields
    mapped = set(agent.motor_vision_map)
    w, h = size
    fig, ax = plt.subplots(figsize=(8, 8 * h / w))
    if image is not None:
        ax.imshow(image, extent=(0, w, h, 0))
    else:
        ax.set_facecolor("0.15")
    for f in range(len(fields)):
        u, v = fields.centre(f)
        colour = "yellow" if f in mapped else "white"
        ax.add_patch(plt.Circle((u, v), fields.radius, fill=False, lw=0.6, color=colour,
                                alpha=0.9 if f in mapped else 0.55))
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_title(f"{len(fields)} visual fields ({len(mapped)} mapped to motor fields, yellow; "
                 "the rest found by seeing objects, white) — paper Fig. 4", fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    return _png(fig)


def _pick(schemas: list[Schema], key) -> Schema | None:
    return max(schemas, key=key, default=None)


def schema_tables(result: TrainingResult) -> str:
    """Representative schemas in the paper's table form (§V), with a chained plan."""
    agent = result.agent
    mem = agent.memory
    parts: list[str] = []

    def section(title: str, s: Schema | None, note: str = "") -> None:
        parts.append(f"## {title}\n")
        if s is None:
            parts.append("(none in this memory)\n")
            return
        if note:
            parts.append(note + "\n")
        parts.append(format_schema(s, probabilities=True) + "\n")

    before_vision = result.snapshots.get("before_vision")
    if before_vision is not None:
        early = memory_from_dict(before_vision)
        motor0 = [s for s in early.specific_schemas() if isinstance(s.action, MotorAction)]
        section("A. Motor babbling (memory at the end of stage 1)",
                _pick(motor0, lambda s: (-s.id,)))
    specific = mem.specific_schemas()
    motor = [s for s in specific if isinstance(s.action, MotorAction) and not s.pre]
    section("B. Motor vision mapping", _pick(motor, lambda s: (
        max((p.probability for p in s.post if p.condition.kind == "effector"), default=0),
        -s.id)))
    targets = [s for s in specific if isinstance(s.action, TargetAction) and s.pre]
    touching = [s for s in targets if s.reward_probability > 0 and s.counter_example_of is None]
    section("C. Touching an object", _pick(touching, lambda s: (s.reward_probability,
                                                                 s.activations, -s.id)))
    general = mem.general_schemas()
    section("C'. Generalised touching ($x)", _pick(general, lambda s: (
        s.reward_probability, s.activations, -s.id)))
    counters = [s for s in targets if s.counter_example_of is not None]
    section("D. Counter-example of the generalised schema (pointing plane)",
            _pick(counters, lambda s: (s.activations, -s.id)),
            "The general touch schema failed here: no touch, and the object was moved by the "
            "caregiver (an object condition elsewhere) when they fetched it.")
    # A chained plan from a far object.
    best = None
    for s in counters:
        for c in s.pre:
            if c.kind == "object":
                p = plan(mem, {obj(str(c.args[0]), int(c.args[1]))}, to_reward=True, max_depth=3)
                if p is not None and len(p.steps) >= 2 and (best is None or
                                                            p.reliability > best[1].reliability):
                    best = (c, p)
    parts.append("## E. Chaining: a plan to reward from a far object (paper Fig. 2)\n")
    if best is None:
        parts.append("(no multi-step plan to reward in this memory)\n")
    else:
        c, p = best
        parts.append(f"From state {{{c}}}: reliability {p.reliability:.2f}\n")
        for i, st in enumerate(p.steps, 1):
            parts.append(f"step {i}:\n{format_schema(mem[st.schema.id], probabilities=True)}\n")
    return "\n".join(parts)


def write_gif(path: Path, frames: list[np.ndarray], *, fps: float = 8.0) -> None:
    """An animated GIF of RGB uint8 frames (written atomically)."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=False)
    write_bytes_atomic(path, buf.getvalue())
