"""Synthetic worlds for the mapping tests: a ray-cast depth renderer and a kinematic agent."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ogamus.core import Action, ActionKind, GridSnapshot, Intrinsics, Pose
from ogamus.mapping import FREE, OCCUPIED, UNKNOWN, MapConfig, OccupancyMap

Box3 = tuple[float, float, float, float, float, float]  # xmin, ymin, zmin, xmax, ymax, zmax

INTRINSICS = Intrinsics.from_fov(224, 224, 79.0)


def render_depth(
    pose: Pose, boxes: Sequence[Box3] = (), floor: bool = True, intrinsics: Intrinsics = INTRINSICS
) -> NDArray[np.float32]:
    """Planar depth of a floor (z = 0) and axis-aligned boxes seen from ``pose``; 0 where nothing is hit."""
    us = np.arange(intrinsics.width) + 0.5
    vs = np.arange(intrinsics.height) + 0.5
    uu, vv = np.meshgrid((us - intrinsics.cx) / intrinsics.fx, (vs - intrinsics.cy) / intrinsics.fy)
    # world direction of each pixel's ray, scaled so that its camera-z component is 1 (planar depth)
    rays = np.stack([uu, vv, np.ones_like(uu)], -1) @ pose.rotation().T
    origin = np.array(pose.position)
    depth = np.full(uu.shape, np.inf)
    if floor:
        dz = rays[..., 2]
        down = dz < -1e-9
        depth = np.where(down, -origin[2] / np.where(down, dz, -1.0), depth)
    for box in boxes:
        lo, hi = np.array(box[:3]), np.array(box[3:])
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - origin) / rays, (hi - origin) / rays
        near = np.nanmax(np.minimum(t1, t2), -1)
        far = np.nanmin(np.maximum(t1, t2), -1)
        hit = (far >= near) & (near > 0)
        depth = np.minimum(depth, np.where(hit, near, np.inf))
    return np.where(np.isfinite(depth), depth, 0.0).astype(np.float32)


def grid_world(size: int, resolution: float = 0.1) -> tuple[NDArray[np.int8], float]:
    """An all-free square grid of ``size`` cells with a one-cell border wall; returns (cells, origin)."""
    cells = np.full((size, size), FREE, np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = OCCUPIED
    return cells, -(size // 2 + 0.5) * resolution


def fill(cells: NDArray[np.int8], origin: float, resolution: float, box: tuple[float, float, float, float],
         value: int) -> None:
    """Set the cells overlapping the map-frame rectangle (xmin, ymin, xmax, ymax) to ``value``."""
    c0, r0 = (math.floor((v - origin) / resolution) for v in box[:2])
    c1, r1 = (math.floor((v - origin) / resolution) for v in box[2:])
    cells[r0 : r1 + 1, c0 : c1 + 1] = value


def map_of(cells: NDArray[np.int8], origin: float, resolution: float = 0.1) -> OccupancyMap:
    return OccupancyMap.from_snapshot(GridSnapshot(origin, origin, resolution, cells.copy()),
                                      MapConfig(resolution=resolution))


class KinematicAgent:
    """Executes navigation actions on a true grid. A MoveAhead whose swept disk touches an occupied cell
    fails and leaves the agent where it was (as in the household simulator)."""

    def __init__(self, truth: NDArray[np.int8], origin: float, resolution: float = 0.1,
                 pose: Pose | None = None, radius: float = 0.18) -> None:
        self.blocked = truth == OCCUPIED
        self.origin = origin
        self.resolution = resolution
        self.radius = radius
        self.pose = pose if pose is not None else Pose(0.0, 0.0, 1.5, 0.0, 30.0)
        self.failed_moves = 0

    def _collides(self, x: float, y: float) -> bool:
        res, r = self.resolution, self.radius
        for row in range(math.floor((y - r - self.origin) / res), math.floor((y + r - self.origin) / res) + 1):
            for col in range(math.floor((x - r - self.origin) / res), math.floor((x + r - self.origin) / res) + 1):
                if not self.blocked[row, col]:
                    continue
                x0, y0 = self.origin + col * res, self.origin + row * res
                nearest_x, nearest_y = min(max(x, x0), x0 + res), min(max(y, y0), y0 + res)
                if math.hypot(nearest_x - x, nearest_y - y) < r:
                    return True
        return False

    def step(self, action: Action) -> bool:
        p = self.pose
        if action.kind is ActionKind.MOVE_AHEAD:
            yaw = math.radians(p.yaw)
            if any(self._collides(p.x + 0.25 * t * math.cos(yaw), p.y + 0.25 * t * math.sin(yaw))
                   for t in (0.25, 0.5, 0.75, 1.0)):
                self.failed_moves += 1
                return False
            self.pose = Pose(p.x + 0.25 * math.cos(yaw), p.y + 0.25 * math.sin(yaw), p.z, p.yaw, p.horizon)
        elif action.kind in (ActionKind.ROTATE_LEFT, ActionKind.ROTATE_RIGHT):
            turn = 30.0 if action.kind is ActionKind.ROTATE_LEFT else -30.0
            self.pose = Pose(p.x, p.y, p.z, (p.yaw + turn) % 360.0, p.horizon)
        elif action.kind in (ActionKind.LOOK_UP, ActionKind.LOOK_DOWN):
            tilt = 30.0 if action.kind is ActionKind.LOOK_DOWN else -30.0
            if abs(p.horizon + tilt) > 60.0:
                return False
            self.pose = Pose(p.x, p.y, p.z, p.yaw, p.horizon + tilt)
        else:
            raise ValueError(f"the kinematic agent only moves, got {action}")
        return True


__all__ = ["FREE", "INTRINSICS", "OCCUPIED", "UNKNOWN", "KinematicAgent", "fill", "grid_world", "map_of",
           "render_depth"]
