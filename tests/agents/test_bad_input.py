"""Bad input: clear errors naming what is wrong (bindings, matches, the memory's arguments
and ids, saved files, printing)."""

from __future__ import annotations

import copy
import json
import re

import numpy as np
import pytest

from socialpoint.agents import (
    Match,
    MotorAction,
    SchemaFormatError,
    SchemaMemory,
    TargetAction,
    UnboundVariableError,
    UnknownVariableError,
    Var,
    chaining_graph,
    effector,
    export_graphml,
    format_memory,
    format_schema,
    format_table,
    hand,
    load_memory,
    memory_from_dict,
    memory_to_dict,
    obj,
    plan,
    save_memory,
    touching,
)


@pytest.fixture
def general():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], TargetAction({effector(f)}), [obj("block", f), effector(f), touching()])
    return m.generalise()[0]


def test_grounding_a_general_schema_needs_exactly_its_variables(general):
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        Match.of(general, {})
    with pytest.raises(UnknownVariableError, match=r"\$y"):
        Match.of(general, {"x": 4, "y": 2})
    with pytest.raises(TypeError, match="'four'"):
        Match.of(general, {"x": "four"})
    m = Match.of(general, {"x": 4})
    assert m.pre == {obj("block", 4)} and m.action == TargetAction({effector(4)})
    assert m.probability(touching()) == 1.0 and m.is_general


def test_lazily_grounded_match_equals_eager_one(general):
    lazy = Match(general, {"x": 6})
    eager = Match.of(general, {"x": 6})
    assert lazy == eager and hash(lazy) == hash(eager)
    assert lazy.pre == eager.pre and lazy.action == eager.action
    assert dict(lazy.post) == dict(eager.post)
    with pytest.raises(AttributeError, match="immutable"):
        lazy.schema = general  # type: ignore[misc]
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        _ = Match(general, {}).pre


def test_unknown_variable_in_plan_goal_and_state():
    m = SchemaMemory()
    with pytest.raises(ValueError, match=r"\$q"):
        m.plan([obj("block", 1)], goal=[obj("block", Var("q"))])
    with pytest.raises(UnboundVariableError, match=r"\$q"):
        m.applicable([obj("block", Var("q"))])
    with pytest.raises(TypeError, match="single"):
        m.best_for_goal([], touching())


# --- bad input to the memory, the planner, persistence and the tables: one class of errors
# (a TypeError / KeyError / SchemaFormatError that names the argument, id or file, never an
# AttributeError or "'NoneType' object is not iterable" from deep inside)


def _memory_with_general():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], TargetAction({effector(f)}), [obj("block", f), effector(f), touching()],
                 reward=1.0)
    g = m.generalise()[0]
    m.record([obj("block", 203)], TargetAction({effector(203)}), [obj("block", 56), effector(203)])
    m.record_observation([obj("block", 12), hand(3)], [obj("block", 40), hand(40)])
    return m, g


STATE_CALLS = [
    ("state", lambda m, x: m.applicable(x)),
    ("state", lambda m, x: m.best_for_goal(x, [touching()])),
    ("goal", lambda m, x: m.best_for_goal([], x)),
    ("state", lambda m, x: m.plan(x, to_reward=True)),
    ("goal", lambda m, x: m.plan([], goal=x) if x is not None else m.plan([], goal=[x])),
    ("state", lambda m, x: m.specific_matches(x)),
    ("state", lambda m, x: m.general_matches(x)),
    ("state", lambda m, x: m.rewarding_matches(x)),
    ("pre", lambda m, x: m.record(x, MotorAction(1), [])),
    ("post", lambda m, x: m.record([], MotorAction(1), x)),
    ("pre", lambda m, x: m.record_observation(x, [])),
    ("post", lambda m, x: m.record_observation([], x)),
    ("pre", lambda m, x: m.would_be_new(x, MotorAction(1))),
    ("pre", lambda m, x: m.find(x, MotorAction(1))),
    ("observed_pre", lambda m, x: m.achieving_schemas(x, [])),
    ("observed_post", lambda m, x: m.achieving_schemas([], x)),
    ("goal", lambda m, x: m.schemas_with_goal(x)),
]


@pytest.mark.parametrize("name, call", STATE_CALLS)
@pytest.mark.parametrize("bad", [None, 7, "block", obj("block", 3), [None]])
def test_bad_condition_sets_name_the_argument(name, call, bad):
    m, _ = _memory_with_general()
    with pytest.raises(TypeError) as info:
        call(m, bad)
    msg = str(info.value)
    assert msg.startswith(name) and "not iterable" not in msg, msg


