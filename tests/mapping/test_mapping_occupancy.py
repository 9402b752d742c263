import math

import numpy as np
import pytest
from mapping_helpers import INTRINSICS, render_depth

from ogamus.core import GridSnapshot, Intrinsics, Pose
from ogamus.mapping import FREE, OCCUPIED, UNKNOWN, MapConfig, MappingError, OccupancyMap

WALL = (2.0, -5.0, 0.0, 2.3, 5.0, 2.5)  # a wall whose face is 2 m ahead of the start (a cell centre)
LEVEL = Pose(0.0, 0.0, 1.5, 0.0, 0.0)


def state_at(grid: OccupancyMap, x: float, y: float) -> int:
    return int(grid.state()[grid.world_to_cell(x, y)])


def test_a_wall_ahead_is_occupied_the_floor_before_it_free_and_behind_it_unknown() -> None:
    grid = OccupancyMap()
    assert grid.update(render_depth(LEVEL, [WALL]), INTRINSICS, LEVEL)
    for x in np.arange(0.3, 1.9, 0.1):
        assert state_at(grid, float(x), 0.0) == FREE, f"x = {x:.2f}"
    for y in (-1.0, 0.0, 1.0):
        assert state_at(grid, 2.0, y) == OCCUPIED
    for x in (2.2, 3.0, 4.0):
        assert state_at(grid, x, 0.0) == UNKNOWN
    # outside the field of view (79°) nothing is known: straight left at 2 m
    assert state_at(grid, 0.0, 2.0) == UNKNOWN


def test_a_floor_only_view_gives_free_cells_and_no_obstacles() -> None:
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    grid = OccupancyMap()
    grid.update(render_depth(pose), INTRINSICS, pose)
    assert not grid.occupied_mask().any()
    for x in (1.0, 2.0, 3.0, 4.5):
        assert state_at(grid, x, 0.0) == FREE
    assert state_at(grid, -1.5, 0.0) == UNKNOWN  # behind the camera
    assert state_at(grid, 6.0, 0.0) == UNKNOWN  # beyond max_range (5 m)


def test_the_camera_frame_convention_puts_obstacles_where_they_are() -> None:
    # looking along +y (yaw 90) at a box standing at x in [-0.3, 0.3], y in [2, 2.4]
    pose = Pose(0.0, 0.0, 1.5, 90.0, 30.0)
    box = (-0.3, 2.0, 0.0, 0.3, 2.4, 0.9)
    grid = OccupancyMap()
    grid.update(render_depth(pose, [box]), INTRINSICS, pose)
    assert state_at(grid, 0.0, 2.05) == OCCUPIED
    assert state_at(grid, 0.0, 1.2) == FREE
    assert state_at(grid, 2.05, 0.0) == UNKNOWN
    occupied = np.argwhere(grid.occupied_mask())
    xs = [grid.cell_to_world((int(r), int(c)))[0] for r, c in occupied]
    ys = [grid.cell_to_world((int(r), int(c)))[1] for r, c in occupied]
    assert min(xs) >= -0.4 and max(xs) <= 0.4 and min(ys) >= 1.9 and max(ys) <= 2.5


def test_points_above_the_agent_are_not_obstacles() -> None:
    shelf = (1.5, -1.0, 1.8, 1.9, 1.0, 2.2)  # hangs above obstacle_height
    pose = Pose(0.0, 0.0, 1.5, 0.0, -30.0)
    grid = OccupancyMap()
    grid.update(render_depth(pose, [shelf]), INTRINSICS, pose)
    assert not grid.occupied_mask().any()


def test_integrating_the_same_frame_again_changes_nothing() -> None:
    grid = OccupancyMap()
    depth = render_depth(LEVEL, [WALL])
    assert grid.update(depth, INTRINSICS, LEVEL)
    version = grid.version
    assert not grid.update(depth, INTRINSICS, LEVEL)
    assert grid.version == version


def test_one_free_ray_does_not_erase_an_obstacle_but_repeated_ones_do() -> None:
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    box = (1.8, -0.3, 0.0, 2.2, 0.3, 0.6)
    grid = OccupancyMap()
    grid.update(render_depth(pose, [box]), INTRINSICS, pose)
    assert state_at(grid, 1.85, 0.0) == OCCUPIED
    gone = render_depth(pose)  # the box was moved away: the floor is seen through its place
    grid.update(gone, INTRINSICS, pose)
    assert state_at(grid, 1.85, 0.0) == OCCUPIED
    for _ in range(3):
        grid.update(gone, INTRINSICS, pose)
    assert state_at(grid, 1.85, 0.0) == FREE


