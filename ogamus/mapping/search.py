"""A* on a boolean grid: 8-connected with octile costs (no corner cutting) or 4-connected.

The goal is a set of cells (a mask or an iterable), e.g. every traversable cell within reach of an
object. Before searching, the 4-connected component of the start is computed (OpenCV, well under a
millisecond): when no goal cell lies in it, the answer is None at once instead of after flooding
the whole grid. Diagonal steps need both orthogonal neighbours free, so 8-connected reachability
equals 4-connected reachability and the pre-check is exact.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from ogamus.mapping.errors import MappingError

Cell = tuple[int, int]  # (row, col)

SQRT2 = math.sqrt(2.0)
_TIE_BREAK = 1.0 + 1e-3  # prefer deeper nodes among equal f: far fewer expansions on open floor


def astar(
    traversable: NDArray[np.bool_],
    start: Cell,
    goals: NDArray[np.bool_] | Iterable[Cell],
    *,
    diagonal: bool = True,
    max_expansions: int | None = None,
    weight: float = 1.0,
) -> list[Cell] | None:
    """Shortest path of cells from ``start`` to the nearest goal cell, both included; None if none.

    ``traversable[r, c]`` says whether the path may enter cell (r, c). The start itself need not be
    traversable (the agent may stand in an obstacle's inflation); goal cells must be. ``goals`` is a
    boolean mask of the grid's shape or an iterable of (row, col) cells (off-grid cells are ignored).
    ``max_expansions`` bounds the search; when reached, the answer is None. ``weight`` > 1 inflates
    the heuristic (weighted A*): far fewer expansions behind long walls, paths at most ``weight``
    times the shortest.
    """
    if not (math.isfinite(weight) and weight >= 1.0):
        raise MappingError(f"heuristic weight must be a finite number >= 1, got {weight!r}")
    grid = np.asarray(traversable)
    if grid.ndim != 2 or grid.dtype != np.bool_:
        raise MappingError(f"traversable must be a 2-D bool array, got {grid.dtype} with shape {grid.shape}")
    rows, cols = grid.shape
    sr, sc = int(start[0]), int(start[1])
    if not (0 <= sr < rows and 0 <= sc < cols):
        raise MappingError(f"start cell {start!r} is off the {rows} x {cols} grid")
    goal_mask = _goal_mask(goals, grid.shape)
    if goal_mask[sr, sc]:
        return [(sr, sc)]
    passable = grid.copy()
    passable[sr, sc] = True
    goal_mask &= grid
    if not goal_mask.any():
        return None
    goal_mask &= _component_of(passable, (sr, sc))
    if not goal_mask.any():
        return None

    goal_rows = np.flatnonzero(goal_mask.any(axis=1))
    goal_cols = np.flatnonzero(goal_mask.any(axis=0))
    # padded by one cell so neighbour lookups need no bounds checks; heuristic works in padded coords
    g_r0, g_r1 = int(goal_rows[0]) + 1, int(goal_rows[-1]) + 1
    g_c0, g_c1 = int(goal_cols[0]) + 1, int(goal_cols[-1]) + 1
    width = cols + 2
    padded = np.zeros((rows + 2, width), np.uint8)
    padded[1:-1, 1:-1] = passable
    open_cells = padded.tobytes()
    padded[1:-1, 1:-1] = goal_mask
    goal_cells = padded.tobytes()

    # (offset, row step, column step) of each orthogonal neighbour
    orthogonal = ((-width, -1, 0), (width, 1, 0), (-1, 0, -1), (1, 0, 1))
    # each diagonal with its steps and the two orthogonal offsets that must be free for it (no corner cutting)
    diagonals = (
        (-width - 1, -1, -1, -width, -1), (-width + 1, -1, 1, -width, 1),
        (width - 1, 1, -1, width, -1), (width + 1, 1, 1, width, 1),
    ) if diagonal else ()

    scale = weight * _TIE_BREAK
    # the heuristic's row and column distances to the goals' bounding box, per padded row and column: the
    # octile estimate below is then a few operations inline, the same ones (in the same order) per cell
    row_gap = [g_r0 - r if r < g_r0 else (r - g_r1 if r > g_r1 else 0) for r in range(rows + 2)]
    col_gap = [g_c0 - c if c < g_c0 else (c - g_c1 if c > g_c1 else 0) for c in range(width)]
    octile = SQRT2 - 2.0

    def heuristic(r: int, c: int) -> float:
        dr, dc = row_gap[r], col_gap[c]
        if not diagonal:
            return float(dr + dc) * scale
        return (dr + dc + octile * min(dr, dc)) * scale

    start_index = (sr + 1) * width + sc + 1
    cost: dict[int, float] = {start_index: 0.0}
    parent: dict[int, int] = {start_index: -1}
    closed = bytearray(len(open_cells))
    frontier: list[tuple[float, int]] = [(heuristic(sr + 1, sc + 1), start_index)]
    expansions = 0
    push, pop = heapq.heappush, heapq.heappop
    inf = math.inf
    while frontier:
        _, index = pop(frontier)
        if closed[index]:
            continue
        if goal_cells[index]:
            return _trace(parent, index, width)
        closed[index] = 1
        expansions += 1
        if max_expansions is not None and expansions > max_expansions:
            return None
        base = cost[index]
        r, c = divmod(index, width)
        for offset, step_r, step_c in orthogonal:
            nxt = index + offset
            if open_cells[nxt] and not closed[nxt]:
                new_cost = base + 1.0
                if new_cost < cost.get(nxt, inf):
                    cost[nxt] = new_cost
                    parent[nxt] = index
                    dr, dc = row_gap[r + step_r], col_gap[c + step_c]
                    h = (dr + dc + octile * (dr if dr < dc else dc)) * scale if diagonal else float(dr + dc) * scale
                    push(frontier, (new_cost + h, nxt))
        for offset, step_r, step_c, side_a, side_b in diagonals:
            nxt = index + offset
            if open_cells[nxt] and not closed[nxt] and open_cells[index + side_a] and open_cells[index + side_b]:
                new_cost = base + SQRT2
                if new_cost < cost.get(nxt, inf):
                    cost[nxt] = new_cost
                    parent[nxt] = index
                    dr, dc = row_gap[r + step_r], col_gap[c + step_c]
                    push(frontier, (new_cost + (dr + dc + octile * (dr if dr < dc else dc)) * scale, nxt))
    return None


def path_length(path: list[Cell]) -> float:
    """Length of a cell path in cells (1 per orthogonal step, sqrt 2 per diagonal one)."""
    total = 0.0
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        total += SQRT2 if r0 != r1 and c0 != c1 else 1.0
    return total


def reachable_mask(traversable: NDArray[np.bool_], start: Cell) -> NDArray[np.bool_]:
    """Cells reachable from ``start`` over traversable cells (the start itself always counts)."""
    grid = np.asarray(traversable)
    if grid.ndim != 2 or grid.dtype != np.bool_:
        raise MappingError(f"traversable must be a 2-D bool array, got {grid.dtype} with shape {grid.shape}")
    rows, cols = grid.shape
    if not (0 <= start[0] < rows and 0 <= start[1] < cols):
        raise MappingError(f"start cell {start!r} is off the {rows} x {cols} grid")
    passable = grid.copy()
    passable[start[0], start[1]] = True
    return _component_of(passable, (int(start[0]), int(start[1])))


def _component_of(passable: NDArray[np.bool_], cell: Cell) -> NDArray[np.bool_]:
    """The 4-connected component of the passable ``cell``: a flood fill from it (a tenth of the time that
    labelling every component of the grid took; the same cells, a component being what it is)."""
    import cv2  # local: OpenCV only when planning

    image = passable.astype(np.uint8)
    cv2.floodFill(image, None, (int(cell[1]), int(cell[0])), 2, 0, 0, 4)  # 4: four-connected
    result: NDArray[np.bool_] = image == 2
    return result


def _goal_mask(goals: NDArray[np.bool_] | Iterable[Cell], shape: tuple[int, ...]) -> NDArray[np.bool_]:
    if isinstance(goals, np.ndarray):
        if goals.shape != shape or goals.dtype != np.bool_:
            raise MappingError(
                f"a goal mask must be a bool array of the grid's shape {shape}, got {goals.dtype} {goals.shape}"
            )
        return goals.copy()
    mask = np.zeros(shape, np.bool_)
    for cell in goals:
        r, c = int(cell[0]), int(cell[1])
        if 0 <= r < shape[0] and 0 <= c < shape[1]:
            mask[r, c] = True
    return mask


def _trace(parent: dict[int, int], index: int, width: int) -> list[Cell]:
    path: list[Cell] = []
    while index != -1:
        r, c = divmod(index, width)
        path.append((r - 1, c - 1))
        index = parent[index]
    path.reverse()
    return path
