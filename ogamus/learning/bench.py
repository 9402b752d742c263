"""``ogamus bench detector``: the learned detector's time a frame on simulator frames, stage by stage.

The floor is the first stage's network alone on the frame (one forward pass at 224 x 224); the stages are
the network with its half-size pass and decoding, then the second stage (crops, box features, the box
classifier). One torch thread, as the agent runs it.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

DETECTOR_TARGET_MS = 30.0
FRAMES = 60


def bench_detector(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np
    import torch

    import ogamus.learning.plugins  # noqa: F401 - registers the learned detector
    from ogamus.core.types import Action, ActionKind, SceneSpec
    from ogamus.perception.detectors import DETECTORS
    from ogamus.sim.env import HouseholdEnv

    frames_wanted = int(args.steps or FRAMES)
    layouts = list(args.layout or ["kitchen", "apartment"])
    rng = np.random.default_rng(args.seed)
    frames = []
    with HouseholdEnv() as env:
        for layout in layouts:
            env.reset_scene(SceneSpec(layout, args.seed))
            action = Action(ActionKind.ROTATE_LEFT)
            for _ in range(frames_wanted // len(layouts)):
                observation, result = env.step(action)
                frames.append(observation)
                turn = not result.success or rng.random() < 0.3
                action = Action(ActionKind.ROTATE_LEFT if turn else ActionKind.MOVE_AHEAD)
    detector = DETECTORS.create("learned")
    network = detector.model  # type: ignore[attr-defined]
    for observation in frames[:3]:  # warm-up: first calls allocate
        detector.detect(observation)
    whole, forward, boxes = [], [], []
    with torch.no_grad():
        for observation in frames:
            start = time.perf_counter()
            found = detector.detect(observation)
            whole.append(1000 * (time.perf_counter() - start))
            boxes.append(len(found))
            image = torch.from_numpy(np.ascontiguousarray(observation.rgb.transpose(2, 0, 1))).float()[None] / 255.0
            image = image.to(memory_format=torch.channels_last)
            start = time.perf_counter()
            network(image)
            forward.append(1000 * (time.perf_counter() - start))
    median, floor = statistics.median(whole), statistics.median(forward)
    return {
        "frames": len(frames), "layouts": layouts, "threads": torch.get_num_threads(),
        "ms_per_frame_median": round(median, 2), "ms_per_frame_mean": round(statistics.fmean(whole), 2),
        "floor_ms_first_stage_forward": round(floor, 2), "ratio_to_floor": round(median / floor, 2),
        "detections_per_frame": round(statistics.fmean(boxes), 1),
        "headline": [{"what": "learned detector, both stages, one thread", "measured": round(median, 1),
                      "unit": "ms/frame", "floor": f"{floor:.1f} ms first-stage forward",
                      "target": DETECTOR_TARGET_MS, "met": median <= DETECTOR_TARGET_MS}],
    }