def test_a_collision_mark_survives_free_rays() -> None:
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    grid = OccupancyMap()
    assert grid.mark_blocked(1.5, 0.0)
    assert not grid.mark_blocked(1.5, 0.0)  # already blocked: no change
    for _ in range(6):
        grid.update(render_depth(pose), INTRINSICS, pose)
    assert state_at(grid, 1.5, 0.0) == OCCUPIED
    assert not grid.mark_blocked(1000.0, 0.0)  # off the grid: ignored


def test_the_start_footprint_is_free_and_the_rest_unknown() -> None:
    grid = OccupancyMap(MapConfig(resolution=0.05))
    assert state_at(grid, 0.0, 0.0) == FREE
    assert state_at(grid, 0.15, 0.0) == FREE
    assert state_at(grid, 0.5, 0.0) == UNKNOWN
    snapshot = grid.snapshot()
    assert isinstance(snapshot, GridSnapshot) and snapshot.resolution == 0.05
    assert set(np.unique(snapshot.cells).tolist()) <= {UNKNOWN, FREE, OCCUPIED}
    # the start is the centre of its cell, and cell (0, 0) starts at the snapshot origin
    assert grid.cell_to_world(grid.start_cell) == pytest.approx((0.0, 0.0))
    assert grid.world_to_cell(snapshot.origin_x + 1e-6, snapshot.origin_y + 1e-6) == (0, 0)
    rows, cols = grid.shape
    assert rows * 0.05 >= MapConfig().extent and cols == rows


def test_traversable_inflates_obstacles_and_chooses_about_unknown() -> None:
    grid = OccupancyMap()
    grid.mark_blocked(1.0, 0.0)
    trav = grid.traversable()
    assert not trav[grid.world_to_cell(1.0, 0.0)]
    assert not trav[grid.world_to_cell(1.2, 0.0)]  # within the agent radius (0.2 m)
    assert trav[grid.world_to_cell(1.35, 0.0)]
    assert trav[grid.world_to_cell(3.0, 3.0)]  # unknown, optimistic
    assert not grid.traversable(unknown_is_free=False)[grid.world_to_cell(3.0, 3.0)]
    assert grid.traversable(unknown_is_free=False)[grid.start_cell]


def test_the_line_the_agent_travelled_stays_traversable_unless_it_collided_there() -> None:
    blind = np.zeros((INTRINSICS.height, INTRINSICS.width), np.float32)  # no valid depth: only the motion counts
    for trust in (True, False):
        grid = OccupancyMap(MapConfig(trust_travelled=trust))
        grid.update(blind, INTRINSICS, Pose(0.0, 0.0, 1.5, 0.0, 0.0))
        grid.update(blind, INTRINSICS, Pose(0.5, 0.0, 1.5, 0.0, 0.0))
        grid.mark_blocked(0.25, 0.15)  # seen later beside the passage: its inflation covers the line
        assert grid.traversable()[grid.world_to_cell(0.25, 0.0)] is np.bool_(trust)
        assert not grid.traversable()[grid.world_to_cell(0.35, 0.1)]  # beside the line: inflated as before
    grid = OccupancyMap()
    grid.update(blind, INTRINSICS, Pose(0.0, 0.0, 1.5, 0.0, 0.0))
    grid.update(blind, INTRINSICS, Pose(0.5, 0.0, 1.5, 0.0, 0.0))
    grid.mark_blocked(0.3, 0.0)  # a collision on the line itself: the passage is closed now
    assert not grid.traversable()[grid.world_to_cell(0.3, 0.0)]


def test_an_agent_inside_an_inflation_may_step_away_but_not_closer() -> None:
    grid = OccupancyMap()
    grid.mark_blocked(0.3, 0.0)
    here = (0.12, 0.0)  # 0.18 m from the obstacle cell: inside its inflation
    assert not grid.traversable()[grid.world_to_cell(*here)]
    trav = grid.traversable(free_around=here)
    assert trav[grid.world_to_cell(*here)]
    assert trav[grid.world_to_cell(0.0, 0.0)]  # backing away
    assert not trav[grid.world_to_cell(0.2, 0.0)]  # approaching


def test_frontier_cells_border_unknown_space() -> None:
    pose = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    grid = OccupancyMap()
    grid.update(render_depth(pose), INTRINSICS, pose)
    frontier = grid.frontier_mask()
    assert frontier.any()
    assert not (frontier & ~grid.free_mask()).any()
    assert not frontier[grid.world_to_cell(2.0, 0.0)]  # deep inside the seen floor


def test_invalid_depth_is_ignored_and_a_wrong_shape_refused() -> None:
    grid = OccupancyMap()
    depth = render_depth(LEVEL, [WALL])
    depth[:, :112] = np.nan
    depth[:, 112:150] = 0.0
    grid.update(depth, INTRINSICS, LEVEL)
    assert state_at(grid, 2.0, 1.0) == UNKNOWN  # the left half was invalid
    assert state_at(grid, 2.0, -1.0) == OCCUPIED
    with pytest.raises(MappingError, match="does not match intrinsics"):
        grid.update(np.zeros((10, 10), np.float32), INTRINSICS, LEVEL)


