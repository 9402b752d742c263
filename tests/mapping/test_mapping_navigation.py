import math

import numpy as np
import pytest
from mapping_helpers import INTRINSICS, KinematicAgent, fill, grid_world, map_of, render_depth

from ogamus.core import Action, ActionKind, Intrinsics, Pose
from ogamus.mapping import (
    OCCUPIED,
    GoalUnreachable,
    MappingError,
    NavigationGoal,
    Navigator,
    NavStatus,
    OccupancyMap,
    face_target,
    look_around_actions,
)

RES = 0.1


def drive(grid: OccupancyMap, agent: KinematicAgent, goal: NavigationGoal, navigator: Navigator | None = None,
          budget: int = 200) -> tuple[NavStatus, int]:
    """Run the navigator until it stops acting; failed moves are reported back as the agent does."""
    navigator = navigator or Navigator()
    for steps in range(budget):
        decision = navigator.decide(grid, agent.pose, goal)
        if decision.action is None:
            return decision.status, steps
        assert decision.action.kind in {ActionKind.MOVE_AHEAD, ActionKind.ROTATE_LEFT, ActionKind.ROTATE_RIGHT,
                                        ActionKind.LOOK_UP, ActionKind.LOOK_DOWN}
        if not agent.step(decision.action):
            assert decision.action.kind is ActionKind.MOVE_AHEAD
            navigator.on_move_failed(grid, agent.pose)
    raise AssertionError(f"navigator still acting after {budget} steps; agent at {agent.pose}")


def two_rooms() -> tuple[np.ndarray, float]:
    cells, origin = grid_world(101, RES)
    fill(cells, origin, RES, (1.5, -5.0, 1.5, 5.0), OCCUPIED)  # a wall at x = 1.5 ...
    fill(cells, origin, RES, (1.5, 1.6, 1.5, 2.4), 0)  # ... with a door at y in [1.6, 2.4]
    return cells, origin


def test_navigator_goes_through_a_door_on_a_known_map() -> None:
    cells, origin = two_rooms()
    grid, agent = map_of(cells, origin), KinematicAgent(cells, origin)
    goal = NavigationGoal(3.0, 0.0, 0.3)
    status, steps = drive(grid, agent, goal)
    assert status is NavStatus.REACHED
    assert math.hypot(agent.pose.x - 3.0, agent.pose.y) <= 0.3
    assert agent.failed_moves == 0
    assert steps < 45  # about 5.5 m of path: 22 moves plus turns


def test_a_hidden_obstacle_is_marked_on_collision_and_avoided() -> None:
    truth, origin = grid_world(101, RES)
    fill(truth, origin, RES, (0.9, -0.35, 1.1, 0.35), OCCUPIED)  # in the way, but not on the map
    known, _ = grid_world(101, RES)
    grid, agent = map_of(known, origin), KinematicAgent(truth, origin)
    status, _ = drive(grid, agent, NavigationGoal(2.0, 0.0, 0.3))
    assert status is NavStatus.REACHED
    assert agent.failed_moves >= 1
    marked = np.argwhere(grid.occupied_mask() & (known != OCCUPIED))
    assert len(marked) >= 1
    for r, c in marked:  # marks lie at the obstacle, not somewhere else
        x, y = grid.cell_to_world((int(r), int(c)))
        assert 0.6 <= x <= 1.2 and abs(y) <= 0.6


