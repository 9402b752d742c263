"""Model inputs computed from one frame and 2-D boxes: numpy only, shared by extraction and inference.

The same functions build the training samples (from ground-truth boxes) and the learned plug-ins'
inputs (from belief boxes or detections), so a model never sees features computed two ways.

* ``open_crop``: the box with a 25 % margin (context: a drawer out of its dresser), resized to
  ``CROP_SIZE`` x ``CROP_SIZE``, as 4 channels: RGB in [0, 1] and depth relative to the crop's median
  depth (metres, clipped to +-1).
* ``open_features``: the box's normalised size, depth percentiles and 3-D extent (as below).
* ``relation_features``: ``RELATION_FEATURES`` numbers for an (item, receptacle) pair: normalised box
  coordinates, depth percentiles inside each box, the height range and horizontal centre of each box's
  back-projected pixels in the map frame, and pair terms (overlap, height gap, horizontal distance).
* ``box_crop`` / ``box_features``: the detector's second stage reads a detected box as a small RGB crop
  (``BOX_CROP_SIZE``, the same 25 % margin) and ``BOX_FEATURES`` numbers: the box as the relation model
  sees it, plus its size in metres.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ogamus.core.classes import CLASSES
from ogamus.core.types import Box, Intrinsics, Pose

DETECTOR_INPUT = 224  # side of the square frame the detector sees (here, not in models: plug-in configs check it)
CROP_SIZE = 64
CROP_CHANNELS = 4
CROP_MARGIN = 0.25
FEATURE_VERSION = 3
# Objects the relation model asks "on / inside what?" about: all but the floor-standing furniture, since
# fixed objects stand on receptacles too (a stove burner or microwave on a countertop, a houseplant on a shelf)
FLOOR_STANDING: frozenset[str] = frozenset({
    "countertop", "diningtable", "coffeetable", "sidetable", "shelf", "sofa", "armchair", "bed", "desk", "dresser",
    "toilet", "fridge", "cabinet", "drawer", "floorlamp", "chair", "garbagecan", "sinkbasin",
    # and what stands on the floor or hangs on a wall since the catalog follows AI2-THOR's (a sink's or a
    # bathtub's basin is part of it, as the sink basin always was)
    "sink", "bathtub", "bathtubbasin", "blinds", "showercurtain", "showerdoor", "toiletpaperhanger",
    "towelholder", "handtowelholder",
})
RELATION_ITEMS: frozenset[str] = frozenset(CLASSES) - FLOOR_STANDING
_BOX_FEATURES = 15
OPEN_FEATURES = _BOX_FEATURES - 4  # without the box position: where it sits in the image says nothing of open
RELATION_FEATURES = 2 * _BOX_FEATURES + 8
BOX_FEATURES = _BOX_FEATURES + 2
DEPTH_SCALE = 5.0  # metres; divides depths and heights to keep features near [-1, 1]
# the box classifier's crop: most household items span under 32 px of the 224 frame, so a larger crop would
# only repeat pixels (and cost three times the compute on the 2-core machine)
BOX_CROP_SIZE = 32
MIN_PIXELS = 20  # visible pixels of a ground-truth object below which it is not a sample


def input_spec() -> dict[str, Any]:
    """What the models' inputs are made of: a dataset and a checkpoint of another spec do not fit this code."""
    return {"crop_size": CROP_SIZE, "crop_channels": CROP_CHANNELS, "open_features": OPEN_FEATURES,
            "relation_features": RELATION_FEATURES, "box_crop_size": BOX_CROP_SIZE, "box_features": BOX_FEATURES,
            "feature_version": FEATURE_VERSION, "min_pixels": MIN_PIXELS}


def _resize_indices(start: int, stop: int, size: int) -> NDArray[np.int64]:
    """``size`` sample positions spread over ``[start, stop)`` (pixel centres, nearest neighbour)."""
    positions = start + (np.arange(size) + 0.5) * (stop - start) / size
    return np.clip(np.floor(positions).astype(np.int64), start, max(start, stop - 1))


def _resize_indices_many(starts: NDArray[np.int64], stops: NDArray[np.int64], size: int) -> NDArray[np.int64]:
    """``_resize_indices`` of many ranges, one row each (the same arithmetic, so the same positions)."""
    positions = starts[:, None] + (np.arange(size) + 0.5) * (stops - starts)[:, None] / size
    return np.clip(np.floor(positions).astype(np.int64), starts[:, None], np.maximum(starts, stops - 1)[:, None])


