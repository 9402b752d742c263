"""The README's plug-in examples (docs/examples) run as written: by module:attr, in replay and in the registries."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.belief.predictors import PREDICTORS
from ogamus.cli import main
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.perception.detectors import DETECTORS
from ogamus.sim import HouseholdEnv, SimConfig
from recorder import EpisodeRecorder

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"


@pytest.fixture(autouse=True)
def examples_importable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))


def test_the_example_plugins_follow_their_protocols() -> None:
    predictor = PREDICTORS.create("cautious_on:CautiousOn", factor=0.5)
    detector = DETECTORS.create("confident_detector:ConfidentDetector", min_score=0.6)
    assert predictor.requires_ground_truth is False and detector.requires_ground_truth is True
    with pytest.raises(Exception, match="factor must be in"):
        PREDICTORS.create("cautious_on:CautiousOn", factor=2)


def test_replay_with_the_example_predictor_changes_only_on(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = AgentConfig(predictor="geometric")
    spec = EpisodeSpec("ex", "on", SceneSpec("kitchen", 1000), "(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))", "on",
                       (3.275, 1.125, 0.0), 270.0, max_steps=12)
    with HouseholdEnv(SimConfig()) as env, EpisodeRecorder(tmp_path / "rec", run_config={}) as recorder:
        run_episode(Agent(config), env, spec, [recorder])
    recording = recorder.last_file
    assert recording is not None
    assert main(["replay", str(recording), "--predictor", "cautious_on:CautiousOn", "--predictor-arg", "factor=0.5",
                 "--out", str(tmp_path / "out.mcap"), "--json"]) == 0
    steps = json.loads(capsys.readouterr().out)["diff"]["per_step"]
    changed = {entry["atom"].strip("(").split()[0] for step in steps for entry in step["changed"]}
    assert changed == {"on"}  # every changed probability is an on atom, and some did change
