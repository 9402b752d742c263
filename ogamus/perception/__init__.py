"""Perception: detectors, back-projection into the map frame, and the ``PerceptionPipeline``.

Light at import (numpy and ogamus only); a learned detector imports torch inside its own module.
"""

from ogamus.perception.detectors import (
    DETECTORS,
    Detector,
    GroundTruthDetector,
    NoisyGTConfig,
    NoisyGTDetector,
    filter_detections,
)
from ogamus.perception.geometry import GeometryConfig, Localization, localize, localize_detections
from ogamus.perception.metrics import DetectionCounts, detector_counts, measure_detector
from ogamus.perception.pipeline import Perception, PerceptionPipeline, PipelineConfig

__all__ = [
    "DETECTORS",
    "DetectionCounts",
    "Detector",
    "GeometryConfig",
    "GroundTruthDetector",
    "Localization",
    "NoisyGTConfig",
    "NoisyGTDetector",
    "Perception",
    "PerceptionPipeline",
    "PipelineConfig",
    "detector_counts",
    "filter_detections",
    "localize",
    "localize_detections",
    "measure_detector",
]
