"""An example detector plug-in: another detector's boxes above a score of your choosing.

    ogamus replay recordings/ --detector confident_detector:ConfidentDetector --detector-arg min_score=0.6 \\
        --out replayed/

A detector is any object with ``requires_ground_truth`` and ``detect(observation) -> list[Detection]``
(``ogamus.perception.detectors.Detector``): deterministic, boxes inside the image, scores in [0, 1], in
``detection_sort_key`` order. ``observation.rgb`` is the frame the agent saw, bit for bit in replay too.
"""

from __future__ import annotations

from ogamus.core.types import Detection, Observation
from ogamus.perception.detectors import DETECTORS


class ConfidentDetector:
    """The ``inner`` detector's detections scoring at least ``min_score``."""

    def __init__(self, inner: str = "noisy-gt", min_score: float = 0.5) -> None:
        self.inner = DETECTORS.create(inner)
        self.min_score = min_score

    @property
    def requires_ground_truth(self) -> bool:
        return bool(self.inner.requires_ground_truth)

    def detect(self, observation: Observation) -> list[Detection]:
        return [d for d in self.inner.detect(observation) if d.score >= self.min_score]
