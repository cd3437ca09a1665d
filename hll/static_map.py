"""Static-world memory: where past cycles saw things stay put, in the world frame.

SCE (:func:`hll.clustering.static_cluster_elimination`) forgets everything
between scan pairs: a person who stops forms static clusters and is deleted
like a wall.  :class:`StaticMap` keeps, on a coarse grid of world cells, in
how many cycles SCE's static clusters had a return or a centre there.  It
is fed only with static clusters *away from the tracked person*, so a
standing person never becomes part of it, and it answers one question:
was this place known static before (a chair leg), or is it free or unseen
(a person who has just stopped there)?

Poses are the simulator's off the robot and dead reckoning on it; the
look-up tolerance (``FollowConfig.static_tolerance``) allows for the drift
between the cycles that saw a place and the one that asks.
"""

from __future__ import annotations

from typing import Dict, Iterable, Set, Tuple

import numpy as np

Cell = Tuple[int, int]


class StaticMap:
    """Counts, per world cell, of the cycles that saw static returns there.

    Parameters
    ----------
    cell : float
        Cell size (m).
    min_cycles : int
        A cell seen static in at least this many cycles is known static.
    tolerance : float
        :meth:`known` looks this far (m) around a place: pose drift and the
        spread of a small object's centre between viewpoints.
    """

    def __init__(self, cell: float = 0.05, min_cycles: int = 2, tolerance: float = 0.1) -> None:
        if not (cell > 0 and tolerance >= 0 and min_cycles >= 1):
            raise ValueError("cell must be > 0, tolerance >= 0 and min_cycles >= 1")
        self.cell = float(cell)
        self.min_cycles = int(min_cycles)
        self.tolerance = float(tolerance)
        self.counts: Dict[Cell, int] = {}
        self.cycles = 0

    def cells(self, xy) -> Set[Cell]:
        """The cells of world points ``xy`` (..., 2)."""
        p = np.floor(np.asarray(xy, dtype=np.float64).reshape(-1, 2) / self.cell).astype(np.int64)
        return {(int(a), int(b)) for a, b in p}

    def add(self, points: Iterable) -> None:
        """One cycle's static world points (each cell counted once per call)."""
        cells: Set[Cell] = set()
        for xy in points:
            cells |= self.cells(xy)
        for c in cells:
            self.counts[c] = self.counts.get(c, 0) + 1
        self.cycles += 1

    def count(self, xy) -> int:
        """Most cycles that saw static returns within :attr:`tolerance` of ``xy`` (2,)."""
        i, j = (int(v) for v in np.floor(np.asarray(xy, dtype=np.float64) / self.cell))
        k = int(np.ceil(self.tolerance / self.cell))
        get = self.counts.get
        return max(get((i + a, j + b), 0) for a in range(-k, k + 1) for b in range(-k, k + 1))

    def known(self, xy) -> bool:
        """Whether the world place ``xy`` (2,) was seen static in ``min_cycles`` cycles."""
        return self.count(xy) >= self.min_cycles

    def known_points(self) -> np.ndarray:
        """World centres (n, 2) of the cells seen static in ``min_cycles`` cycles.

        The cells themselves, without :meth:`known`'s look-up tolerance: what
        :mod:`hll.avoid` steers round.
        """
        cells = [c for c, n in self.counts.items() if n >= self.min_cycles]
        return (np.asarray(cells, dtype=np.float64).reshape(-1, 2) + 0.5) * self.cell