@pytest.mark.parametrize("call", [
    lambda m: m.find([], "move"),
    lambda m: m.would_be_new([], "move"),
    lambda m: m.find([], [1]),
])
def test_bad_actions_are_refused_not_looked_up(call):
    m, _ = _memory_with_general()
    with pytest.raises(TypeError, match="action must be"):
        call(m)


@pytest.mark.parametrize("call", [
    lambda m: m[999],
    lambda m: m.goal_of(999),
    lambda m: m.counter_examples(999),
    lambda m: m.linked_schemas(999),
    lambda m: m.general_matches([], schema_ids=[999]),
])
def test_unknown_schema_ids_raise_key_error_naming_the_id(call):
    m, _ = _memory_with_general()
    with pytest.raises(KeyError, match="999"):
        call(m)


def test_known_ids_still_answer_and_odd_ids_are_unknown():
    m, g = _memory_with_general()
    assert [s.counter_example_of for s in m.counter_examples(g.id)] == [g.id]
    assert m.counter_examples(0) == []  # a specific schema has none
    assert m.goal_of(0) == frozenset()
    with pytest.raises(KeyError, match=r"\[1\]"):
        m[[1]]
    assert [1] not in m and 999 not in m and 0 in m
    with pytest.raises(TypeError, match="binding"):
        m.general_matches([], binding=5)
    with pytest.raises(TypeError, match="schema_ids"):
        m.general_matches([], schema_ids=5)


@pytest.mark.parametrize("call", [
    lambda x, tmp: save_memory(x, tmp / "m.json"),
    lambda x, tmp: memory_to_dict(x),
    lambda x, tmp: export_graphml(x, tmp / "g.graphml"),
    lambda x, tmp: chaining_graph(x),
    lambda x, tmp: plan(x, [], to_reward=True),
    lambda x, tmp: format_memory(x),
])
@pytest.mark.parametrize("not_a_memory", [None, {"schemas": []}, "memory.json"])
def test_something_that_is_not_a_memory_is_a_type_error_naming_it(call, not_a_memory, tmp_path):
    with pytest.raises(TypeError, match="expected a SchemaMemory") as info:
        call(not_a_memory, tmp_path)
    assert repr(not_a_memory) in str(info.value)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_tables_refuse_what_is_not_a_schema():
    with pytest.raises(TypeError, match="expected a Schema, got 3"):
        format_table([3])
    with pytest.raises(TypeError, match="iterable of Schema"):
        format_table(None)
    with pytest.raises(TypeError, match="expected a Schema"):
        format_schema("schema")


def test_load_memory_names_the_file_for_non_utf8_and_too_deep_json(tmp_path):
    path = tmp_path / "mem.json"
    save_memory(_memory_with_general()[0], path)
    path.write_bytes(b"\xff\xfe" + path.read_bytes())  # e.g. saved as UTF-16 by an editor
    with pytest.raises(SchemaFormatError, match="not UTF-8") as info:
        load_memory(path)
    assert "mem.json" in str(info.value)
    path.write_text("[" * 100_000)
    with pytest.raises(SchemaFormatError, match="nested too deeply") as info:
        load_memory(path)
    assert "mem.json" in str(info.value)


def _paths(x, p=()):
    yield p
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _paths(v, (*p, k))
    elif isinstance(x, list):
        for i, v in enumerate(x[:3]):
            yield from _paths(v, (*p, i))


def test_every_corrupted_field_of_a_saved_memory_is_a_schema_format_error():
    """Replace each value of a saved document (every key, the first items of every list)
    by values of the wrong kind: loading raises SchemaFormatError and nothing else."""
    doc = json.loads(json.dumps(memory_to_dict(_memory_with_general()[0])))
    others = []
    for path in list(_paths(doc))[1:]:
        for bad in (None, [], {}, "x", -1, [None], 1.5):
            d = copy.deepcopy(doc)
            t = d
            for k in path[:-1]:
                t = t[k]
            t[path[-1]] = bad
            try:
                memory_from_dict(d)
            except SchemaFormatError:
                pass
            except Exception as e:  # noqa: BLE001 - what the test looks for
                others.append(f"{path} = {bad!r}: {type(e).__name__}: {e}")
    assert not others, "\n".join(others[:10])


def _linked_memory_dict() -> dict:
    m, _ = _memory_with_general()
    m.record([obj("block", 12)], TargetAction({effector(12)}), [obj("block", 40), effector(12)])
    d = memory_to_dict(m)
    assert d["mirror_links"] and {s["origin"] for s in d["schemas"]} == {
        "experience", "generalised", "counter_example", "observation"}
    return d


def _schema(d: dict, origin: str) -> dict:
    return next(s for s in d["schemas"] if s["origin"] == origin)


