"""Small 3-D helpers on belief objects: their estimated boxes and point-to-box distances."""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import NDArray

from ogamus.core.types import Box, Intrinsics, ObjectBelief, Pose, Vec3

Bounds = tuple[Vec3, Vec3]


def bounds_of(obj: ObjectBelief) -> Bounds:
    """The object's estimated box; ``position`` +- ``size``/2 for objects without one (older records)."""
    if obj.bounds is not None:
        return obj.bounds
    return centred_bounds(obj.position, obj.size)


def centred_bounds(position: Vec3, size: Vec3) -> Bounds:
    half = [s / 2.0 for s in size]
    return ((position[0] - half[0], position[1] - half[1], position[2] - half[2]),
            (position[0] + half[0], position[1] + half[1], position[2] + half[2]))


def size_of(bounds: Bounds) -> Vec3:
    lo, hi = bounds
    return (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])


def distance_to_bounds(point: Vec3, bounds: Bounds) -> float:
    """Euclidean distance from ``point`` to the box (0 inside it)."""
    lo, hi = bounds
    dx = max(lo[0] - point[0], 0.0, point[0] - hi[0])
    dy = max(lo[1] - point[1], 0.0, point[1] - hi[1])
    dz = max(lo[2] - point[2], 0.0, point[2] - hi[2])
    # ``sum`` of the squares written out: its int start and left-to-right additions, so the same float
    return math.sqrt(0 + dx**2 + dy**2 + dz**2)


def inside_bounds(point: Vec3, bounds: Bounds, margin: float = 0.0, vertical_margin: float | None = None) -> bool:
    """Whether ``point`` is in the box grown by ``margin`` (``vertical_margin`` along z, if given)."""
    lo, hi = bounds
    dz = margin if vertical_margin is None else vertical_margin
    return (lo[0] - margin <= point[0] <= hi[0] + margin and lo[1] - margin <= point[1] <= hi[1] + margin
            and lo[2] - dz <= point[2] <= hi[2] + dz)


def grow(bounds: Bounds, margin: float) -> Bounds:
    lo, hi = bounds
    return ((lo[0] - margin, lo[1] - margin, lo[2] - margin), (hi[0] + margin, hi[1] + margin, hi[2] + margin))


def translate(bounds: Bounds, offset: Vec3) -> Bounds:
    lo, hi = bounds
    dx, dy, dz = offset
    return ((lo[0] + dx, lo[1] + dy, lo[2] + dz), (hi[0] + dx, hi[1] + dy, hi[2] + dz))


def project(point: Vec3, pose: Pose, intrinsics: Intrinsics) -> tuple[float, float, float] | None:
    """Image coordinates ``(u, v)`` (pixel ``u`` spans ``[u, u+1)``) and depth of a map point; None behind."""
    rotation = pose.rotation_rows()  # columns: camera right, down, forward in the map frame
    d = (point[0] - pose.x, point[1] - pose.y, point[2] - pose.z)
    x, y, z = (sum(rotation[k][axis] * d[k] for k in range(3)) for axis in range(3))
    if z <= 1e-6:
        return None
    return (intrinsics.fx * x / z + intrinsics.cx, intrinsics.fy * y / z + intrinsics.cy, z)


def projected_box(bounds: Bounds, pose: Pose, intrinsics: Intrinsics) -> tuple[float, float, float, float] | None:
    """The image rectangle covering the projections of the box's corners that lie in front of the camera.

    ``project`` of each corner, unrolled: a corner's camera coordinate is ``sum`` of three products (``0 +
    a + b + c``, left to right), and each product depends on one of the corner's map coordinates only, so
    the products are formed once per box face instead of once per corner; the additions and the corner
    order (hence the min and max of ties) are ``project``'s."""
    lo, hi = bounds
    rotation = pose.rotation_rows()  # columns: camera right, down, forward in the map frame
    xs = (lo[0] - pose.x, hi[0] - pose.x)
    ys = (lo[1] - pose.y, hi[1] - pose.y)
    zs = (lo[2] - pose.z, hi[2] - pose.z)
    # per camera axis: the first product with sum's int start added, then the other two
    first = [[0 + rotation[0][axis] * d for d in xs] for axis in range(3)]
    second = [[rotation[1][axis] * d for d in ys] for axis in range(3)]
    third = [[rotation[2][axis] * d for d in zs] for axis in range(3)]
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    us: list[float] = []
    vs: list[float] = []
    for i in range(2):
        for j in range(2):
            partial = (first[0][i] + second[0][j], first[1][i] + second[1][j], first[2][i] + second[2][j])
            for k in range(2):
                z = partial[2] + third[2][k]
                if z > 0.05:  # project's "in front" (z > 1e-6) and the corner test's depth above 5 cm
                    us.append(fx * (partial[0] + third[0][k]) / z + cx)
                    vs.append(fy * (partial[1] + third[1][k]) / z + cy)
    if not us:
        return None
    return (min(us), min(vs), max(us), max(vs))


