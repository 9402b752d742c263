"""Object-level detection precision and recall against ground-truth boxes (for calibration and evaluation).

A detection is a true positive when it has the class of a not yet matched ground-truth object and a
box IoU >= ``iou_threshold`` (0.5, as in the paper) with it. Per frame, detections are matched in order
of decreasing score, each to the unmatched same-class ground-truth box of highest IoU (the usual
VOC matching). Counts are summed over frames (micro average). An empty denominator gives 1.0: no
detections means no wrong ones, no ground truth means nothing missed.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ogamus.core.errors import PluginError
from ogamus.core.types import Box, Detection, Observation
from ogamus.perception.boxes import box_iou
from ogamus.perception.detectors import Detector, ground_truth_boxes


@dataclass(frozen=True)
class DetectionCounts:
    true_positives: int = 0
    detections: int = 0
    ground_truth: int = 0

    @property
    def precision(self) -> float:
        return self.true_positives / self.detections if self.detections else 1.0

    @property
    def recall(self) -> float:
        return self.true_positives / self.ground_truth if self.ground_truth else 1.0

    def __add__(self, other: DetectionCounts) -> DetectionCounts:
        return DetectionCounts(self.true_positives + other.true_positives, self.detections + other.detections,
                               self.ground_truth + other.ground_truth)


def match_flags(detections: Sequence[tuple[str, float, Box]], truth: Sequence[tuple[str, Box]],
                iou_threshold: float = 0.5) -> list[bool]:
    """Per ``(class, score, box)`` detection, whether VOC matching makes it a true positive.

    Matching runs in order of decreasing score, so the flags of the detections above any score threshold
    are the ones that matching only those detections would give: one pass serves every threshold.
    """
    used = [False] * len(truth)
    flags = [False] * len(detections)
    for i in sorted(range(len(detections)), key=lambda i: -detections[i][1]):  # stable: ties keep order
        cls, _, box = detections[i]
        best, best_iou = -1, iou_threshold
        for j, (tcls, tbox) in enumerate(truth):
            if used[j] or tcls != cls:
                continue
            iou = box_iou(box, tbox)
            if iou >= best_iou:
                best, best_iou = j, iou
        if best >= 0:
            used[best] = True
            flags[i] = True
    return flags


def match_detections(
    detections: Sequence[Detection], truth: Sequence[tuple[str, Box]], iou_threshold: float = 0.5
) -> DetectionCounts:
    """Counts for one frame; ``truth`` holds ``(class, box)`` of the ground-truth objects."""
    hits = match_flags([(d.cls, d.score, d.bbox) for d in detections], truth, iou_threshold)
    return DetectionCounts(sum(hits), len(detections), len(truth))


def average_precision(scores: Sequence[float], hits: Sequence[bool], ground_truth: int) -> float:
    """VOC all-point interpolated AP of one class: area under the precision envelope over recall."""
    if ground_truth == 0:
        return float("nan")
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    tp = np.cumsum(np.asarray(hits, dtype=np.float64)[order]) if len(hits) else np.zeros(0)
    precision = tp / np.arange(1, len(tp) + 1)
    recall = tp / ground_truth
    envelope = np.maximum.accumulate(precision[::-1])[::-1] if len(precision) else precision
    previous = np.concatenate([[0.0], recall[:-1]]) if len(recall) else recall
    return float(np.sum((recall - previous) * envelope))


@dataclass
class RankedHits:
    """Scored detections and their VOC hits per class, summed over frames, for mAP@``iou_threshold``."""

    iou_threshold: float = 0.5
    scores: dict[str, list[float]] = field(default_factory=dict)
    hits: dict[str, list[bool]] = field(default_factory=dict)
    truth: dict[str, int] = field(default_factory=dict)

    def add(self, detections: Sequence[tuple[str, float, Box]], truth: Sequence[tuple[str, Box]]) -> list[bool]:
        """One frame; returns the hit flag of each detection."""
        for cls, _ in truth:
            self.truth[cls] = self.truth.get(cls, 0) + 1
        flags = match_flags(detections, truth, self.iou_threshold)
        for (cls, score, _), hit in zip(detections, flags, strict=True):
            self.scores.setdefault(cls, []).append(score)
            self.hits.setdefault(cls, []).append(hit)
        return flags

    def mean_average_precision(self) -> float:
        """The mean AP over the classes that have ground truth (0.0 when none has)."""
        aps = [average_precision(self.scores.get(c, []), self.hits.get(c, []), n) for c, n in self.truth.items()]
        return float(np.mean(aps)) if aps else 0.0


def detector_counts(
    detector: Detector, observations: Iterable[Observation], *, iou_threshold: float = 0.5, min_pixels: int = 20
) -> DetectionCounts:
    """Summed counts of ``detector`` over ``observations``, against GT boxes of objects with >= ``min_pixels``."""
    total = DetectionCounts()
    for obs in observations:
        if obs.ground_truth is None:
            raise PluginError(f"measuring a detector needs ground truth; observation {obs.step} has none")
        truth = [(b.object.type, b.bbox) for b in ground_truth_boxes(obs.ground_truth, min_pixels)]
        total = total + match_detections(detector.detect(obs), truth, iou_threshold)
    return total


def measure_detector(
    detector: Detector, observations: Iterable[Observation], *, iou_threshold: float = 0.5, min_pixels: int = 20
) -> tuple[float, float]:
    """``(precision, recall)`` of ``detector`` over ``observations`` at IoU ``iou_threshold``."""
    counts = detector_counts(detector, observations, iou_threshold=iou_threshold, min_pixels=min_pixels)
    return counts.precision, counts.recall
