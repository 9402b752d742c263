"""The detector's decoding and second stage give what the plain max-pool, top-k, one-crop-per-box ways give."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from ogamus.learning.features import box_crop, box_features_many
from ogamus.learning.models import (
    DETECTOR_STRIDE,
    Scored,
    decode_detections,
    half_size,
    pixel_box,
    same_class_suppressed,
    second_stage,
)
from ogamus.perception.boxes import box_iou
from ogamus.perception.testing import contract_observations


def _decoded_by_max_pool_and_top_k(heatmap: torch.Tensor, box: torch.Tensor, score_threshold: float,
                                   max_detections: int, scale: float, nms_iou: float) -> list[Scored]:
    scores = torch.sigmoid(heatmap)
    peaks = scores == F.max_pool2d(scores[None], 3, 1, 1)[0]
    flat = (scores * peaks).flatten()
    values, indices = torch.topk(flat, min(max_detections, flat.numel()))
    _, h, w = scores.shape
    out: list[Scored] = []
    for value, index in zip(values.tolist(), indices.tolist(), strict=True):
        if value < score_threshold:
            break
        cls, rest = divmod(index, h * w)
        row, col = divmod(rest, w)
        log_w, log_h, dx, dy = box[:, row, col].tolist()
        cx, cy = (col + dx) * DETECTOR_STRIDE, (row + dy) * DETECTOR_STRIDE
        half_w, half_h = np.exp(min(log_w, 6.0)) * DETECTOR_STRIDE / 2, np.exp(min(log_h, 6.0)) * DETECTOR_STRIDE / 2
        out.append((cls, value, ((cx - half_w) * scale, (cy - half_h) * scale, (cx + half_w) * scale,
                                 (cy + half_h) * scale)))
    kept: list[Scored] = []
    for cls, score, found in sorted(out, key=lambda d: -d[1]):
        if all(c != cls or box_iou(found, other) <= nms_iou for c, _, other in kept):
            kept.append((cls, score, found))
    return kept


@pytest.mark.parametrize("channels_last", [True, False])
def test_decoding_finds_the_peaks_max_pooling_finds(channels_last: bool) -> None:
    generator = torch.Generator().manual_seed(1)
    for side, scale in ((56, 1.0), (28, 2.0), (5, 1.0)):
        heat = torch.randn((1, 9, side, side), generator=generator) * 2.0 - 2.0
        box = torch.randn((1, 4, side, side), generator=generator)
        if channels_last:
            heat, box = heat.to(memory_format=torch.channels_last), box.to(memory_format=torch.channels_last)
        for threshold, most, nms_iou in ((0.1, 50, 0.5), (0.3, 5, 0.5), (0.05, 200, 1.0), (0.2, 1, 0.5)):
            expected = _decoded_by_max_pool_and_top_k(heat[0], box[0], threshold, most, scale, nms_iou)
            assert decode_detections(heat[0], box[0], threshold, most, scale, scale, nms_iou) == expected


def test_a_score_at_the_threshold_is_kept_and_one_float_below_is_not() -> None:
    threshold = 0.3  # float32(0.3) lies above 0.3: the test against it is made in float64
    at = float(torch.logit(torch.tensor(threshold, dtype=torch.float64)))
    heat = torch.full((2, 8, 8), -9.0)
    heat[0, 2, 2], heat[1, 6, 6] = at, 5.0
    found = decode_detections(heat, torch.zeros((4, 8, 8)), threshold, 10, 1.0, 1.0)
    scores = torch.sigmoid(heat)
    assert [c for c, _, _ in found] == ([1, 0] if float(scores[0, 2, 2]) >= threshold else [1])


def test_same_class_suppression_compares_boxes_of_one_class_only() -> None:
    boxes: list[Scored] = [(1, 0.9, (0.0, 0.0, 10.0, 10.0)), (2, 0.8, (0.0, 0.0, 10.0, 10.0)),
                           (1, 0.7, (1.0, 0.0, 11.0, 10.0)), (1, 0.6, (50.0, 50.0, 60.0, 60.0)),
                           (2, 0.95, (0.5, 0.0, 10.5, 10.0))]
    assert same_class_suppressed(boxes, 0.5) == [boxes[4], boxes[0], boxes[3]]
    assert same_class_suppressed(boxes, 1.0) == sorted(boxes, key=lambda d: -d[1])


def test_the_second_stage_classifies_each_distinct_box_once_with_the_outputs_of_all() -> None:
    """Boxes of several classes at one place are classified once; every box keeps the class and score that
    classifying every box (the batch as it comes) gives, bit for bit."""
    import ogamus.learning  # noqa: F401  (registers 'learned')
    from ogamus.learning.inference import SAME_ROWS_BATCH, LearnedDetector
    from ogamus.perception.detectors import DETECTORS

    detector = DETECTORS.create("learned")
    assert isinstance(detector, LearnedDetector) and detector.second is not None
    second = detector.second
    observation = contract_observations()[0]
    h, w = observation.depth.shape
    rng = np.random.default_rng(3)
    places = [pixel_box((float(x), float(y), float(x + rng.integers(4, 150)), float(y + rng.integers(4, 150))), w, h)
              for x, y in rng.integers(0, 200, (12, 2))]
    many: list[Scored] = [(int(c), float(s), places[int(p)])
                          for c, s, p in zip(rng.integers(0, 85, 40), rng.uniform(0.1, 1.0, 40),
                                             rng.integers(0, len(places), 40), strict=True)]
    for boxes in (many, many[:SAME_ROWS_BATCH], many[:SAME_ROWS_BATCH - 1], [many[0], many[0]], many[:1],
                  [(c, s, places[0]) for c, s, _ in many[:6]]):
        pixels = [b for _, _, b in boxes]
        crops = torch.from_numpy(np.stack([box_crop(observation.rgb, b) for b in pixels])).float() / 255.0
        features = torch.from_numpy(box_features_many(observation.depth, pixels, observation.intrinsics,
                                                      observation.pose))
        with torch.no_grad():
            probabilities = torch.softmax(second.model(crops.to(memory_format=torch.channels_last), features), dim=1)
        classes, scores = second_stage(torch.tensor([s for _, s, _ in boxes]), probabilities, second.alpha)
        expected = same_class_suppressed([(c, s, b) for c, s, b in zip(classes.tolist(), scores.tolist(), pixels,
                                                                       strict=True)], detector.nms_iou)
        with torch.no_grad():
            assert detector._reclassified(observation, boxes, second) == expected


@pytest.mark.parametrize("channels_last", [True, False])
def test_the_half_size_frame_is_avg_pool2ds(channels_last: bool) -> None:
    generator = torch.Generator().manual_seed(2)
    for shape in ((1, 3, 224, 224), (2, 3, 224, 224), (1, 5, 17, 10)):
        images = torch.randint(0, 256, shape, generator=generator).float() / 255.0
        if channels_last:
            images = images.to(memory_format=torch.channels_last)
        assert torch.equal(half_size(images), F.avg_pool2d(images, 2))
        noise = torch.rand(shape, generator=generator) * 1e3 - 500.0
        assert torch.equal(half_size(noise), F.avg_pool2d(noise, 2))