def expand_box(box: Box, margin: float, width: int, height: int) -> Box:
    x0, y0, x1, y1 = box
    mx, my = round((x1 - x0) * margin), round((y1 - y0) * margin)
    nx0, ny0 = max(0, x0 - mx), max(0, y0 - my)
    nx1, ny1 = min(width, x1 + mx), min(height, y1 + my)
    return (nx0, ny0, max(nx1, nx0 + 1), max(ny1, ny0 + 1))


def crop_resize(image: NDArray[np.generic], box: Box, size: int) -> NDArray[np.generic]:
    """Nearest-neighbour resize of ``image[y0:y1, x0:x1]`` to ``size`` x ``size`` (works for any dtype)."""
    x0, y0, x1, y1 = box
    rows = _resize_indices(y0, y1, size)
    cols = _resize_indices(x0, x1, size)
    return image[rows[:, None], cols[None, :]]


def open_crop(rgb: NDArray[np.uint8], depth: NDArray[np.float32], box: Box) -> NDArray[np.float32]:
    """The ``CROP_CHANNELS`` x ``CROP_SIZE`` x ``CROP_SIZE`` input of the ``open`` classifier."""
    h, w = depth.shape
    region = expand_box(box, CROP_MARGIN, w, h)
    colour = crop_resize(rgb, region, CROP_SIZE).astype(np.float32) / 255.0
    d = crop_resize(depth, region, CROP_SIZE).astype(np.float32)
    valid = d > 0
    median = float(np.median(d[valid])) if valid.any() else 0.0
    relative = np.where(valid, np.clip(d - median, -1.0, 1.0), 0.0).astype(np.float32)
    return np.concatenate([colour.transpose(2, 0, 1), relative[None]], axis=0)


def box_crop(rgb: NDArray[np.uint8], box: Box) -> NDArray[np.uint8]:
    """The box with a ``CROP_MARGIN`` margin as 3 x ``BOX_CROP_SIZE`` x ``BOX_CROP_SIZE`` uint8 RGB."""
    h, w = rgb.shape[:2]
    region = expand_box(box, CROP_MARGIN, w, h)
    return np.ascontiguousarray(crop_resize(rgb, region, BOX_CROP_SIZE).transpose(2, 0, 1))


def box_crop_pixels(boxes: list[Box], width: int, height: int) -> NDArray[np.int64]:
    """The pixels of ``box_crop`` of many boxes of a ``width`` x ``height`` frame, as flat indices (row times
    ``width`` plus column), N x ``BOX_CROP_SIZE`` x ``BOX_CROP_SIZE``: one gather reads every crop, channels last
    (the layout the box classifier runs in), from the frame's H*W x 3 rows."""
    regions = np.asarray([expand_box(b, CROP_MARGIN, width, height) for b in boxes], dtype=np.int64).reshape(-1, 4)
    rows = _resize_indices_many(regions[:, 1], regions[:, 3], BOX_CROP_SIZE)
    cols = _resize_indices_many(regions[:, 0], regions[:, 2], BOX_CROP_SIZE)
    return rows[:, :, None] * width + cols[:, None, :]


def box_features(depth: NDArray[np.float32], box: Box, intrinsics: Intrinsics, pose: Pose) -> NDArray[np.float32]:
    """``BOX_FEATURES`` floats: the box's place and shape in the frame, its depth percentiles and 3-D extent
    (as the relation model's) and its width and height in metres at its median depth: a book, a towel and a
    laptop can look alike in a small crop, not in size."""
    feats, _ = _box_features(depth, box, intrinsics, pose)
    x0, y0, x1, y1 = box
    distance = feats[8] * DEPTH_SCALE
    return np.asarray([*feats, (x1 - x0) / intrinsics.fx * distance, (y1 - y0) / intrinsics.fy * distance],
                      dtype=np.float32)


