import math

import numpy as np
import pytest

from ogamus.belief.spatial import camera_to_map
from ogamus.core import ConfigError, Intrinsics, Pose
from ogamus.perception.geometry import GeometryConfig, back_project_box, central_box, localize, percentiles
from ogamus.perception.testing import SyntheticObject, render


def test_central_box_keeps_the_middle_fraction() -> None:
    assert central_box((10, 20, 30, 60), 0.5) == (15, 30, 25, 50)
    assert central_box((0, 0, 3, 3), 0.5) == (0, 0, 2, 2)  # 1.5 px rounds to 2, the odd pixel left over goes last
    assert central_box((4, 4, 5, 5), 0.1) == (4, 4, 5, 5)  # never empty


def test_a_fronto_parallel_plane_back_projects_to_its_depth() -> None:
    k = Intrinsics.from_fov(64, 48, 60.0)
    depth = np.full((48, 64), 2.0, np.float32)
    points, d = back_project_box(depth, k, (0, 0, 64, 48))
    assert points.shape == (64 * 48, 3)
    np.testing.assert_allclose(points[:, 2], 2.0)
    np.testing.assert_allclose(points.mean(axis=0), [0.0, 0.0, 2.0], atol=1e-9)  # pixel centres are symmetric
    assert d.min() == d.max() == pytest.approx(2.0)


@pytest.mark.parametrize("yaw,horizon", [(0.0, 0.0), (90.0, 30.0), (-135.0, -20.0), (37.0, 60.0)])
def test_a_box_at_known_depth_lands_on_the_right_map_point(yaw: float, horizon: float) -> None:
    pose = Pose(1.0, -2.0, 1.5, yaw, horizon)
    k = Intrinsics.from_fov(120, 120, 90.0)
    distance = 2.5
    forward = pose.forward()
    centre = np.array(pose.position) + distance * forward
    # a cube whose near face is perpendicular to the view only for axis-aligned views; take a thin
    # camera-facing patch instead: a plane of valid depth inside a box, background invalid (0)
    depth = np.zeros((120, 120), np.float32)
    depth[40:80, 40:80] = distance
    loc = localize(depth, k, pose, (40, 40, 80, 80))
    assert loc is not None
    np.testing.assert_allclose(loc.position, centre, atol=1e-6)
    assert loc.points == 20 * 20
    lo, hi = loc.bounds
    assert all(lo[i] <= loc.position[i] <= hi[i] for i in range(3))


def test_camera_to_map_matches_the_pose_transform() -> None:
    pose = Pose(0.5, 0.25, 1.2, 120.0, 15.0)
    pts = np.array([[0.1, -0.2, 1.0], [0.0, 0.0, 3.0]])
    transform = pose.camera_to_parent()
    expected = (transform @ np.c_[pts, np.ones(2)].T).T[:, :3]
    np.testing.assert_allclose(camera_to_map(pts, pose), expected)


def test_invalid_depth_is_ignored_and_an_all_invalid_centre_gives_none() -> None:
    k = Intrinsics.from_fov(40, 40, 90.0)
    pose = Pose(0.0, 0.0, 1.5, 0.0, 0.0)
    depth = np.full((40, 40), 3.0, np.float32)
    depth[::2, ::2] = 0.0  # holes everywhere
    loc = localize(depth, k, pose, (10, 10, 30, 30))
    assert loc is not None and loc.position[0] == pytest.approx(3.0)
    depth[15:25, 15:25] = 0.0
    assert localize(depth, k, pose, (10, 10, 30, 30)) is None


def test_position_uses_the_central_part_and_extent_ignores_far_background() -> None:
    """A box seen head-on: its box in the image also covers the wall 2 m behind it."""
    pose = Pose(0.0, 0.0, 1.0, 0.0, 0.0)
    k = Intrinsics.from_fov(96, 96, 90.0)
    cube = SyntheticObject("box_a", "box", (2.0, -0.3, 0.7), (2.6, 0.3, 1.3))
    depth, mask = render([cube], pose, k, room=((-5.0, -5.0, 0.0), (4.6, 5.0, 3.0)))
    ys, xs = np.nonzero(mask == 0)
    loose = (int(xs.min()) - 4, int(ys.min()) - 4, int(xs.max()) + 5, int(ys.max()) + 5)  # box with background
    loc = localize(depth, k, pose, loose)
    assert loc is not None
    assert loc.position == pytest.approx((2.0, 0.0, 1.0), abs=0.03)  # the visible face, within a pixel
    lo, hi = loc.bounds
    assert hi[0] < 2.5  # the wall at x = 4.6 is not part of the object
    assert lo[1] == pytest.approx(-0.3, abs=0.05) and hi[1] == pytest.approx(0.3, abs=0.05)
    narrow = localize(depth, k, pose, loose, GeometryConfig(central_fraction=1.0))
    assert narrow is not None and narrow.position[0] > 2.2  # the whole box mixes in the wall


def test_a_pitched_camera_sees_the_floor_at_height_zero() -> None:
    pose = Pose(0.0, 0.0, 1.5, 45.0, 60.0)
    k = Intrinsics.from_fov(64, 64, 60.0)
    depth, _ = render([], pose, k, room=((-10.0, -10.0, 0.0), (10.0, 10.0, 3.0)))
    loc = localize(depth, k, pose, (0, 0, 64, 64), GeometryConfig(central_fraction=0.2))
    assert loc is not None
    assert loc.position[2] == pytest.approx(0.0, abs=2e-3)
    ahead = 1.5 / math.tan(math.radians(60.0))
    assert loc.position[0] == pytest.approx(ahead * math.cos(math.radians(45.0)), abs=0.03)
    assert loc.position[1] == pytest.approx(ahead * math.sin(math.radians(45.0)), abs=0.03)


