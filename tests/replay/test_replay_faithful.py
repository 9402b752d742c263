"""Replay with the plug-ins that made a recording reproduces its /belief exactly, step for step."""

from __future__ import annotations

from pathlib import Path

import pytest
from replay_fixtures import NOISY_ARGS, STEPS

from ogamus.core import RecordingError, StepRecord
from recorder import topics as T
from recorder.reader import EpisodeReader
from replay.output import METADATA_REPLAY, replay_metadata
from replay.reanalysis import pipeline_from_recording, reanalyze, replay_steps
from replay.runner import ReplayOptions, finished_replay, replay_recording
from replay.testing import record_live


@pytest.mark.parametrize("fixture", ["gt_live", "noisy_live"])
def test_replay_reproduces_the_logged_belief_exactly(fixture: str, request: pytest.FixtureRequest) -> None:
    path, live = request.getfixturevalue(fixture)
    reader = EpisodeReader(path)
    replayed = list(reanalyze(reader, pipeline_from_recording(reader)))
    assert len(replayed) == len(live) == STEPS
    for record, original, logged in zip(replayed, live, reader.steps(), strict=True):
        assert record.belief.to_dict() == original.belief.to_dict() == logged.belief.to_dict()
        assert record.detections == original.detections
        assert record.belief == logged.belief
    # the beliefs are not trivial: objects were anchored and atoms predicted
    assert replayed[-1].belief.objects and replayed[-1].belief.probabilities


def test_pipeline_from_recording_uses_the_recorded_plugins(noisy_live: tuple[Path, list[StepRecord]]) -> None:
    pipeline = pipeline_from_recording(noisy_live[0])
    assert (pipeline.config.detector, pipeline.config.predictor) == ("noisy-gt", "geometric")
    assert dict(pipeline.config.detector_args) == NOISY_ARGS
    swapped = pipeline_from_recording(noisy_live[0], predictor="gt", detector_args={"recall": 0.5})
    assert (swapped.config.detector, swapped.config.predictor) == ("noisy-gt", "gt")
    assert dict(swapped.config.detector_args) == {**NOISY_ARGS, "recall": 0.5}  # args alone update the recorded


def test_replayed_records_keep_everything_but_perception(gt_recording: Path) -> None:
    reader = EpisodeReader(gt_recording)
    steps = list(replay_steps(reader, pipeline_from_recording(reader)))
    for s in steps:
        assert s.failure is None
        assert s.record.observation is s.logged.observation
        assert (s.record.plan, s.record.action, s.record.result) == (s.logged.plan, s.logged.action, s.logged.result)


def test_output_is_identical_where_replay_is_faithful_and_replays_itself(gt_recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "replayed.mcap"
    outcome = replay_recording(gt_recording, out, ReplayOptions(copy_sensors=True))
    assert outcome.status == "complete" and outcome.steps_written == STEPS
    assert outcome.diff is not None and outcome.diff.totals["identical_steps"] == STEPS
    source, replayed = EpisodeReader(gt_recording), EpisodeReader(out)
    assert replayed.status == "finished"  # the source's result is carried over
    assert [r.belief for r in replayed.steps()] == [r.belief for r in source.steps()]
    assert replayed.check() == []  # with the sensors copied the output is a complete recording
    meta = replay_metadata(replayed)
    assert meta is not None and meta["source"] == str(gt_recording.resolve())
    assert meta["outcome"] == {"status": "complete", "steps": STEPS, "error": None, "skipped": []}
    again = list(reanalyze(replayed, pipeline_from_recording(replayed)))
    assert [r.belief for r in again] == [r.belief for r in source.steps()]


def test_output_without_sensors_is_small_and_points_at_its_source(gt_recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "light.mcap"
    replay_recording(gt_recording, out, ReplayOptions(predictor="geometric"))
    reader = EpisodeReader(out)
    topics = reader.topics()
    for topic in (T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_GT_MASK):
        assert topic not in topics
    for topic in (T.TOPIC_BELIEF, T.TOPIC_DETECTIONS, T.TOPIC_GT_ATOMS, T.TOPIC_ACTION, T.TOPIC_PLAN):
        assert topics[topic] == STEPS
    assert out.stat().st_size < gt_recording.stat().st_size
    assert reader.metadata[METADATA_REPLAY]["predictor"] == "geometric"
    assert reader.info.config["predictor"] == "geometric"  # the output's config describes its own belief
    assert reader.info.config["detector"] == "gt"
    for logged, new in zip(EpisodeReader(gt_recording).steps(), reader.steps(), strict=True):
        assert new.step == logged.step and new.time == logged.time
        assert new.observation.pose == logged.observation.pose and new.plan == logged.plan


def test_a_truncated_recording_replays_its_intact_prefix(gt_recording: Path, tmp_path: Path) -> None:
    cut = tmp_path / "killed.mcap"
    data = gt_recording.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    outcome = replay_recording(cut, tmp_path / "out.mcap")
    kept = EpisodeReader(cut).step_indices
    assert 0 < len(kept) < STEPS and outcome.steps_written == len(kept)
    assert outcome.problems and "no footer" in outcome.problems[0]
    assert outcome.diff is not None and outcome.diff.totals["identical_steps"] == len(kept)


@pytest.mark.parametrize(("fixture", "predictor"), [("gt_live", None), ("gt_live", "geometric"), ("noisy_live", None),
                                                    ("noisy_live", "gt")])
def test_the_logged_belief_a_replay_compares_is_the_recorded_one(fixture: str, predictor: str | None,
                                                                  request: pytest.FixtureRequest,
                                                                  tmp_path: Path) -> None:
    """A replay decodes the logged /belief only where the replayed one encodes to other bytes; its diff is the
    one computed from both files decoded whole (``finished_replay``), faithful or not."""
    path, _ = request.getfixturevalue(fixture)
    options = ReplayOptions(predictor=predictor)
    reader = EpisodeReader(path)
    steps = list(replay_steps(reader, options.pipeline(reader)))
    assert [s.logged.belief.to_dict() for s in steps] == [r.belief.to_dict() for r in EpisodeReader(path).steps()]
    assert all(s.belief_message == s.messages[T.TOPIC_BELIEF].data for s in steps) == (predictor is None)
    outcome = replay_recording(path, tmp_path / "out.mcap", options)
    again = finished_replay(path, tmp_path / "out.mcap", options)
    assert outcome.diff is not None and again is not None and again.diff is not None
    assert outcome.diff.to_dict() == again.diff.to_dict()


def test_a_logged_belief_that_does_not_decode_stops_the_replay_as_before(tmp_path: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    from recorder import codec

    encode = codec.encode_belief
    monkeypatch.setattr(codec, "encode_belief", lambda step, belief: b'{"step":3}' if step == 3 else
                        encode(step, belief))
    path = tmp_path / "bad.mcap"
    record_live(path, "gt", "gt", steps=6, seed=1)
    monkeypatch.undo()
    with pytest.raises(RecordingError, match=r"step 3 does not decode \(KeyError") as read:
        list(EpisodeReader(path).steps())
    with pytest.raises(RecordingError) as replayed:
        replay_recording(path, tmp_path / "out.mcap")
    assert str(replayed.value) == str(read.value)
    assert [r.step for r in EpisodeReader(tmp_path / "out.mcap").steps()] == [0, 1, 2]
