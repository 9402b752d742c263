"""``ogamus bench mapping``: time the map update, A*, the navigator and the explorers on synthetic data.

The scene is a 6 x 6 m room with furniture boxes, ray-cast here in numpy at 224 x 224 (79° field of
view), seen from poses along a loop; no simulator is needed, so the numbers isolate this room's cost.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ogamus.core.types import Belief, Intrinsics, Pose
from ogamus.mapping.config import MapConfig
from ogamus.mapping.explore import EXPLORERS
from ogamus.mapping.navigation import NavigationGoal, Navigator
from ogamus.mapping.occupancy import OccupancyMap
from ogamus.mapping.search import astar

Box3 = tuple[float, float, float, float, float, float]

ROOM: tuple[Box3, ...] = (
    (-3.1, -3.1, 0.0, 3.1, -3.0, 2.5), (-3.1, 3.0, 0.0, 3.1, 3.1, 2.5),
    (-3.1, -3.1, 0.0, -3.0, 3.1, 2.5), (3.0, -3.1, 0.0, 3.1, 3.1, 2.5),
    (1.0, -0.6, 0.0, 1.6, 0.6, 0.8), (-2.0, 1.5, 0.0, -1.2, 2.9, 0.9), (0.5, -2.9, 0.0, 2.5, -2.3, 2.0),
)


def render_boxes(pose: Pose, intrinsics: Intrinsics, boxes: Sequence[Box3]) -> NDArray[np.float32]:
    """Planar depth of the floor and axis-aligned boxes seen from ``pose`` (0 where nothing is hit)."""
    us = np.arange(intrinsics.width) + 0.5
    vs = np.arange(intrinsics.height) + 0.5
    uu, vv = np.meshgrid((us - intrinsics.cx) / intrinsics.fx, (vs - intrinsics.cy) / intrinsics.fy)
    rays = np.stack([uu, vv, np.ones_like(uu)], -1) @ pose.rotation().T
    origin = np.array(pose.position)
    down = rays[..., 2] < -1e-9
    depth = np.where(down, -origin[2] / np.where(down, rays[..., 2], -1.0), np.inf)
    for box in boxes:
        lo, hi = np.array(box[:3]), np.array(box[3:])
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - origin) / rays, (hi - origin) / rays
        near = np.nanmax(np.minimum(t1, t2), -1)
        far = np.nanmin(np.maximum(t1, t2), -1)
        depth = np.minimum(depth, np.where((far >= near) & (near > 0), near, np.inf))
    return np.where(np.isfinite(depth), depth, 0.0).astype(np.float32)


def _timed(fn: Callable[[], object], repeats: int) -> dict[str, float]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1e3)
    ordered = sorted(times)
    return {"mean_ms": float(np.mean(times)), "p95_ms": ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))],
            "max_ms": ordered[-1]}


def bench_mapping(args: argparse.Namespace) -> dict[str, Any]:
    frames = getattr(args, "steps", None) or 60
    intrinsics = Intrinsics.from_fov(224, 224, 79.0)
    poses = [Pose(1.8 * math.cos(a), 1.8 * math.sin(a), 1.5, math.degrees(a) + 90.0 + 30.0 * (i % 3 - 1), 30.0)
             for i, a in enumerate(np.linspace(0.0, 2.0 * math.pi, frames, endpoint=False))]
    depths = [render_boxes(p, intrinsics, ROOM) for p in poses]
    result: dict[str, Any] = {"frames": frames, "image": "224x224"}

    for label, config in (("update_res0.10_stride2", MapConfig()),
                          ("update_res0.05_stride2", MapConfig(resolution=0.05)),
                          ("update_res0.10_stride4", MapConfig(pixel_stride=4))):
        grid = OccupancyMap(config)
        queue = list(zip(depths, poses, strict=True))

        def integrate(grid: OccupancyMap = grid, queue: list[tuple[NDArray[np.float32], Pose]] = queue) -> None:
            depth, pose = queue.pop(0)
            grid.update(depth, intrinsics, pose)

        result[label] = _timed(integrate, frames)

    grid = OccupancyMap()
    for depth, pose in zip(depths, poses, strict=True):
        grid.update(depth, intrinsics, pose)
    trav = grid.traversable()
    start, goal = grid.world_to_cell(-2.5, -2.5), grid.world_to_cell(2.5, 2.0)
    result["grid_shape"] = list(grid.shape)
    result["astar_room_diagonal"] = _timed(lambda: astar(trav, start, [goal]), 20)
    open_grid = np.ones(grid.shape, np.bool_)
    centre = grid.start_cell
    result["astar_open_10m"] = _timed(lambda: astar(open_grid, centre, [(centre[0], centre[1] + 100)]), 20)
    walled = open_grid.copy()
    walled[centre[0] - 100 : centre[0] + 100, centre[1] + 50] = False  # a 20 m wall: the worst case
    result["astar_behind_20m_wall"] = _timed(lambda: astar(walled, centre, [(centre[0], centre[1] + 100)]), 5)

    navigator = Navigator()
    here = Pose(-2.5, -2.5, 1.5, 0.0, 30.0)
    target = NavigationGoal(2.5, 2.0, 0.5)

    def decide_fresh() -> None:
        navigator._cache = None  # time the replanning, not the cache hit
        navigator.decide(grid, here, target)

    result["navigator_decide"] = _timed(decide_fresh, 20)
    rng = np.random.default_rng(getattr(args, "seed", 0))
    for name in EXPLORERS.names():
        explorer = EXPLORERS.create(name)

        def propose(explorer: Any = explorer) -> None:
            explorer.reset()
            explorer.next_goal(grid, Belief(), here, rng)

        result[f"explorer_{name}"] = _timed(propose, 20)
    return result
