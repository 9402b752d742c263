"""A 2-D occupancy grid built incrementally from posed depth frames.

Each cell keeps log-odds evidence: an obstacle point in a cell adds ``hit_log_odds`` (once per frame),
a ray passing over it adds ``miss_log_odds``; in a frame a hit wins over a miss in the same cell.
Because ``hit + miss > 0`` (checked in ``MapConfig``), one stray free ray never erases an obstacle.
Cells never touched stay *unknown*. Collisions reported by the agent (``mark_blocked``) go into a
separate layer that depth cannot erase, since what stopped the agent may be invisible to the camera.

Free space comes from the rays to floor and obstacle points. Rather than walking every ray, the
frame's points are binned by azimuth around the camera (one bin per sampled pixel column); a cell is
passed over when its centre lies closer to the camera than the farthest point in its azimuth bin.
That is the union of the rays' ground projections, at a cost independent of the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ogamus.core.types import GridSnapshot, Intrinsics, Pose
from ogamus.mapping.config import MapConfig
from ogamus.mapping.errors import MappingError

Cell = tuple[int, int]  # (row, col): row indexes y, col indexes x
BoolGrid = NDArray[np.bool_]

UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True)
class _RayTable:
    """Unit-depth camera rays of the sampled pixels, and the azimuth bin width that matches them."""

    rays: NDArray[np.float64]  # 3 x N: ((u - cx) / fx, (v - cy) / fy, 1)
    bin_width: float  # radians
    n_bins: int


class OccupancyMap:
    """Occupancy grid in the map frame (see ``ogamus.core.types`` for the frame conventions).

    The grid is a fixed square of ``config.extent`` metres centred on the episode start; the start
    position is the centre of cell ``start_cell``, and the agent's footprint there starts free.
    """

    def __init__(self, config: MapConfig | None = None) -> None:
        self.config = config if config is not None else MapConfig()
        res = self.config.resolution
        half = math.ceil(self.config.extent / 2.0 / res)
        size = 2 * half + 1
        self._init_arrays(size, size, -(half + 0.5) * res, -(half + 0.5) * res)
        self._carve_footprint(0.0, 0.0)
        self._refresh_state(slice(0, size), slice(0, size))
        self._version = 0

    def _init_arrays(self, rows: int, cols: int, origin_x: float, origin_y: float) -> None:
        self.origin_x = float(origin_x)
        self.origin_y = float(origin_y)
        self._log_odds = np.zeros((rows, cols), np.float32)
        self._observed = np.zeros((rows, cols), np.bool_)
        self._blocked = np.zeros((rows, cols), np.bool_)
        self._travelled = np.zeros((rows, cols), np.bool_)  # cells the agent's centre passed over
        self._last_position: tuple[float, float] | None = None
        self._state = np.full((rows, cols), UNKNOWN, np.int8)
        self._version = 0
        self._inflated: dict[float, tuple[int, BoolGrid]] = {}  # radius in cells -> (map version, mask)
        self._ray_tables: dict[tuple[Intrinsics, int], _RayTable] = {}

    @classmethod
    def from_snapshot(cls, snapshot: GridSnapshot, config: MapConfig | None = None) -> OccupancyMap:
        """A map holding ``snapshot``'s cells (occupied cells with full confidence), e.g. from a recording.

        ``config.resolution`` must equal the snapshot's; the grid takes the snapshot's origin and shape.
        """
        cfg = config if config is not None else MapConfig(resolution=snapshot.resolution)
        if not math.isclose(cfg.resolution, snapshot.resolution, rel_tol=1e-9):
            raise MappingError(
                f"snapshot resolution {snapshot.resolution} m differs from config resolution {cfg.resolution} m"
            )
        cells = np.asarray(snapshot.cells)
        if cells.ndim != 2 or cells.size == 0:
            raise MappingError(f"snapshot cells must be a non-empty 2-D array, got shape {cells.shape}")
        bad = ~np.isin(cells, (UNKNOWN, FREE, OCCUPIED))
        if bad.any():
            raise MappingError(
                f"snapshot cells must be -1, 0 or 100; found {sorted(set(cells[bad].tolist()))[:5]}"
            )
        grid = cls.__new__(cls)
        grid.config = cfg
        grid._init_arrays(cells.shape[0], cells.shape[1], snapshot.origin_x, snapshot.origin_y)
        grid._observed[:] = cells != UNKNOWN
        grid._log_odds[cells == FREE] = cfg.min_log_odds
        grid._log_odds[cells == OCCUPIED] = cfg.max_log_odds
        grid._refresh_state(slice(0, cells.shape[0]), slice(0, cells.shape[1]))
        return grid

    # ------------------------------------------------------------------ geometry

    @property
    def resolution(self) -> float:
        return self.config.resolution

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self._state.shape
        return (rows, cols)

    @property
    def version(self) -> int:
        """Increases whenever a cell changes state; caches of derived masks key on it."""
        return self._version

    @property
    def start_cell(self) -> Cell:
        return self.world_to_cell(0.0, 0.0)

    def world_to_cell(self, x: float, y: float) -> Cell:
        """The cell containing map point ``(x, y)``; it may lie off the grid (see ``contains``)."""
        res = self.config.resolution
        return (math.floor((y - self.origin_y) / res), math.floor((x - self.origin_x) / res))

    def cell_to_world(self, cell: Cell) -> tuple[float, float]:
        """Centre of ``cell`` in the map frame."""
        res = self.config.resolution
        return (self.origin_x + (cell[1] + 0.5) * res, self.origin_y + (cell[0] + 0.5) * res)

    def contains(self, cell: Cell) -> bool:
        rows, cols = self.shape
        return 0 <= cell[0] < rows and 0 <= cell[1] < cols

    def cells_within(self, x: float, y: float, radius: float) -> BoolGrid:
        """Mask of the cells whose centres lie within ``radius`` of ``(x, y)``."""
        mask = np.zeros(self.shape, np.bool_)
        window = self._window(x - radius, x + radius, y - radius, y + radius)
        if window is None:
            return mask
        rows, cols = window
        dx, dy = self._centre_offsets(rows, cols, x, y)
        mask[rows, cols] = dx * dx + dy * dy <= radius * radius
        return mask

    # ------------------------------------------------------------------ state

    def state(self) -> NDArray[np.int8]:
        """A copy of the cells: -1 unknown, 0 free, 100 occupied."""
        return self._state.copy()

    def snapshot(self) -> GridSnapshot:
        return GridSnapshot(self.origin_x, self.origin_y, self.config.resolution, self.state())

    def occupied_mask(self) -> BoolGrid:
        return np.equal(self._state, OCCUPIED)

    def free_mask(self) -> BoolGrid:
        return np.equal(self._state, FREE)

    def unknown_mask(self) -> BoolGrid:
        return np.equal(self._state, UNKNOWN)

    def frontier_mask(self) -> BoolGrid:
        """Free cells with an unknown 4-neighbour."""
        unknown = self.unknown_mask()
        near_unknown = np.zeros_like(unknown)
        near_unknown[1:, :] |= unknown[:-1, :]
        near_unknown[:-1, :] |= unknown[1:, :]
        near_unknown[:, 1:] |= unknown[:, :-1]
        near_unknown[:, :-1] |= unknown[:, 1:]
        return self.free_mask() & near_unknown

    def inflated_mask(self, squeeze: bool = False) -> BoolGrid:
        """Occupied cells grown by the agent radius (``squeeze``: by ``MapConfig.squeeze_radius``): where the
        agent's centre must never go."""
        radius = self.config.squeeze_cells if squeeze else self.config.inflation_cells
        cached = self._inflated.get(radius)
        if cached is None or cached[0] != self._version:
            cached = self._inflated[radius] = (self._version, _dilate(self._state == OCCUPIED, radius))
        return cached[1].copy()

    def traversable(self, unknown_is_free: bool = True, free_around: tuple[float, float] | None = None,
                    squeeze: bool = False) -> BoolGrid:
        """Where the agent's centre may be planned to go.

        Never inside inflated obstacles (``squeeze``: inflated by ``MapConfig.squeeze_radius`` only). Unknown
        cells count as traversable when ``unknown_is_free`` (optimistic planning, needed to explore); otherwise
        only known-free cells do. ``free_around`` is the agent's position: when it stands in an obstacle's
        inflation, the nearby cells that lead away from the obstacle become traversable, so it can get out
        (see ``_escape_cells``).
        """
        trav = ~self.inflated_mask(squeeze)
        if not unknown_is_free:
            trav &= self._state == FREE
        if self.config.trust_travelled:
            trav |= self._travelled & ~self._blocked
        if free_around is not None:
            trav |= self._escape_cells(free_around[0], free_around[1], trav)
        return trav

    def _escape_cells(self, x: float, y: float, trav: BoolGrid) -> BoolGrid:
        """Cells near an agent standing in an inflated zone from which it may leave it.

        Those within one agent radius that are not occupied and not closer to an obstacle than the
        agent's own cell: the agent may back away from or slide along an obstacle, never approach it.
        """
        escape = np.zeros(self.shape, np.bool_)
        here = self.world_to_cell(x, y)
        if not self.contains(here) or trav[here]:
            return escape
        radius = self._footprint_radius()
        reach = radius + self.config.agent_radius + 2.0 * self.config.resolution
        window = self._window(x - reach, x + reach, y - reach, y + reach)
        if window is None:
            return escape
        rows, cols = window
        import cv2  # local: keeps the module importable and light without OpenCV

        clear = (self._state[rows, cols] != OCCUPIED).astype(np.uint8)
        clearance = np.asarray(cv2.distanceTransform(clear, cv2.DIST_L2, cv2.DIST_MASK_PRECISE), np.float64)
        own = clearance[here[0] - rows.start, here[1] - cols.start]
        dx, dy = self._centre_offsets(rows, cols, x, y)
        escape[rows, cols] = (dx * dx + dy * dy <= radius * radius) & (clear > 0) & (clearance >= own - 1e-6)
        return escape

    # ------------------------------------------------------------------ updates

    def mark_blocked(self, x: float, y: float) -> bool:
        """Record an obstacle found by collision at map point ``(x, y)``; True if the cell changed state.

        Kept in a layer that free rays do not erase. Points off the grid are ignored (False).
        """
        cell = self.world_to_cell(x, y)
        if not self.contains(cell):
            return False
        r, c = cell
        self._blocked[r, c] = True
        self._observed[r, c] = True
        self._log_odds[r, c] = self.config.max_log_odds
        return self._refresh_state(slice(r, r + 1), slice(c, c + 1))

    def _travel(self, x: float, y: float) -> None:
        """The segment from the previous update's position to ``(x, y)``: cells the agent's centre crossed."""
        last = self._last_position
        self._last_position = (x, y)
        x0, y0 = last if last is not None else (x, y)
        n = max(1, math.ceil(math.hypot(x - x0, y - y0) / (0.5 * self.config.resolution)))
        for k in range(n + 1):
            cell = self.world_to_cell(x0 + (x - x0) * k / n, y0 + (y - y0) * k / n)
            if self.contains(cell):
                self._travelled[cell] = True

    def update(self, depth: NDArray[np.floating], intrinsics: Intrinsics, pose: Pose) -> bool:
        """Integrate one depth frame seen from camera ``pose`` (map frame); True if any cell changed state.

        ``depth`` is planar depth in metres (H x W matching ``intrinsics``); 0, NaN and inf are invalid.
        """
        depth_arr = np.asarray(depth)
        if depth_arr.shape != (intrinsics.height, intrinsics.width):
            raise MappingError(
                f"depth image shape {depth_arr.shape} does not match intrinsics "
                f"{intrinsics.height} x {intrinsics.width} (rows x cols)"
            )
        cfg = self.config
        res = cfg.resolution
        self._travel(pose.x, pose.y)
        table = self._ray_table(intrinsics)
        step = cfg.pixel_stride
        sampled = depth_arr[step // 2 :: step, step // 2 :: step].reshape(-1).astype(np.float64)
        world = pose.rotation() @ _ray_points(table.rays, sampled)
        px, py = pose.x, pose.y
        dx, dy, z = world[0], world[1], world[2] + pose.z  # dx, dy relative to the camera
        horizontal = np.hypot(dx, dy)

        near = horizontal <= cfg.max_range
        is_floor = z < cfg.floor_height
        is_obstacle = (z >= cfg.floor_height) & (z <= cfg.obstacle_height)
        carving = is_floor | is_obstacle

        # farthest ray end per azimuth bin: everything nearer in that bin was passed over
        carved_range, carved_dx, carved_dy = horizontal[carving], dx[carving], dy[carving]
        reach = np.minimum(carved_range, cfg.max_range)
        azimuth = np.arctan2(carved_dy, carved_dx)
        bins = _azimuth_bins(azimuth, math.radians(pose.yaw), table)
        reach_per_bin = np.zeros(table.n_bins, np.float64)
        np.maximum.at(reach_per_bin, bins, reach)
        # a single empty bin between two seen ones is a sampling gap, not a lack of evidence
        empty = reach_per_bin == 0.0
        gap_fill = np.minimum(np.roll(reach_per_bin, 1), np.roll(reach_per_bin, -1))
        reach_per_bin = np.where(empty, gap_fill, reach_per_bin)

        pad = self._footprint_radius() + res
        window = self._window(*_reach_extent(px, py, carved_dx, carved_dy, carved_range, cfg.max_range, pad))
        if window is None:
            return False
        rows, cols = window
        cdx, cdy = self._centre_offsets(rows, cols, px, py)
        cell_range = np.hypot(cdx, cdy)
        cell_bins = _azimuth_bins(np.arctan2(cdy, cdx), math.radians(pose.yaw), table)
        passed = cell_range <= reach_per_bin[cell_bins] + 1e-9

        hit = self._points_mask(rows, cols, px + dx[is_obstacle & near], py + dy[is_obstacle & near])
        passed |= self._points_mask(rows, cols, px + dx[is_floor & near], py + dy[is_floor & near])
        footprint = cell_range <= self._footprint_radius()

        log_odds = self._log_odds[rows, cols]
        log_odds[passed & ~hit] += np.float32(cfg.miss_log_odds)
        log_odds[hit] += np.float32(cfg.hit_log_odds)
        np.clip(log_odds, cfg.min_log_odds, cfg.max_log_odds, out=log_odds)
        log_odds[footprint] = np.float32(cfg.min_log_odds)
        self._blocked[rows, cols][footprint] = False
        self._observed[rows, cols] |= passed | hit | footprint
        return self._refresh_state(rows, cols)

    # ------------------------------------------------------------------ internals

    def _footprint_radius(self) -> float:
        # at least the agent's own cell, whatever the radius
        return max(self.config.agent_radius, self.config.resolution * 0.75)

    def _carve_footprint(self, x: float, y: float) -> None:
        inside = self.cells_within(x, y, self._footprint_radius())
        self._log_odds[inside] = self.config.min_log_odds
        self._observed[inside] = True

    def _refresh_state(self, rows: slice, cols: slice) -> bool:
        before = self._state[rows, cols]
        after = np.where(
            self._blocked[rows, cols] | (self._observed[rows, cols] & (self._log_odds[rows, cols] > 0.0)),
            np.int8(OCCUPIED),
            np.where(self._observed[rows, cols], np.int8(FREE), np.int8(UNKNOWN)),
        ).astype(np.int8)
        changed = bool(np.any(before != after))
        if changed:
            self._state[rows, cols] = after
            self._version += 1
        return changed

    def _window(self, x0: float, x1: float, y0: float, y1: float) -> tuple[slice, slice] | None:
        """Row and column slices of the cells overlapping the box, clipped to the grid; None if empty."""
        res = self.config.resolution
        rows, cols = self.shape
        c0 = max(0, math.floor((x0 - self.origin_x) / res))
        c1 = min(cols, math.floor((x1 - self.origin_x) / res) + 1)
        r0 = max(0, math.floor((y0 - self.origin_y) / res))
        r1 = min(rows, math.floor((y1 - self.origin_y) / res) + 1)
        if c0 >= c1 or r0 >= r1:
            return None
        return slice(r0, r1), slice(c0, c1)

    def _centre_offsets(
        self, rows: slice, cols: slice, x: float, y: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Offsets (dx, dy) from ``(x, y)`` to the centres of the window's cells, as 2-D arrays."""
        res = self.config.resolution
        xs = self.origin_x + (np.arange(cols.start, cols.stop) + 0.5) * res - x
        ys = self.origin_y + (np.arange(rows.start, rows.stop) + 0.5) * res - y
        return np.broadcast_to(xs[None, :], (ys.size, xs.size)), np.broadcast_to(ys[:, None], (ys.size, xs.size))

    def _points_mask(self, rows: slice, cols: slice, xs: NDArray[np.float64], ys: NDArray[np.float64]) -> BoolGrid:
        res = self.config.resolution
        mask = np.zeros((rows.stop - rows.start, cols.stop - cols.start), np.bool_)
        c = np.floor((xs - self.origin_x) / res).astype(np.int64) - cols.start
        r = np.floor((ys - self.origin_y) / res).astype(np.int64) - rows.start
        inside = (r >= 0) & (r < mask.shape[0]) & (c >= 0) & (c < mask.shape[1])
        mask[r[inside], c[inside]] = True
        return mask

    def _ray_table(self, intrinsics: Intrinsics) -> _RayTable:
        key = (intrinsics, self.config.pixel_stride)
        table = self._ray_tables.get(key)
        if table is None:
            step = self.config.pixel_stride
            us = np.arange(step // 2, intrinsics.width, step, dtype=np.float64)
            vs = np.arange(step // 2, intrinsics.height, step, dtype=np.float64)
            uu, vv = np.meshgrid((us + 0.5 - intrinsics.cx) / intrinsics.fx, (vs + 0.5 - intrinsics.cy) / intrinsics.fy)
            rays = np.stack([uu.ravel(), vv.ravel(), np.ones(uu.size)])
            # one bin per sampled column at the image centre, where columns are farthest apart in angle
            bin_width = step / intrinsics.fx
            n_bins = math.ceil(2.0 * math.pi / bin_width)
            table = _RayTable(rays, 2.0 * math.pi / n_bins, n_bins)
            self._ray_tables[key] = table
        return table


def _ray_points(rays: NDArray[np.float64], depth: NDArray[np.float64]) -> NDArray[np.float64]:
    """Camera-frame points (3 x N) of the rays whose ``depth`` is valid (finite, > 0): ``rays[:, valid] *
    depth[valid]`` bit for bit and in its memory layout (column-major), so a matrix product of it gets the
    same operands; built row by row with contiguous reads, where that product broadcast over a 3-long inner
    axis and cost several times as much."""
    valid = np.isfinite(depth) & (depth > 0.0)
    if not valid.all():
        rays, depth = rays.compress(valid, axis=1), depth.compress(valid)
    points = np.empty((depth.size, 3)).T
    for axis in range(3):
        np.multiply(rays[axis], depth, out=points[axis])
    return points


def _reach_extent(px: float, py: float, dx: NDArray[np.float64], dy: NDArray[np.float64],
                  horizontal: NDArray[np.float64], max_range: float, pad: float) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)``: the box round ``(px, py)`` grown by ``pad`` and holding the end of every ray, the
    ray ``(dx, dy)`` (of length ``horizontal``) cut at ``max_range``; the end is ``p + d * scale``, ``scale``
    being ``min(h, max_range) / max(h, 1e-9)`` (0 where h is 0).

    Without forming every end: a ray within range has ``scale = h / h = 1`` exactly, so its end is ``p + d``,
    and since rounding is monotone the least of those is ``p + min(d)`` (the greatest likewise); only the
    rays beyond range are scaled. Rays shorter than 1e-9 m end within 1e-9 m of ``p``, well inside ``pad``,
    whichever way they are counted."""
    far = horizontal > max_range
    near = ~far
    x0, x1, y0, y1 = px - pad, px + pad, py - pad, py + pad
    if near.any():
        x0 = min(x0, px + float(dx.min(where=near, initial=np.inf)))
        x1 = max(x1, px + float(dx.max(where=near, initial=-np.inf)))
        y0 = min(y0, py + float(dy.min(where=near, initial=np.inf)))
        y1 = max(y1, py + float(dy.max(where=near, initial=-np.inf)))
    if far.any():
        scale = max_range / horizontal[far]
        end_x, end_y = px + dx[far] * scale, py + dy[far] * scale
        x0, x1 = min(x0, float(end_x.min())), max(x1, float(end_x.max()))
        y0, y1 = min(y0, float(end_y.min())), max(y1, float(end_y.max()))
    return x0, x1, y0, y1


def _azimuth_bins(azimuth: NDArray[np.float64], yaw: float, table: _RayTable) -> NDArray[np.int64]:
    relative = np.mod(azimuth - yaw + math.pi, 2.0 * math.pi)
    return np.minimum((relative / table.bin_width).astype(np.int64), table.n_bins - 1)


def _dilate(mask: BoolGrid, radius_cells: float) -> BoolGrid:
    """Grow ``mask`` by a disk of ``radius_cells`` (centre-to-centre distance)."""
    if radius_cells <= 0.0 or not mask.any():
        return mask.copy()
    import cv2  # local: keeps the module importable and light without OpenCV

    reach = math.floor(radius_cells + 1e-9)
    offsets = np.arange(-reach, reach + 1)
    kernel = (offsets[:, None] ** 2 + offsets[None, :] ** 2 <= radius_cells**2 + 1e-9).astype(np.uint8)
    grown = cv2.dilate(mask.astype(np.uint8), kernel)
    return np.asarray(grown, dtype=np.bool_)
