"""Object-level detection precision and recall against ground-truth boxes (for calibration and evaluation).

A detection is a true positive when it has the class of a not yet matched ground-truth object and a
box IoU >= ``iou_threshold`` (0.5, as in the paper) with it. Per frame, detections are matched in order
of decreasing score, each to the unmatched same-class ground-truth box of highest IoU (the usual
VOC matching). Counts are summed over frames (micro average). An empty denominator gives 1.0: no
detections means no wrong ones, no ground truth means nothing missed.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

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


def match_detections(
    detections: Sequence[Detection], truth: Sequence[tuple[str, Box]], iou_threshold: float = 0.5
) -> DetectionCounts:
    """Counts for one frame; ``truth`` holds ``(class, box)`` of the ground-truth objects."""
    used = [False] * len(truth)
    hits = 0
    order = sorted(range(len(detections)), key=lambda i: -detections[i].score)  # stable: ties keep order
    for i in order:
        det = detections[i]
        best, best_iou = -1, iou_threshold
        for j, (cls, box) in enumerate(truth):
            if used[j] or cls != det.cls:
                continue
            iou = box_iou(det.bbox, box)
            if iou >= best_iou:
                best, best_iou = j, iou
        if best >= 0:
            used[best] = True
            hits += 1
    return DetectionCounts(hits, len(detections), len(truth))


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
