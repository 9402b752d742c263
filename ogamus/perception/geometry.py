"""Where a detection is in the map frame: back-projection of its box through the depth image.

Position follows the paper: the mean back-projected point of the *central part* of the box
(``central_fraction`` of its width and height, 0.5 by default), skipping invalid depth (0). Only the box
and the depth image are used, never the ground-truth mask, so ground-truth and learned detectors are
treated alike. The extent is a robust estimate from the whole box: pixels whose depth lies within a
band around the median depth of the central part (to drop the background seen around the object),
then per-axis percentiles of their map-frame points.

Pixel ``(u, v)`` covers ``[u, u+1) x [v, v+1)``; its ray passes through the pixel centre ``(u + 0.5,
v + 0.5)``, which is where a rasteriser samples depth. Depth is planar (camera ``z``), so a pixel's
camera-frame point is ``depth * ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ogamus.belief.spatial import camera_to_map, patch_points
from ogamus.core.errors import ConfigError
from ogamus.core.types import Box, Detection, Intrinsics, Observation, Pose, Vec3

Points = NDArray[np.float64]  # N x 3


@dataclass(frozen=True)
class GeometryConfig:
    central_fraction: float = 0.5  # share of the box width and height whose points give the position
    extent_percentiles: tuple[float, float] = (5.0, 95.0)  # robust min / max of the object's points
    extent_band: float = 0.30  # metres: pixels this close in depth to the median belong to the object...
    extent_band_relative: float = 0.25  # ...or within this fraction of the median depth, whichever is wider
    extent_gap: float = 0.10  # metres: a jump in depth wider than this (or than the relative one) ends the object
    extent_gap_relative: float = 0.05
    floor_clearance: float = 0.03  # metres: points this low are floor (z = 0 in the map frame), not object
    max_depth: float = 100.0  # metres; depth beyond this is treated as invalid, like 0

    def __post_init__(self) -> None:
        if not 0.0 < self.central_fraction <= 1.0:
            raise ConfigError(f"central_fraction must be in (0, 1], got {self.central_fraction}")
        lo, hi = self.extent_percentiles
        if not 0.0 <= lo < hi <= 100.0:
            raise ConfigError(f"extent_percentiles must satisfy 0 <= lo < hi <= 100, got {self.extent_percentiles}")
        if min(self.extent_band, self.extent_band_relative, self.extent_gap, self.extent_gap_relative) < 0.0:
            raise ConfigError(
                f"extent bands and gaps must be >= 0, got {self.extent_band}, {self.extent_band_relative}, "
                f"{self.extent_gap}, {self.extent_gap_relative}"
            )
        if not self.max_depth > 0.0:
            raise ConfigError(f"max_depth must be > 0, got {self.max_depth}")


@dataclass(frozen=True)
class Localization:
    """A detection placed in the map frame."""

    position: Vec3  # mean point of the central part of the box
    bounds: tuple[Vec3, Vec3]  # robust axis-aligned extent (min corner, max corner); contains position
    points: int  # valid depth pixels behind the position

    @property
    def size(self) -> Vec3:
        lo, hi = self.bounds
        return (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])


def central_box(box: Box, fraction: float) -> Box:
    """The middle ``fraction`` of ``box`` in each direction, at least one pixel, centred (rounding down)."""
    x0, y0, x1, y1 = box

    def middle(a: int, b: int) -> tuple[int, int]:
        extent = b - a
        keep = max(1, round(extent * fraction))
        start = a + (extent - keep) // 2
        return start, start + keep

    cx0, cx1 = middle(x0, x1)
    cy0, cy1 = middle(y0, y1)
    return (cx0, cy0, cx1, cy1)


def clip_box(box: Box, intrinsics: Intrinsics) -> Box:
    x0, y0, x1, y1 = box
    return (max(0, x0), max(0, y0), min(intrinsics.width, x1), min(intrinsics.height, y1))


def back_project_box(
    depth: NDArray[np.float32], intrinsics: Intrinsics, box: Box, max_depth: float = 100.0
) -> tuple[Points, NDArray[np.float64]]:
    """Camera-frame points of the valid-depth pixels inside ``box``, and their depths."""
    x0, y0, x1, y1 = clip_box(box, intrinsics)
    if x1 <= x0 or y1 <= y0:
        return np.zeros((0, 3)), np.zeros(0)
    patch = depth[y0:y1, x0:x1].astype(np.float64)
    vs, us = np.nonzero(_valid_depth(patch, max_depth))
    d = patch[vs, us]
    return patch_points(intrinsics, x0, y0, vs, us, d, span=(x1 - x0, y1 - y0)), d


def _valid_depth(patch: NDArray[np.float64], max_depth: float) -> NDArray[np.bool_]:
    """Finite, > 0 and <= ``max_depth``; with a finite ``max_depth`` the two comparisons alone say so (NaN and
    +-inf fail one of them)."""
    valid: NDArray[np.bool_] = (patch > 0.0) & (patch <= max_depth)
    if not math.isfinite(max_depth):
        valid &= np.isfinite(patch)
    return valid


def localize(
    depth: NDArray[np.float32], intrinsics: Intrinsics, pose: Pose, box: Box,
    config: GeometryConfig | None = None,
) -> Localization | None:
    """Map-frame position and extent of whatever ``box`` shows; None when its centre has no valid depth."""
    cfg = config or GeometryConfig()
    clipped = clip_box(box, intrinsics)
    x0, y0, x1, y1 = clipped
    if x1 <= x0 or y1 <= y0:
        return None
    # the box's pixels are back-projected once; the central part is a mask on them (same pixels, same order)
    patch = depth[y0:y1, x0:x1].astype(np.float64)
    valid = _valid_depth(patch, cfg.max_depth)
    cx0, cy0, cx1, cy1 = central_box(clipped, cfg.central_fraction)
    inner = np.zeros_like(valid)
    inner[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0] = True
    central = np.flatnonzero(inner[valid])
    if central.size == 0:
        return None
    box_depth = patch[valid]
    vs, us = np.nonzero(valid)
    box_points = camera_to_map(patch_points(intrinsics, x0, y0, vs, us, box_depth, span=(x1 - x0, y1 - y0)), pose)
    # ``mean(axis=0)`` is this very sum (row after row) over the count, without its checks
    position = np.add.reduce(box_points.take(central, axis=0), axis=0) / central.size
    reference = _median(box_depth.take(central))
    object_points = box_points.compress(_object_pixels(box_depth, box_points[:, 2], reference, cfg), axis=0)
    lo, hi = percentiles(object_points, cfg.extent_percentiles)
    lo, hi = np.minimum(lo, position), np.maximum(hi, position)
    return Localization(_vec(position), (_vec(lo), _vec(hi)), int(central.size))


def _median(values: NDArray[np.float64]) -> float:
    """``np.median`` of a 1-D array without NaNs, bit for bit: the middle order statistic, or the mean of the two."""
    half = values.size // 2
    if values.size % 2:
        return float(np.partition(values, half)[half])
    part = np.partition(values, (half - 1, half))
    return float((part[half - 1] + part[half]) / 2)


def _object_pixels(
    depth: NDArray[np.float64], height: NDArray[np.float64], reference: float, cfg: GeometryConfig
) -> NDArray[np.bool_]:
    """Which box pixels belong to the object whose central depth is ``reference``.

    Kept: depth within the band around ``reference``; above the floor (``floor_clearance``) unless
    that leaves nothing; and depth-connected to ``reference`` (no gap wider than the allowed one
    between consecutive sorted depths), which cuts off a wall or furniture standing behind.
    """
    band = max(cfg.extent_band, cfg.extent_band_relative * reference)
    keep = np.abs(depth - reference) <= band
    off_floor = keep & (height > cfg.floor_clearance)
    if off_floor.any():
        keep = off_floor
    elif not keep.any():  # only with a zero band: fall back to the pixel nearest the reference depth
        keep = np.zeros_like(keep)
        keep[int(np.argmin(np.abs(depth - reference)))] = True
        return keep
    values = depth[keep]
    gap = max(cfg.extent_gap, cfg.extent_gap_relative * reference)
    if _one_run(values, gap):  # most boxes: no break, so every kept pixel is connected (no sort needed)
        return keep
    values.sort()
    breaks = np.flatnonzero(np.diff(values) > gap)  # run k spans [starts[k], ends[k])
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks + 1, [len(values)]])
    nearest = int(np.argmin(np.abs(values - reference)))
    run = int(np.searchsorted(ends, nearest, side="right"))
    # a run holds every kept depth between its first and last value (a break is a step wider than ``gap``
    # >= 0, never one between equal depths), so the run is a range of depths: no argsort of the pixels needed
    connected: NDArray[np.bool_] = keep & (depth >= values[starts[run]]) & (depth <= values[ends[run] - 1])
    return connected


_RUN_BUCKETS = 4096  # more buckets than this (a gap tiny against the depth range): sort instead


def _one_run(values: NDArray[np.float64], gap: float) -> bool:
    """True only when the sorted ``values`` (unsorted here, not empty) have no step wider than ``gap``.

    Without sorting: the range cut into buckets a third of ``gap`` wide, every bucket holding a value. Two
    neighbours in sorted order then lie in the same or adjacent buckets (the bucket index is monotone in the
    value), so they differ by less than two thirds of ``gap`` plus rounding, and ``diff > gap`` holds nowhere.
    False says nothing: the caller sorts."""
    low = float(values.min())
    span = float(values.max()) - low
    if span <= gap:  # every step is at most the span (subtraction rounds monotonically)
        return True
    width = gap / 3.0
    if not width > 0.0 or span / width > _RUN_BUCKETS:
        return False
    buckets = ((values - low) / width).astype(np.intp)  # >= 0, so the cast floors
    return bool(np.bincount(buckets).all())


def percentiles(points: NDArray[np.float64], qs: tuple[float, float]) -> NDArray[np.float64]:
    """``np.percentile(points, qs, axis=0)`` (its default linear method) bit for bit, without the general
    function's checks and copies: numpy's virtual indexes and interpolation, step by step in float64 scalars
    (the same IEEE operations numpy applies per element), over the order statistics it reads
    (``order_statistics``)."""
    n = points.shape[0]
    plan: list[tuple[int, int, float]] = []  # per q: the two ranks it interpolates between, and gamma
    for q in qs:
        virtual = (n - 1) * (q / 100)
        if virtual >= n - 1:
            previous, first, second = -1.0, n - 1, n - 1
        elif virtual < 0:
            previous, first, second = 0.0, 0, 0
        else:
            below = math.floor(virtual)
            previous, first, second = float(below), below % n, (below + 1) % n
        plan.append((first, second, virtual - previous))
    stats = order_statistics(points, {k for first, second, _ in plan for k in (first, second)})
    columns = {k: v.tolist() for k, v in stats.items()}
    rows: list[list[float]] = []
    for first, second, gamma in plan:
        row = []
        for a, b in zip(columns[first], columns[second], strict=True):
            diff = b - a
            row.append(b - diff * (1 - gamma) if gamma >= 0.5 else a + diff * gamma)
        rows.append(row)
    return np.array(rows)


def order_statistics(points: NDArray[np.float64], ranks: set[int]) -> dict[int, NDArray[np.float64]]:
    """Per column of ``points`` (N x 3), the ``k``-th smallest value for each ``k`` in ``ranks``.

    One single-rank partition per rank, from the highest down, each over the prefix the previous one left
    (which holds the smallest values), and the prefix's maximum for the rank just below it: numpy's
    partition with several ranks at once is several times slower on a few thousand points."""
    columns = np.ascontiguousarray(points.T)
    stats: dict[int, NDArray[np.float64]] = {}
    limit = columns.shape[1]  # columns[:, :limit] holds the ``limit`` smallest values of each column
    for k in sorted(ranks, reverse=True):
        if k == limit - 1:
            stats[k] = columns[:, :limit].max(axis=1)
        else:
            prefix = columns[:, :limit]
            prefix.partition(k, axis=1)
            stats[k] = prefix[:, k].copy()
            limit = k
    return stats


def localize_detections(
    observation: Observation, detections: Sequence[Detection], config: GeometryConfig | None = None
) -> tuple[Localization | None, ...]:
    return tuple(
        localize(observation.depth, observation.intrinsics, observation.pose, d.bbox, config) for d in detections
    )


def _vec(a: NDArray[np.float64]) -> Vec3:
    return (float(a[0]), float(a[1]), float(a[2]))
