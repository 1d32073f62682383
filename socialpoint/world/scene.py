"""The table, the seats and the objects, and the seeded scenario that places them.

World frame: metres, z up, table top at z = 0, table centred on the origin.
Seat k sits at angle 2πk / seats; a participant at a seat faces the centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialpoint.seating import seat_pose  # noqa: F401  (the seats' geometry, re-exported)
from socialpoint.world.config import ObjectsConfig, TableConfig
from socialpoint.world.sim import GROUP_FINGER, GROUP_OBJECT, GROUP_STATIC, Sim

#: Colours (RGBA). Cameras tell kinds and owners apart by hue (see vision.py).
TABLE_RGBA = (0.62, 0.62, 0.60, 1.0)
FLOOR_RGBA = (0.22, 0.22, 0.25, 1.0)
BODY_RGBA = (0.40, 0.38, 0.42, 1.0)
KIND_RGBA = {"block": (0.85, 0.12, 0.10, 1.0), "ball": (0.12, 0.25, 0.85, 1.0),
             "cylinder": (0.55, 0.85, 0.10, 1.0), "disc": (0.50, 0.15, 0.95, 1.0)}
HAND_RGBA = (0.15, 0.70, 0.20, 1.0)
#: A human's body and face on a table that shows presence (``WorldConfig.presence_cues``):
#: hues the other colours leave free (OpenCV hue 166 and 77 of 180).
BODY_CUE_RGBA = (0.85, 0.10, 0.45, 1.0)
FACE_RGBA = (0.10, 0.85, 0.525, 1.0)
FINGER_RGBA = ((0.95, 0.85, 0.10, 1.0), (0.85, 0.15, 0.80, 1.0),
               (0.10, 0.80, 0.85, 1.0), (1.00, 0.55, 0.05, 1.0))
OBJECT_KINDS = ("block", "ball", "cylinder", "disc")
#: A disc's diameter and height, in object sizes: as wide as the others (the world's reach
#: margins assume so), half as high.
DISC_DIAMETER, DISC_HEIGHT = 1.0, 0.5
#: Nominal friction coefficients of an object: lateral, rolling, spinning (object
#: dynamics noise scales all three by one factor per object and episode).
OBJECT_FRICTION = (0.6, 0.01, 0.002)


def _shape(kind: str, size: float) -> tuple[str, tuple[float, ...]]:
    """The pybullet shape and its size of an object of ``kind`` (``Sim.add_body``'s)."""
    if kind == "block":
        return "box", (size, size, size)
    if kind == "ball":
        return "sphere", (size / 2,)
    if kind == "cylinder":
        return "cylinder", (size / 2, size)
    if kind == "disc":
        return "cylinder", (DISC_DIAMETER * size / 2, DISC_HEIGHT * size)
    raise ValueError(f"unknown object kind {kind!r}; choose from {OBJECT_KINDS}")


@dataclass
class TableObject:
    """An object on the table.

    Attributes:
        name: Stable name, e.g. ``"block_0"``.
        kind: ``"block"``, ``"ball"``, ``"cylinder"`` or ``"disc"``.
        body: pybullet body id.
        mass: Its mass this episode (kg) (ground truth; varies with object-dynamics noise).
        friction: Its lateral friction coefficient this episode (ground truth; its rolling
            and spinning friction are scaled by the same factor).
    """

    name: str
    kind: str
    body: int
    mass: float = 0.0
    friction: float = OBJECT_FRICTION[0]


class Scene:
    """Builds the table and the objects in a simulation.

    Args:
        sim: The pybullet facade.
        table: Table geometry.
        objects: Which objects to create.
    """

    def __init__(self, *, sim: Sim, table: TableConfig, objects: ObjectsConfig) -> None:
        self.sim = sim
        self.table = table
        self.objects_cfg = objects
        self.objects: list[TableObject] = []
        self.table_body = -1

    def build(self) -> None:
        """Create floor, table and objects (objects parked under the table until placed)."""
        sim = self.sim
        sim.add_body("box", (4.0, 4.0, 0.02), position=(0.0, 0.0, -0.76), rgba=FLOOR_RGBA,
                     group=GROUP_STATIC, mask=GROUP_OBJECT)
        self.table_body = sim.add_body(
            "cylinder", (self.table.radius, 0.04), position=(0.0, 0.0, -0.02), rgba=TABLE_RGBA,
            group=GROUP_STATIC, mask=GROUP_OBJECT | GROUP_FINGER, friction=0.5)
        self.objects = []
        size = self.objects_cfg.size
        for kind, count in self.objects_cfg.counts():
            for i in range(count):
                shape = _shape(kind, size)
                body = sim.add_body(shape[0], shape[1],
                                    position=(0.0, 0.0, -0.5 - 0.1 * len(self.objects)),
                                    rgba=KIND_RGBA[kind], mass=self.objects_cfg.mass,
                                    group=GROUP_OBJECT,
                                    mask=GROUP_STATIC | GROUP_OBJECT | GROUP_FINGER,
                                    friction=OBJECT_FRICTION[0])
                # Rolling/spinning friction and damping so pushed objects stop, not roll away.
                sim.set_dynamics(body, rollingFriction=OBJECT_FRICTION[1],
                                 spinningFriction=OBJECT_FRICTION[2],
                                 linearDamping=0.4, angularDamping=0.4)
                self.objects.append(TableObject(f"{kind}_{i}", kind, body,
                                                mass=self.objects_cfg.mass))

    def vary_dynamics(self, rng: np.random.Generator, *, friction_spread: float,
                      mass_spread: float) -> None:
        """Scale every object's friction and mass by factors drawn uniformly from
        [1 - spread, 1 + spread] (one draw for the episode; call right after :meth:`build`).

        Args:
            rng: The episode's object-dynamics generator.
            friction_spread: Relative spread of the friction coefficients.
            mass_spread: Relative spread of the masses.
        """
        u = rng.uniform(-1.0, 1.0, size=(len(self.objects), 2))
        factors = 1.0 + u * np.array([friction_spread, mass_spread])
        lateral, rolling, spinning = OBJECT_FRICTION
        for obj, (f, m) in zip(self.objects, factors, strict=True):
            obj.friction = float(lateral * f)
            obj.mass = float(self.objects_cfg.mass * m)
            self.sim.set_dynamics(obj.body, mass=obj.mass, lateralFriction=obj.friction,
                                  rollingFriction=float(rolling * f),
                                  spinningFriction=float(spinning * f))

    def rest_height(self, obj: TableObject) -> float:
        """Height of an object's centre when it rests on the table (m)."""
        size = self.objects_cfg.size
        return (DISC_HEIGHT * size if obj.kind == "disc" else size) / 2.0

    def place(self, obj: TableObject, xy: np.ndarray, yaw: float = 0.0) -> None:
        """Put an object at rest on the table at ``xy`` (m) with heading ``yaw`` (rad)."""
        orn = self.sim.quaternion_from_euler((0.0, 0.0, yaw))
        self.sim.move_body(obj.body, (float(xy[0]), float(xy[1]), self.rest_height(obj)), orn)

    def position(self, obj: TableObject) -> np.ndarray:
        """World position of an object's centre (m)."""
        return self.sim.base_pose(obj.body)[0]

    def on_table(self, xy: np.ndarray, margin: float) -> bool:
        """Whether a point lies on the table top at least ``margin`` m from its edge."""
        return float(np.hypot(xy[0], xy[1])) <= self.table.radius - margin
