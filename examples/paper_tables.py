"""Rebuild the schema tables of Sheldon & Lee §V with the schema memory.

Run::

    python examples/paper_tables.py

Each section records the experiences the paper describes into a
:class:`~socialpoint.agents.SchemaMemory` and prints the resulting schemas in
the paper's table form. No simulator is involved.
"""

from __future__ import annotations

from socialpoint.agents import (
    MotorAction,
    SchemaMemory,
    TargetAction,
    effector,
    format_table,
    obj,
    touching,
)

#: Joint angles (radians) of a few motor fields, as printed in the paper.
BABBLE = MotorAction(17, joints=(0.69, 0.87, 0.0))
#: Motor fields that bring the end effector to visual fields 3, 5, 9 and 203.
REACH = {
    3: MotorAction(41, joints=(0.23, 0.43, 0.0)),
    5: MotorAction(52, joints=(0.35, 0.52, 0.0)),
    9: MotorAction(66, joints=(0.52, 0.61, 0.0)),
    203: MotorAction(288, joints=(1.57, 0.17, 0.35)),
}


def section(title: str, schemas, *, probabilities: bool = False) -> None:
    print(format_table(schemas, probabilities=probabilities, title=title))
    print()


def main() -> SchemaMemory:
    memory = SchemaMemory()

    # A. Motor babbling: vision constrained off, schemas with no context.
    for _ in range(10):
        memory.record([], BABBLE, [])
    section("V.A. Motor babbling", [memory.find([], BABBLE)])

    # B. Motor vision mapping: vision switched on; the effector's visual field
    # becomes a post-condition (not penalised for the 10 blind activations).
    for _ in range(3):
        memory.record([], BABBLE, [effector(7)])
    for field, motor in REACH.items():
        for _ in range(3):
            memory.record([], motor, [effector(field)])
    section("V.B. Motor vision mapping", [memory.find([], BABBLE)], probabilities=True)

    # C. Touching objects: a few examples in different positions.
    for field in (3, 5, 9):
        memory.record(
            [obj("block", field)],
            REACH[field],
            [obj("block", field), effector(field), touching()],
            reward=1.0,
        )
    section("V.C. Touching objects", [memory.find([obj("block", 3)], REACH[3])])
    general = memory.generalise()
    section("V.C. Touching objects, generalised", general)

    # D. Pointing counter-examples: the general touching schema is tried on a
    # far object; the arm reaches field 203 (pointing), no touch, and the
    # object ends up in field 56. A specific counter-example is created.
    far = [obj("block", 203)]
    result = memory.record(far, TargetAction({effector(203)}), [obj("block", 56), effector(203)])
    assert result.counter_example
    section("V.D. Pointing counter-examples", [result.schema])

    best_far = memory.best_for_goal(far, [effector(203)])
    best_near = memory.best_for_goal([obj("block", 77)], [touching()])
    print(f"For field 203 the memory now uses schema {best_far.schema.id} (the counter-example);")
    print(f"for field 77 it still uses schema {best_near.schema.id} (the general one, $x=77).")
    return memory


if __name__ == "__main__":
    main()
