"""Navigable grid of a scene for a disc-shaped agent, and geodesic distances on it. Pure numpy.

A cell is free when a disc of the agent's radius centred on it lies on the walkable floor (rooms and
doorway gaps) and touches no obstacle footprint. Distances are 8-connected path lengths in metres.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

RectT = tuple[float, float, float, float]
SQRT2 = math.sqrt(2.0)


def disc_hits_rects(x: float, y: float, radius: float, rects: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which rectangles (N x 4: x0, y0, x1, y1) a disc at (x, y) overlaps (touching counts as free)."""
    if len(rects) == 0:
        return np.zeros(0, dtype=bool)
    dx = np.maximum(np.maximum(rects[:, 0] - x, x - rects[:, 2]), 0.0)
    dy = np.maximum(np.maximum(rects[:, 1] - y, y - rects[:, 3]), 0.0)
    return np.asarray(dx * dx + dy * dy < radius * radius - 1e-9)


@dataclass(frozen=True, eq=False)
class NavGrid:
    origin_x: float
    origin_y: float
    resolution: float
    free: NDArray[np.bool_]  # rows (y) x cols (x)

    @staticmethod
    def build(floor: Sequence[RectT], obstacles: Sequence[RectT], radius: float,
              resolution: float = 0.05) -> NavGrid:
        fl = np.asarray(floor, dtype=np.float64).reshape(-1, 4)
        ox, oy = float(fl[:, 0].min()), float(fl[:, 1].min())
        cols = math.ceil((fl[:, 2].max() - ox) / resolution)
        rows = math.ceil((fl[:, 3].max() - oy) / resolution)
        xs = ox + (np.arange(cols) + 0.5) * resolution
        ys = oy + (np.arange(rows) + 0.5) * resolution
        walkable = np.zeros((rows, cols), dtype=bool)
        for x0, y0, x1, y1 in fl:  # disc inside the floor: cell centre at least radius from its edges
            cx = (xs >= x0 - 1e-9) & (xs <= x1 + 1e-9)
            cy = (ys >= y0 - 1e-9) & (ys <= y1 + 1e-9)
            walkable[np.ix_(cy, cx)] = True
        free = walkable.copy()
        for x0, y0, x1, y1 in np.asarray(obstacles, dtype=np.float64).reshape(-1, 4):
            c0 = max(0, math.floor((x0 - radius - ox) / resolution))
            c1 = min(cols, math.ceil((x1 + radius - ox) / resolution) + 1)
            r0 = max(0, math.floor((y0 - radius - oy) / resolution))
            r1 = min(rows, math.ceil((y1 + radius - oy) / resolution) + 1)
            if c0 >= c1 or r0 >= r1:
                continue
            dx = np.maximum(np.maximum(x0 - xs[c0:c1], xs[c0:c1] - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - ys[r0:r1], ys[r0:r1] - y1), 0.0)
            hit = dy[:, None] ** 2 + dx[None, :] ** 2 < radius * radius - 1e-9
            free[r0:r1, c0:c1] &= ~hit
        return NavGrid(ox, oy, resolution, free)

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.free.shape[0]), int(self.free.shape[1]))

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return (math.floor((y - self.origin_y) / self.resolution),
                math.floor((x - self.origin_x) / self.resolution))

    def centre(self, row: int, col: int) -> tuple[float, float]:
        return (self.origin_x + (col + 0.5) * self.resolution, self.origin_y + (row + 0.5) * self.resolution)

    def centres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        rows, cols = self.shape
        xs = self.origin_x + (np.arange(cols, dtype=np.float64) + 0.5) * self.resolution
        ys = self.origin_y + (np.arange(rows, dtype=np.float64) + 0.5) * self.resolution
        return xs, ys

    def nearest_free(self, x: float, y: float, max_distance: float = 0.5) -> tuple[int, int] | None:
        """The free cell nearest to (x, y), within ``max_distance``."""
        r, c = self.cell(x, y)
        rows, cols = self.shape
        reach = math.ceil(max_distance / self.resolution)
        r0, r1, c0, c1 = max(0, r - reach), min(rows, r + reach + 1), max(0, c - reach), min(cols, c + reach + 1)
        if r0 >= r1 or c0 >= c1:
            return None
        window = self.free[r0:r1, c0:c1]
        if not window.any():
            return None
        xs, ys = self.centres()
        d2 = (ys[r0:r1, None] - y) ** 2 + (xs[None, c0:c1] - x) ** 2
        d2 = np.where(window, d2, np.inf)
        k = int(np.argmin(d2))
        if not math.isfinite(float(d2.flat[k])) or d2.flat[k] > max_distance ** 2:
            return None
        return (r0 + k // window.shape[1], c0 + k % window.shape[1])

    def near_rects(self, rects: Sequence[RectT], within: float) -> NDArray[np.bool_]:
        """Free cells whose centre is within ``within`` (horizontally) of any rectangle."""
        xs, ys = self.centres()
        rows, cols = self.shape
        mask = np.zeros(self.shape, dtype=bool)
        res = self.resolution
        for x0, y0, x1, y1 in rects:
            c0 = max(0, math.floor((x0 - within - self.origin_x) / res))
            c1 = min(cols, math.ceil((x1 + within - self.origin_x) / res) + 1)
            r0 = max(0, math.floor((y0 - within - self.origin_y) / res))
            r1 = min(rows, math.ceil((y1 + within - self.origin_y) / res) + 1)
            if c0 >= c1 or r0 >= r1:
                continue
            dx = np.maximum(np.maximum(x0 - xs[c0:c1], xs[c0:c1] - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - ys[r0:r1], ys[r0:r1] - y1), 0.0)
            mask[r0:r1, c0:c1] |= dy[:, None] ** 2 + dx[None, :] ** 2 <= within * within
        return mask & self.free

    def distances(self, start: tuple[int, int], targets: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
        """Dijkstra from ``start`` over free cells; stops early once every target cell is settled or the
        nearest target is reached (``targets`` given)."""
        rows, cols = self.shape
        dist = np.full(rows * cols, np.inf)
        free = self.free.ravel()
        s = start[0] * cols + start[1]
        if not free[s]:
            return dist.reshape(rows, cols)
        goal = None if targets is None else targets.ravel()
        dist[s] = 0.0
        heap: list[tuple[float, int]] = [(0.0, s)]
        steps = ((-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
                 (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2))
        done = np.zeros(rows * cols, dtype=bool)
        while heap:
            d, k = heapq.heappop(heap)
            if done[k]:
                continue
            done[k] = True
            if goal is not None and goal[k]:
                break
            r, c = divmod(k, cols)
            for dr, dc, w in steps:
                rr, cc = r + dr, c + dc
                if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                n = rr * cols + cc
                if not free[n] or done[n]:
                    continue
                if dr and dc and not (free[r * cols + cc] and free[rr * cols + c]):
                    continue  # no corner cutting
                nd = d + w
                if nd < dist[n]:
                    dist[n] = nd
                    heapq.heappush(heap, (nd, n))
        metres: NDArray[np.float64] = (dist * self.resolution).reshape(rows, cols)
        return metres

    def geodesic(self, x: float, y: float, targets: NDArray[np.bool_]) -> float:
        """Shortest path length (metres) from (x, y) to the nearest target cell; ``inf`` if none is reachable."""
        if not targets.any():
            return math.inf
        start = self.nearest_free(x, y)
        if start is None:
            return math.inf
        d = self.distances(start, targets)
        best = float(np.min(np.where(targets, d, np.inf)))
        if not math.isfinite(best):
            return math.inf
        sx, sy = self.centre(*start)
        return best + math.hypot(sx - x, sy - y)

    def reachable(self, start: tuple[int, int]) -> NDArray[np.bool_]:
        """Free cells connected to ``start`` (8-connected flood fill, vectorised)."""
        reach = np.zeros(self.shape, dtype=bool)
        if not self.free[start]:
            return reach
        reach[start] = True
        while True:
            grown = reach.copy()
            grown[1:, :] |= reach[:-1, :]
            grown[:-1, :] |= reach[1:, :]
            grown[:, 1:] |= grown[:, :-1]
            grown[:, :-1] |= grown[:, 1:]
            grown &= self.free
            if np.array_equal(grown, reach):
                return reach
            reach = grown