@pytest.mark.parametrize(("mutate", "needle"), [
    (lambda d: _schema(d, "generalised").update(origin="experience"),
     "origin 'experience' for a general schema"),
    (lambda d: _schema(d, "experience").update(origin="generalised"),
     "origin 'generalised' for a specific schema"),
    (lambda d: _schema(d, "observation").update(origin="experience"),
     "for a perceptual schema"),
    (lambda d: _schema(d, "counter_example").update(counter_example_of=None),
     "with counter_example_of None"),
    (lambda d: _schema(d, "counter_example").update(
        counter_example_of=_schema(d, "counter_example")["id"]), "not a general schema"),
    (lambda d: _schema(d, "counter_example").update(
        counter_example_of=_schema(d, "experience")["id"]), "not a general schema"),
    (lambda d: _schema(d, "experience").update(examples=[_schema(d, "experience")["id"]]),
     "a specific schema with examples"),
    (lambda d: _schema(d, "observation")["pre"].append(["touching", "front"]),
     "touching()"),
    (lambda d: _schema(d, "experience")["post"][0].__setitem__(2, 99), "tried 99 times"),
    (lambda d: d["mirror_links"].append(list(d["mirror_links"][0])), "twice"),
])
def test_a_saved_memory_unlike_any_the_memory_makes_is_refused(mutate, needle):
    d = _linked_memory_dict()
    memory_from_dict(json.loads(json.dumps(d)))               # as saved: loads
    mutate(d)
    with pytest.raises(SchemaFormatError, match=re.escape(needle)):
        memory_from_dict(d)


@pytest.mark.parametrize(("lifted", "match"), [
    ([["presence", 0]], "staging lifted[0] is 'presence'; the curriculum lifts 'vision' first"),
    ([["vision", 1], ["vision", 2]], "staging lifted[1] is 'vision'; the curriculum lifts "
                                     "'objects' next"),
    ([["sentences", 1]], "staging lifted[0] is 'sentences'"),
    ([["vision", 5], ["objects", 3]], "staging lifted[1] step must be an integer >= 5, got 3"),
    ([["vision"]], r"staging lifted\[0\] must be \[constraint, step\]"),
    ("vision", "staging lifted must be a list"),
])
def test_a_saved_robot_lifts_only_in_the_curriculums_order(lifted, match):
    """A damaged or edited agent file's lifted constraints are refused unless they are the
    curriculum's, in its order, at steps that never go back (a robot never made to see
    presence was given its conditions; one 'vision' twice was at stage 3)."""
    from socialpoint.agents.staging import Staging, StagingConfig

    good = {"lifted": [["vision", 4], ["objects", 9]], "novel": [], "stage_start": 9}
    assert Staging.from_dict(good, StagingConfig()).stage == 3
    with pytest.raises(ValueError, match=match.replace("[", r"\[").replace("]", r"\]")
                       if "\\" not in match else match):
        Staging.from_dict({**good, "lifted": lifted}, StagingConfig())


def test_the_voice_refuses_one_string_and_contexts_it_never_records_in():
    from socialpoint.agents.voice import Voice

    v = Voice()
    with pytest.raises(ValueError, match="not one string: got 'give'"):
        v.hear("give")                               # would have heard 'g', 'i', 'v', 'e'
    v.hear(["give"])
    assert v.lexicon == ["give"]
    for read in (lambda: v.best("nonsense", reliability=3.0),
                 lambda: v.outcome("nonsense", ("give",)),
                 lambda: v.reliability("nonsense", ("give",))):
        with pytest.raises(ValueError, match="context must be one of .* got 'nonsense'"):
            read()
    assert v.best(None, reliability=3.0) == ()


@pytest.mark.parametrize(("last_stage", "slots", "ok"), [
    (7, 1, False), (7, 2, True), (6, 0, False), (6, 1, True), (5, 0, True)])
def test_a_robot_needs_the_word_slots_of_its_last_stage(last_stage, slots, ok):
    """A stage-7 robot says two words at once: with one slot it trained until sentences
    lifted and then crashed; now it is refused when built, naming both."""
    import numpy as np

    from socialpoint.agents.developmental import DevelopmentalAgent, DevelopmentalConfig
    from socialpoint.agents.staging import StagingConfig

    cfg = DevelopmentalConfig(staging=StagingConfig(last_stage=last_stage))
    build = lambda: DevelopmentalAgent(n_motor_fields=10, image_width=780,  # noqa: E731
                                       utterance_slots=slots,
                                       rng=np.random.Generator(np.random.PCG64(0)), config=cfg)
    if ok:
        build()
    else:
        with pytest.raises(ValueError, match=f"stage {last_stage} .* got {slots}"):
            build()



