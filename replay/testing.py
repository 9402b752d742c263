"""Test and benchmark support: recordings made the way the agent makes them, without the simulator.

``record_live`` runs the real ``PerceptionPipeline`` over ``recorder.synthetic`` frames (with ground truth)
and writes each step with ``EpisodeWriter``, exactly as ``Agent.run`` + ``EpisodeRecorder`` would: the
logged ``/belief`` is what that pipeline produced, so replaying the file must reproduce it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ogamus.core import Belief, EpisodeInfo, StepRecord
from ogamus.perception import PerceptionPipeline, PipelineConfig
from recorder.synthetic import synthetic_info, synthetic_result, synthetic_steps
from recorder.writer import EpisodeWriter

FRAME_SIZE = 64  # pixels: tiny frames keep tests fast; the geometry is the same at any size


def agent_config(detector: str, predictor: str, detector_args: Mapping[str, Any] | None = None,
                 predictor_args: Mapping[str, Any] | None = None, epsilon: float = 0.1) -> dict[str, Any]:
    """An episode config shaped like ``AgentConfig.to_dict()``."""
    return {"detector": detector, "detector_args": dict(detector_args or {}), "predictor": predictor,
            "predictor_args": dict(predictor_args or {}), "explorer": "frontier", "explorer_args": {},
            "planner": "fast-downward", "planner_timeout": 10.0, "epsilon": epsilon, "min_sightings": 2,
            "approach_distance": 1.0, "max_action_failures": 3, "seed": 0}


def record_live(path: Path, detector: str = "gt", predictor: str = "gt", *, steps: int = 12, seed: int = 0,
                detector_args: Mapping[str, Any] | None = None, predictor_args: Mapping[str, Any] | None = None,
                ground_truth: bool = True, episode: str = "ep0", size: int = FRAME_SIZE) -> list[StepRecord]:
    """Run the live pipeline over synthetic observations (with ground truth) and record it as the agent would.

    Returns the records written (their beliefs are what the live pipeline made)."""
    pipeline = PerceptionPipeline.from_names(detector, predictor, detector_args, predictor_args,
                                             config=PipelineConfig.with_epsilon(0.1))
    info: EpisodeInfo = dataclasses.replace(
        synthetic_info(seed=seed, episode=episode),
        config=agent_config(detector, predictor, detector_args, predictor_args))
    belief = Belief()
    written: list[StepRecord] = []
    with EpisodeWriter(path, info, record_ground_truth=ground_truth) as writer:
        for record in synthetic_steps(steps, seed=seed, size=size):
            perception = pipeline.perceive(record.observation, belief)
            belief = perception.belief
            live = dataclasses.replace(record, detections=perception.detections, belief=belief)
            writer.write_step(live)
            written.append(live)
        writer.finish(synthetic_result(info, steps))
    return written
