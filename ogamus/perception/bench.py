"""``ogamus bench perception``: per-step time of the perception pipeline and the noisy-gt calibration.

Runs on synthetic frames (``ogamus.perception.testing``), so it needs no simulator. To enable it,
``ogamus/bench.py`` maps ``"perception"`` to ``"ogamus.perception.bench:bench_perception"``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from ogamus.core.types import Belief
from ogamus.perception.detectors import DETECTORS
from ogamus.perception.metrics import detector_counts
from ogamus.perception.pipeline import PerceptionPipeline
from ogamus.perception.testing import calibration_observations


def bench_perception(args: argparse.Namespace) -> dict[str, Any]:
    steps = args.steps or 200
    seed = int(getattr(args, "seed", 0) or 0)
    frames = calibration_observations(steps, seed=seed, size=224)
    scene = frames[0].ground_truth
    result: dict[str, Any] = {"steps": steps, "image": "224x224",
                              "objects_in_scene": len(scene.objects) if scene else 0}
    for detector, predictor in (("gt", "gt"), ("noisy-gt", "geometric")):
        pipeline = PerceptionPipeline.from_names(detector, predictor)
        belief = Belief()
        start = time.perf_counter()
        for obs in frames:
            belief = pipeline.step(obs, belief)
        elapsed = time.perf_counter() - start
        key = f"{detector}+{predictor}"
        result[f"{key} ms_per_step"] = round(1000.0 * elapsed / steps, 3)
        result[f"{key} objects"] = len(belief.objects)
        result[f"{key} atoms"] = len(belief.probabilities)
    counts = detector_counts(DETECTORS.create("noisy-gt", seed=seed), frames)
    result["noisy-gt precision"] = round(counts.precision, 4)
    result["noisy-gt recall"] = round(counts.recall, 4)
    result["noisy-gt detections"] = counts.detections
    result["ground-truth objects"] = counts.ground_truth
    return result
