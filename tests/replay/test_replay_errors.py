"""A user's plug-in that raises, and plug-ins that need data the recording lacks."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pytest
from replay_fixtures import STEPS

from ogamus.belief.predictors import GroundTruthPredictor
from ogamus.cli import main
from ogamus.core import Atom, Belief, ObjectBelief, Observation, PluginError, RegistryError
from recorder.reader import EpisodeReader
from replay.errors import MissingSensorsError, ReplayError, ReplayStepError
from replay.output import replay_metadata
from replay.reanalysis import pipeline_from_recording, reanalyze
from replay.runner import ReplayOptions, replay_recording

FAIL_AT = 5


class RaisingPredictor:
    """The GT predictor, except that it raises at one step."""

    requires_ground_truth = True

    def __init__(self, fail_at: int = FAIL_AT) -> None:
        self.fail_at = fail_at
        self.inner = GroundTruthPredictor()

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        if observation.step == self.fail_at:
            raise RuntimeError(f"my model cannot handle frame {observation.step}")
        return self.inner.predict(observation, belief, objects)


RAISING = f"{__name__}:RaisingPredictor"


def test_reanalyze_names_the_step_and_the_recording(gt_recording: Path) -> None:
    pipeline = pipeline_from_recording(gt_recording, predictor=RAISING)
    with pytest.raises(ReplayStepError) as info:
        list(reanalyze(gt_recording, pipeline))
    assert info.value.step == FAIL_AT and info.value.recording == gt_recording
    assert f"step {FAIL_AT}" in str(info.value) and str(gt_recording) in str(info.value)
    assert "my model cannot handle frame 5" in str(info.value) and RAISING in str(info.value)
    cause = info.value.__cause__
    assert isinstance(cause, PluginError) and isinstance(cause.__cause__, RuntimeError)  # the plug-in's own error


def test_stop_keeps_a_valid_output_up_to_the_failing_step(gt_recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "stopped.mcap"
    outcome = replay_recording(gt_recording, out, ReplayOptions(predictor=RAISING))
    assert outcome.status == "stopped" and outcome.stopped_at == FAIL_AT
    assert outcome.error is not None and f"step {FAIL_AT}" in outcome.error and gt_recording.name in outcome.error
    reader = EpisodeReader(out)
    assert not reader.recovered and reader.problems == []  # finished properly: footer and summary present
    assert reader.step_indices == list(range(FAIL_AT))
    assert reader.status == "incomplete"  # the source's result is not claimed for a partial replay
    logged = list(EpisodeReader(gt_recording).steps())
    assert [r.belief for r in reader.steps()] == [r.belief for r in logged[:FAIL_AT]]
    meta = replay_metadata(reader)
    assert meta is not None and meta["outcome"]["status"] == "stopped"
    assert f"step {FAIL_AT}" in meta["outcome"]["error"]


def test_skip_continues_with_the_previous_belief_and_notes_the_step(gt_recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "skipped.mcap"
    outcome = replay_recording(gt_recording, out, ReplayOptions(predictor=RAISING, on_error="skip"))
    assert outcome.status == "complete" and outcome.steps_written == STEPS
    diff = outcome.diff
    assert diff is not None and diff.skipped_steps == [FAIL_AT]
    assert "RuntimeError: my model cannot handle frame 5" in (diff.steps[FAIL_AT].skipped or "")
    beliefs = [r.belief for r in EpisodeReader(out).steps()]
    assert beliefs[FAIL_AT] == beliefs[FAIL_AT - 1]
    detections = [r.detections for r in EpisodeReader(out).steps()]
    assert detections[FAIL_AT] == () and detections[FAIL_AT - 1] != ()
    meta = replay_metadata(EpisodeReader(out))
    assert meta is not None and [s["step"] for s in meta["outcome"]["skipped"]] == [FAIL_AT]
    assert diff.totals["skipped_steps"] == 1


def test_cli_reports_the_error_and_exits_non_zero(gt_recording: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli.mcap"
    code = main(["replay", str(gt_recording), "--predictor", RAISING, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    assert f"step {FAIL_AT}" in captured.err and str(gt_recording) in captured.err
    assert EpisodeReader(out).step_indices == list(range(FAIL_AT))
    code = main(["replay", str(gt_recording), "--predictor", RAISING, "--predictor-arg", "fail_at=2",
                 "--on-error", "skip", "--out", str(out), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["diff"]["skipped_steps"] == [2]


def test_ground_truth_plugins_on_a_recording_without_it_fail_before_the_run(
        no_truth_recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "never.mcap"
    with pytest.raises(MissingSensorsError) as info:
        replay_recording(no_truth_recording, out, ReplayOptions(detector="gt", predictor="gt"))
    message = str(info.value)
    assert "ground truth" in message and "'gt'" in message and str(no_truth_recording) in message
    assert not out.exists()
    with pytest.raises(MissingSensorsError):
        reanalyze(no_truth_recording, pipeline_from_recording(no_truth_recording))  # raises on the call itself
    assert main(["replay", str(no_truth_recording), "--out", str(out)]) == 1
    assert "ground truth" in capsys.readouterr().err and not out.exists()


def test_a_replay_output_without_sensors_cannot_be_replayed_again(gt_recording: Path, tmp_path: Path) -> None:
    light = tmp_path / "light.mcap"
    replay_recording(gt_recording, light)
    with pytest.raises(MissingSensorsError, match="--copy-sensors"):
        replay_recording(light, tmp_path / "again.mcap")


def test_unknown_plugins_fail_before_anything_is_written(gt_recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.mcap"
    with pytest.raises(RegistryError, match="unknown predictor 'learned-v9'"):
        replay_recording(gt_recording, out, ReplayOptions(predictor="learned-v9"))
    with pytest.raises(PluginError, match="does not accept config"):
        replay_recording(gt_recording, out, ReplayOptions(predictor="gt", predictor_args={"bogus": 1}))
    with pytest.raises(ReplayError, match="its own source"):
        replay_recording(gt_recording, gt_recording)
    assert not out.exists()
