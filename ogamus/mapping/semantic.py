"""The ``semantic`` explorer: frontiers and receptacle inspections ordered by the expected chance of finding
a missing goal object per step of travel, from priors counted in the training scenes.

After the modular object-goal navigators (SemExp, PONI, L3MVN): where a class is usually found is learned
from data (``ogamus.core.priors``, a table built by ``ogamus priors build``), never written per class.

For each missing class ``c`` and each known receptacle ``r`` of type ``h`` the chance that ``r`` holds a
``c`` is ``q(r, c) = sum_k P(k | near r) * P(an h holds a c | room type k)``, where the room type posterior
comes from the classes the agent has confirmed near ``r`` (naive Bayes over the table's presence counts).
What the agent has already seen there lowers it: each close view of an open surface multiplies it by
``miss_per_view`` (a small thing on a table seen from 1 m would have been detected), while the inside of a
closed container stays unseen until it is opened. The chance still hidden in the unmapped space is the
expected number of holders of ``c`` in such a room less the holders already known, shared among the
frontier clusters by their length. Every option (a frontier, an inspection) is scored
``chance / (steps + 1)``, steps estimated from the A* path, the turn to face it and the work on arrival
(a look around at a frontier, a look or an Open at a receptacle); the best one wins.

Without goal information (``next_goal``, the plain ``Explorer`` protocol) it explores like ``frontier``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ogamus.core.config import with_overrides
from ogamus.core.priors import SemanticPriors, load_priors
from ogamus.core.types import Belief, ObjectBelief, Pose, Vec3
from ogamus.mapping.explore import EXPLORERS, Explorer, FrontierExplorer, FrontierExplorerConfig, _check
from ogamus.mapping.navigation import NavigationGoal, plan_path
from ogamus.mapping.occupancy import OccupancyMap
from ogamus.mapping.search import path_length

MOVE_STEP = 0.25  # metres per MoveAhead
TURN_STEP = 30.0  # degrees per Rotate


@dataclass(frozen=True)
class Candidate:
    """A known receptacle the agent could look at (or open) for a missing goal object."""

    object_id: str
    cls: str
    position: Vec3
    closed: bool = False  # openable and not open: its inside has not been seen
    close_views: int = 0  # steps it was in view from near by (its outside seen)


@runtime_checkable
class GoalDirectedExplorer(Explorer, Protocol):
    """An explorer that also knows what the agent is looking for and which furniture it could inspect."""

    def choose(
        self,
        grid_map: OccupancyMap,
        belief: Belief,
        pose: Pose,
        rng: np.random.Generator,
        missing: frozenset[str],
        candidates: Sequence[Candidate],
    ) -> NavigationGoal | Candidate | None:
        """The next frontier (a goal) or receptacle to inspect (a candidate), or None: nowhere left."""
        ...


@dataclass(frozen=True)
class SemanticExplorerConfig(FrontierExplorerConfig):
    priors: str = ""  # path of a priors table; "" = the shipped datasets/weights/priors.json
    miss_per_view: float = 0.5  # chance a thing on an open surface went unseen in one close view of it
    room_radius: float = 3.0  # metres: objects this near a receptacle say which room type it stands in
    frontier_weight: float = 1.0  # multiplies the chance hidden behind the frontiers
    unseen_floor: float = 0.05  # the least expected number of unseen holders of a class (the map may lie)
    inspect_steps: float = 3.0  # steps spent at a receptacle to look at it (tilts, turns)
    open_steps: float = 5.0  # ... and to open it (approach to face, Open, look)
    look_around_steps: float = 14.0  # a full turn at a frontier, with the tilts
    detour: float = 1.3  # path length over straight-line distance, for the ranking before A*

    def _problems(self) -> list[str]:
        problems = super()._problems()
        if not isinstance(self.priors, str):
            problems.append(f"priors must be a path (a string; '' for the shipped table), got {self.priors!r}")
        if not (isinstance(self.miss_per_view, int | float) and 0.0 <= self.miss_per_view <= 1.0):
            problems.append(f"miss_per_view must be a number in [0, 1], got {self.miss_per_view!r}")
        _check(problems, "room_radius", self.room_radius, minimum=0.0, strict=True)
        _check(problems, "frontier_weight", self.frontier_weight, minimum=0.0)
        _check(problems, "unseen_floor", self.unseen_floor, minimum=0.0)
        for name in ("inspect_steps", "open_steps", "look_around_steps"):
            _check(problems, name, getattr(self, name), minimum=0.0)
        _check(problems, "detour", self.detour, minimum=1.0)
        return problems


@dataclass(frozen=True)
class Option:
    """One scored choice, for tests and the plan record."""

    chance: float
    steps: float
    choice: NavigationGoal | Candidate

    @property
    def utility(self) -> float:
        return self.chance / (self.steps + 1.0)


class SemanticExplorer(FrontierExplorer):
    """Frontiers and inspections by expected chance of finding the missing goal objects per step."""

    config: SemanticExplorerConfig

    def __init__(self, config: SemanticExplorerConfig | None = None, *, priors_table: SemanticPriors | None = None,
                 **overrides: Any) -> None:
        cfg = with_overrides(SemanticExplorerConfig, config, overrides, "explorer 'semantic'")
        super().__init__(cfg)
        self.config = cfg
        self.priors = priors_table if priors_table is not None else load_priors(cfg.priors or None)
        self.last_options: list[Option] = []
        self._host_types = self.priors.host_types

    # ------------------------------------------------------------------ the chances

    def room_posterior(self, objects: Sequence[ObjectBelief], near: tuple[float, float] | None) -> dict[str, float]:
        """Room types by the classes confirmed within ``room_radius`` of ``near`` (all of them for None)."""
        radius = self.config.room_radius
        seen = [o.cls for o in objects
                if near is None or math.hypot(o.position[0] - near[0], o.position[1] - near[1]) <= radius]
        return self.priors.room_posterior(seen)

    def holds(self, cls: str, host: str, rooms: Mapping[str, float]) -> float:
        """P(one ``host`` holds a ``cls``) under the room-type posterior ``rooms``."""
        return sum(p * self.priors.host_chance(cls, host, room) for room, p in rooms.items())

    def candidate_chances(self, candidates: Sequence[Candidate], objects: Sequence[ObjectBelief],
                          missing: frozenset[str]) -> list[float]:
        """For each candidate, the chance it holds at least one missing class, after what was seen of it."""
        out: list[float] = []
        for cand in candidates:
            rooms = self.room_posterior(objects, (cand.position[0], cand.position[1]))
            seen_factor = 1.0 if cand.closed else self.config.miss_per_view ** cand.close_views
            none = 1.0
            for cls in missing:
                none *= 1.0 - min(1.0, self.holds(cls, cand.cls, rooms) * seen_factor)
            out.append(1.0 - none)
        return out

    def unseen_chance(self, objects: Sequence[ObjectBelief], missing: frozenset[str]) -> float:
        """The chance that a missing class stands somewhere not yet mapped: per class, the expected holders
        in a room of the believed type less those of the receptacles already known."""
        cfg = self.config
        rooms = self.room_posterior(objects, None)
        known = [o for o in objects if o.cls in self._host_types]
        none = 1.0
        for cls in missing:
            expected = sum(p * self.priors.expected_hosts(cls, room) for room, p in rooms.items())
            accounted = sum(self.holds(cls, o.cls, rooms) for o in known)
            none *= 1.0 - min(1.0, max(cfg.unseen_floor, expected - accounted))
        return 1.0 - none

    # ------------------------------------------------------------------ choosing

    def choose(
        self,
        grid_map: OccupancyMap,
        belief: Belief,
        pose: Pose,
        rng: np.random.Generator,
        missing: frozenset[str],
        candidates: Sequence[Candidate],
    ) -> NavigationGoal | Candidate | None:
        cfg = self.config
        self.last_options = []
        if not missing:
            return self.next_goal(grid_map, belief, pose, rng)
        if cfg.look_around_first and self._should_look_around(grid_map, pose):
            self._looked_from.append((pose.x, pose.y))
            return NavigationGoal(pose.x, pose.y, cfg.goal_radius, look_around=True, label="look around")
        objects = [o for o in belief.objects if o.sightings >= 1]
        options: list[Option] = []
        # inspections: only of receptacles that may hold something we miss
        chances = self.candidate_chances(candidates, objects, missing)
        for cand, chance in zip(candidates, chances, strict=True):
            if chance <= 0.0 or self._is_blacklisted(cand.position[0], cand.position[1]):
                continue
            work = cfg.open_steps if cand.closed else cfg.inspect_steps
            steps = self._straight_steps(pose, cand.position[0], cand.position[1], cfg.inspect_radius) + work
            options.append(Option(chance, steps, cand))
        # frontiers: the chance hidden in the unmapped space, shared by cluster length
        clusters = self.frontier_clusters(grid_map, pose)
        if clusters:
            hidden = cfg.frontier_weight * self.unseen_chance(objects, missing)
            total = sum(size for _, _, size in clusters)
            look = cfg.look_around_steps if cfg.look_around else 0.0
            for _, (x, y), size in clusters:
                goal = NavigationGoal(x, y, cfg.goal_radius, look_around=cfg.look_around, label="frontier")
                steps = self._straight_steps(pose, x, y, cfg.goal_radius) + look
                options.append(Option(hidden * size / total, steps, goal))
        # A* for the most promising few, re-scored with the path's length; unreachable ones drop out
        options.sort(key=lambda o: (-o.utility, _key(o.choice)))
        checked: list[Option] = []
        for option in options[: cfg.max_checks]:
            path_steps = self._path_steps(grid_map, pose, option)
            if path_steps is not None:
                checked.append(Option(option.chance, path_steps, option.choice))
        checked.sort(key=lambda o: (-o.utility, _key(o.choice)))
        self.last_options = checked
        if checked:
            best = checked[0].choice
            if isinstance(best, NavigationGoal):
                self._issued.append((best.x, best.y))
            return best
        return self._fallback_goal(grid_map, pose, rng) if cfg.fallback_random else None

    def _straight_steps(self, pose: Pose, x: float, y: float, radius: float) -> float:
        distance = max(0.0, math.hypot(x - pose.x, y - pose.y) - radius)
        return self.config.detour * distance / MOVE_STEP + _turn_steps(pose, x, y)

    def _path_steps(self, grid_map: OccupancyMap, pose: Pose, option: Option) -> float | None:
        cfg = self.config
        choice = option.choice
        if isinstance(choice, Candidate):
            goal = NavigationGoal(choice.position[0], choice.position[1], cfg.inspect_radius, face=choice.position)
            work = cfg.open_steps if choice.closed else cfg.inspect_steps
        else:
            goal = choice
            work = cfg.look_around_steps if choice.look_around else 0.0
        path = plan_path(grid_map, (pose.x, pose.y), goal, unknown_is_free=cfg.unknown_is_free)
        if path is None:
            return None
        return path_length(path) * grid_map.resolution / MOVE_STEP + _turn_steps(pose, goal.x, goal.y) + work


def _turn_steps(pose: Pose, x: float, y: float) -> float:
    if math.hypot(x - pose.x, y - pose.y) < 1e-6:
        return 0.0
    bearing = math.degrees(math.atan2(y - pose.y, x - pose.x))
    diff = abs((bearing - pose.yaw + 180.0) % 360.0 - 180.0)
    return diff / TURN_STEP


def _key(choice: NavigationGoal | Candidate) -> tuple[str, float, float]:
    """A total order for ties (deterministic choices)."""
    if isinstance(choice, Candidate):
        return (choice.object_id, choice.position[0], choice.position[1])
    return ("", choice.x, choice.y)


def priors_files(priors: str = "", **_: Any) -> list[Path]:
    """The table a semantic explorer built with these settings reads (for results' data digests)."""
    if priors:
        return [Path(priors)]
    from ogamus.core.data import WEIGHTS, shipped
    from ogamus.core.priors import SHIPPED_PRIORS

    return [shipped(WEIGHTS, SHIPPED_PRIORS)]


EXPLORERS.add("semantic", SemanticExplorer, data_files=priors_files, config=SemanticExplorerConfig)
