"""JSON save/load round trip, atomic writes, bad files, GraphML export."""

from __future__ import annotations

import json
import os
import re

import networkx as nx
import pytest

from socialpoint.agents import (
    FORMAT_VERSION,
    MotorAction,
    SchemaFormatError,
    SchemaMemory,
    TargetAction,
    effector,
    export_graphml,
    hand,
    load_memory,
    memory_from_dict,
    memory_to_dict,
    obj,
    persistence,
    save_memory,
    touching,
)


def rich_memory() -> SchemaMemory:
    m = SchemaMemory(min_examples=3, lift_threshold=0.75)
    for u, v in [(10, 10), (100.5, 40.25), (333.125, 200)]:
        m.visual_fields.observe(u, v)
    for f in (3, 5, 9):
        m.record([], MotorAction(100 + f, joints=(0.1 * f, 0.2, 0.0)), [effector(f)])
        m.record([], MotorAction(100 + f), [effector(f), effector(f + 1)])
        m.record([], MotorAction(100 + f), [effector(f)])
        m.record(
            [obj("block", f)],
            MotorAction(100 + f),
            [obj("block", f), effector(f), touching("front")],
            reward=0.1 * f,
        )
    m.generalise()
    m.record([obj("block", 203)], TargetAction({effector(203)}), [obj("block", 56), effector(203)])
    m.record([obj("block", 12), effector(3)], MotorAction(7), [obj("block", 40), effector(40)])
    m.record_observation([obj("block", 12), hand(3)], [obj("block", 40), hand(40)])
    m.record_observation([hand(3)], [hand(40)])
    return m


def test_round_trip_is_exact(tmp_path):
    m = rich_memory()
    assert m.general_schemas() and m.counter_examples(m.general_schemas()[0].id)
    assert m.mirror_links() and m.perceptual_schemas()
    path = tmp_path / "mem.json"
    save_memory(m, path)
    raw = json.loads(path.read_text())
    assert raw["format_version"] == FORMAT_VERSION
    back = load_memory(path)
    assert memory_to_dict(back) == memory_to_dict(m)
    assert back.schemas() == m.schemas()  # probabilities, counts, origins, marks
    assert back.mirror_links() == m.mirror_links()
    assert back.visual_fields == m.visual_fields
    assert back.config() == m.config()
    s = back.find([], MotorAction(103))
    assert s.probability(effector(3)) == 1.0 and s.probability(effector(4)) == 0.5
    assert back.find([], MotorAction(103)).action.joints == (0.30000000000000004, 0.2, 0.0)
    # the loaded memory behaves the same
    g = back.general_schemas()[0]
    assert back.best_for_goal([obj("block", 77)], [touching()]).schema.id == g.id
    assert back.best_for_goal([obj("block", 203)], [touching()]) is None
    r = back.record([], MotorAction(999), [effector(1)])
    assert r.schema.id == m.next_id == back.next_id - 1  # ids continue, no reuse


def test_failed_save_leaves_old_file_intact_and_no_temp(tmp_path, monkeypatch):
    m = rich_memory()
    path = tmp_path / "mem.json"
    save_memory(m, path)
    before = path.read_bytes()
    m.record([], MotorAction(500), [effector(50)])

    def boom(obj, fp, **kw):
        fp.write('{"format_version": 1, "half": ')  # a partial write, then failure
        raise OSError("disk full")

    monkeypatch.setattr(persistence.json, "dump", boom)
    with pytest.raises(OSError, match="disk full"):
        save_memory(m, path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["mem.json"]
    monkeypatch.undo()
    save_memory(m, path)
    assert len(load_memory(path)) == len(m)


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda d: d.pop("format_version"), "missing 'format_version'"),
        (lambda d: d.update(format_version=99), "unsupported format_version 99"),
        (lambda d: d.update(format_version="1"), "unsupported format_version '1'"),
        (lambda d: d.update(kind="other"), "'kind'"),
        (lambda d: d.pop("schemas"), "missing 'schemas'"),
        (lambda d: d["schemas"][0]["pre"].append(["smell", "roses"]), "unknown condition kind 'smell'"),
        (lambda d: d["schemas"][0]["post"][0].__setitem__(1, 9), "successes"),
        (lambda d: d["schemas"][0]["post"][0][0].__setitem__(1, -4), "-4"),
        (lambda d: d["schemas"][0].pop("origin"), "missing ['origin']"),
        (lambda d: d["schemas"][0].update(action={"fly": 1}), "unknown action"),
        (lambda d: d["schemas"][0].update(origin="dream"), "'dream'"),
        (lambda d: d["mirror_links"].append([0, 1]), "mirror_links"),
        (lambda d: d["config"].update(min_examples=0), "min_examples"),
        (lambda d: d["visual_fields"]["centres"].append("x"), "visual_fields"),
        (lambda d: d["schemas"].append(dict(d["schemas"][0])), "duplicate schema id"),
    ],
)
def test_bad_documents_raise_naming_the_problem(mutate, needle):
    d = json.loads(json.dumps(memory_to_dict(rich_memory())))
    mutate(d)
    with pytest.raises(SchemaFormatError) as info:
        memory_from_dict(d)
    assert needle in str(info.value)
    assert isinstance(info.value, ValueError)


def test_corrupted_file_raises_with_path(tmp_path):
    path = tmp_path / "mem.json"
    save_memory(rich_memory(), path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])  # truncated
    with pytest.raises(SchemaFormatError, match="not valid JSON") as info:
        load_memory(path)
    assert "mem.json" in str(info.value)
    path.write_text("[1, 2]")
    with pytest.raises(SchemaFormatError, match="JSON object"):
        load_memory(path)


def test_graphml_export(tmp_path):
    m = rich_memory()
    path = tmp_path / "chain.graphml"
    export_graphml(m, path)
    g = nx.read_graphml(path)
    assert g.number_of_nodes() == len(m)
    assert g.number_of_edges() == m.chaining_graph().number_of_edges() > 0
    node = g.nodes[str(m.general_schemas()[0].id)]
    assert node["origin"] == "generalised" and "$x" in node["label"]
    kinds = {d["kind"] for _, _, d in g.edges(data=True)}
    assert kinds == {"chain", "mirror"}
    assert persistence.graph_attributes_ok(m.chaining_graph())


@pytest.mark.parametrize("indent", ["xx", "//", 2.5, -1, True, 101])
def test_a_bad_indent_is_refused_before_anything_is_written(tmp_path, indent):
    # "xx" wrote a file load_memory refused ("not valid JSON"), 2.5 failed inside json
    path = tmp_path / "mem.json"
    with pytest.raises(ValueError, match=re.escape(f"indent must be None, an integer in [0, 100] "
                                                   f"or a string of spaces and tabs, got {indent!r}")):
        save_memory(rich_memory(), path, indent=indent)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("indent", [None, 0, 2, "\t", "  "])
def test_every_indent_save_memory_takes_loads_back(tmp_path, indent):
    m = rich_memory()
    save_memory(m, tmp_path / "mem.json", indent=indent)
    assert memory_to_dict(load_memory(tmp_path / "mem.json")) == memory_to_dict(m)