def test_geometry_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="central_fraction"):
        GeometryConfig(central_fraction=0.0)
    with pytest.raises(ConfigError, match="percentiles"):
        GeometryConfig(extent_percentiles=(90.0, 10.0))


def test_the_box_percentiles_are_numpys_bit_for_bit() -> None:
    """Replays of recordings made before must reproduce their beliefs exactly: the lighter percentile gives
    numpy's own values, ties, rounded depths and every size from one point up included."""
    rng = np.random.default_rng(7)
    for n in [*range(1, 40), 97, 1000, 4099]:
        for rounded in (False, True):
            points = rng.normal(size=(n, 3)) * rng.uniform(0.01, 5.0)
            if rounded:
                points = np.round(points, 2)  # many equal values, as quantised depth gives
            for qs in ((5.0, 95.0), (0.0, 100.0), (10.0, 90.0), (2.5, 97.5)):
                assert percentiles(points, qs).tobytes() == np.percentile(points, qs, axis=0).tobytes()


def _object_pixels_by_sorting(depth: np.ndarray, height: np.ndarray, reference: float,
                              cfg: GeometryConfig) -> np.ndarray:
    """The rule of ``_object_pixels`` written out plainly: band, floor, then the sorted depths' run nearest
    the reference (no shortcut for boxes without a break)."""
    band = max(cfg.extent_band, cfg.extent_band_relative * reference)
    keep = np.abs(depth - reference) <= band
    if (keep & (height > cfg.floor_clearance)).any():
        keep = keep & (height > cfg.floor_clearance)
    if not keep.any():
        keep = np.zeros_like(keep)
        keep[int(np.argmin(np.abs(depth - reference)))] = True
        return keep
    values = np.sort(depth[keep])
    gap = max(cfg.extent_gap, cfg.extent_gap_relative * reference)
    runs = np.split(values, np.flatnonzero(np.diff(values) > gap) + 1)
    nearest = int(np.argmin(np.abs(values - reference)))
    start = 0
    for run in runs:
        if start <= nearest < start + run.size:
            return keep & (depth >= run[0]) & (depth <= run[-1])
        start += run.size
    raise AssertionError("the nearest depth lies in no run")


def test_the_object_pixels_shortcut_keeps_what_sorting_keeps() -> None:
    """Boxes without a break in depth skip the sort (a bucket test); the pixels kept must be the sorting
    rule's exactly, with breaks just over and just under the gap, ties, one pixel and a zero band."""
    from ogamus.perception.geometry import _object_pixels, _one_run

    rng = np.random.default_rng(11)
    configs = [GeometryConfig(), GeometryConfig(extent_gap=0.02, extent_gap_relative=0.0),
               GeometryConfig(extent_band=0.0, extent_band_relative=0.0),
               GeometryConfig(extent_gap=0.0, extent_gap_relative=0.0)]
    shortcuts = 0
    for trial in range(3000):
        cfg = configs[trial % len(configs)]
        n = int(rng.integers(1, 400))
        reference = float(rng.uniform(0.3, 6.0))
        gap = max(cfg.extent_gap, cfg.extent_gap_relative * reference)
        kind = trial % 5
        if kind == 0:  # a dense surface: no break
            depth = reference + rng.uniform(-0.2, 0.2, n)
        elif kind == 1:  # an object and a wall behind it, just over or under the gap apart
            split = reference + float(rng.uniform(0.0, 0.1))
            step = gap * float(rng.choice([0.999999, 1.0, 1.000001, 1.5]))
            depth = np.where(rng.random(n) < 0.6, split - rng.uniform(0.0, 0.1, n), split + step)
        elif kind == 2:  # quantised depth: many ties
            depth = np.round(reference + rng.normal(0.0, 0.15, n), 2)
        elif kind == 3:  # sparse values: gaps of every size
            depth = reference + rng.uniform(-1.0, 1.0, n) ** 3
        else:  # evenly spaced at about the gap, the bucket test's edge
            depth = reference + (np.arange(n) - n / 2) * gap * float(rng.uniform(0.3, 1.01))
        height = rng.uniform(-0.05, 1.0, n)
        got = _object_pixels(depth, height, reference, cfg)
        assert np.array_equal(got, _object_pixels_by_sorting(depth, height, reference, cfg)), trial
        kept = depth[got]
        if kept.size and _one_run(kept, gap):
            shortcuts += 1
            assert not (np.diff(np.sort(kept)) > gap).any()
    assert shortcuts > 500  # the shortcut is exercised, not only the sort


def test_patch_points_with_and_without_span_and_beyond_the_image_agree() -> None:
    from ogamus.belief.spatial import patch_points, pixel_rays

    k = Intrinsics.from_fov(64, 48, 70.0)
    rng = np.random.default_rng(5)
    for _ in range(200):
        x0, y0 = (int(v) for v in rng.integers(-5, 70, 2))
        h, w = (int(v) for v in rng.integers(1, 30, 2))
        vs, us = np.nonzero(rng.random((h, w)) < 0.8)
        depth = rng.uniform(0.2, 8.0, vs.size)
        expected = pixel_rays(k, us + x0, vs + y0) * depth[:, None]
        for span in (None, (w, h)):
            assert patch_points(k, x0, y0, vs, us, depth, span=span).tobytes() == expected.tobytes()