def test_other_intrinsics_and_resolutions_agree() -> None:
    small = Intrinsics.from_fov(96, 96, 79.0)
    for resolution in (0.05, 0.25):
        grid = OccupancyMap(MapConfig(resolution=resolution, pixel_stride=1))
        grid.update(render_depth(LEVEL, [WALL], intrinsics=small), small, LEVEL)
        assert state_at(grid, 2.0 + resolution / 4, 0.0) == OCCUPIED
        assert state_at(grid, 1.0, 0.0) == FREE


def test_from_snapshot_round_trips_the_cells() -> None:
    grid = OccupancyMap()
    grid.update(render_depth(LEVEL, [WALL]), INTRINSICS, LEVEL)
    copy = OccupancyMap.from_snapshot(grid.snapshot())
    np.testing.assert_array_equal(copy.state(), grid.state())
    assert copy.world_to_cell(1.0, 0.5) == grid.world_to_cell(1.0, 0.5)
    with pytest.raises(MappingError, match="resolution"):
        OccupancyMap.from_snapshot(grid.snapshot(), MapConfig(resolution=0.05))
    bad = GridSnapshot(0.0, 0.0, 0.1, np.full((3, 3), 7, np.int8))
    with pytest.raises(MappingError, match="-1, 0 or 100"):
        OccupancyMap.from_snapshot(bad)


def test_cells_within_matches_distances() -> None:
    grid = OccupancyMap()
    mask = grid.cells_within(0.33, -0.21, 0.5)
    for r, c in np.argwhere(mask):
        x, y = grid.cell_to_world((int(r), int(c)))
        assert math.hypot(x - 0.33, y + 0.21) <= 0.5
    assert 60 <= int(mask.sum()) <= 100  # about pi * 5^2 cells


def test_ray_points_are_the_masked_product_in_its_layout() -> None:
    """The frame's camera points are what ``rays[:, valid] * depth[valid]`` gave, values and memory layout, so
    the rotation's matrix product sees the same operands: with invalid depths (0, NaN, inf) and without."""
    from ogamus.mapping.occupancy import _ray_points

    rng = np.random.default_rng(2)
    for trial in range(60):
        n = int(rng.integers(0, 3000))
        rays = np.ascontiguousarray(rng.normal(size=(3, n)))
        depth = rng.uniform(0.1, 9.0, n)
        if trial % 2:
            depth[rng.random(n) < 0.2] = rng.choice([0.0, np.nan, np.inf, -1.0])
        valid = np.isfinite(depth) & (depth > 0.0)
        expected = rays[:, valid] * depth[valid]
        got = _ray_points(rays, depth)
        assert got.shape == expected.shape and got.strides == expected.strides
        assert got.tobytes(order="A") == expected.tobytes(order="A")
        pose_rotation = rng.normal(size=(3, 3))
        assert (pose_rotation @ got).tobytes() == (pose_rotation @ expected).tobytes()


def test_reach_extent_is_the_extent_of_every_scaled_ray_end() -> None:
    """The window's box from ray ends computed the plain way (every end scaled, then min and max), to the
    last bit: rays within and beyond range, of zero and sub-nanometre length, none at all."""
    from ogamus.mapping.occupancy import _reach_extent

    rng = np.random.default_rng(8)
    for trial in range(400):
        n = int(rng.integers(0, 500))
        length = rng.choice([rng.uniform(0.0, 8.0, n), rng.uniform(0.0, 1e-9, n), np.zeros(n)],
                            p=[0.8, 0.1, 0.1]) if trial % 7 else rng.uniform(0.0, 8.0, n)
        angle = rng.uniform(-np.pi, np.pi, n)
        dx, dy = length * np.cos(angle), length * np.sin(angle)
        horizontal = np.hypot(dx, dy)
        px, py = (float(v) for v in rng.uniform(-10.0, 10.0, 2))
        max_range, pad = float(rng.choice([5.0, 2.0, 0.5])), float(rng.uniform(0.2, 0.4))
        reach = np.minimum(horizontal, max_range)
        scale = np.where(horizontal > 0.0, reach / np.maximum(horizontal, 1e-9), 0.0)
        end_x, end_y = px + dx * scale, py + dy * scale
        expected = (min(px - pad, float(end_x.min(initial=px))), max(px + pad, float(end_x.max(initial=px))),
                    min(py - pad, float(end_y.min(initial=py))), max(py + pad, float(end_y.max(initial=py))))
        got = _reach_extent(px, py, dx, dy, horizontal, max_range, pad)
        assert np.array(got).tobytes() == np.array(expected).tobytes(), trial
