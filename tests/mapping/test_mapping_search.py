import heapq
import itertools
import math

import numpy as np
import pytest

from ogamus.mapping import MappingError, astar, path_length, reachable_mask


def dijkstra_cost(trav: np.ndarray, start: tuple[int, int], goal: np.ndarray, diagonal: bool = True) -> float:
    """Reference shortest cost with the same move rules (no corner cutting), written the slow way."""
    rows, cols = trav.shape
    moves = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)]
    if diagonal:
        moves += [(dr, dc, math.sqrt(2.0)) for dr in (-1, 1) for dc in (-1, 1)]
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        cost, (r, c) = heapq.heappop(heap)
        if cost > best[(r, c)]:
            continue
        if goal[r, c]:
            return cost
        for dr, dc, step in moves:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or not trav[nr, nc]:
                continue
            if dr and dc and not (trav[r + dr, c] and trav[r, c + dc]):
                continue
            if cost + step < best.get((nr, nc), math.inf):
                best[(nr, nc)] = cost + step
                heapq.heappush(heap, (cost + step, (nr, nc)))
    return math.inf


def check_path(trav: np.ndarray, path: list[tuple[int, int]], diagonal: bool = True) -> None:
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        assert max(abs(r1 - r0), abs(c1 - c0)) == 1, "steps go to neighbouring cells"
        if not diagonal:
            assert abs(r1 - r0) + abs(c1 - c0) == 1
        assert trav[r1, c1]
        if r0 != r1 and c0 != c1:
            assert trav[r0, c1] and trav[r1, c0], "no corner cutting"


def test_open_grid_path_is_straight_and_optimal() -> None:
    trav = np.ones((50, 60), bool)
    path = astar(trav, (10, 5), [(30, 50)])
    assert path is not None and path[0] == (10, 5) and path[-1] == (30, 50)
    check_path(trav, path)
    # octile distance: 20 diagonal + 25 straight
    assert path_length(path) == pytest.approx(20 * math.sqrt(2) + 25)


def test_path_goes_around_a_wall_and_none_when_sealed() -> None:
    trav = np.ones((30, 30), bool)
    trav[0:25, 15] = False
    path = astar(trav, (5, 5), [(5, 25)])
    assert path is not None
    check_path(trav, path)
    assert any(r >= 25 for r, _ in path)
    trav[25:, 15] = False
    assert astar(trav, (5, 5), [(5, 25)]) is None


def test_goal_set_reaches_the_nearest_member() -> None:
    trav = np.ones((40, 40), bool)
    goals = np.zeros_like(trav)
    goals[20, 35] = True
    goals[20, 8] = True
    path = astar(trav, (20, 20), goals)
    assert path is not None and path[-1] == (20, 8)
    assert astar(trav, (20, 20), [(20, 20), (0, 0)]) == [(20, 20)]


def test_diagonal_squeeze_between_two_blocked_cells_is_refused() -> None:
    trav = np.ones((3, 3), bool)
    trav[0, 1] = trav[1, 0] = False
    trav[0, 2] = trav[1, 2] = trav[2, 0] = trav[2, 1] = trav[2, 2] = False
    # (1, 1) -> (0, 0) would cut between (0, 1) and (1, 0)
    assert astar(trav, (1, 1), [(0, 0)]) is None


def test_start_may_be_blocked_but_goal_cells_must_be_traversable() -> None:
    trav = np.ones((10, 10), bool)
    trav[5, 5] = False
    path = astar(trav, (5, 5), [(5, 8)])
    assert path is not None and path[0] == (5, 5)
    trav[2, 2] = False
    assert astar(trav, (8, 8), [(2, 2)]) is None
    assert astar(trav, (8, 8), [(2, 2), (100, 100)]) is None  # off-grid goals ignored


def test_four_connected_paths_use_orthogonal_steps() -> None:
    trav = np.ones((20, 20), bool)
    path = astar(trav, (2, 2), [(12, 9)], diagonal=False)
    assert path is not None
    check_path(trav, path, diagonal=False)
    assert len(path) - 1 == 17


@pytest.mark.parametrize("seed", range(12))
def test_costs_match_a_reference_dijkstra_on_random_grids(seed: int) -> None:
    rng = np.random.default_rng(seed)
    trav = rng.random((25, 25)) > 0.3
    trav[0, 0] = True
    goal = np.zeros_like(trav)
    goal[rng.integers(0, 25, 3), rng.integers(0, 25, 3)] = True
    for diagonal in (True, False):
        expected = dijkstra_cost(trav, (0, 0), goal & trav, diagonal)
        path = astar(trav, (0, 0), goal, diagonal=diagonal)
        if math.isinf(expected):
            assert path is None
        else:
            assert path is not None
            check_path(trav, path, diagonal)
            assert path_length(path) == pytest.approx(expected, abs=1e-2)  # tie-break may cost <= 0.1 %


def test_weighted_search_stays_within_its_bound() -> None:
    rng = np.random.default_rng(5)
    trav = rng.random((40, 40)) > 0.25
    trav[0, 0] = trav[39, 39] = True
    exact = astar(trav, (0, 0), [(39, 39)])
    assert exact is not None
    weighted = astar(trav, (0, 0), [(39, 39)], weight=2.0)
    assert weighted is not None
    assert path_length(exact) <= path_length(weighted) <= 2.0 * path_length(exact) + 1e-9


