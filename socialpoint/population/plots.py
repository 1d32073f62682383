"""Figures comparing the conditions of a run (drawn from its store).

The ``*_figure`` functions return matplotlib figures (shown inline in a notebook);
the ``*_png`` ones render and close them. No backend is forced here: without a
display matplotlib falls back to Agg by itself.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
import pandas as pd

from socialpoint.agents.staging import CONSTRAINT_OF_STAGE
from socialpoint.curriculum import PRESENCE_POINTING
from socialpoint.figures import STAGE_NAMES
from socialpoint.figures import png_bytes as _png
from socialpoint.population.api import SERIES_COLUMNS


def _colours(conditions: list[str]) -> dict[str, Any]:
    cmap = plt.get_cmap("tab10")
    return {c: cmap(i % 10) for i, c in enumerate(conditions)}


def _band(ax: Any, df: Any, colour: Any, label: str) -> None:
    """Mean over seeds with the min-max spread shaded."""
    g = df.groupby("step")["value"]
    steps = np.asarray(g.mean().index)
    ax.plot(steps, g.mean().to_numpy(), color=colour, lw=1.6, label=label)
    ax.fill_between(steps, g.min().to_numpy(), g.max().to_numpy(), color=colour, alpha=0.2, lw=0)


def _no_series() -> pd.DataFrame:
    """An empty series (the columns of ``Run.series``)."""
    return pd.DataFrame(columns=list(SERIES_COLUMNS))


def conditions_figure(run: Any, *, agent: str = "arm_0") -> plt.Figure:
    """Fig. 3 per condition (schemas over training, mean and min-max over seeds, median
    stage lifts dotted) above the pointing rate at far objects during training."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8.5, 6.8), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    colours = _colours(run.conditions)
    known = run.metric_names("series")     # (a run of few steps or plug-ins may lack them)
    schemas, pointing = (run.series(m, agent=agent) if m in known else _no_series()
                         for m in ("schemas", "pointing_rate_far_play"))
    lifts = run.events("stage_lift", agent=agent)
    n_seeds = {}
    for cond in run.conditions:
        c = colours[cond]
        sub = schemas[schemas["condition"] == cond]
        if sub.empty:
            continue
        n_seeds[cond] = sub["seed"].nunique()
        _band(ax, sub, c, f"{cond} ({n_seeds[cond]} seeds)")
        for stage, grp in lifts[lifts["condition"] == cond].groupby("stage"):
            step = float(np.median(grp["step"]))
            ax.axvline(step, color=c, ls=":", lw=1)
            ax.text(step, 5, " " + STAGE_NAMES[CONSTRAINT_OF_STAGE[int(stage)]], rotation=90,
                    va="bottom", fontsize=7, color=c)
        p = pointing[pointing["condition"] == cond]
        if not p.empty:
            _band(bx, p, c, cond)
    ax.set_ylabel("schemas")
    ax.set_title(f"{run.experiment.name}: schema growth by condition (paper Fig. 3; "
                 "mean, min-max over seeds)", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    bx.set_ylabel(f"pointing at far objects\n(per {run.experiment.window}-step window)")
    bx.set_xlabel("training step")
    bx.set_ylim(-0.02, 1.02)
    return fig


def final_metrics_figure(run: Any, *, agent: str = "arm_0") -> plt.Figure:
    """Frozen-evaluation metrics (and pointing in play at the end of training, and the robot's
    own value of reaching a far object) by condition: mean bar, one dot per seed."""
    final = run.final(agent=agent)
    metrics = [m for m in ("reach_accuracy", "touch_success_in_reach", "pointing_rate_far",
                           "pointing_rate_play", "far_reach_value", "giving_success",
                           "word_comprehension", "asks_when_pointing", "speech_requests")
               if m in final]
    fig, axes = plt.subplots(1, max(1, len(metrics)), figsize=(3.2 * max(1, len(metrics)), 3.4),
                             squeeze=False)
    colours = _colours(run.conditions)
    for ax, m in zip(axes[0], metrics, strict=False):
        for i, cond in enumerate(run.conditions):
            vals = final.loc[final["condition"] == cond, m].dropna().to_numpy()
            if len(vals):
                ax.bar(i, vals.mean(), color=colours[cond], alpha=0.5)
                ax.plot(np.full(len(vals), i) + np.linspace(-0.15, 0.15, len(vals)), vals, "o",
                        color=colours[cond], ms=4)
        ax.set_xticks(range(len(run.conditions)), run.conditions, rotation=20, fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_title(m.replace("_", " "), fontsize=9)
    fig.suptitle(f"{run.experiment.name}: frozen evaluation of {agent}", fontsize=10)
    fig.tight_layout()
    return fig


def conditions_png(run: Any) -> bytes:
    """:func:`conditions_figure` as PNG bytes."""
    return _png(conditions_figure(run))


def final_metrics_png(run: Any) -> bytes:
    """:func:`final_metrics_figure` as PNG bytes."""
    return _png(final_metrics_figure(run))


def series_figure(run: Any, metric: str, *, agent: str = "arm_0") -> plt.Figure:
    """A training-time metric by condition (colour) and seed (one line each)."""
    df = run.series(metric, agent=agent)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    colours = _colours(run.conditions)
    for cond in run.conditions:
        sub = df[df["condition"] == cond]
        for i, (_seed, grp) in enumerate(sub.groupby("seed")):
            ax.plot(grp["step"], grp["value"], color=colours[cond], lw=1, alpha=0.8,
                    label=cond if i == 0 else None)
    ax.set_xlabel("training step")
    ax.set_ylabel(metric.replace("_", " "))
    ax.set_title(f"{run.experiment.name}: {metric} by condition, one line per seed", fontsize=10)
    ax.legend(fontsize=8)
    return fig


#: The presence measures (a table that shows who is there) and how plots name them.
PRESENCE_METRICS = tuple(zip(PRESENCE_POINTING, ("attending", "turned away", "away"), strict=True))


def has_presence(run: Any, *, agent: str = "arm_0") -> bool:
    """Whether a run measured pointing with the caregiver attending, turned away and away."""
    final = run.final(agent=agent)
    return all(m in final and final[m].notna().any() for m, _ in PRESENCE_METRICS)


def presence_figure(run: Any, *, agent: str = "arm_0") -> plt.Figure:
    """Pointing at a far object (frozen, first action) with the caregiver attending, at her
    seat turned away, and away, by condition: mean bar, one dot per seed. A robot that has
    learnt when someone is there points mostly when she attends."""
    final = run.final(agent=agent)
    fig, ax = plt.subplots(figsize=(max(6.0, 2.2 * len(run.conditions)), 3.6))
    colours = _colours(run.conditions)
    width = 0.8 / len(PRESENCE_METRICS)
    shades = (1.0, 0.6, 0.3)
    for i, cond in enumerate(run.conditions):
        rows = final[final["condition"] == cond]
        for j, (m, label) in enumerate(PRESENCE_METRICS):
            vals = rows[m].dropna().to_numpy()
            if not len(vals):
                continue
            x = i + (j - 1) * width
            ax.bar(x, vals.mean(), width=width * 0.9, color=colours[cond], alpha=shades[j],
                   label=label if i == 0 else None, edgecolor="black", linewidth=0.4)
            ax.plot(np.full(len(vals), x), vals, "o", color="black", ms=3)
    ax.set_xticks(range(len(run.conditions)), run.conditions, fontsize=8)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("pointing at a far object", fontsize=8)
    ax.set_title(f"{run.experiment.name}: when {agent} points — the caregiver attending, "
                 "turned away, away (mean, one dot per seed)", fontsize=9)
    ax.legend(fontsize=8, title="caregiver", title_fontsize=8, loc="upper left",
              bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def presence_png(run: Any) -> bytes:
    """:func:`presence_figure` as PNG bytes."""
    return _png(presence_figure(run))


#: The metrics drawn by generation in :func:`lineages_figure` (those a run has).
LINEAGE_METRICS = ("pointing_rate_far", "giving_success", "touch_success_in_reach",
                   "agreement_teacher", "drift")


def has_lineage(run: Any) -> bool:
    """Whether a run has a generation taught by an earlier one."""
    return bool((run.lineages()["generations"] > 1).any())


def lineages_figure(run: Any, *, agent: str = "arm_0") -> plt.Figure:
    """Final metrics by generation along each lineage of a run (a chain of teachers and
    students, labelled by its last condition): mean over seeds (line), min-max spread
    (band), one dot per seed; agreement with the teacher and drift from the first
    generation where the run has them."""
    final = run.final(agent=agent)
    metrics = [m for m in LINEAGE_METRICS if m in final]
    names = list(dict.fromkeys(run.lineages(agent=agent)["lineage"]))
    fig, axes = plt.subplots(1, max(1, len(metrics)), figsize=(3.4 * max(1, len(metrics)), 3.4),
                             squeeze=False)
    colours = _colours(names)
    longest = 1
    for ax, m in zip(axes[0], metrics, strict=False):
        df = run.by_generation(m, agent=agent)
        for name in names:
            sub = df[(df["lineage"] == name) & df["value"].notna()]
            if sub.empty:
                continue
            g = sub.groupby("generation")["value"]
            gens = np.asarray(g.mean().index)
            longest = max(longest, int(gens.max()) + 1)
            ax.fill_between(gens, g.min().to_numpy(), g.max().to_numpy(), color=colours[name],
                            alpha=0.15, lw=0)
            ax.plot(gens, g.mean().to_numpy(), color=colours[name], lw=1.6, marker="o",
                    label=name.rsplit(" > ", 1)[-1])
            ax.scatter(sub["generation"], sub["value"], s=12, color=colours[name], alpha=0.6)
        ax.set_title(m, fontsize=9)
        ax.set_xlabel("generation")
        ax.set_ylim(-0.05, 1.05)
    for ax in axes[0]:
        ax.set_xticks(range(longest))
    axes[0][0].legend(fontsize=7, loc="lower left", title="lineage (last condition)",
                      title_fontsize=7)
    fig.suptitle(f"{run.experiment.name}: final metrics by generation (band: spread over seeds)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def lineage_graph_figure(run: Any) -> plt.Figure:
    """Who taught whom: the run's lineage graph, one column per generation (scripted teacher
    profiles first), jobs coloured by condition."""
    g = run.lineage()
    for _, d in g.nodes(data=True):
        d["layer"] = int(d.get("generation", -1))
    pos = nx.multipartite_layout(g, subset_key="layer")
    colours = _colours(run.conditions)
    fig, ax = plt.subplots(figsize=(2.2 + 2.0 * len({d["layer"] for _, d in g.nodes(data=True)}),
                                    1.0 + 0.45 * max(4, g.number_of_nodes() // 2)))
    node_colour = [colours.get(d.get("condition"), (0.7, 0.7, 0.7, 1.0)) for _, d in g.nodes(data=True)]
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=True, arrowsize=10, edge_color="0.5", width=0.8)
    nx.draw_networkx_nodes(g, pos, ax=ax, node_size=120, node_color=node_colour)
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=6,
                            labels={n: n.replace("teacher:", "") for n in g.nodes})
    ax.set_title(f"{run.experiment.name}: who taught whom (left to right: generations)", fontsize=9)
    ax.axis("off")
    fig.tight_layout()
    return fig


def lineages_png(run: Any, *, agent: str = "arm_0") -> bytes:
    """:func:`lineages_figure` as PNG bytes."""
    return _png(lineages_figure(run, agent=agent))
