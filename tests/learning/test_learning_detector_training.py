"""Detector training helpers: the one-pass matching that serves every score threshold, AP, zoom windows."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from ogamus.core.classes import CLASSES, PICKUPABLE
from ogamus.core.errors import ConfigError
from ogamus.core.types import Detection
from ogamus.learning.features import FLOOR_STANDING, RELATION_ITEMS
from ogamus.learning.training import (
    TrainConfig,
    _learning_rate,
    _zoom_boxes,
    best_f1_threshold,
    detector_targets,
    epoch_order,
    operating_threshold,
    repeat_factors,
)
from ogamus.perception.detectors import DETECTORS
from ogamus.perception.metrics import RankedHits, average_precision, match_detections, match_flags

pytestmark = pytest.mark.slow  # training


def _random_frame(rng: np.random.Generator) -> tuple[list[tuple[str, float, tuple[int, int, int, int]]],
                                                       list[tuple[str, tuple[int, int, int, int]]]]:
    def box() -> tuple[int, int, int, int]:
        x, y = (int(v) for v in rng.integers(0, 150, 2))
        w, h = (int(v) for v in rng.integers(5, 60, 2))
        return (x, y, x + w, y + h)

    truth = [(str(rng.choice(["cup", "mug", "bed"])), box()) for _ in range(int(rng.integers(0, 6)))]
    found = []
    for cls, (x0, y0, x1, y1) in truth:
        if rng.random() < 0.8:
            dx, dy = (int(v) for v in rng.integers(-6, 7, 2))
            found.append((cls, float(rng.random()), (x0 + dx, y0 + dy, x1 + dx, y1 + dy)))
    found += [(str(rng.choice(["cup", "mug", "bed"])), float(rng.random()), box())
              for _ in range(int(rng.integers(0, 4)))]
    return found, truth


@pytest.mark.parametrize("seed", range(20))
def test_match_flags_agree_with_voc_matching_at_every_threshold(seed: int) -> None:
    found, truth = _random_frame(np.random.default_rng(seed))
    flags = match_flags(found, truth)
    for t in (0.0, 0.25, 0.5, 0.75, 0.95):
        kept = [d for d in found if d[1] >= t]
        counts = match_detections([Detection(c, s, b) for c, s, b in kept], truth)
        assert counts.true_positives == sum(f for d, f in zip(found, flags, strict=True) if d[1] >= t)


def test_average_precision_of_perfect_mixed_and_empty_rankings() -> None:
    assert average_precision([0.9, 0.8], [True, True], 2) == pytest.approx(1.0)
    assert average_precision([0.9, 0.8], [True, True], 4) == pytest.approx(0.5)  # half the objects never found
    # hit, miss, hit over 2 objects: 1/2 * 1 + 1/2 * 2/3
    assert average_precision([0.9, 0.8, 0.7], [True, False, True], 2) == pytest.approx(0.5 + 1 / 3)
    assert average_precision([], [], 3) == 0.0
    assert math.isnan(average_precision([0.5], [False], 0))


def test_best_f1_threshold_prefers_the_balanced_point() -> None:
    at = {t: {"precision": 0.2, "recall": 0.9} for t in (0.05, 0.1)}
    at.update({t: {"precision": 0.7, "recall": 0.7} for t in (0.15, 0.2)})
    at.update({t: {"precision": 0.95, "recall": 0.1} for t in (0.25, 0.3)})
    from ogamus.learning import training

    scores = {"at": {t: at.get(t, {"precision": 1.0, "recall": 0.0}) for t in training.SCORE_THRESHOLDS}}
    assert best_f1_threshold(scores) == 0.2
    assert operating_threshold(scores, None) == 0.2
    assert operating_threshold(scores, 0.6) == 0.2  # 0.15 and 0.2 reach precision 0.6 with equal recall: the higher
    assert operating_threshold(scores, 0.15) == 0.1  # everything reaches 0.15: the most recall
    assert operating_threshold(scores, 0.9) == 0.3
    assert operating_threshold(scores, 0.99) == 0.2  # only thresholds that find nothing reach it: best F1


def test_zoom_windows_scale_boxes_and_drop_the_mostly_cut_ones() -> None:
    boxes = np.array([[10, 10, 30, 30], [100, 100, 140, 120], [0, 0, 112, 224]], dtype=np.int32)
    labels = np.array([1, 2, 3], dtype=np.int32)
    moved, kept = _zoom_boxes(boxes, labels, (100, 100, 112))  # the lower right quarter, doubled
    assert kept.tolist() == [2] and moved.tolist() == [[0, 0, 80, 40]]
    heat, _, mask = detector_targets(moved, kept, len(CLASSES))
    assert mask.sum() == 1 and heat[2].max() == 1.0


def test_learning_rate_warms_up_then_decays() -> None:
    config = TrainConfig(lr=1e-3)
    rates = [_learning_rate(config, s, 100, 10) for s in range(100)]
    assert rates[0] < rates[9] == pytest.approx(1e-3)
    assert all(a >= b for a, b in itertools.pairwise(rates[9:])) and rates[-1] < 0.05e-3


def test_relation_items_cover_pickupables_and_fixed_objects_on_furniture() -> None:
    assert PICKUPABLE <= RELATION_ITEMS
    assert {"houseplant", "microwave", "stoveburner"} <= RELATION_ITEMS
    assert not RELATION_ITEMS & FLOOR_STANDING and set(CLASSES) == RELATION_ITEMS | FLOOR_STANDING


def test_detector_default_threshold_comes_from_its_checkpoint(weights: dict[str, Path], tmp_path: Path) -> None:
    meta = json.loads(weights["detector"].with_suffix(".json").read_text())
    assert 0.0 < meta["score_threshold"] < 1.0 and "map50" in meta["val_metrics"]["detector"]
    assert DETECTORS.create("learned", weights=str(weights["detector"])).score_threshold == meta["score_threshold"]
    assert DETECTORS.create("learned", weights=str(weights["detector"]), score_threshold=0.7).score_threshold == 0.7


def test_ranked_hits_average_over_classes_with_ground_truth() -> None:
    ranked = RankedHits()
    box = (10, 10, 50, 50)
    flags = ranked.add([("apple", 0.9, box), ("apple", 0.8, (100, 100, 140, 140)), ("mug", 0.7, box)],
                       [("apple", box), ("cup", box)])
    assert flags == [True, False, False]
    # apple: one hit ranked first, AP 1.0; cup: never found, AP 0.0; mug has no ground truth and does not count
    assert ranked.mean_average_precision() == pytest.approx(0.5)
    assert RankedHits().mean_average_precision() == 0.0


def test_repeat_factors_raise_the_frames_of_rare_classes_only() -> None:
    # 100 frames: class 0 in every one, class 1 in frames 0-3 (twice in frame 0), frame 99 has no box
    frame = np.array([*range(99), 0, 0, 1, 2, 3])
    labels = np.array([0] * 99 + [1, 1, 1, 1, 1])
    factors = repeat_factors(frame, labels, 100, threshold=0.16)
    assert factors[:4] == pytest.approx([2.0] * 4)  # sqrt(0.16 / 0.04)
    assert factors[4:] == pytest.approx([1.0] * 96)
    assert repeat_factors(frame, labels, 100, threshold=0.01) == pytest.approx(np.ones(100))


def test_epoch_order_draws_each_frame_its_factor_times_on_average() -> None:
    factors = np.array([1.0, 3.0, 1.5, 1.0])
    generator = torch.Generator().manual_seed(0)
    counts = np.zeros(4)
    for _ in range(400):
        order = epoch_order(factors, generator)
        counts += np.bincount(order, minlength=4)
        assert set(order.tolist()) == {0, 1, 2, 3}  # every frame at least once, whole factors always
    assert counts / 400 == pytest.approx(factors, abs=0.08)
    plain = epoch_order(np.ones(5), torch.Generator().manual_seed(1))
    assert sorted(plain.tolist()) == [0, 1, 2, 3, 4]


def test_repeat_threshold_must_be_a_share() -> None:
    with pytest.raises(ConfigError, match="repeat_threshold"):
        TrainConfig(repeat_threshold=1.5)
