"""Where to go when the planner has no plan: exploration goals on the occupancy map.

Two explorers are registered in ``EXPLORERS``:

* ``random``: the paper's strategy. A cell sampled uniformly from the known-free cells reachable
  from the agent (optionally also unknown ones), at least ``min_distance`` away.
* ``frontier``: free cells next to unknown ones, clustered (8-connected); clusters are scored by
  length / (1 + distance) ** distance_weight and the best reachable one wins. Goals ask the agent
  to look around on arrival.

Every explorer returns only goals that A* can reach on the current map (optimistically through
unknown cells, never through inflated obstacles), keeps a per-episode blacklist fed by
``mark_unreachable`` and forgets it on ``reset()``. Points the agent wants inspected (closed
containers that may hide a goal object) passed as ``interesting`` come first, nearest first, once each.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ogamus.core.config import config_to_dict, with_overrides
from ogamus.core.errors import ConfigError
from ogamus.core.registry import Registry
from ogamus.core.types import Belief, Pose, Vec3
from ogamus.mapping.navigation import NavigationGoal, plan_path
from ogamus.mapping.occupancy import BoolGrid, OccupancyMap
from ogamus.mapping.search import reachable_mask


@runtime_checkable
class Explorer(Protocol):
    """Chooses exploration goals. May keep state within an episode; ``reset()`` starts a new one."""

    def reset(self) -> None: ...

    def next_goal(
        self,
        grid_map: OccupancyMap,
        belief: Belief,
        pose: Pose,
        rng: np.random.Generator,
        interesting: Sequence[Vec3] = (),
    ) -> NavigationGoal | None:
        """A new reachable goal, or None when there is nowhere left worth going."""
        ...

    def mark_unreachable(self, goal: NavigationGoal) -> None:
        """The agent failed to reach ``goal``: never propose a goal near it again this episode."""
        ...


def _is_explorer(candidate: object) -> bool:
    return isinstance(candidate, Explorer)


EXPLORERS: Registry[Explorer] = Registry("explorer", check=_is_explorer)


# --------------------------------------------------------------------------- configs


def _check(problems: list[str], name: str, value: object, *, minimum: float, strict: bool = False) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = value > minimum if strict else value >= minimum  # type: ignore[operator]
    if not ok:
        relation = ">" if strict else ">="
        problems.append(f"{name} must be a finite number {relation} {minimum}, got {value!r}")


@dataclass(frozen=True)
class ExplorerConfig:
    """Settings every explorer shares."""

    goal_radius: float = 0.5  # how close to the chosen cell counts as arrived
    blacklist_radius: float = 0.5  # no goal within this distance of an unreachable one
    inspect_radius: float = 1.0  # how close to go to an interesting point (manipulation reaches 1.5 m)
    unknown_is_free: bool = True  # reachability through unknown cells, like the navigator's default
    max_checks: int = 8  # candidates verified with A* per call before giving up

    def _problems(self) -> list[str]:
        problems: list[str] = []
        _check(problems, "goal_radius", self.goal_radius, minimum=0.0, strict=True)
        _check(problems, "blacklist_radius", self.blacklist_radius, minimum=0.0)
        _check(problems, "inspect_radius", self.inspect_radius, minimum=0.0, strict=True)
        if not (isinstance(self.max_checks, int) and self.max_checks >= 1):
            problems.append(f"max_checks must be an integer >= 1, got {self.max_checks!r}")
        return problems

    def __post_init__(self) -> None:
        problems = self._problems()
        if problems:
            raise ConfigError(f"invalid {type(self).__name__}: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)


@dataclass(frozen=True)
class RandomExplorerConfig(ExplorerConfig):
    min_distance: float = 1.0  # sampled cells at least this far away (relaxed when nothing else is left)
    include_unknown: bool = False  # also sample unknown cells (the paper's "everything is traversable")
    look_around: bool = False

    def _problems(self) -> list[str]:
        problems = super()._problems()
        _check(problems, "min_distance", self.min_distance, minimum=0.0)
        return problems


@dataclass(frozen=True)
class FrontierExplorerConfig(ExplorerConfig):
    min_cluster_cells: int = 3  # smaller frontier clusters are noise
    distance_weight: float = 1.0  # score = cluster length (m) / (1 + distance (m)) ** distance_weight
    min_distance: float = 0.5  # frontier cells nearer than this are seen by looking around instead
    revisit_radius: float = 1.0  # no frontier goal within this distance of one handed out before
    look_around: bool = True
    look_around_first: bool = True  # first, if most of the agent's surroundings are unknown, look around
    surroundings_radius: float = 1.5
    fallback_random: bool = True  # no frontier left: fall back to a random free cell

    def _problems(self) -> list[str]:
        problems = super()._problems()
        if not (isinstance(self.min_cluster_cells, int) and self.min_cluster_cells >= 1):
            problems.append(f"min_cluster_cells must be an integer >= 1, got {self.min_cluster_cells!r}")
        _check(problems, "distance_weight", self.distance_weight, minimum=0.0)
        _check(problems, "min_distance", self.min_distance, minimum=0.0)
        _check(problems, "revisit_radius", self.revisit_radius, minimum=0.0)
        _check(problems, "surroundings_radius", self.surroundings_radius, minimum=0.0, strict=True)
        return problems


# --------------------------------------------------------------------------- shared machinery


class _ExplorerBase:
    config: ExplorerConfig

    def __init__(self) -> None:
        self._blacklist: list[tuple[float, float]] = []
        self._inspected: list[Vec3] = []

    def reset(self) -> None:
        self._blacklist.clear()
        self._inspected.clear()

    @property
    def blacklist(self) -> tuple[tuple[float, float], ...]:
        return tuple(self._blacklist)

    def mark_unreachable(self, goal: NavigationGoal) -> None:
        self._blacklist.append((goal.x, goal.y))

    def _is_blacklisted(self, x: float, y: float) -> bool:
        radius = self.config.blacklist_radius
        return any(math.hypot(x - bx, y - by) <= radius for bx, by in self._blacklist)

    def _blacklist_mask(self, grid_map: OccupancyMap) -> BoolGrid:
        mask = np.zeros(grid_map.shape, np.bool_)
        for bx, by in self._blacklist:
            mask |= grid_map.cells_within(bx, by, self.config.blacklist_radius)
        return mask

    def _reachable(self, grid_map: OccupancyMap, pose: Pose, goal: NavigationGoal) -> bool:
        return plan_path(grid_map, (pose.x, pose.y), goal, unknown_is_free=self.config.unknown_is_free) is not None

    def _inspection_goal(
        self, grid_map: OccupancyMap, pose: Pose, interesting: Sequence[Vec3]
    ) -> NavigationGoal | None:
        pending = [
            p for p in interesting
            if not any(math.dist(p, q) < 0.05 for q in self._inspected) and not self._is_blacklisted(p[0], p[1])
        ]
        pending.sort(key=lambda p: math.hypot(p[0] - pose.x, p[1] - pose.y))
        for pending_point in pending[: self.config.max_checks]:
            point = (float(pending_point[0]), float(pending_point[1]), float(pending_point[2]))
            self._inspected.append(point)  # once each, reachable or not
            goal = NavigationGoal(point[0], point[1], self.config.inspect_radius, face=point, label="inspect")
            if self._reachable(grid_map, pose, goal):
                return goal
        return None

    def _trav_and_reach(self, grid_map: OccupancyMap, pose: Pose) -> tuple[BoolGrid, BoolGrid] | None:
        here = grid_map.world_to_cell(pose.x, pose.y)
        if not grid_map.contains(here):
            return None
        trav = grid_map.traversable(self.config.unknown_is_free, free_around=(pose.x, pose.y))
        return trav, reachable_mask(trav, here)


# --------------------------------------------------------------------------- random


class RandomExplorer(_ExplorerBase):
    """The paper's exploration: a random reachable cell believed free."""

    config: RandomExplorerConfig

    def __init__(self, config: RandomExplorerConfig | None = None, **overrides: Any) -> None:
        super().__init__()
        self.config = with_overrides(RandomExplorerConfig, config, overrides, "explorer 'random'")

    def next_goal(
        self,
        grid_map: OccupancyMap,
        belief: Belief,
        pose: Pose,
        rng: np.random.Generator,
        interesting: Sequence[Vec3] = (),
    ) -> NavigationGoal | None:
        inspect = self._inspection_goal(grid_map, pose, interesting)
        if inspect is not None:
            return inspect
        return self._random_goal(grid_map, pose, rng, label="random")

    def _random_goal(
        self, grid_map: OccupancyMap, pose: Pose, rng: np.random.Generator, label: str
    ) -> NavigationGoal | None:
        cfg = self.config
        masks = self._trav_and_reach(grid_map, pose)
        if masks is None:
            return None
        trav, reach = masks
        wanted = grid_map.unknown_mask() | grid_map.free_mask() if cfg.include_unknown else grid_map.free_mask()
        candidates = wanted & trav & reach & ~self._blacklist_mask(grid_map)
        far = candidates & ~grid_map.cells_within(pose.x, pose.y, cfg.min_distance)
        for pool in (far, candidates):
            cells = np.argwhere(pool)
            if cells.size == 0:
                continue
            order = rng.permutation(len(cells))[: cfg.max_checks]
            for i in order:
                x, y = grid_map.cell_to_world((int(cells[i][0]), int(cells[i][1])))
                goal = NavigationGoal(x, y, cfg.goal_radius, look_around=cfg.look_around, label=label)
                if self._reachable(grid_map, pose, goal):
                    return goal
        return None


