"""From a map and a goal region to the next low-level action.

The agent moves in ``MoveAhead`` steps of 0.25 m along one of 12 headings (``RotateLeft`` = +30°).
Each call replans with A* on the inflated grid (cached while the map and the agent's cell stay the
same; with no path there, once more with the smaller ``MapConfig.squeeze_radius``), picks a lookahead
waypoint on the path that is in straight line of sight, and chooses the heading with the fewest estimated
steps to it: rotations now, the step, the distance left and the rotations still needed after the step (each
rotation costing ``turn_cost`` steps). Collisions are fed
back through ``Navigator.on_move_failed`` (marks the map), after which the next call plans around.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from ogamus.core.config import config_to_dict
from ogamus.core.errors import ConfigError
from ogamus.core.types import Action, ActionKind, Intrinsics, Pose, Vec3
from ogamus.mapping.errors import GoalUnreachable, MappingError
from ogamus.mapping.occupancy import BoolGrid, OccupancyMap
from ogamus.mapping.search import Cell, astar

Point = tuple[float, float]


@dataclass(frozen=True)
class NavigationGoal:
    """Reach within ``radius`` metres (horizontally) of ``(x, y)``; then face ``face`` if given.

    ``look_around`` asks the agent to turn a full circle on arrival (set by exploration goals).
    ``label`` says what the goal is for, for the plan record ("frontier", "inspect fridge_1", ...).
    """

    x: float
    y: float
    radius: float = 0.5
    face: Vec3 | None = None
    look_around: bool = False
    label: str = ""

    def __post_init__(self) -> None:
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in (self.x, self.y)):
            raise MappingError(f"navigation goal needs a finite point (x, y), got ({self.x!r}, {self.y!r})")
        if not (isinstance(self.radius, int | float) and math.isfinite(self.radius) and self.radius > 0.0):
            raise MappingError(f"navigation goal radius must be a finite number > 0 m, got {self.radius!r}")
        if self.face is not None and (
            len(self.face) != 3 or not all(isinstance(v, int | float) and math.isfinite(v) for v in self.face)
        ):
            raise MappingError(f"navigation goal face must be 3 finite numbers (x, y, z), got {self.face!r}")

    @property
    def point(self) -> Point:
        return (self.x, self.y)


@dataclass(frozen=True)
class NavigatorConfig:
    move_step: float = 0.25  # metres per MoveAhead
    rotation_step: float = 30.0  # degrees per RotateLeft / RotateRight
    horizon_step: float = 30.0  # degrees per LookUp / LookDown
    horizon_limit: float = 60.0  # |horizon| never exceeds this
    goal_tolerance: float = 0.15  # a goal region is never smaller than this radius (the step lattice is coarse)
    approach_margin: float = 0.15  # A* aims this far inside the goal region, so the last step lands in it
    lookahead: float = 1.0  # metres along the path to look for a waypoint in line of sight
    turn_cost: float = 1.0  # a rotation costs as much as this many MoveAhead steps
    unknown_is_free: bool = True  # plan through unknown cells (optimistic); never through inflated obstacles
    collision_distance: float = 0.3  # where the obstacle of a failed MoveAhead is marked, ahead of the agent
    max_expansions: int | None = 250_000  # bound on A* work per call (None: unbounded)

    def __post_init__(self) -> None:
        problems: list[str] = []
        positive = ("move_step", "rotation_step", "horizon_step", "lookahead", "collision_distance")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                problems.append(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("goal_tolerance", "approach_margin", "turn_cost", "horizon_limit"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                problems.append(f"{name} must be a finite number >= 0, got {value!r}")
        if isinstance(self.rotation_step, int | float) and self.rotation_step > 0.0:
            turns = 360.0 / self.rotation_step
            if abs(turns - round(turns)) > 1e-9:
                problems.append(f"rotation_step must divide 360 degrees, got {self.rotation_step!r}")
        if self.max_expansions is not None and not (isinstance(self.max_expansions, int) and self.max_expansions > 0):
            problems.append(f"max_expansions must be a positive integer or None, got {self.max_expansions!r}")
        if problems:
            raise ConfigError("invalid NavigatorConfig: " + "; ".join(problems))

    @property
    def headings(self) -> int:
        return round(360.0 / self.rotation_step)

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)


class NavStatus(StrEnum):
    MOVING = "moving"  # the action is a MoveAhead or a Rotate towards the path
    FACING = "facing"  # in the goal region; the action turns towards goal.face
    REACHED = "reached"  # in the goal region and facing as asked; no action
    UNREACHABLE = "unreachable"  # no path on the current map; no action


@dataclass(frozen=True)
class NavigationStep:
    """What the navigator decided for one step, with the path it followed (map frame, start first)."""

    status: NavStatus
    action: Action | None
    reason: str = ""
    path: tuple[Point, ...] = ()
    waypoint: Point | None = None

    @property
    def reached(self) -> bool:
        """In the goal region (the action, if any, only turns towards ``goal.face``)."""
        return self.status in (NavStatus.REACHED, NavStatus.FACING)


class Navigator:
    """Turns a navigation goal into ``MoveAhead`` / ``Rotate*`` actions, replanning every call."""

    def __init__(self, config: NavigatorConfig | None = None) -> None:
        self.config = config if config is not None else NavigatorConfig()
        self._cache: tuple[tuple[Any, ...], list[Cell] | None] | None = None
        self._blocked_from: set[tuple[int, int]] = set()  # positions (cm) a MoveAhead failed from

    def next_action(self, grid_map: OccupancyMap, pose: Pose, goal: NavigationGoal) -> Action | None:
        """The next action towards ``goal``; None once the goal region is reached (and faced).

        Raises ``GoalUnreachable`` when no path exists on the current map.
        """
        step = self.decide(grid_map, pose, goal)
        if step.status is NavStatus.UNREACHABLE:
            raise GoalUnreachable(goal, step.reason)
        return step.action

    def decide(self, grid_map: OccupancyMap, pose: Pose, goal: NavigationGoal) -> NavigationStep:
        """Like ``next_action`` but never raises for an unreachable goal and says why it chose what it did."""
        cfg = self.config
        here = (pose.x, pose.y)
        if self.reached(pose, goal):
            return self._arrived(pose, goal, "in the goal region")
        cells = self._plan_cells(grid_map, here, goal)
        if cells is None:
            return NavigationStep(NavStatus.UNREACHABLE, None, _unreachable_reason(grid_map, here, goal, cfg))
        waypoints = [grid_map.cell_to_world(c) for c in cells]
        waypoints[0] = here
        if len(waypoints) == 1:  # standing in a goal cell but just outside the radius: head for the point
            if _position_key(pose) in self._blocked_from:
                # a step from here was blocked: the obstacle lies between the agent and the point (a bowl
                # 0.71 m away across a table's edge took twelve blocked steps): as near as it gets
                return self._arrived(pose, goal, "in a goal cell, the way to the point blocked")
            waypoints.append(goal.point)
        trav = grid_map.traversable(cfg.unknown_is_free, free_around=here)
        target = self._lookahead(grid_map, trav, waypoints)
        action, reason = self._steer(grid_map, trav, pose, target)
        status = NavStatus.MOVING if action is not None else NavStatus.UNREACHABLE
        return NavigationStep(status, action, reason, tuple(waypoints), target)

    def _arrived(self, pose: Pose, goal: NavigationGoal, reason: str) -> NavigationStep:
        if goal.face is not None:
            turns = face_target(pose, goal.face, self.config)
            if turns:
                return NavigationStep(NavStatus.FACING, turns[0], "turning to face the goal")
        return NavigationStep(NavStatus.REACHED, None, reason)

    def reached(self, pose: Pose, goal: NavigationGoal) -> bool:
        """Within the goal radius (at least ``goal_tolerance``), horizontally."""
        return math.hypot(pose.x - goal.x, pose.y - goal.y) <= max(goal.radius, self.config.goal_tolerance)

    def plan(self, grid_map: OccupancyMap, pose: Pose, goal: NavigationGoal) -> list[Point] | None:
        """The current path as map points (cell centres after the agent's own position); None if none."""
        cells = self._plan_cells(grid_map, (pose.x, pose.y), goal)
        if cells is None:
            return None
        return [(pose.x, pose.y)] + [grid_map.cell_to_world(c) for c in cells[1:]]

    def on_move_failed(self, grid_map: OccupancyMap, pose: Pose) -> Point:
        """Mark the obstacle that stopped a ``MoveAhead`` from ``pose``; returns the point marked."""
        yaw = math.radians(pose.yaw)
        point = (pose.x + self.config.collision_distance * math.cos(yaw),
                 pose.y + self.config.collision_distance * math.sin(yaw))
        grid_map.mark_blocked(*point)
        self._blocked_from.add(_position_key(pose))
        return point

    # ------------------------------------------------------------------ internals

    def _plan_cells(self, grid_map: OccupancyMap, here: Point, goal: NavigationGoal) -> list[Cell] | None:
        cfg = self.config
        # the map object itself is part of the key (compared by identity): a new episode's map never
        # hits a path cached on the previous one, even at the same version number
        key = (grid_map, grid_map.version, grid_map.world_to_cell(*here), goal.x, goal.y, goal.radius)
        if self._cache is not None and self._cache[0][0] is grid_map and self._cache[0][1:] == key[1:]:
            return self._cache[1]
        cells = plan_path(
            grid_map, here, goal, unknown_is_free=cfg.unknown_is_free, tolerance=cfg.goal_tolerance,
            approach_margin=cfg.approach_margin, max_expansions=cfg.max_expansions,
        )
        if cells is None and grid_map.config.squeeze_radius < grid_map.config.agent_radius:
            cells = plan_path(  # the map's cells may have closed a gap the agent fits through
                grid_map, here, goal, unknown_is_free=cfg.unknown_is_free, tolerance=cfg.goal_tolerance,
                approach_margin=cfg.approach_margin, max_expansions=cfg.max_expansions, squeeze=True,
            )
        self._cache = (key, cells)
        return cells

    def _lookahead(self, grid_map: OccupancyMap, trav: BoolGrid, waypoints: list[Point]) -> Point:
        """The farthest waypoint within ``lookahead`` metres along the path that is in line of sight."""
        here = waypoints[0]
        along = 0.0
        reach = 1
        for i in range(1, len(waypoints)):
            along += math.dist(waypoints[i - 1], waypoints[i])
            if along > self.config.lookahead and i > 1:
                break
            reach = i
        for i in range(reach, 0, -1):
            if segment_clear(grid_map, trav, here, waypoints[i]):
                return waypoints[i]
        return waypoints[1]

    def _steer(
        self, grid_map: OccupancyMap, trav: BoolGrid, pose: Pose, target: Point
    ) -> tuple[Action | None, str]:
        """The action towards the heading whose next step best approaches ``target``.

        First choice: a step that stays on traversable cells and gets closer. Failing that, any step
        that does not cross a known obstacle up to ``collision_distance`` ahead (it may brush an inflated
        zone; a collision marks the map there). None when every heading's step crosses an obstacle.
        """
        cfg = self.config
        n = cfg.headings
        here = (pose.x, pose.y)
        current = round(pose.yaw / cfg.rotation_step) % n
        distance_now = math.dist(here, target)
        occupied_free = ~grid_map.occupied_mask()
        # a fallback step is checked up to where a collision would be marked (``on_move_failed``): a step
        # that failed from here is then not tried again (checked only to its end, it was, for good)
        probe = max(cfg.move_step, cfg.collision_distance)
        best: tuple[float, int, int] | None = None  # (score, turns, heading) of a clear, closer step
        fallback: tuple[float, int, int] | None = None
        for k in range(n):
            angle = math.radians(k * cfg.rotation_step)
            after = (here[0] + cfg.move_step * math.cos(angle), here[1] + cfg.move_step * math.sin(angle))
            ahead = (here[0] + probe * math.cos(angle), here[1] + probe * math.sin(angle))
            remaining = math.dist(after, target)
            turns = min((k - current) % n, (current - k) % n)
            # steps to go: turns now, this step, the rest of the way, and the turns still needed there
            bearing = math.degrees(math.atan2(target[1] - after[1], target[0] - after[0]))
            off = abs((bearing - k * cfg.rotation_step + 180.0) % 360.0 - 180.0)
            later_turns = max(0.0, off - cfg.rotation_step / 2.0) / cfg.rotation_step if remaining > 1e-6 else 0.0
            score = (turns + later_turns) * cfg.turn_cost + 1.0 + remaining / cfg.move_step
            candidate = (score, turns, k)
            if remaining < distance_now - 1e-6 and segment_clear(grid_map, trav, here, after):
                best = candidate if best is None or candidate < best else best
            elif (fallback is None or candidate < fallback) and segment_clear(grid_map, occupied_free, here, ahead):
                fallback = candidate
        if best is not None:
            heading, reason = best[2], "following the path"
        elif fallback is not None:
            heading, reason = fallback[2], "no clear step closer to the path; trying one that avoids known obstacles"
        else:
            return None, "every step from here crosses a known obstacle"
        if heading == current:
            return Action(ActionKind.MOVE_AHEAD), reason
        left = (heading - current) % n
        kind = ActionKind.ROTATE_LEFT if left <= n - left else ActionKind.ROTATE_RIGHT
        return Action(kind), reason


def _position_key(pose: Pose) -> tuple[int, int]:
    """The agent's position to the centimetre: a blocked MoveAhead leaves it where it was."""
    return (round(pose.x * 100.0), round(pose.y * 100.0))


def goal_region(
    grid_map: OccupancyMap, goal: NavigationGoal, trav: BoolGrid, *, tolerance: float = 0.15, margin: float = 0.0
) -> BoolGrid:
    """Traversable cells whose centres lie within ``max(goal.radius, tolerance) - margin`` of the goal point."""
    radius = max(goal.radius, tolerance) - margin
    radius = max(radius, grid_map.resolution * 0.75)  # at least the goal's own cell
    region: BoolGrid = grid_map.cells_within(goal.x, goal.y, radius) & trav
    return region


def plan_path(
    grid_map: OccupancyMap,
    start: Point,
    goal: NavigationGoal,
    *,
    unknown_is_free: bool = True,
    tolerance: float = 0.15,
    approach_margin: float = 0.15,
    max_expansions: int | None = None,
    squeeze: bool = False,
) -> list[Cell] | None:
    """A* from the cell of ``start`` to the goal region; None when no path exists.

    Aims ``approach_margin`` inside the region first (so 0.25 m steps end inside it), then, if that
    fails, anywhere in it. ``squeeze``: obstacles inflated by ``MapConfig.squeeze_radius`` instead of the
    agent radius. Raises ``MappingError`` when ``start`` lies off the grid.
    """
    start_cell = grid_map.world_to_cell(*start)
    if not grid_map.contains(start_cell):
        raise MappingError(f"agent position {start} lies off the map grid (shape {grid_map.shape})")
    trav = grid_map.traversable(unknown_is_free, free_around=start, squeeze=squeeze)
    inner = goal_region(grid_map, goal, trav, tolerance=tolerance, margin=approach_margin)
    path = astar(trav, start_cell, inner, max_expansions=max_expansions) if inner.any() else None
    if path is None and approach_margin > 0.0:
        whole = goal_region(grid_map, goal, trav, tolerance=tolerance)
        if (whole & ~inner).any():
            path = astar(trav, start_cell, whole, max_expansions=max_expansions)
    return path


def segment_clear(grid_map: OccupancyMap, trav: BoolGrid, a: Point, b: Point) -> bool:
    """Whether the straight segment a-b stays on traversable cells (sampled at a third of a cell)."""
    res = grid_map.resolution
    samples = max(2, math.ceil(math.dist(a, b) / (res / 3.0)) + 1)
    if samples <= _SCALAR_SAMPLES:
        return _segment_clear_scalar(grid_map, trav, a, b, samples)
    t = np.linspace(0.0, 1.0, samples)
    cols = np.floor((a[0] + (b[0] - a[0]) * t - grid_map.origin_x) / res).astype(np.int64)
    rows = np.floor((a[1] + (b[1] - a[1]) * t - grid_map.origin_y) / res).astype(np.int64)
    n_rows, n_cols = trav.shape
    if rows.min() < 0 or cols.min() < 0 or rows.max() >= n_rows or cols.max() >= n_cols:
        return False
    return bool(trav[rows, cols].all())


_SCALAR_SAMPLES = 96  # up to this many samples (a 3 m segment at 0.1 m cells) a loop beats numpy's set-up


def _segment_clear_scalar(grid_map: OccupancyMap, trav: BoolGrid, a: Point, b: Point, samples: int) -> bool:
    """``segment_clear`` for a short segment, sample by sample: ``np.linspace``'s points (``k * (1 / (n - 1))``,
    the last one exactly 1) and the same arithmetic per point, so the same cells; stops at the first
    off-grid or blocked one, and looks each cell up once however many samples fall in it."""
    res, origin_x, origin_y = grid_map.resolution, grid_map.origin_x, grid_map.origin_y
    n_rows, n_cols = trav.shape
    step = 1.0 / (samples - 1)
    dx, dy = b[0] - a[0], b[1] - a[1]
    last = (-1, -1)
    for k in range(samples):
        t = k * step if k < samples - 1 else 1.0
        col = math.floor((a[0] + dx * t - origin_x) / res)
        row = math.floor((a[1] + dy * t - origin_y) / res)
        if row < 0 or col < 0 or row >= n_rows or col >= n_cols:
            return False
        if (row, col) != last:
            if not trav[row, col]:
                return False
            last = (row, col)
    return True


def face_target(
    pose: Pose, target: Vec3, config: NavigatorConfig | None = None
) -> list[Action]:
    """Rotate / LookUp / LookDown actions that bring the 3-D map point ``target`` near the image centre.

    Yaw goes to the allowed heading nearest the target's bearing (shorter way round), horizon to the
    allowed tilt nearest its elevation (positive looking down), within ``±horizon_limit``.
    """
    cfg = config if config is not None else NavigatorConfig()
    if len(target) != 3 or not all(math.isfinite(v) for v in target):
        raise MappingError(f"face_target needs a finite point (x, y, z), got {target!r}")
    actions: list[Action] = []
    dx, dy = target[0] - pose.x, target[1] - pose.y
    horizontal = math.hypot(dx, dy)
    if horizontal > 1e-6:
        bearing = math.degrees(math.atan2(dy, dx))
        turn = (bearing - pose.yaw + 180.0) % 360.0 - 180.0
        steps = _round_half_up(turn / cfg.rotation_step)
        kind = ActionKind.ROTATE_LEFT if steps > 0 else ActionKind.ROTATE_RIGHT
        actions.extend(Action(kind) for _ in range(abs(steps)))
    elevation_down = math.degrees(math.atan2(pose.z - target[2], horizontal))
    wanted = max(-cfg.horizon_limit, min(cfg.horizon_limit, elevation_down))
    tilt = _round_half_up((wanted - pose.horizon) / cfg.horizon_step)
    while tilt and abs(pose.horizon + tilt * cfg.horizon_step) > cfg.horizon_limit + 1e-6:
        tilt -= 1 if tilt > 0 else -1
    kind = ActionKind.LOOK_DOWN if tilt > 0 else ActionKind.LOOK_UP
    actions.extend(Action(kind) for _ in range(abs(tilt)))
    return actions


def look_around_actions(intrinsics: Intrinsics | None = None, rotation_step: float = 30.0) -> list[Action]:
    """``RotateLeft`` actions that sweep the view over the full circle.

    Without intrinsics: 360 / step - 1 turns (every heading faced once). With them, only as many as
    the horizontal field of view needs (10 for 79°, 11 at most).
    """
    if not (math.isfinite(rotation_step) and rotation_step > 0.0):
        raise MappingError(f"rotation_step must be a finite number > 0 degrees, got {rotation_step!r}")
    turns = math.ceil(360.0 / rotation_step - 1e-9) - 1
    if intrinsics is not None:
        fov = math.degrees(2.0 * math.atan(intrinsics.width / (2.0 * intrinsics.fx)))
        turns = min(turns, max(0, math.ceil((360.0 - fov) / rotation_step - 1e-9)))
    return [Action(ActionKind.ROTATE_LEFT) for _ in range(turns)]


def _round_half_up(value: float) -> int:
    # symmetric in sign: halfway cases round away from zero either way (Python's round() goes to even)
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


def _unreachable_reason(grid_map: OccupancyMap, here: Point, goal: NavigationGoal, cfg: NavigatorConfig) -> str:
    trav = grid_map.traversable(cfg.unknown_is_free, free_around=here)
    if not goal_region(grid_map, goal, trav, tolerance=cfg.goal_tolerance).any():
        return "every cell of the goal region is inside an (inflated) obstacle or off the grid"
    return "no path from the agent to the goal region on the current map"
