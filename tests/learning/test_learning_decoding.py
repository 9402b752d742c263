"""The detector's decoding and second stage give what the plain max-pool, top-k, one-crop-per-box ways give."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from ogamus.core.types import Detection, Observation
from ogamus.learning.features import DETECTOR_INPUT, box_crop, box_features_many
from ogamus.learning.inference import LearnedDetector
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
from ogamus.perception.detectors import detection_sort_key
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


def test_the_candidates_scores_are_the_whole_maps_bit_for_bit() -> None:
    """Only the logits that may reach the threshold are scored, each as the sigmoid of the whole map scores it
    (torch's scalar path for a short run's last values may differ in the last bit; the vector path is taken)."""
    from ogamus.learning.models import map_scores

    generator = torch.Generator().manual_seed(3)
    logits = (torch.randn((85 * 56 * 56,), generator=generator) * 3.0 - 4.0).numpy()
    whole = torch.sigmoid(torch.from_numpy(logits)).numpy()
    for threshold in (0.0, 0.05, 0.1, 0.3, 0.9, 0.999, 1.0):
        for part in (logits, logits[:1000], logits[:37]):
            index, scores = map_scores(part, threshold)
            assert np.array_equal(scores, whole[index])
            # every score that reaches the threshold is among them, and few below it
            assert set(np.flatnonzero(whole[:len(part)].astype(np.float64) >= threshold)) <= set(index.tolist())
            assert np.all(scores >= threshold - 2e-5)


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
        frame = torch.from_numpy(observation.rgb).float() / 255.0
        with torch.no_grad():
            assert detector._reclassified(observation, frame, boxes, second) == expected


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


def _plain_peaks(outputs: tuple[torch.Tensor, torch.Tensor], threshold: float, most: int,
                 scale: float, nms_iou: float) -> list[Scored]:
    """One image's decoded boxes from every score of its map: max-pooled peaks, sorted in Python."""
    heat, box = outputs[0][0], outputs[1][0]
    scores = torch.sigmoid(heat)
    peaks = scores == F.max_pool2d(scores[None], 3, 1, 1)[0]
    found = [(v, r, q, c) for v, (c, r, q) in zip(scores[peaks].tolist(), peaks.nonzero().tolist(), strict=True)
             if v >= threshold]
    out: list[Scored] = []
    for v, r, q, c in sorted(found, key=lambda t: (-t[0], t[1], t[2], t[3]))[:most]:
        log_w, log_h, dx, dy = box[:, r, q].tolist()
        cx, cy = (q + dx) * DETECTOR_STRIDE, (r + dy) * DETECTOR_STRIDE
        half_w = math.exp(min(log_w, 6.0)) * DETECTOR_STRIDE / 2
        half_h = math.exp(min(log_h, 6.0)) * DETECTOR_STRIDE / 2
        out.append((c, v, ((cx - half_w) * scale, (cy - half_h) * scale, (cx + half_w) * scale, (cy + half_h) * scale)))
    return _plain_suppressed(out, nms_iou)


def _plain_suppressed(boxes: list[Scored], nms_iou: float) -> list[Scored]:
    kept: list[Scored] = []
    for cls, score, found in sorted(boxes, key=lambda d: -d[1]):
        if all(c != cls or box_iou(found, other) <= nms_iou for c, _, other in kept):
            kept.append((cls, score, found))
    return kept