def box_features_many(depth: NDArray[np.float32], boxes: list[Box], intrinsics: Intrinsics,
                      pose: Pose) -> NDArray[np.float32]:
    """``box_features`` of many boxes of one frame at once (N x ``BOX_FEATURES``): the back-projection of every
    box's points in one product and the percentiles read from each box's sorted values, instead of numpy calls
    per feature (the detector's second stage reads up to 50 boxes a frame). Equal to ``box_features`` up to
    float rounding (linear interpolation as numpy's); a box's row does not depend on the other boxes."""
    n = len(boxes)
    if n == 0:
        return np.zeros((0, BOX_FEATURES), dtype=np.float32)
    w, h = intrinsics.width, intrinsics.height
    # a pixel's camera-frame x and y over its depth, per column and row: _box_points' arithmetic, once a frame
    across = np.broadcast_to((np.arange(depth.shape[1]) + 0.5 - intrinsics.cx) / intrinsics.fx, depth.shape)
    down = np.broadcast_to(((np.arange(depth.shape[0]) + 0.5 - intrinsics.cy) / intrinsics.fy)[:, None], depth.shape)
    depth_sorted, grid_x, grid_y, grid_d = [], [], [], []
    # a simulator frame has depth everywhere but where nothing lies within the far plane (1 in 450 frames): each
    # box's valid pixels are then all of them, read without the masks
    everywhere = bool((depth > 0).all())
    for x0, y0, x1, y1 in boxes:
        values = depth[y0:y1, x0:x1]
        if everywhere:
            depth_sorted.append(np.sort(values, axis=None))
            grid_x.append(across[y0:y1:2, x0:x1:2].ravel())  # _box_points' pixels: every 2nd row and column
            grid_y.append(down[y0:y1:2, x0:x1:2].ravel())
            grid_d.append(values[::2, ::2].ravel())
            continue
        valid = values > 0
        depth_sorted.append(np.sort(values[valid]))
        keep = valid[::2, ::2]
        grid_x.append(across[y0:y1:2, x0:x1:2][keep])
        grid_y.append(down[y0:y1:2, x0:x1:2][keep])
        grid_d.append(values[::2, ::2][keep])
    depth_counts = np.asarray([len(v) for v in depth_sorted])
    depth_q = _sorted_quantiles(np.concatenate(depth_sorted)[None], depth_counts, (10.0, 50.0, 90.0))
    d10, d50, d90 = depth_q[:, :, 0].T / DEPTH_SCALE
    d = np.concatenate(grid_d).astype(np.float64)
    # 3 x N, the camera-frame points turned to map axes: each box's x, y and z a contiguous run, sorted in
    # place below (_box_points' N x 3 product, the same sums; transposing an N x 3 one costs 10 times more)
    by_axis = pose.rotation() @ np.stack([np.concatenate(grid_x) * d, np.concatenate(grid_y) * d, d])
    counts = np.asarray([len(g) for g in grid_d])
    for end, count in zip(np.cumsum(counts).tolist(), counts.tolist(), strict=True):
        by_axis[:, end - count:end].sort(axis=1)
    rel_q = _sorted_quantiles(by_axis, counts, (10.0, 50.0, 90.0))
    z = rel_q[:, :, 2] / DEPTH_SCALE
    spread = np.hypot(rel_q[:, 2, 0] - rel_q[:, 0, 0], rel_q[:, 2, 1] - rel_q[:, 0, 1]) / DEPTH_SCALE
    box = np.asarray(boxes, dtype=np.float64)
    bw, bh = box[:, 2] - box[:, 0], box[:, 3] - box[:, 1]
    area = np.maximum(1.0, bw * bh)
    distance = d50 * DEPTH_SCALE
    out = np.stack([box[:, 0] / w, box[:, 1] / h, box[:, 2] / w, box[:, 3] / h, bw / w, bh / h,
                    np.log(area / (w * h)) / 10.0, d10, d50, d90, depth_counts / area,
                    z[:, 0], z[:, 1], z[:, 2], spread, bw / intrinsics.fx * distance, bh / intrinsics.fy * distance],
                   axis=1)
    return out.astype(np.float32)


def _sorted_quantiles(ordered: NDArray[np.floating[Any]], counts: NDArray[np.int_],
                      percentiles: tuple[float, ...]) -> NDArray[np.float64]:
    """Per consecutive segment of the columns of ``ordered`` (segment k holds ``counts[k]`` of them, each row
    sorted within each segment), each row's percentiles with numpy's default (linear) interpolation, in
    float64: segments x percentiles x rows, 0 for an empty segment."""
    segments = len(counts)
    out = np.zeros((segments, len(percentiles), ordered.shape[0]))
    if ordered.shape[1] == 0:
        return out
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    filled = counts > 0
    size = counts[filled].astype(np.float64)
    last = counts[filled] - 1
    for j, p in enumerate(percentiles):
        q = p / 100.0
        virtual = size * q + (1.0 - q) - 1.0  # numpy's index for the linear method
        below = np.floor(virtual)
        gamma = virtual - below
        lo = np.minimum(np.maximum(below.astype(np.int64), 0), last) + starts[filled]
        hi = np.minimum(np.maximum(below.astype(np.int64) + 1, 0), last) + starts[filled]
        a, b = ordered[:, lo].astype(np.float64), ordered[:, hi].astype(np.float64)
        diff = b - a
        out[filled, j] = np.where(gamma >= 0.5, b - diff * (1.0 - gamma), a + diff * gamma).T
    return out


def open_features(depth: NDArray[np.float32], box: Box, intrinsics: Intrinsics, pose: Pose) -> NDArray[np.float32]:
    """``OPEN_FEATURES`` floats of the box's shape and 3-D extent (an open door widens and deepens it)."""
    return np.asarray(_box_features(depth, box, intrinsics, pose)[0][4:], dtype=np.float32)