@pytest.mark.parametrize("seed", range(4))
def test_random_goals_in_a_cluttered_room_are_reached(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cells, origin = grid_world(81, RES)
    for _ in range(4):
        x, y = rng.uniform(-3.0, 3.0, 2)
        if math.hypot(x, y) > 1.0:
            fill(cells, origin, RES, (x - 0.3, y - 0.3, x + 0.3, y + 0.3), OCCUPIED)
    grid, agent = map_of(cells, origin), KinematicAgent(cells, origin)
    navigator = Navigator()
    reached = 0
    for _ in range(4):
        gx, gy = rng.uniform(-3.3, 3.3, 2)
        goal = NavigationGoal(float(gx), float(gy), radius=float(rng.choice([0.2, 0.5, 1.0])))
        if navigator.plan(grid, agent.pose, goal) is None:
            with pytest.raises(GoalUnreachable):
                navigator.next_action(grid, agent.pose, goal)
            continue
        status, _ = drive(grid, agent, goal, navigator)
        assert status is NavStatus.REACHED
        reached += 1
    assert reached >= 2


def test_navigating_on_a_map_built_from_depth() -> None:
    # room 6 x 6 m with a table between the start and the goal; the map starts empty
    walls = [(-3.1, -3.1, 0.0, 3.1, -3.0, 2.5), (-3.1, 3.0, 0.0, 3.1, 3.1, 2.5),
             (-3.1, -3.1, 0.0, -3.0, 3.1, 2.5), (3.0, -3.1, 0.0, 3.1, 3.1, 2.5)]
    table = (1.0, -0.6, 0.0, 1.6, 0.6, 0.8)
    truth, origin = grid_world(81, RES)
    for box in [*walls, table]:
        fill(truth, origin, RES, (box[0], box[1], box[3] - 1e-6, box[4] - 1e-6), OCCUPIED)
    grid = OccupancyMap()
    agent = KinematicAgent(truth, origin)
    navigator = Navigator()
    goal = NavigationGoal(2.5, 0.0, 0.3)
    for _ in range(120):
        grid.update(render_depth(agent.pose, [*walls, table]), INTRINSICS, agent.pose)
        action = navigator.next_action(grid, agent.pose, goal)
        if action is None:
            break
        if not agent.step(action):
            navigator.on_move_failed(grid, agent.pose)
    else:
        raise AssertionError(f"goal not reached; agent at {agent.pose}")
    assert math.hypot(agent.pose.x - 2.5, agent.pose.y) <= 0.3
    assert grid.state()[grid.world_to_cell(1.3, 0.0)] == OCCUPIED  # the table got mapped


def test_next_action_is_none_at_the_goal_and_raises_when_unreachable() -> None:
    cells, origin = grid_world(41, RES)
    fill(cells, origin, RES, (1.0, -0.5, 1.0, 0.5), OCCUPIED)
    fill(cells, origin, RES, (2.0, -0.5, 2.0, 0.5), OCCUPIED)
    fill(cells, origin, RES, (1.0, -0.5, 2.0, -0.5), OCCUPIED)
    fill(cells, origin, RES, (1.0, 0.5, 2.0, 0.5), OCCUPIED)  # a sealed box around (1.5, 0)
    grid, navigator = map_of(cells, origin), Navigator()
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    assert navigator.next_action(grid, pose, NavigationGoal(0.1, 0.0, 0.3)) is None
    with pytest.raises(GoalUnreachable, match="unreachable"):
        navigator.next_action(grid, pose, NavigationGoal(1.5, 0.0, 0.2))
    decision = navigator.decide(grid, pose, NavigationGoal(1.5, 0.0, 0.2))
    assert decision.status is NavStatus.UNREACHABLE and not decision.reached and decision.reason
    # a wider goal region reaches outside the box: reachable
    assert navigator.next_action(grid, pose, NavigationGoal(1.5, 0.0, 1.0)) is not None


def test_arrival_turns_to_face_the_target() -> None:
    cells, origin = grid_world(81, RES)
    grid, agent = map_of(cells, origin), KinematicAgent(cells, origin)
    fridge = (2.0, 2.0, 0.3)
    status, _ = drive(grid, agent, NavigationGoal(2.0, 2.0, 1.0, face=fridge))
    assert status is NavStatus.REACHED
    pose = agent.pose
    bearing = math.degrees(math.atan2(fridge[1] - pose.y, fridge[0] - pose.x))
    assert abs((bearing - pose.yaw + 180.0) % 360.0 - 180.0) <= 15.0 + 1e-9
    assert face_target(pose, fridge) == []


def kinds(actions: list[Action]) -> list[ActionKind]:
    return [a.kind for a in actions]


def test_face_target_rotations_and_tilts() -> None:
    pose = Pose(0.0, 0.0, 1.5, 0.0, 0.0)
    assert face_target(pose, (2.0, 0.0, 1.5)) == []
    assert kinds(face_target(pose, (0.0, 2.0, 1.5))) == [ActionKind.ROTATE_LEFT] * 3
    assert kinds(face_target(pose, (1.0, -1.0, 1.5))) == [ActionKind.ROTATE_RIGHT] * 2  # -45° rounds away
    assert kinds(face_target(pose, (-2.0, -0.1, 1.5))) == [ActionKind.ROTATE_RIGHT] * 6
    # 1.5 m below at 1.5 m distance: 45° down -> two LookDown (60°, rounding away from zero)
    assert kinds(face_target(pose, (1.5, 0.0, 0.0))) == [ActionKind.LOOK_DOWN] * 2
    assert kinds(face_target(pose, (3.0, 0.0, 0.7))) == []  # 14.9° down: level is nearest
    assert kinds(face_target(pose, (2.0, 0.0, 0.7))) == [ActionKind.LOOK_DOWN]  # 21.8° down -> 30
    # straight below: clamped at 60°
    assert kinds(face_target(Pose(0.0, 0.0, 1.5, 0.0, 30.0), (0.0, 0.0, 0.0))) == [ActionKind.LOOK_DOWN]
    # above: look up from a downward tilt
    assert kinds(face_target(Pose(0.0, 0.0, 1.5, 90.0, 30.0), (0.0, 1.0, 2.5))) == [ActionKind.LOOK_UP] * 3
    with pytest.raises(MappingError):
        face_target(pose, (math.nan, 0.0, 0.0))


def test_look_around_is_at_most_twelve_rotations() -> None:
    assert [a.kind for a in look_around_actions()] == [ActionKind.ROTATE_LEFT] * 11
    assert len(look_around_actions(INTRINSICS)) == 10  # 79° field of view
    assert len(look_around_actions(Intrinsics.from_fov(224, 224, 150.0))) == 7
    assert all(isinstance(a, Action) for a in look_around_actions())


def test_navigation_goal_validation() -> None:
    with pytest.raises(MappingError, match="radius"):
        NavigationGoal(0.0, 0.0, 0.0)
    with pytest.raises(MappingError, match="finite"):
        NavigationGoal(math.inf, 0.0)
    with pytest.raises(MappingError, match="face"):
        NavigationGoal(0.0, 0.0, 1.0, face=(1.0, 2.0))  # type: ignore[arg-type]


def test_the_plan_starts_at_the_agent_and_ends_in_the_goal_region() -> None:
    cells, origin = two_rooms()
    grid, navigator = map_of(cells, origin), Navigator()
    pose = Pose(0.05, -0.02, 1.5, 0.0, 30.0)
    goal = NavigationGoal(3.0, 0.0, 0.5)
    path = navigator.plan(grid, pose, goal)
    assert path is not None and path[0] == (0.05, -0.02)
    assert math.dist(path[-1], goal.point) <= 0.5
    assert any(1.6 <= y <= 2.4 and abs(x - 1.5) < 0.06 for x, y in path)  # through the door
    step = navigator.decide(grid, pose, goal)
    assert step.path[0] == path[0] and step.waypoint is not None


@pytest.mark.parametrize("seed", [24, 25])  # of seeds 0-39, the worlds where it happened
def test_a_move_that_failed_is_not_tried_again_from_the_same_pose(seed: int) -> None:
    """Things not on the map stop MoveAheads; the collision is marked 0.3 m ahead, beyond the 0.25 m step.
    The navigator's fallback step must see that mark, or it retries the same move until the caller gives up
    (the household agent did so up to 19 times in a row)."""
    rng = np.random.default_rng(seed)
    truth, origin = grid_world(81, RES)
    for _ in range(8):
        x, y = rng.uniform(-3.0, 3.0, 2)
        w, h = rng.uniform(0.1, 0.8, 2)
        if math.hypot(x, y) > 1.0:
            fill(truth, origin, RES, (x - w / 2, y - h / 2, x + w / 2, y + h / 2), OCCUPIED)
    known, _ = grid_world(81, RES)
    grid = map_of(known, origin)
    agent = KinematicAgent(truth, origin, pose=Pose(0.03, -0.04, 1.5, 0.0, 30.0))  # off the cell centres
    navigator = Navigator()
    failed: list[tuple[float, float, float]] = []
    for _ in range(4):
        gx, gy = rng.uniform(-3.3, 3.3, 2)
        goal = NavigationGoal(float(gx), float(gy), radius=0.5)
        for _ in range(150):
            decision = navigator.decide(grid, agent.pose, goal)
            if decision.action is None:
                break
            if not agent.step(decision.action):
                failed.append((round(agent.pose.x, 3), round(agent.pose.y, 3), agent.pose.yaw))
                navigator.on_move_failed(grid, agent.pose)
        assert decision.action is None, f"still moving after 150 steps towards {goal}"
    assert failed, "no hidden obstacle was hit: the test exercises nothing"
    assert len(set(failed)) == len(failed), sorted(failed)


def test_a_goal_cell_whose_way_to_the_point_is_blocked_counts_as_arrived() -> None:
    """Standing in a cell of the goal region just outside its radius, the navigator heads for the goal point;
    when that step is blocked (the point lies on a table), it is as near as it gets: arrived, not a retry
    (a bowl 0.71 m away across a table's edge took the household agent twelve blocked steps in a row)."""
    truth, origin = grid_world(61, RES)
    fill(truth, origin, RES, (0.4, -0.6, 1.4, 0.6), OCCUPIED)
    grid = map_of(truth.copy(), origin)
    agent = KinematicAgent(truth, origin, pose=Pose(0.05, 0.01, 1.5, 0.0, 30.0))
    goal = NavigationGoal(0.75, 0.0, 0.7)
    assert math.dist((agent.pose.x, agent.pose.y), goal.point) > goal.radius  # outside, in a goal cell
    navigator = Navigator()
    failed = acted = 0
    for _ in range(20):
        decision = navigator.decide(grid, agent.pose, goal)
        if decision.action is None:
            break
        acted += 1
        if not agent.step(decision.action):
            failed += 1
            navigator.on_move_failed(grid, agent.pose)
    assert decision.status is NavStatus.REACHED and decision.reason.startswith("in a goal cell")
    assert failed == 1 and acted <= 4


def test_a_gap_the_inflation_closes_is_squeezed_through() -> None:
    """A 0.4 m door for an agent 0.36 m wide: on 0.1 m cells the full 0.2 m inflation closes it, and the
    navigator plans once more with ``MapConfig.squeeze_radius``."""
    from ogamus.core import GridSnapshot
    from ogamus.mapping import MapConfig, plan_path

    cells, origin = grid_world(101, RES)
    fill(cells, origin, RES, (1.5, -5.0, 1.5, 5.0), OCCUPIED)
    fill(cells, origin, RES, (1.5, 1.56, 1.5, 1.94), 0)  # four free cells: y in [1.55, 1.95]
    goal = NavigationGoal(3.0, 1.75, 0.3)
    grid = map_of(cells, origin)
    assert plan_path(grid, (0.0, 1.75), goal) is None
    assert plan_path(grid, (0.0, 1.75), goal, squeeze=True) is not None
    agent = KinematicAgent(cells, origin, pose=Pose(0.0, 1.75, 1.5, 0.0, 30.0))
    status, _ = drive(grid, agent, goal)
    assert status is NavStatus.REACHED and agent.pose.x > 2.5
    never = OccupancyMap.from_snapshot(GridSnapshot(origin, origin, RES, cells.copy()),
                                       MapConfig(resolution=RES, squeeze_radius=0.2))
    assert Navigator().decide(never, Pose(0.0, 1.75, 1.5, 0.0, 30.0), goal).status is NavStatus.UNREACHABLE


def test_short_segments_are_checked_as_the_sampled_line_checks_them() -> None:
    """The loop for short segments samples the very points ``np.linspace`` gives and reads the same cells:
    the same answer on random grids, segments leaving the grid, of zero length and along cell edges."""
    from ogamus.mapping import OccupancyMap
    from ogamus.mapping.navigation import segment_clear

    def sampled_line(grid_map: OccupancyMap, trav: np.ndarray, a: tuple[float, float],
                     b: tuple[float, float]) -> bool:
        res = grid_map.resolution
        t = np.linspace(0.0, 1.0, max(2, math.ceil(math.dist(a, b) / (res / 3.0)) + 1))
        cols = np.floor((a[0] + (b[0] - a[0]) * t - grid_map.origin_x) / res).astype(np.int64)
        rows = np.floor((a[1] + (b[1] - a[1]) * t - grid_map.origin_y) / res).astype(np.int64)
        if rows.min() < 0 or cols.min() < 0 or rows.max() >= trav.shape[0] or cols.max() >= trav.shape[1]:
            return False
        return bool(trav[rows, cols].all())

    rng = np.random.default_rng(6)
    grid_map = OccupancyMap()
    half = grid_map.shape[0] * grid_map.resolution / 2.0
    answers = set()
    for trial in range(3000):
        trav = rng.random(grid_map.shape) > rng.choice([0.0, 0.02, 0.2])
        a = (float(rng.uniform(-half - 0.5, half + 0.5)), float(rng.uniform(-half - 0.5, half + 0.5)))
        if trial % 5 == 0:  # on cell edges
            a = (round(a[0], 1) + grid_map.origin_x % 0.1, round(a[1], 1) + grid_map.origin_y % 0.1)
        length, angle = float(rng.choice([0.0, 0.25, rng.uniform(0.0, 3.5)])), float(rng.uniform(-np.pi, np.pi))
        b = (a[0] + length * math.cos(angle), a[1] + length * math.sin(angle))
        expected = sampled_line(grid_map, trav, a, b)
        assert segment_clear(grid_map, trav, a, b) is expected, trial
        answers.add(expected)
    assert answers == {True, False}
