"""Paper table form and the runnable example."""

from __future__ import annotations

import pathlib
import runpy

from socialpoint.agents import (
    MotorAction,
    SchemaMemory,
    TargetAction,
    Var,
    effector,
    format_memory,
    format_schema,
    format_table,
    hand,
    obj,
    touching,
)

EXAMPLE = pathlib.Path(__file__).resolve().parents[2] / "examples" / "paper_tables.py"


def test_schema_printed_as_paper_table():
    m = SchemaMemory()
    s = m.record(
        [obj("block", 3)],
        MotorAction(1, joints=(0.23, 0.43, 0.0)),
        [obj("block", 3), effector(3), touching()],
    ).schema
    lines = format_schema(s).splitlines()
    assert [c.strip() for c in lines[0].split("|")] == ["Pre-conditions", "Action", "Post-conditions"]
    cells = [[c.strip() for c in ln.split("|")] for ln in lines[2:]]
    assert cells[0] == ["Object block in field 3", "Motor action joint1=0.23 joint2=0.43 joint3=0",
                        "Object block in field 3"]
    assert cells[1] == ["", "", "End effector in field 3"]
    assert cells[2] == ["", "", "Touching"]
    assert len(cells) == 3
    # all rows have their column separators at the same place
    assert len({ln.index("|") for ln in lines if "|" in ln}) == 1


def test_probabilities_ids_and_sections():
    m = SchemaMemory()
    m.record([], MotorAction(1), [effector(7)])
    m.record([], MotorAction(1), [effector(8)])
    m.record_observation([hand(1)], [hand(2)])
    out = format_table(m.specific_schemas(), probabilities=True)
    assert "End effector in field 7 (p=0.50, 1/2)" in out
    assert "End effector in field 8 (p=1.00, 1/1)" in out
    mem = format_memory(m)
    assert "Specific schemas (1)" in mem and "Perceptual schemas (1)" in mem
    assert "General schemas" not in mem and "(observed)" in mem
    g = TargetAction({effector(Var("x"))})
    assert str(g) == "Target action: End effector in field $x"


def test_paper_tables_example_prints_all_tables(capsys):
    runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = capsys.readouterr().out
    for title in (
        "A. Motor babbling",
        "B. Motor vision mapping",
        "C. Touching objects",
        "generalised",
        "D. Pointing counter-examples",
    ):
        assert title in out
    assert "Motor action joint1=0.69 joint2=0.87 joint3=0" in out
    assert "End effector in field 7" in out
    assert "Object block in field $x" in out
    assert "Target action: End effector in field $x" in out
    assert "Target action: End effector in field 203" in out
    assert "Object block in field 56" in out
    # the counter-example table: effector in 203 but no touch, object not in 203
    section = out.split("D. Pointing counter-examples", 1)[1]
    table = section.split("\n\n", 1)[0]
    assert "Touching" not in table and "Object block in field 203" in table


def test_docs_example_runs():
    doc = EXAMPLE.parents[1] / "docs" / "schema_memory.md"
    code = doc.read_text().split("```python\n", 1)[1].split("```", 1)[0]
    ns: dict[str, object] = {}
    exec(compile(code, str(doc), "exec"), ns)  # the example asserts its own results
    assert ns["plan"].reliability == 0.75
