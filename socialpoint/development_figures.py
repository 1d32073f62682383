"""The figures of one robot's development (paper Figs. 3 and 4), drawn from its records
alone: ``socialpoint develop`` writes them, and a population run's read-only API draws
them from its store. No simulator import (``socialpoint.population`` uses it).
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from socialpoint.agents.persistence import memory_from_dict
from socialpoint.figures import STAGE_NAMES
from socialpoint.figures import png_bytes as _png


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


def schema_growth_png(runs: dict[str, Any]) -> bytes:
    """Fig. 3: schemas over time with stage lifts marked, one curve per condition;
    below it, the rate of pointing at far objects over time. ``runs``: label -> a
    development's record (a ``TrainingResult``, or anything with its ``timeline`` and
    ``lifts``)."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    palette = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown",
               "tab:pink", "tab:gray", "tab:olive", "tab:cyan")
    colours = {label: palette[i % len(palette)] for i, label in enumerate(runs)}
    for label, res in runs.items():
        steps = [t["step"] for t in res.timeline]
        ax.plot(steps, [t["schemas"] for t in res.timeline], label=label,
                color=colours.get(label), lw=1.6)
        for name, step in res.lifts:
            ax.axvline(step, color=colours.get(label), ls=":", lw=1)
            ax.text(step, 5, " " + STAGE_NAMES[name],
                    rotation=90, va="bottom", fontsize=7, color=colours.get(label))
        x, y = windowed(res.timeline, "pointing_far", given="only_far_present", window=150)
        bx.plot(x, y, marker="o", ms=3, color=colours.get(label), label=label)
    ax.set_ylabel("schemas")
    ax.set_title("Schema growth through the LCAS stages (paper Fig. 3)")
    ax.legend(loc="upper left", fontsize=8)
    bx.set_ylabel("pointing, when only far\nobjects are on the table")
    bx.set_xlabel("step")
    bx.set_ylim(-0.02, 1.02)
    return _png(fig)


#: A panel of Fig. 4: (title, the robot's visual fields then, the fields its motor-vision map
#: covered then).
FieldsPanel = tuple[str, Any, set[int]]


def fields_panels(agent: Any, snapshots: dict[int, Any]) -> list[FieldsPanel]:
    """Fig. 4's panels: the visual fields at the end of stage 2 (motor-mapped fields on the
    empty table, as the paper shows them) if that checkpoint exists, and as they are now."""
    panels: list[FieldsPanel] = []
    ck = snapshots.get(2)
    if ck is not None and ck.memory is not None:
        vf = memory_from_dict(ck.memory).visual_fields
        mapped = ({int(f) for f, _, _ in ck.agent["state"]["motor_vision_map"]}
                  if ck.agent is not None else set())
        panels.append(("end of stage 2: the fields its finger was seen in, on the empty table",
                       vf, mapped))
    panels.append(("end of training: objects seen add fields of their own",
                   agent.memory.visual_fields, set(agent.motor_vision_map)))
    return panels


def visual_fields_png(panels: list[FieldsPanel], image: np.ndarray | None,
                      size: tuple[int, int]) -> bytes:
    """Fig. 4: the robot's visual fields over its own view of the empty table, one panel per
    moment (filled: mapped to a motor field; outlined: found by seeing something else)."""
    w, h = size
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 6.4 * h / w + 0.6),
                             squeeze=False)
    for ax, (title, fields, mapped) in zip(axes[0], panels, strict=True):
        if image is not None:
            ax.imshow(image, extent=(0, w, h, 0))
        else:
            ax.set_facecolor("0.15")
        for f in range(len(fields)):
            u, v = fields.centre(f)
            if f in mapped:
                ax.add_patch(plt.Circle((u, v), fields.radius, fill=True, lw=0.8,
                                        facecolor=(1.0, 0.85, 0.1, 0.35), edgecolor="gold"))
            else:
                ax.add_patch(plt.Circle((u, v), fields.radius, fill=False, lw=0.8,
                                        color="white", alpha=0.8))
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        ax.set_title(f"{title}\n{len(fields)} visual fields, {len(mapped & set(range(len(fields))))} "
                     "mapped to motor fields (filled)", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("The robot's visual fields (paper Fig. 4), in its own camera image", fontsize=11)
    return _png(fig)