# --------------------------------------------------------------------------- frontier


class FrontierExplorer(_ExplorerBase):
    """Goes to the best frontier cluster (free cells next to unknown), then looks around."""

    config: FrontierExplorerConfig

    def __init__(self, config: FrontierExplorerConfig | None = None, **overrides: Any) -> None:
        super().__init__()
        self.config = with_overrides(FrontierExplorerConfig, config, overrides, "explorer 'frontier'")
        self._issued: list[tuple[float, float]] = []
        self._looked_from: list[tuple[float, float]] = []
        self._fallback = RandomExplorer(
            RandomExplorerConfig(goal_radius=self.config.goal_radius, blacklist_radius=self.config.blacklist_radius,
                                 unknown_is_free=self.config.unknown_is_free, max_checks=self.config.max_checks,
                                 look_around=self.config.look_around)
        )

    def reset(self) -> None:
        super().reset()
        self._issued.clear()
        self._looked_from.clear()
        self._fallback.reset()

    def mark_unreachable(self, goal: NavigationGoal) -> None:
        super().mark_unreachable(goal)
        self._fallback.mark_unreachable(goal)

    def next_goal(
        self,
        grid_map: OccupancyMap,
        belief: Belief,
        pose: Pose,
        rng: np.random.Generator,
        interesting: Sequence[Vec3] = (),
    ) -> NavigationGoal | None:
        cfg = self.config
        inspect = self._inspection_goal(grid_map, pose, interesting)
        if inspect is not None:
            return inspect
        if cfg.look_around_first and self._should_look_around(grid_map, pose):
            self._looked_from.append((pose.x, pose.y))
            return NavigationGoal(pose.x, pose.y, cfg.goal_radius, look_around=True, label="look around")
        goal = self._frontier_goal(grid_map, pose)
        if goal is None and cfg.fallback_random:
            goal = self._fallback_goal(grid_map, pose, rng)
        return goal

    def _fallback_goal(self, grid_map: OccupancyMap, pose: Pose, rng: np.random.Generator) -> NavigationGoal | None:
        """A random reachable cell once no frontier is left. It asks for a look around only where none was
        done before: boxed into a corner of the map, the agent turned full circles in one place for a hundred
        steps, each showing what the last one had."""
        goal = self._fallback._random_goal(grid_map, pose, rng, label="random (no frontier left)")
        if goal is None or not goal.look_around:
            return goal
        radius = self.config.revisit_radius
        if any(math.hypot(goal.x - x, goal.y - y) < radius for x, y in (*self._looked_from, *self._issued)):
            return replace(goal, look_around=False)
        self._looked_from.append((goal.x, goal.y))
        return goal

    def frontier_clusters(self, grid_map: OccupancyMap, pose: Pose) -> list[tuple[float, tuple[float, float], int]]:
        """Candidate goals as ``(score, (x, y), size_in_cells)``, best first; excludes blacklisted ones."""
        cfg = self.config
        masks = self._trav_and_reach(grid_map, pose)
        if masks is None:
            return []
        trav, reach = masks
        frontier = grid_map.frontier_mask() & trav & reach
        frontier &= ~grid_map.cells_within(pose.x, pose.y, cfg.min_distance)
        frontier &= ~self._blacklist_mask(grid_map)
        for ix, iy in self._issued:
            frontier &= ~grid_map.cells_within(ix, iy, cfg.revisit_radius)
        if not frontier.any():
            return []
        import cv2  # local: OpenCV only when exploring

        _, labels_any = cv2.connectedComponents(frontier.astype(np.uint8), connectivity=8)
        labels: NDArray[np.int32] = np.asarray(labels_any, dtype=np.int32)
        rows, cols = np.nonzero(frontier)
        cell_labels = labels[rows, cols]
        order = np.argsort(cell_labels, kind="stable")
        rows, cols, cell_labels = rows[order], cols[order], cell_labels[order]
        starts = np.flatnonzero(np.r_[True, cell_labels[1:] != cell_labels[:-1]])
        ends = np.r_[starts[1:], cell_labels.size]
        res = grid_map.resolution
        scored: list[tuple[float, tuple[float, float], int]] = []
        for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
            size = e - s
            if size < cfg.min_cluster_cells:
                continue
            r, c = rows[s:e], cols[s:e]
            centre_r, centre_c = r.mean(), c.mean()
            pick = int(np.argmin((r - centre_r) ** 2 + (c - centre_c) ** 2))  # the cell nearest the centroid
            point = grid_map.cell_to_world((int(r[pick]), int(c[pick])))
            distance = math.hypot(point[0] - pose.x, point[1] - pose.y)
            scored.append((size * res / (1.0 + distance) ** cfg.distance_weight, point, size))
        scored.sort(key=lambda item: (-item[0], item[1]))
        return scored

    def _frontier_goal(self, grid_map: OccupancyMap, pose: Pose) -> NavigationGoal | None:
        cfg = self.config
        for _, (x, y), _ in self.frontier_clusters(grid_map, pose)[: cfg.max_checks]:
            goal = NavigationGoal(x, y, cfg.goal_radius, look_around=cfg.look_around, label="frontier")
            if self._reachable(grid_map, pose, goal):
                self._issued.append((x, y))
                return goal
        return None

    def _should_look_around(self, grid_map: OccupancyMap, pose: Pose) -> bool:
        cfg = self.config
        if any(math.hypot(pose.x - lx, pose.y - ly) < cfg.revisit_radius for lx, ly in self._looked_from):
            return False
        around = grid_map.cells_within(pose.x, pose.y, cfg.surroundings_radius)
        total = int(around.sum())
        return total > 0 and int((around & grid_map.unknown_mask()).sum()) > total // 2


EXPLORERS.add("random", RandomExplorer, config=RandomExplorerConfig)
EXPLORERS.add("frontier", FrontierExplorer, config=FrontierExplorerConfig)
