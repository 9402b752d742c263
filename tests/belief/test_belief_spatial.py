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
