"""Learning: schema memory, developmental controller and policies.

Nothing in this package imports pybullet: agents see only their observations.

The schema memory (paper §IV-V) is plain Python on numpy and networkx::

    from socialpoint.agents import SchemaMemory, MotorAction, effector, obj, touching

    memory = SchemaMemory()
    memory.record([], MotorAction(12), [effector(3)])
    memory.record([obj("block", 3)], MotorAction(12), [obj("block", 3), effector(3), touching()])

See ``docs/schema_memory.md``.
"""

from socialpoint.agents.actions import Action, MotorAction, TargetAction
from socialpoint.agents.conditions import (
    CONDITION_KINDS,
    SENSORS,
    BindingError,
    Condition,
    StateIndex,
    UnboundVariableError,
    UnknownVariableError,
    Value,
    Var,
    as_condition_set,
    attending,
    binding_sort_key,
    effector,
    hand,
    heard,
    match,
    normalise_state,
    obj,
    other_effector,
    present,
    touching,
    unify,
)
from socialpoint.agents.memory import WORLD_KINDS, Match, RecordResult, SchemaMemory, world_change
from socialpoint.agents.persistence import (
    FORMAT_VERSION,
    SchemaFormatError,
    export_graphml,
    load_memory,
    memory_from_dict,
    memory_to_dict,
    save_memory,
)
from socialpoint.agents.planning import MAX_PLAN_DEPTH, Plan, PlanStep, chaining_graph, plan
from socialpoint.agents.schema import Origin, PostConditionStats, Schema
from socialpoint.agents.tables import format_memory, format_schema, format_table
from socialpoint.agents.visual_fields import VisualFields

__all__ = [
    "CONDITION_KINDS",
    "FORMAT_VERSION",
    "MAX_PLAN_DEPTH",
    "SENSORS",
    "WORLD_KINDS",
    "Action",
    "BindingError",
    "Condition",
    "Match",
    "MotorAction",
    "Origin",
    "Plan",
    "PlanStep",
    "PostConditionStats",
    "RecordResult",
    "Schema",
    "SchemaFormatError",
    "SchemaMemory",
    "StateIndex",
    "TargetAction",
    "UnboundVariableError",
    "UnknownVariableError",
    "Value",
    "Var",
    "VisualFields",
    "as_condition_set",
    "attending",
    "binding_sort_key",
    "chaining_graph",
    "effector",
    "export_graphml",
    "format_memory",
    "format_schema",
    "format_table",
    "hand",
    "heard",
    "load_memory",
    "match",
    "memory_from_dict",
    "memory_to_dict",
    "normalise_state",
    "obj",
    "other_effector",
    "plan",
    "present",
    "save_memory",
    "touching",
    "unify",
    "world_change",
]