def test_bad_inputs_raise() -> None:
    trav = np.ones((5, 5), bool)
    with pytest.raises(MappingError, match="off the"):
        astar(trav, (9, 0), [(1, 1)])
    with pytest.raises(MappingError, match="bool"):
        astar(np.ones((5, 5), np.uint8), (0, 0), [(1, 1)])
    with pytest.raises(MappingError, match="shape"):
        astar(trav, (0, 0), np.ones((4, 4), bool))
    with pytest.raises(MappingError, match="weight"):
        astar(trav, (0, 0), [(1, 1)], weight=0.5)


def test_expansion_budget_and_reachability() -> None:
    trav = np.ones((60, 60), bool)
    trav[5:, 30] = False
    assert astar(trav, (59, 0), [(59, 59)], max_expansions=10) is None
    assert astar(trav, (59, 0), [(59, 59)]) is not None
    reach = reachable_mask(trav, (0, 0))
    assert reach[59, 59] and not reach[10, 30]
    trav[:5, 30] = False
    assert not reachable_mask(trav, (0, 0))[0, 59]


def reference_component(trav: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Cells 4-connected to ``start`` over traversable ones (the start counts), by breadth-first search."""
    seen = np.zeros_like(trav)
    seen[start] = True
    queue = [start]
    while queue:
        r, c = queue.pop()
        for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= nr < trav.shape[0] and 0 <= nc < trav.shape[1] and trav[nr, nc] and not seen[nr, nc]:
                seen[nr, nc] = True
                queue.append((nr, nc))
    return seen


def reference_astar(trav: np.ndarray, start: tuple[int, int], goal: np.ndarray, diagonal: bool,
                    weight: float) -> list[tuple[int, int]] | None:
    """``astar``'s documented rule the plain way: goals cut to the start's component, the octile distance to
    their bounding box times ``weight * (1 + 1e-3)``, ties of f broken by (row, column)."""
    if goal[start]:
        return [start]
    goal = goal & trav & reference_component(trav, start)
    if not goal.any():
        return None
    rows, cols = np.flatnonzero(goal.any(axis=1)), np.flatnonzero(goal.any(axis=0))
    scale = weight * (1.0 + 1e-3)

    def h(r: int, c: int) -> float:
        dr = max(int(rows[0]) - r, 0, r - int(rows[-1]))
        dc = max(int(cols[0]) - c, 0, c - int(cols[-1]))
        return (dr + dc + (math.sqrt(2.0) - 2.0) * min(dr, dc)) * scale if diagonal else float(dr + dc) * scale

    moves = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)]
    if diagonal:
        moves += [(dr, dc, math.sqrt(2.0)) for dr in (-1, 1) for dc in (-1, 1)]
    cost, parent, closed = {start: 0.0}, {start: start}, set()
    heap = [(h(*start), start)]
    while heap:
        _, (r, c) = heapq.heappop(heap)
        if (r, c) in closed:
            continue
        if goal[r, c]:
            path = [(r, c)]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return path[::-1]
        closed.add((r, c))
        for dr, dc, step in moves:
            nr, nc = r + dr, c + dc
            ok = 0 <= nr < trav.shape[0] and 0 <= nc < trav.shape[1] and trav[nr, nc] and (nr, nc) not in closed
            if ok and dr and dc:
                ok = bool(trav[r + dr, c] and trav[r, c + dc])
            if ok and cost[(r, c)] + step < cost.get((nr, nc), math.inf):
                cost[(nr, nc)] = cost[(r, c)] + step
                parent[(nr, nc)] = (r, c)
                heapq.heappush(heap, (cost[(nr, nc)] + h(nr, nc), (nr, nc)))
    return None


def test_paths_and_components_are_the_plain_references_exactly() -> None:
    """The inlined heuristic and the flood-filled component give the very paths (not only their costs) of the
    rule written out plainly, ties included, and the very reachable cells."""
    rng = np.random.default_rng(23)
    found = 0
    for trial in range(150):
        shape = (int(rng.integers(3, 30)), int(rng.integers(3, 30)))
        trav = rng.random(shape) > rng.uniform(0.05, 0.45)
        start = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        goal = np.zeros(shape, np.bool_)
        centre = (int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1])))
        rr, cc = np.ogrid[:shape[0], :shape[1]]
        goal[(rr - centre[0]) ** 2 + (cc - centre[1]) ** 2 <= int(rng.integers(0, 9))] = True
        passable = trav.copy()
        passable[start] = True
        assert np.array_equal(reachable_mask(trav, start), reference_component(passable, start)), trial
        for diagonal, weight in ((True, 1.0), (False, 1.0), (True, 2.0)):
            expected = reference_astar(passable, start, goal, diagonal, weight)
            assert astar(trav, start, goal, diagonal=diagonal, weight=weight) == expected, (trial, diagonal, weight)
            found += expected is not None
    assert found > 100
