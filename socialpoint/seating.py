"""Who sits where at the table: the seat assignment of robots and humans, and the free seat
beside a robot (where a requester or a robot teacher sits). Plain arithmetic on the world's
config, no simulator: experiment files are checked with it without loading pybullet."""

from __future__ import annotations

import math

import numpy as np

from socialpoint.world.camera import Camera
from socialpoint.world.config import CameraConfig, TableConfig, WorldConfig

#: Where a human sits: this far (m) outside the table edge.
HUMAN_OUTSET = 0.25
#: The height (m) of a seated human's torso.
TORSO_HEIGHT = 0.40


def seat_pose(table: TableConfig, seat: int, outset: float) -> tuple[np.ndarray, float]:
    """Position on the table plane and heading (towards the centre) of a seat.

    Args:
        table: The table.
        seat: Seat index.
        outset: Distance outside the table edge (m).

    Returns:
        (xy of shape (2,) in m, heading in rad).
    """
    ang = 2.0 * math.pi * seat / table.seats
    r = table.radius + outset
    return np.array([r * math.cos(ang), r * math.sin(ang)]), ang + math.pi


def body_centre(table: TableConfig, seat: int) -> np.ndarray:
    """World centre (m) of the part above the table of the torso of a human at ``seat``."""
    xy, _ = seat_pose(table, seat, HUMAN_OUTSET)
    return np.array([xy[0], xy[1], TORSO_HEIGHT / 4])


def sees_body_at(table: TableConfig, camera: CameraConfig, robot_seat: int,
                 human_seat: int) -> bool:
    """Whether the camera of a robot at ``robot_seat`` has the body of a human at
    ``human_seat`` in its view (its centre: what both vision backends go by)."""
    xy, heading = seat_pose(table, robot_seat, table.base_offset)
    cam = Camera(cfg=camera, base_xy=(xy[0], xy[1]), base_yaw=heading)
    return bool(cam.project(body_centre(table, human_seat)[None, :])[1][0])


def student_sees_caregiver(*, robots: int, humans: int, seats: int,
                           seating: tuple[int, ...] | None, camera: tuple[int, int]) -> bool:
    """:func:`sees_body_at` for the first robot (the student) and the first human (the
    caregiver) of a table given as plain numbers (an experiment file's), on the default
    table and a camera of ``camera`` (width, height) px."""
    robot_seats, human_seats = table_seats(robots=robots, humans=humans, seats=seats,
                                           seating=seating)
    return sees_body_at(TableConfig(seats=seats), CameraConfig(width=camera[0], height=camera[1]),
                        robot_seats[0], human_seats[0])


def table_seats(*, robots: int, humans: int, seats: int, seating: tuple[int, ...] | None = None
                ) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(robot seats, human seats) of a table of ``seats`` seats (``seating``: robots then
    humans; None: the env's default).

    Raises:
        ValueError: A seating that does not fit.
    """
    return WorldConfig(robots=robots, humans=humans, table=TableConfig(seats=seats),
                       seating=seating).seat_assignment()


def seat_beside(robots: tuple[int, ...], humans: tuple[int, ...], seats: int, index: int = 0
                ) -> int | None:
    """A free seat beside robot ``index`` of a table whose robots and humans sit at
    ``robots`` and ``humans`` (of ``seats`` seats): the next seat round the table, else the
    one before; None if both are taken."""
    mine = robots[index]
    taken = set(robots) | set(humans)
    return next((s for s in ((mine + 1) % seats, (mine - 1) % seats) if s not in taken), None)


__all__ = ["HUMAN_OUTSET", "TORSO_HEIGHT", "body_centre", "seat_beside", "seat_pose", "sees_body_at",
           "student_sees_caregiver", "table_seats"]