@pytest.mark.parametrize("bad", [True, 1.0, np.float64(1.0)])
@pytest.mark.parametrize("call", [
    lambda m, x: m[x],
    lambda m, x: m.goal_of(x),
    lambda m, x: m.counter_examples(x),
    lambda m, x: m.linked_schemas(x),
    lambda m, x: m.general_matches([], schema_ids=[x]),
])
def test_a_bool_or_a_float_is_not_a_schema_id(call, bad):
    m, _ = _memory_with_general()
    assert m[1].id == 1 and m[np.int64(1)].id == 1 and np.int64(1) in m
    # True == 1 and 1.0 == 1 as dict keys: they answered for schema 1
    assert bad not in m
    with pytest.raises(KeyError, match=re.escape(repr(bad))):
        call(m, bad)


@pytest.mark.parametrize("bad, exc", [
    ("effector 3", TypeError), (("effector", 3), TypeError), ([effector(3)], TypeError),
    (effector(Var("x")), ValueError),
])
def test_producers_refuse_what_is_not_a_ground_condition_as_general_producers_do(bad, exc):
    m, _ = _memory_with_general()
    assert [mt.schema.id for mt in m.producers(obj("block", 56))] == [4]
    # a string or tuple answered [] (nothing brings it about), a list "unhashable type"
    for call in (m.producers, m.general_producers):
        with pytest.raises(exc, match=re.escape(repr(bad))):
            call(bad)


@pytest.mark.parametrize("name, call", [
    ("to_reward", lambda m, x: m.plan([obj("block", 4)], to_reward=x)),
    ("to_reward", lambda m, x: plan(m, [obj("block", 4)], [touching()], to_reward=x)),
    ("motor_only", lambda m, x: m.best_for_goal([obj("block", 4)], [touching()], motor_only=x)),
    ("general", lambda m, x: m.best_for_goal([obj("block", 4)], [touching()], general=x)),
    ("general", lambda m, x: m.rewarding_matches([obj("block", 4)], general=x)),
])
@pytest.mark.parametrize("bad", ["no", "False", 1, None])
def test_flags_of_the_queries_are_bools_not_anything_truthy(name, call, bad):
    # to_reward="False" planned to reward; motor_only="no" kept only motor schemas
    m, _ = _memory_with_general()
    with pytest.raises(TypeError, match=f"{name} must be true or false, got {bad!r}"):
        call(m, bad)
    assert m.best_for_goal([obj("block", 4)], [touching()], motor_only=np.False_, general=np.True_)
    assert m.plan([obj("block", 4)], to_reward=np.True_) is not None


@pytest.mark.parametrize(("changes", "needle"), [
    ({"id": True}, "id must be a non-negative int, got True"),
    ({"id": -1}, "id must be a non-negative int, got -1"),
    ({"id": 1.0}, "id must be a non-negative int, got 1.0"),
    ({"id": np.int64(1)}, "id must be a non-negative int, got np.int64(1)"),
    ({"activations": 2.5}, "activations must be a non-negative int, got 2.5"),
    ({"activations": -1, "rewarded": -1}, "activations must be a non-negative int, got -1"),
    ({"rewarded": False}, "rewarded must be a non-negative int, got False"),
    ({"failures": -3}, "failures must be a non-negative int, got -3"),
    ({"failures": 0.5}, "failures must be a non-negative int, got 0.5"),
    ({"counter_example_of": True}, "counter_example_of must be a non-negative int, got True"),
    ({"counter_example_of": -2}, "counter_example_of must be a non-negative int, got -2"),
    ({"activations": 1, "rewarded": 2}, "bad counts activations=1 rewarded=2"),
])
def test_a_schema_built_by_hand_refuses_a_bad_id_or_count(changes, needle):
    """Schema(...) took id=True, id=-1 and any failures or (non-negative-compared) counts:
    it refuses them as PostConditionStats refuses its counts, naming the field."""
    from socialpoint.agents import Schema
    given = {"id": 0, "pre": frozenset(), "action": MotorAction(1), "activations": 2,
             "rewarded": 1, **changes}
    with pytest.raises(ValueError, match=re.escape(needle)):
        Schema(**given)


def test_a_schema_takes_plain_ints_and_the_memory_still_makes_them():
    from socialpoint.agents import Origin, Schema
    s = Schema(id=0, pre=frozenset(), action=MotorAction(1), activations=3, rewarded=3,
               failures=1, counter_example_of=7, origin=Origin.COUNTER_EXAMPLE)
    assert (s.id, s.activations, s.rewarded, s.failures, s.counter_example_of) == (0, 3, 3, 1, 7)
    m = SchemaMemory()
    r = m.record([], MotorAction(1), [effector(1)], reward=np.float64(1.0))
    assert r.schema.rewarded == 1 and m.record([], MotorAction(1), []).schema.activations == 2
