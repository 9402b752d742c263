"""The box features, one box at a time and many at once, agree."""

from __future__ import annotations

import numpy as np
import pytest

from ogamus.learning.features import BOX_FEATURES, FrameBoxes, box_features, box_features_many, relation_features
from ogamus.perception.testing import contract_observations


def test_many_boxes_at_once_give_each_boxs_features() -> None:
    rng = np.random.default_rng(4)
    for observation in contract_observations()[:3]:
        depth = observation.depth.copy()
        depth[:40, :40] = 0.0  # a corner without depth: a box there has no points
        h, w = depth.shape
        boxes = [(0, 0, 30, 30), (5, 5, 6, 6), (0, 0, w, h)]
        for _ in range(25):
            x0, y0 = (int(v) for v in rng.integers(0, min(w, h) - 2, 2))
            boxes.append((x0, y0, int(min(w, x0 + rng.integers(1, 80))), int(min(h, y0 + rng.integers(1, 80)))))
        many = box_features_many(depth, boxes, observation.intrinsics, observation.pose)
        one = np.stack([box_features(depth, b, observation.intrinsics, observation.pose) for b in boxes])
        assert many.shape == (len(boxes), BOX_FEATURES) and many.dtype == np.float32
        np.testing.assert_allclose(many, one, rtol=1e-6, atol=1e-7)
        assert np.all(many[0, 7:10] == 0.0)  # no valid depth: percentiles 0, as one box at a time gives
    assert box_features_many(depth, [], observation.intrinsics, observation.pose).shape == (0, BOX_FEATURES)


def test_a_frames_box_features_are_computed_once_and_equal_fresh_ones() -> None:
    observation = contract_observations()[0]
    frame = FrameBoxes(observation.depth, observation.intrinsics, observation.pose)
    h, w = observation.depth.shape
    a, b = (w // 10, h // 5, w // 2, h - 2), (w // 4, h // 3, w - 1, h)
    cached = relation_features(observation.depth, a, b, observation.intrinsics, observation.pose, frame)
    fresh = relation_features(observation.depth, a, b, observation.intrinsics, observation.pose)
    assert np.array_equal(cached, fresh)
    assert frame.features(a) is frame.features(a)  # the same object: not computed again
    with pytest.raises(TypeError):
        frame.features([1, 2, 6, 9])  # type: ignore[arg-type]  # a box is a tuple, hashable


def test_many_crops_at_once_are_each_boxs_crop() -> None:
    from ogamus.learning.features import box_crop, box_crop_pixels

    rng = np.random.default_rng(7)
    for h, w in ((224, 224), (180, 300)):  # not square: a row is ``w`` pixels long
        rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        boxes = [(0, 0, w, h), (0, 0, 1, 1), (w - 1, h - 1, w, h), (10, h - 24, 12, h), (100, 3, 180, 9)]
        for _ in range(30):
            x0, y0 = int(rng.integers(0, w - 2)), int(rng.integers(0, h - 2))
            boxes.append((x0, y0, int(min(w, x0 + rng.integers(1, 120))), int(min(h, y0 + rng.integers(1, 120)))))
        pixels = box_crop_pixels(boxes, w, h)
        assert pixels.shape == (len(boxes), 32, 32)
        crops = rgb.reshape(-1, 3)[pixels]
        assert np.array_equal(crops.transpose(0, 3, 1, 2), np.stack([box_crop(rgb, b) for b in boxes]))
        assert box_crop_pixels([], w, h).shape == (0, 32, 32)


def test_a_frame_with_depth_everywhere_gives_the_features_the_masked_pixels_give() -> None:
    """Without a pixel of zero depth every box's pixels are read whole, without masks: the same numbers."""
    rng = np.random.default_rng(5)
    observation = contract_observations()[0]
    h, w = observation.depth.shape
    depth = rng.uniform(0.3, 6.0, (h, w)).astype(np.float32)
    masked = depth.copy()
    masked[h - 1, w - 1] = 0.0  # one pixel without depth, outside every box below: the masked way
    boxes = [(0, 0, w - 1, h - 1), (5, 5, 6, 6), (3, 4, 50, 61), (7, 8, 9, 30)]
    for _ in range(25):
        x0, y0 = (int(v) for v in rng.integers(0, min(w, h) - 3, 2))
        boxes.append((x0, y0, int(min(w - 1, x0 + rng.integers(1, 90))), int(min(h - 1, y0 + rng.integers(1, 90)))))
    whole = box_features_many(depth, boxes, observation.intrinsics, observation.pose)
    assert np.array_equal(whole, box_features_many(masked, boxes, observation.intrinsics, observation.pose))
    one = np.stack([box_features(depth, b, observation.intrinsics, observation.pose) for b in boxes])
    np.testing.assert_allclose(whole, one, rtol=1e-6, atol=1e-7)


def test_a_boxs_features_do_not_depend_on_the_other_boxes() -> None:
    observation = contract_observations()[1]
    h, w = observation.depth.shape
    boxes = [(0, 0, w, h), (3, 4, 50, 61), (w // 2, h // 3, w - 1, h), (7, 7, 8, 9), (3, 4, 50, 61)]
    many = box_features_many(observation.depth, boxes, observation.intrinsics, observation.pose)
    for i, b in enumerate(boxes):
        assert np.array_equal(many[i], box_features_many(observation.depth, [b], observation.intrinsics,
                                                         observation.pose)[0])


def test_percentiles_of_sorted_segments_are_numpys() -> None:
    from ogamus.learning.features import _sorted_quantiles

    rng = np.random.default_rng(5)
    segments = [rng.normal(size=(n, 3)) for n in (1, 2, 0, 7, 100, 3)]
    counts = np.asarray([len(s) for s in segments])
    ordered = np.concatenate([np.sort(s, axis=0) for s in segments]).T
    got = _sorted_quantiles(ordered, counts, (10.0, 50.0, 90.0))
    assert got.shape == (len(segments), 3, 3)
    for k, s in enumerate(segments):
        expected = np.percentile(s, [10, 50, 90], axis=0) if len(s) else np.zeros((3, 3))
        np.testing.assert_allclose(got[k], expected, rtol=0, atol=1e-12)  # numpy's lerp, up to rounding
