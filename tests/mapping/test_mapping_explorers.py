import math

import numpy as np
import pytest
from mapping_helpers import INTRINSICS, fill, grid_world, map_of, render_depth

from ogamus.core import Belief, Pose
from ogamus.mapping import (
    EXPLORERS,
    OCCUPIED,
    UNKNOWN,
    Explorer,
    FrontierExplorer,
    NavigationGoal,
    OccupancyMap,
    RandomExplorer,
    plan_path,
)
from ogamus.mapping.testing import START, ExplorerContract, partly_explored_world

RES = 0.1


class TestEveryRegisteredExplorer(ExplorerContract):
    """The contract, once per registered name (a new registration is covered automatically)."""

    @pytest.fixture(autouse=True, params=EXPLORERS.names())
    def _explorer_name(self, request: pytest.FixtureRequest) -> None:
        self.name = request.param

    def make_explorer(self) -> Explorer:
        return EXPLORERS.create(self.name)


def test_both_strategies_are_registered() -> None:
    assert {"random", "frontier"} <= set(EXPLORERS.names())


def test_random_goals_are_known_free_and_spread_out() -> None:
    grid = partly_explored_world()
    explorer = RandomExplorer()
    rng = np.random.default_rng(0)
    goals = [explorer.next_goal(grid, Belief(), START, rng) for _ in range(20)]
    state = grid.state()
    for goal in goals:
        assert goal is not None and goal.label == "random" and not goal.look_around
        assert state[grid.world_to_cell(goal.x, goal.y)] == 0
        assert math.hypot(goal.x - START.x, goal.y - START.y) >= 1.0
    assert len({(g.x, g.y) for g in goals if g is not None}) >= 15


def test_random_may_sample_unknown_cells_when_asked() -> None:
    grid = partly_explored_world()
    explorer = RandomExplorer(include_unknown=True, min_distance=0.0)
    rng = np.random.default_rng(1)
    state = grid.state()
    seen = {int(state[grid.world_to_cell(g.x, g.y)])
            for g in (explorer.next_goal(grid, Belief(), START, rng) for _ in range(40)) if g is not None}
    assert UNKNOWN in seen  # the unknown room behind the door is reachable through the doorway


def test_frontier_goes_to_the_doorway_and_asks_to_look_around() -> None:
    grid = partly_explored_world()
    explorer = FrontierExplorer()
    goal = explorer.next_goal(grid, Belief(), START, np.random.default_rng(0))
    assert goal is not None and goal.look_around and goal.label == "frontier"
    assert abs(goal.x - 1.0) < 0.15 and abs(goal.y) < 0.45


def test_frontier_prefers_the_larger_closer_opening() -> None:
    cells, origin = grid_world(81, RES)
    fill(cells, origin, RES, (3.5, -4.0, 4.0, 4.0), UNKNOWN)  # a wide unknown band 4.5 m east
    fill(cells, origin, RES, (-1.3, 0.8, -1.1, 1.0), UNKNOWN)  # a small unknown patch 1.5 m west
    grid = map_of(cells, origin)
    clusters = FrontierExplorer().frontier_clusters(grid, START)
    assert len(clusters) >= 2
    best_point = clusters[0][1]
    assert best_point[0] > 3.0  # the long frontier wins despite being farther
    narrow = FrontierExplorer(distance_weight=3.0).frontier_clusters(grid, START)
    assert narrow[0][1][0] < 0.0  # a strong distance weight picks the near one


def test_frontier_first_looks_around_when_it_knows_little() -> None:
    grid = OccupancyMap()  # only the start footprint is known
    explorer = FrontierExplorer()
    here = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    goal = explorer.next_goal(grid, Belief(), here, np.random.default_rng(0))
    assert goal is not None and goal.look_around and math.hypot(goal.x, goal.y) < 1e-9
    # having looked from here, it does not ask again at the same place
    second = explorer.next_goal(grid, Belief(), here, np.random.default_rng(0))
    assert second is None or math.hypot(second.x, second.y) > 0.0


def test_frontier_on_a_real_view_is_at_the_edge_of_what_was_seen() -> None:
    grid = OccupancyMap()
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    wall = (3.0, -5.0, 0.0, 3.3, 5.0, 2.5)
    grid.update(render_depth(pose, [wall]), INTRINSICS, pose)
    explorer = FrontierExplorer(look_around_first=False)
    goal = explorer.next_goal(grid, Belief(), pose, np.random.default_rng(0))
    assert goal is not None and goal.label == "frontier"
    assert plan_path(grid, (pose.x, pose.y), goal) is not None
    assert grid.frontier_mask()[grid.world_to_cell(goal.x, goal.y)]


def test_frontier_without_frontiers_falls_back_or_gives_up() -> None:
    cells, origin = grid_world(41, RES)  # everything known
    grid = map_of(cells, origin)
    goal = FrontierExplorer().next_goal(grid, Belief(), START, np.random.default_rng(0))
    assert goal is not None and goal.label.startswith("random")
    assert FrontierExplorer(fallback_random=False).next_goal(grid, Belief(), START, np.random.default_rng(0)) is None


def test_frontier_does_not_send_the_agent_back_to_the_same_frontier() -> None:
    grid = partly_explored_world()
    explorer = FrontierExplorer(fallback_random=False)
    first = explorer.next_goal(grid, Belief(), START, np.random.default_rng(0))
    assert first is not None and first.label == "frontier"
    assert explorer.next_goal(grid, Belief(), START, np.random.default_rng(0)) is None  # the only frontier
    explorer.reset()
    assert explorer.next_goal(grid, Belief(), START, np.random.default_rng(0)) == first


def test_blacklisted_area_is_avoided_by_random_sampling() -> None:
    grid = partly_explored_world()
    explorer = RandomExplorer(blacklist_radius=1.0)
    explorer.mark_unreachable(NavigationGoal(0.0, 0.0, 0.5))
    rng = np.random.default_rng(4)
    for _ in range(30):
        goal = explorer.next_goal(grid, Belief(), START, rng)
        assert goal is not None and math.hypot(goal.x, goal.y) > 1.0
    assert explorer.blacklist == ((0.0, 0.0),)


def test_goals_avoid_inflated_obstacles() -> None:
    cells, origin = grid_world(61, RES)
    fill(cells, origin, RES, (0.8, -2.0, 1.0, 2.0), OCCUPIED)
    grid = map_of(cells, origin)
    inflated = grid.inflated_mask()
    rng = np.random.default_rng(2)
    for explorer in (RandomExplorer(), FrontierExplorer()):
        for _ in range(10):
            goal = explorer.next_goal(grid, Belief(), START, rng)
            assert goal is not None
            assert not inflated[grid.world_to_cell(goal.x, goal.y)] or goal.face is not None
