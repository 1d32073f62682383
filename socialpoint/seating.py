"""Who sits where at the table: the seat assignment of robots and humans, and the free seat
beside a robot (where a requester or a robot teacher sits). Plain arithmetic on the world's
config, no simulator: experiment files are checked with it without loading pybullet."""

from __future__ import annotations

from socialpoint.world.config import TableConfig, WorldConfig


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


__all__ = ["seat_beside", "table_seats"]
