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
#: A seated human's torso (m): thickness (towards the table), width, height; it stands on
#: the floor-level plane of the table top, half of it above the table.
TORSO_SIZE = (0.18, 0.36, 0.40)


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
    return np.array([xy[0], xy[1], TORSO_SIZE[2] / 4])


def box_corners(centre: np.ndarray, size: tuple[float, float, float], yaw: float) -> np.ndarray:
    """The 8 corners (world, m; shape (8, 3)) of a box of full extents ``size`` (its own x,
    y, z) centred at ``centre`` and turned by ``yaw`` (rad) about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.asarray(size, dtype=np.float64) / 2
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    local = signs * half
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(centre, dtype=np.float64) + local @ rot.T


def torso_box(centre: np.ndarray, heading: float) -> np.ndarray:
    """The corners (shape (8, 3)) of the part above the table of a torso centred at
    ``centre`` (:func:`body_centre`) facing ``heading`` (rad): what a camera can see of it."""
    return box_corners(centre, (*TORSO_SIZE[:2], TORSO_SIZE[2] / 2), heading)


def body_box(table: TableConfig, seat: int) -> np.ndarray:
    """:func:`torso_box` of a human at ``seat``."""
    _, heading = seat_pose(table, seat, HUMAN_OUTSET)
    return torso_box(body_centre(table, seat), heading)


def sees_body_at(table: TableConfig, camera: CameraConfig, robot_seat: int,
                 human_seat: int) -> bool:
    """Whether the camera of a robot at ``robot_seat`` has the whole body of a human at
    ``human_seat`` in its view — its centre and every corner of the part above the table,
    what both vision backends go by (a body cut by the image's edge is not seen)."""
    xy, heading = seat_pose(table, robot_seat, table.base_offset)
    cam = Camera(cfg=camera, base_xy=(xy[0], xy[1]), base_yaw=heading)
    centre_seen = bool(cam.project(body_centre(table, human_seat)[None, :])[1][0])
    return centre_seen and cam.holds_whole(body_box(table, human_seat))


def sees_body_from(*, seats: int, camera: tuple[int, int], robot_seat: int,
                   human_seat: int) -> bool:
    """:func:`sees_body_at` on the default table of ``seats`` seats given as plain numbers
    (an experiment file's), through a camera of ``camera`` (width, height) px."""
    return sees_body_at(TableConfig(seats=seats), CameraConfig(width=camera[0], height=camera[1]),
                        robot_seat, human_seat)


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


__all__ = ["HUMAN_OUTSET", "TORSO_SIZE", "body_box", "body_centre", "box_corners", "seat_beside",
           "seat_pose", "sees_body_at", "sees_body_from", "table_seats", "torso_box"]
