"""Replay is exact for plug-ins that read pixels: the simulator's camera delivers JPEG, the agent perceives
its decode, and the recorder stores those very bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ogamus.learning  # noqa: F401  (registers the learned plug-ins)
from ogamus.agent.agent import Agent, AgentConfig
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig
from recorder import EpisodeRecorder, codec
from recorder.reader import EpisodeReader
from replay.reanalysis import pipeline_from_recording, replay_steps

STEPS = 8


def _spec() -> EpisodeSpec:
    return EpisodeSpec("pixels", "on", SceneSpec("kitchen", 1000), "(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))",
                       "on", (3.275, 1.125, 0.0), 270.0, max_steps=STEPS)


def test_the_camera_frame_is_the_decode_of_its_jpeg_as_the_recorder_reads_it() -> None:
    with HouseholdEnv(SimConfig()) as env:
        obs = env.reset(_spec())
    assert obs.rgb_jpeg is not None
    message = codec.encode_jpeg(obs.rgb, 85, 0, obs.rgb_jpeg)
    assert np.array_equal(codec.decode_jpeg(message), obs.rgb)


def test_raw_frames_when_the_camera_is_told_so() -> None:
    with HouseholdEnv(SimConfig(rgb_jpeg_quality=None)) as env:
        obs = env.reset(_spec())
    assert obs.rgb_jpeg is None and obs.rgb.shape == (224, 224, 3)


@pytest.fixture(scope="module")
def learned_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("learned")
    config = AgentConfig(detector="learned", predictor="learned")
    with HouseholdEnv(SimConfig()) as env, EpisodeRecorder(folder, run_config=config.to_dict()) as recorder:
        run_episode(Agent(config), env, _spec(), [recorder])
    assert recorder.last_file is not None
    return recorder.last_file


def test_replay_of_a_learned_recording_reproduces_every_step(learned_recording: Path) -> None:
    reader = EpisodeReader(learned_recording)
    steps = list(replay_steps(reader, pipeline_from_recording(reader)))
    assert len(steps) == STEPS
    for s in steps:
        assert s.record.detections == s.logged.detections, f"step {s.logged.step}"
        assert s.record.belief == s.logged.belief, f"step {s.logged.step}"
    assert any(s.logged.detections for s in steps)  # the detector saw something: the check is not vacuous
