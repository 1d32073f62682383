"""Visual fields: circles in the robot's own image, found as things are seen.

Paper §IV.F: the image is divided into circular *visual fields* of 10 px
radius. A new field is created whenever something is seen outside every
existing field, centred on it. Ids are ``0, 1, 2, ...`` in order of discovery.

Coordinates are pixels of the robot's own camera image, ``u`` to the right and
``v`` down. Lookups use a uniform grid hash with cell size equal to the radius,
so a query inspects at most the 3x3 cells around the pixel, whatever the number
of fields.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["VisualFields"]


def _check_coord(name: str, x: Any) -> float:
    if isinstance(x, (bool, str, bytes)):
        raise TypeError(f"{name} must be a number, got {x!r}")
    try:
        f = float(x)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {x!r} ({type(x).__name__})") from None
    if not math.isfinite(f):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return f


class VisualFields:
    """The set of visual fields discovered so far, with a spatial index.

    Args:
        radius: Field radius in pixels (default 10, as in the paper).

    Raises:
        ValueError: ``radius`` is not a positive finite number.

    Example:
        >>> vf = VisualFields()
        >>> vf.observe(100, 50)
        0
        >>> vf.field_of(105, 52), vf.field_of(200, 200)
        (0, None)
    """

    def __init__(self, radius: float = 10.0) -> None:
        r = _check_coord("radius", radius)
        if r <= 0:
            raise ValueError(f"radius must be positive, got {radius!r}")
        self._radius = r
        self._r2 = r * r
        self._centres: list[tuple[float, float]] = []
        self._grid: dict[tuple[int, int], list[int]] = {}
        self._min_cell = [0, 0]
        self._max_cell = [0, 0]

    # -- properties ---------------------------------------------------------

    @property
    def radius(self) -> float:
        """Field radius in pixels."""
        return self._radius

    def __len__(self) -> int:
        return len(self._centres)

    def __repr__(self) -> str:
        return f"VisualFields(radius={self._radius:g}, n={len(self)})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, VisualFields):
            return NotImplemented
        return self._radius == other._radius and self._centres == other._centres

    __hash__ = None  # type: ignore[assignment]  # mutable

    def centre(self, field_id: int) -> tuple[float, float]:
        """Centre ``(u, v)`` of field ``field_id``.

        Raises:
            KeyError: No such field.
        """
        if isinstance(field_id, bool) or not isinstance(field_id, int) or not (
            0 <= field_id < len(self._centres)
        ):
            raise KeyError(f"no visual field {field_id!r} (have {len(self._centres)})")
        return self._centres[field_id]

    def centres(self) -> list[tuple[float, float]]:
        """All centres, indexed by field id."""
        return list(self._centres)

    # -- queries ------------------------------------------------------------

    def _cell(self, u: float, v: float) -> tuple[int, int]:
        return (math.floor(u / self._radius), math.floor(v / self._radius))

    def field_of(self, u: float, v: float) -> int | None:
        """Id of the field containing pixel ``(u, v)``, or None.

        A pixel on the boundary (distance == radius) is inside. If several
        fields contain it, the one with the nearest centre wins (lowest id on a
        tie).
        """
        u = _check_coord("u", u)
        v = _check_coord("v", v)
        cu, cv = self._cell(u, v)
        best: int | None = None
        best_d = self._r2
        grid = self._grid
        centres = self._centres
        for du in (-1, 0, 1):
            for dv in (-1, 0, 1):
                ids = grid.get((cu + du, cv + dv))
                if not ids:
                    continue
                for i in ids:
                    x, y = centres[i]
                    d = (x - u) * (x - u) + (y - v) * (y - v)
                    if d < best_d or (d == best_d and (best is None or i < best)):
                        best, best_d = i, d
        return best

    def observe(self, u: float, v: float) -> int:
        """The field containing ``(u, v)``, creating one centred there if none.

        Returns:
            The field id (new ids are ``len(self)`` at creation time).
        """
        found = self.field_of(u, v)
        if found is not None:
            return found
        return self._add(float(u), float(v))

    def _add(self, u: float, v: float) -> int:
        i = len(self._centres)
        self._centres.append((u, v))
        cell = self._cell(u, v)
        self._grid.setdefault(cell, []).append(i)
        if i == 0:
            self._min_cell = [cell[0], cell[1]]
            self._max_cell = [cell[0], cell[1]]
        else:
            self._min_cell = [min(self._min_cell[0], cell[0]), min(self._min_cell[1], cell[1])]
            self._max_cell = [max(self._max_cell[0], cell[0]), max(self._max_cell[1], cell[1])]
        return i

    def nearest(self, u: float, v: float) -> int | None:
        """Id of the field whose centre is nearest ``(u, v)`` (any distance).

        Returns None only when there are no fields. Ties go to the lowest id.
        Searches grid rings outwards from the pixel's cell.
        """
        u = _check_coord("u", u)
        v = _check_coord("v", v)
        if not self._centres:
            return None
        cu, cv = self._cell(u, v)
        r = self._radius
        max_ring = max(
            abs(cu - self._min_cell[0]),
            abs(cu - self._max_cell[0]),
            abs(cv - self._min_cell[1]),
            abs(cv - self._max_cell[1]),
        )
        best: int | None = None
        best_d = math.inf
        grid = self._grid
        centres = self._centres
        for k in range(max_ring + 1):
            if k == 0:
                cells = [(cu, cv)]
            else:
                cells = [(cu + du, cv - k) for du in range(-k, k + 1)]
                cells += [(cu + du, cv + k) for du in range(-k, k + 1)]
                cells += [(cu - k, cv + dv) for dv in range(-k + 1, k)]
                cells += [(cu + k, cv + dv) for dv in range(-k + 1, k)]
            for cell in cells:
                ids = grid.get(cell)
                if not ids:
                    continue
                for i in ids:
                    x, y = centres[i]
                    d = (x - u) * (x - u) + (y - v) * (y - v)
                    if d < best_d or (d == best_d and best is not None and i < best):
                        best, best_d = i, d
            # every point in ring k+1 is at least k*r away from (u, v)
            if best is not None and best_d < (k * r) * (k * r):
                break
        return best

    # -- serialisation ------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``{"radius": r, "centres": [[u, v], ...]}``."""
        return {"radius": self._radius, "centres": [[u, v] for u, v in self._centres]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> VisualFields:
        """Rebuild from :meth:`to_dict` output, keeping ids.

        Raises:
            ValueError / TypeError: Malformed data (naming the bad entry).
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"visual fields must be a mapping, got {type(data).__name__}")
        if "radius" not in data or "centres" not in data:
            raise ValueError("visual fields need 'radius' and 'centres'")
        vf = cls(radius=data["radius"])
        centres = data["centres"]
        if not isinstance(centres, list):
            raise TypeError("visual fields 'centres' must be a list")
        for i, c in enumerate(centres):
            if not isinstance(c, (list, tuple)) or len(c) != 2:
                raise ValueError(f"visual field {i}: centre must be [u, v], got {c!r}")
            vf._add(_check_coord(f"field {i} u", c[0]), _check_coord(f"field {i} v", c[1]))
        return vf