def _plain_detections(detector: LearnedDetector, observation: Observation) -> list[Detection]:
    """The two-stage learned detector the plain way: both maps' every score, the frame at half size by
    ``avg_pool2d``, each box's crop on its own, every box classified in one batch as it comes."""
    second = detector.second
    assert second is not None
    h, w = observation.rgb.shape[:2]
    rows = np.clip(((np.arange(DETECTOR_INPUT) + 0.5) * h / DETECTOR_INPUT).astype(int), 0, h - 1)
    cols = np.clip(((np.arange(DETECTOR_INPUT) + 0.5) * w / DETECTOR_INPUT).astype(int), 0, w - 1)
    image = observation.rgb[rows[:, None], cols[None, :]]
    x = torch.from_numpy(image[None]).permute(0, 3, 1, 2).float() / 255.0
    most, nms = detector.max_detections, detector.nms_iou
    found = _plain_peaks(detector.model(x), second.floor, most, 1.0, nms)
    big = [d for d in _plain_peaks(detector.model(F.avg_pool2d(x, 2)), second.floor, most, 2.0, nms)
           if max(d[2][2] - d[2][0], d[2][3] - d[2][1]) >= detector.half_scale_min_side]
    sx, sy = w / DETECTOR_INPUT, h / DETECTOR_INPUT
    boxes = [(c, s, pixel_box((x0 * sx, y0 * sy, x1 * sx, y1 * sy), w, h))
             for c, s, (x0, y0, x1, y1) in _plain_suppressed(found + big, nms)[:most]]
    if not boxes:
        return []
    pixels = [b for _, _, b in boxes]
    crops = torch.from_numpy(np.stack([box_crop(observation.rgb, b) for b in pixels])).float() / 255.0
    features = torch.from_numpy(box_features_many(observation.depth, pixels, observation.intrinsics, observation.pose))
    probabilities = torch.softmax(second.model(crops.to(memory_format=torch.channels_last), features), dim=1)
    classes, scores = second_stage(torch.tensor([s for _, s, _ in boxes]), probabilities, second.alpha)
    kept = _plain_suppressed([(c, s, b) for c, s, b in zip(classes.tolist(), scores.tolist(), pixels, strict=True)],
                             nms)
    return sorted((Detection(second.classes.name(c), float(min(1.0, max(0.0, s))), (int(b[0]), int(b[1]), int(b[2]),
                                                                                     int(b[3])))
                   for c, s, b in kept if s >= detector.score_threshold), key=detection_sort_key)


@pytest.fixture(scope="module")
def simulator_frames() -> list[Observation]:
    """A few rendered frames of two layouts, one seen at twice the size (the detector resizes it) and one
    with a patch of no depth (the box features' masked way)."""
    from ogamus.core.types import Action, ActionKind, Intrinsics, SceneSpec
    from ogamus.sim.env import HouseholdEnv

    frames = []
    with HouseholdEnv() as env:
        for layout in ("kitchen", "apartment"):
            env.reset_scene(SceneSpec(layout, 0))
            for kind in (ActionKind.ROTATE_LEFT, ActionKind.MOVE_AHEAD, ActionKind.ROTATE_LEFT, ActionKind.ROTATE_LEFT):
                frames.append(env.step(Action(kind))[0])
    big = frames[1]
    k = big.intrinsics
    frames.append(dataclasses.replace(
        big, rgb=big.rgb.repeat(2, axis=0).repeat(2, axis=1), depth=big.depth.repeat(2, axis=0).repeat(2, axis=1),
        intrinsics=Intrinsics(2 * k.width, 2 * k.height, 2 * k.fx, 2 * k.fy, 2 * k.cx, 2 * k.cy)))
    holed = frames[5].depth.copy()
    holed[60:120, 30:150] = 0.0
    frames.append(dataclasses.replace(frames[5], depth=holed))
    return frames


def test_the_learned_detector_gives_what_the_plain_way_gives_bit_for_bit(simulator_frames: list[Observation]) -> None:
    """Classes, boxes and scores (every bit) as the plain way gives them, frame by frame."""
    import ogamus.learning  # noqa: F401  (registers 'learned')
    from ogamus.perception.detectors import DETECTORS

    detector = DETECTORS.create("learned")
    assert isinstance(detector, LearnedDetector)
    found = 0
    with torch.no_grad():
        for observation in simulator_frames:
            detections = detector.detect(observation)
            assert detections == _plain_detections(detector, observation)
            found += len(detections)
    assert found >= 3 * len(simulator_frames)  # the frames show things: the comparison compares something
