"""What the documentation shows runs and names what exists (README.md, docs/*.md).

The schema memory's example is run by ``tests/agents/test_tables.py``; the population API's
by ``tests/population/test_store.py`` (it needs the shared small run)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import socialpoint
import socialpoint.agents

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(doc: str) -> list[str]:
    """The ```python blocks of a Markdown file under the project root."""
    return re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)


def test_the_readme_use_it_example_runs():
    (code,) = python_blocks("README.md")
    ns: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), ns)
    env = ns["env"]
    assert not env.agents and ns["truncations"] == {"arm_0": True, "arm_1": True}
    assert env.stay == env.n_motor_fields == 19 * 14 + 19 * 4   # "19 x 14 ... then 19 x 4"
    assert set(ns["obs"]["arm_0"]) >= {"touch", "joints", "det_kind", "heard", "heard_from"}
    assert isinstance(ns["actions"]["arm_0"], np.ndarray)
    env.close()


#: Every name docs/schema_memory.md's "Public API" says ``socialpoint.agents`` re-exports.
SCHEMA_MEMORY_API = (
    "obj", "effector", "touching", "heard", "other_effector", "hand", "present", "attending",
    "Condition", "Var", "match", "normalise_state", "as_condition_set", "StateIndex", "unify",
    "binding_sort_key", "UnboundVariableError", "UnknownVariableError", "MotorAction",
    "TargetAction", "VisualFields", "Schema", "PostConditionStats", "Origin", "SchemaMemory",
    "MAX_PLAN_DEPTH", "RecordResult", "Match", "Plan", "PlanStep", "save_memory", "load_memory",
    "memory_to_dict", "memory_from_dict", "export_graphml", "SchemaFormatError",
    "format_schema", "format_table", "format_memory", "WORLD_KINDS", "world_change",
)


def test_the_schema_memory_api_the_doc_lists_is_reexported_from_socialpoint_agents():
    text = (ROOT / "docs" / "schema_memory.md").read_text()
    section = text.split("## Public API", 1)[1].split("## Design decisions", 1)[0]
    assert "Everything below is re-exported from `socialpoint.agents`." in section
    for name in SCHEMA_MEMORY_API:
        assert re.search(rf"\b{name}\b", section), f"{name} is not in the doc's Public API"
        # MAX_PLAN_DEPTH was only in socialpoint.agents.planning
        assert name in socialpoint.agents.__all__, name
        assert hasattr(socialpoint.agents, name), name
    assert socialpoint.agents.MAX_PLAN_DEPTH == 100          # "`MAX_PLAN_DEPTH`, 100"


def _cli_flags() -> dict[str, set[str]]:
    import argparse

    from socialpoint.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: {o for a in p._actions for o in a.option_strings} - {"-h", "--help"}
            for name, p in sub.choices.items()}


def test_the_readme_command_table_names_the_flags_each_command_has():
    """Each row of the README's command table names only its command's flags, and the table
    with the line below it names every flag of every command."""
    text = (ROOT / "README.md").read_text()
    table = text.split("Command line:", 1)[1].split("## Pointing emerges", 1)[0]
    flags = _cli_flags()
    named: set[str] = set()
    for command, synopsis in re.findall(r"^\| `socialpoint (\w+)([^`]*)`", table, re.M):
        shown = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", synopsis))
        assert shown <= flags[command], (command, shown - flags[command])
        named |= {f"{command} {f}" for f in shown}
    below = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*",
                           table.split("lists every flag", 1)[1]))
    # `run` has its own synopsis, in "Population experiments"
    run = text.split("## Population experiments", 1)[1].split("` runs every", 1)[0]
    assert run.lstrip().startswith("`socialpoint run EXPERIMENT.toml")
    named |= {f"run {f}" for f in re.findall(r"(?<![\w-])--[a-z][a-z-]*", run)}
    assert {f.split()[1] for f in named if f.startswith("run ")} <= flags["run"]
    missing = sorted(f"{c} {f}" for c, fs in flags.items() for f in fs
                     if f"{c} {f}" not in named and f not in below)
    assert not missing, missing
