"""Test support for explorer plug-ins: small synthetic maps and a conformance suite (after dm_env's ``test_utils``).

Subclass ``ExplorerContract`` in a test module, name the subclass ``Test...`` and override
``make_explorer``; pytest then runs every ``test_*`` method below against it. The worlds are small
synthetic occupancy maps built here, so the suite needs no simulator and runs in well under a second.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ogamus.core.types import Belief, GridSnapshot, Pose
from ogamus.mapping.config import MapConfig
from ogamus.mapping.explore import Explorer
from ogamus.mapping.navigation import NavigationGoal, plan_path
from ogamus.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

RESOLUTION = 0.1
_SIZE = 81  # 8.1 m square, centre cell at the origin


def _origin() -> float:
    return -(_SIZE // 2 + 0.5) * RESOLUTION


def _cell(x: float, y: float) -> tuple[int, int]:
    return (math.floor((y - _origin()) / RESOLUTION), math.floor((x - _origin()) / RESOLUTION))


def _fill(cells: NDArray[np.int8], x0: float, y0: float, x1: float, y1: float, value: int) -> None:
    (r0, c0), (r1, c1) = _cell(x0, y0), _cell(x1, y1)
    cells[r0 : r1 + 1, c0 : c1 + 1] = value


def partly_explored_world() -> OccupancyMap:
    """Two rooms joined by a door at x = 1: the agent's room (x < 1) is known, the other unknown.

    The outer walls are known and closed, so the only frontier is the doorway, and the unknown space
    outside the house cannot be reached.
    """
    cells = np.full((_SIZE, _SIZE), UNKNOWN, np.int8)
    _fill(cells, -2.0, -2.0, 3.0, 2.0, OCCUPIED)  # outer walls...
    _fill(cells, -1.9, -1.9, 2.9, 1.9, UNKNOWN)  # ...around the unknown inside
    _fill(cells, -1.9, -1.9, 0.95, 1.9, FREE)  # the known room
    _fill(cells, 1.0, -1.9, 1.0, 1.9, OCCUPIED)  # the wall between the rooms...
    _fill(cells, 1.0, -0.4, 1.0, 0.4, FREE)  # ...with a doorway
    return OccupancyMap.from_snapshot(
        GridSnapshot(_origin(), _origin(), RESOLUTION, cells), MapConfig(resolution=RESOLUTION)
    )


def enclosed_world() -> OccupancyMap:
    """The agent in a small closed, fully known cell: nowhere to go."""
    cells = np.full((_SIZE, _SIZE), UNKNOWN, np.int8)
    _fill(cells, -0.6, -0.6, 0.6, 0.6, OCCUPIED)
    _fill(cells, -0.5, -0.5, 0.5, 0.5, FREE)
    return OccupancyMap.from_snapshot(
        GridSnapshot(_origin(), _origin(), RESOLUTION, cells), MapConfig(resolution=RESOLUTION)
    )


START = Pose(-1.0, 0.0, 1.5, 0.0, 30.0)


class ExplorerContract:
    """Mixin: the behaviour every registered explorer promises."""

    def make_explorer(self) -> Explorer:
        raise NotImplementedError("override make_explorer() to return a fresh explorer")

    # helpers ---------------------------------------------------------------------------

    def _goals(self, explorer: Explorer, grid: OccupancyMap, seed: int, count: int) -> list[NavigationGoal | None]:
        rng = np.random.default_rng(seed)
        return [explorer.next_goal(grid, Belief(), START, rng) for _ in range(count)]

    @staticmethod
    def _reachable(grid: OccupancyMap, goal: NavigationGoal) -> bool:
        return plan_path(grid, (START.x, START.y), goal) is not None

    # the contract ------------------------------------------------------------------------

    def test_follows_the_protocol(self) -> None:
        explorer = self.make_explorer()
        assert isinstance(explorer, Explorer)

    def test_goals_are_reachable(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = partly_explored_world()
        goals = self._goals(explorer, grid, seed=0, count=5)
        assert goals[0] is not None, "a partly explored world with an open door must give a goal"
        for goal in goals:
            if goal is not None:
                assert isinstance(goal, NavigationGoal)
                assert self._reachable(grid, goal), f"{goal} is not reachable from {START}"

    def test_same_seed_same_goals_after_reset(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        first = self._goals(explorer, partly_explored_world(), seed=7, count=3)
        explorer.reset()
        again = self._goals(explorer, partly_explored_world(), seed=7, count=3)
        assert first == again

    def test_unreachable_goals_are_blacklisted(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = partly_explored_world()
        rng = np.random.default_rng(3)
        banned: list[NavigationGoal] = []
        for _ in range(4):
            goal = explorer.next_goal(grid, Belief(), START, rng)
            if goal is None:
                break
            for old in banned:
                assert math.hypot(goal.x - old.x, goal.y - old.y) > 0.3, f"{goal} is next to blacklisted {old}"
            explorer.mark_unreachable(goal)
            banned.append(goal)
        assert banned, "expected at least one goal before blacklisting"

    def test_reset_forgets_the_blacklist(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = partly_explored_world()
        first = explorer.next_goal(grid, Belief(), START, np.random.default_rng(11))
        assert first is not None
        explorer.mark_unreachable(first)
        explorer.reset()
        assert explorer.next_goal(grid, Belief(), START, np.random.default_rng(11)) == first

    def test_nowhere_to_go_gives_none_or_a_reachable_goal(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = enclosed_world()
        here = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
        for _ in range(3):
            goal = explorer.next_goal(grid, Belief(), here, np.random.default_rng(0))
            if goal is not None:
                assert plan_path(grid, (0.0, 0.0), goal) is not None

    def test_interesting_points_come_first_and_once(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = partly_explored_world()
        fridge = (-1.5, 1.5, 0.9)
        rng = np.random.default_rng(0)
        goal = explorer.next_goal(grid, Belief(), START, rng, interesting=[fridge])
        assert goal is not None and goal.face == fridge
        assert math.hypot(goal.x - fridge[0], goal.y - fridge[1]) < 1e-9
        again = explorer.next_goal(grid, Belief(), START, rng, interesting=[fridge])
        assert again is None or again.face != fridge

    def test_unreachable_interesting_points_are_skipped(self) -> None:
        explorer = self.make_explorer()
        explorer.reset()
        grid = partly_explored_world()
        walled_in = (-3.0, -3.0, 0.5)  # unknown, but outside the closed outer walls
        goal = explorer.next_goal(grid, Belief(), START, np.random.default_rng(0), interesting=[walled_in])
        assert goal is None or goal.face != walled_in
