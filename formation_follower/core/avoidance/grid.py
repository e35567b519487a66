"""A uniform grid of points in the horizontal plane: who is near whom, not all against
all. Square cells of side ``cell`` (m, world frame); a query reads the 3 x 3 around it."""

from __future__ import annotations

from collections.abc import Hashable, Iterator
from math import floor
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)


class UniformGrid(Generic[K]):
    """Keys by the cell of their position; ``cell`` (m): the largest radius :meth:`near` answers."""

    def __init__(self, cell: float) -> None:
        if not cell > 0.0:
            raise ValueError(f"grid cell {cell!r}: must be > 0")
        self.cell = cell
        self.cells: dict[tuple[int, int], list[K]] = {}

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return floor(x / self.cell), floor(y / self.cell)

    def insert(self, key: K, x: float, y: float) -> None:
        """Put ``key`` at (x, y), metres."""
        self.cells.setdefault(self._key(x, y), []).append(key)

    def near(self, x: float, y: float) -> Iterator[K]:
        """Every key within ``cell`` of (x, y) (and some farther), in insertion order per cell."""
        i, j = self._key(x, y)
        cells = self.cells
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                got = cells.get((i + di, j + dj))
                if got:
                    yield from got
