"""A detector registered when this module is imported, as ``ogamus.learning`` registers ``learned``.

A spawned pool worker knows the name only if its job tells it to import this module first. Tests import
it inside the test (not at collection), so the detector conformance suite does not pick it up.
"""

from __future__ import annotations

from typing import Any

from ogamus.perception.detectors import DETECTORS, GroundTruthDetector

ALIAS_DETECTOR = "eval-helpers-gt"


def alias_detector(**config: Any) -> GroundTruthDetector:
    return GroundTruthDetector(**config)


if ALIAS_DETECTOR not in DETECTORS:
    DETECTORS.add(ALIAS_DETECTOR, alias_detector)