def coverage(box: Box, region: tuple[float, float, float, float] | None) -> float:
    """Share of ``box``'s area inside ``region`` (0 when there is no region)."""
    if region is None:
        return 0.0
    x0, y0, x1, y1 = box
    ix = max(0.0, min(x1, region[2]) - max(x0, region[0]))
    iy = max(0.0, min(y1, region[3]) - max(y0, region[1]))
    area = (x1 - x0) * (y1 - y0)
    return ix * iy / area if area > 0 else 0.0


def pixel_rays(intrinsics: Intrinsics, us: NDArray[np.int_], vs: NDArray[np.int_]) -> NDArray[np.float64]:
    """Camera-frame rays with ``z = 1`` through the centres of pixels ``(us, vs)``."""
    x = (us.astype(np.float64) + 0.5 - intrinsics.cx) / intrinsics.fx
    y = (vs.astype(np.float64) + 0.5 - intrinsics.cy) / intrinsics.fy
    return np.stack([x, y, np.ones_like(x)], axis=-1)


def patch_points(intrinsics: Intrinsics, x0: int, y0: int, vs: NDArray[np.int_], us: NDArray[np.int_],
                 depth: NDArray[np.float64], span: tuple[int, int] | None = None) -> NDArray[np.float64]:
    """Camera-frame points of the pixels ``(x0 + us, y0 + vs)`` at ``depth``: ``pixel_rays(...) * depth`` bit
    for bit, with the rays' x and y computed once per column and row (a box's thousands of pixels share a few
    dozen of each). ``span``: the patch's (columns, rows) when the caller knows them, so that ``us`` and
    ``vs`` need not be scanned for their extent."""
    points = np.empty((depth.size, 3))
    if depth.size == 0:
        return points
    columns, rows = (int(us.max()) + 1, int(vs.max()) + 1) if span is None else span
    np.multiply(_ray_factors(intrinsics, x0, columns, across=True).take(us), depth, out=points[:, 0])
    np.multiply(_ray_factors(intrinsics, y0, rows, across=False).take(vs), depth, out=points[:, 1])
    points[:, 2] = depth
    return points


def _ray_factors(intrinsics: Intrinsics, start: int, count: int, *, across: bool) -> NDArray[np.float64]:
    """``(c + 0.5 - cx) / fx`` for the columns ``start .. start + count - 1`` (``across``), else the rows'
    ``(r + 0.5 - cy) / fy``: a slice of the image's, computed once per intrinsics, or computed here for
    pixels beyond the image (the same arithmetic per element, so the same values)."""
    size = intrinsics.width if across else intrinsics.height
    if start >= 0 and start + count <= size:
        return _image_ray_factors(intrinsics)[0 if across else 1][start:start + count]
    centre, focal = (intrinsics.cx, intrinsics.fx) if across else (intrinsics.cy, intrinsics.fy)
    factors: NDArray[np.float64] = (np.arange(start, start + count).astype(np.float64) + 0.5 - centre) / focal
    return factors


@functools.lru_cache(maxsize=64)
def _image_ray_factors(intrinsics: Intrinsics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    across = (np.arange(intrinsics.width).astype(np.float64) + 0.5 - intrinsics.cx) / intrinsics.fx
    down = (np.arange(intrinsics.height).astype(np.float64) + 0.5 - intrinsics.cy) / intrinsics.fy
    across.flags.writeable = False  # shared by every caller
    down.flags.writeable = False
    return across, down


def camera_to_map(points: NDArray[np.float64], pose: Pose) -> NDArray[np.float64]:
    """Camera-frame points (N x 3) into the pose's parent frame (the map frame for ``Observation.pose``)."""
    out: NDArray[np.float64] = points @ pose.rotation().T
    out += pose.position
    return out


def depth_points(depth: NDArray[np.float32], intrinsics: Intrinsics, pose: Pose,
                 stride: int = 1) -> NDArray[np.float64]:
    """Map-frame points (N x 3) of the valid-depth pixels of every ``stride``-th row and column."""
    sampled = depth[::stride, ::stride].astype(np.float64)
    vs, us = np.nonzero(np.isfinite(sampled) & (sampled > 0.0))
    return camera_to_map(pixel_rays(intrinsics, us * stride, vs * stride) * sampled[vs, us][:, None], pose)


def share_inside(points: NDArray[np.float64], bounds: Bounds, margin: float, total: int) -> float:
    """Share of ``total`` that the ``points`` inside the box grown by ``margin`` make up (0 when total is 0)."""
    if total == 0:
        return 0.0
    lo = np.asarray(bounds[0]) - margin
    hi = np.asarray(bounds[1]) + margin
    return float(np.count_nonzero(np.all((points >= lo) & (points <= hi), axis=1))) / total
