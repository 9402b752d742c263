"""Back-projection helpers of ``ogamus.belief.spatial``."""

from __future__ import annotations

import numpy as np

from ogamus.belief.spatial import patch_points, pixel_rays
from ogamus.core.types import Intrinsics


def test_patch_points_are_pixel_rays_times_depth_bit_for_bit() -> None:
    intrinsics = Intrinsics.from_fov(224, 224, 79.0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        x0, y0 = (int(v) for v in rng.integers(0, 150, 2))
        h, w = (int(v) for v in rng.integers(1, 70, 2))
        vs, us = np.nonzero(rng.random((h, w)) < 0.7)
        depth = rng.uniform(0.2, 8.0, vs.size)
        expected = pixel_rays(intrinsics, us + x0, vs + y0) * depth[:, None]
        assert np.array_equal(patch_points(intrinsics, x0, y0, vs, us, depth), expected)


def test_patch_points_of_no_pixels() -> None:
    none = np.zeros(0, dtype=np.int64)
    assert patch_points(Intrinsics.from_fov(224, 224, 79.0), 3, 4, none, none, np.zeros(0)).shape == (0, 3)


def test_projected_box_is_the_projection_of_each_corner_bit_for_bit() -> None:
    """The unrolled projection gives what projecting the eight corners one by one gives, to the last bit,
    boxes behind, beside and around the camera, flat ones and poses with zero angles included."""
    import struct

    from ogamus.belief.spatial import project, projected_box
    from ogamus.core.types import Pose

    def by_corners(bounds: tuple[tuple[float, float, float], tuple[float, float, float]], pose: Pose,
                   k: Intrinsics) -> tuple[float, float, float, float] | None:
        us, vs = [], []
        for x in (bounds[0][0], bounds[1][0]):
            for y in (bounds[0][1], bounds[1][1]):
                for z in (bounds[0][2], bounds[1][2]):
                    seen = project((x, y, z), pose, k)
                    if seen is not None and seen[2] > 0.05:
                        us.append(seen[0])
                        vs.append(seen[1])
        return (min(us), min(vs), max(us), max(vs)) if us else None

    rng = np.random.default_rng(9)
    k = Intrinsics.from_fov(224, 224, 79.0)
    seen = 0
    for _ in range(4000):
        lo = rng.uniform(-4.0, 4.0, 3)
        hi = lo + rng.uniform(0.0, 2.0, 3) * (rng.random(3) < 0.9)
        bounds = ((float(lo[0]), float(lo[1]), float(lo[2])), (float(hi[0]), float(hi[1]), float(hi[2])))
        pose = Pose(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.choice([0.0, 1.5])),
                    float(rng.choice([0.0, 90.0, rng.uniform(-180, 180)])), float(rng.choice([0.0, 30.0, -30.0])))
        got, expected = projected_box(bounds, pose, k), by_corners(bounds, pose, k)
        assert (got is None) == (expected is None)
        if got is not None and expected is not None:
            assert struct.pack("4d", *got) == struct.pack("4d", *expected)
            seen += 1
    assert seen > 1000


def test_distance_to_bounds_is_the_sum_of_squares_bit_for_bit() -> None:
    import math
    import struct

    from ogamus.belief.spatial import distance_to_bounds

    rng = np.random.default_rng(4)
    for _ in range(5000):
        point = tuple(float(v) for v in rng.choice([rng.uniform(-3, 3), 0.0, -0.0], 3))
        lo = rng.uniform(-3.0, 3.0, 3)
        hi = lo + rng.uniform(0.0, 2.0, 3) * (rng.random(3) < 0.8)
        bounds = (tuple(float(v) for v in lo), tuple(float(v) for v in hi))
        expected = math.sqrt(sum(max(bounds[0][k] - point[k], 0.0, point[k] - bounds[1][k]) ** 2 for k in range(3)))
        assert struct.pack("d", distance_to_bounds(point, bounds)) == struct.pack("d", expected)