def _box_points(depth: NDArray[np.float32], box: Box, intrinsics: Intrinsics, pose: Pose,
                stride: int = 2) -> NDArray[np.float64]:
    """Map-frame points of the valid depth pixels in ``box`` (every ``stride``-th row and column)."""
    x0, y0, x1, y1 = box
    vs, us = np.mgrid[y0:y1:stride, x0:x1:stride]
    d = depth[vs, us].astype(np.float64)
    keep = d > 0
    if not keep.any():
        return np.zeros((0, 3))
    us, vs, d = us[keep], vs[keep], d[keep]
    cam = np.stack([(us + 0.5 - intrinsics.cx) / intrinsics.fx * d, (vs + 0.5 - intrinsics.cy) / intrinsics.fy * d,
                    d], axis=1)
    rel = cam @ pose.rotation().T  # relative to the camera position, map axes
    return np.asarray(rel, dtype=np.float64)


def _box_features(depth: NDArray[np.float32], box: Box, intrinsics: Intrinsics,
                  pose: Pose) -> tuple[list[float], NDArray[np.float64]]:
    w, h = intrinsics.width, intrinsics.height
    x0, y0, x1, y1 = box
    area = max(1, (x1 - x0) * (y1 - y0))
    values = depth[y0:y1, x0:x1]
    valid = values[values > 0]
    if valid.size:
        d10, d50, d90 = (float(v) / DEPTH_SCALE for v in np.percentile(valid, [10, 50, 90]))
    else:
        d10 = d50 = d90 = 0.0
    points = _box_points(depth, box, intrinsics, pose)
    if len(points):
        # one call for every column's percentiles: each column's order statistics, as three calls gave
        low, mid, high = np.percentile(points, [10, 50, 90], axis=0)
        z10, z50, z90 = (float(v) / DEPTH_SCALE for v in (low[2], mid[2], high[2]))
        cx, cy = (float(v) / DEPTH_SCALE for v in np.median(points[:, :2], axis=0))
        spread = float(np.hypot(*(high[:2] - low[:2]))) / DEPTH_SCALE
    else:
        z10 = z50 = z90 = cx = cy = spread = 0.0
    feats = [x0 / w, y0 / h, x1 / w, y1 / h, (x1 - x0) / w, (y1 - y0) / h, math.log(area / (w * h)) / 10.0,
             d10, d50, d90, valid.size / area, z10, z50, z90, spread]
    return feats, np.array([cx, cy, z10, z90])


class FrameBoxes:
    """The box features of one frame, each box's computed once: a box is in many relation pairs."""

    def __init__(self, depth: NDArray[np.float32], intrinsics: Intrinsics, pose: Pose) -> None:
        self.depth, self.intrinsics, self.pose = depth, intrinsics, pose
        self._memo: dict[Box, tuple[list[float], NDArray[np.float64]]] = {}

    def features(self, box: Box) -> tuple[list[float], NDArray[np.float64]]:
        known = self._memo.get(box)
        if known is None:
            known = self._memo[box] = _box_features(self.depth, box, self.intrinsics, self.pose)
        return known


def relation_features(depth: NDArray[np.float32], item: Box, receptacle: Box, intrinsics: Intrinsics,
                      pose: Pose, frame: FrameBoxes | None = None) -> NDArray[np.float32]:
    """``RELATION_FEATURES`` floats describing whether ``item`` may be on / inside ``receptacle``;
    ``frame``: the frame's features of boxes seen in other pairs (``depth``, ``intrinsics`` and ``pose``'s)."""
    boxes = frame or FrameBoxes(depth, intrinsics, pose)
    fa, ga = boxes.features(item)
    fr, gr = boxes.features(receptacle)
    ax0, ay0, ax1, ay1 = item
    rx0, ry0, rx1, ry1 = receptacle
    iw = max(0, min(ax1, rx1) - max(ax0, rx0))
    ih = max(0, min(ay1, ry1) - max(ay0, ry0))
    inter = iw * ih
    area_a = max(1, (ax1 - ax0) * (ay1 - ay0))
    area_r = max(1, (rx1 - rx0) * (ry1 - ry0))
    pair = [inter / area_a, inter / area_r, inter / (area_a + area_r - inter),
            float(ga[2] - gr[3]),  # item bottom minus receptacle top
            float(ga[3] - gr[3]),  # item top minus receptacle top
            float(np.hypot(ga[0] - gr[0], ga[1] - gr[1])),
            (ay1 - ry1) / intrinsics.height, pose.horizon / 60.0]
    return np.asarray([*fa, *fr, *pair], dtype=np.float32)
