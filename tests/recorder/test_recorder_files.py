"""Determinism, size, format version, manifest and input validation."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from recorder_helpers import Episode, record_episode

from ogamus.core import RecordingError
from recorder import EpisodeReader, EpisodeRecorder, EpisodeWriter, UnsupportedFormatError
from recorder import topics as T


def test_same_episode_gives_identical_bytes(episode: Episode, tmp_path: Path) -> None:
    first = record_episode(tmp_path / "a", episode)
    second = record_episode(tmp_path / "b", episode)
    assert first.read_bytes() == second.read_bytes()
    other_version = Episode(dataclasses.replace(episode.info, code_version="9.9.9"), episode.records, episode.result)
    third = record_episode(tmp_path / "c", other_version)
    assert third.read_bytes() != first.read_bytes()
    assert EpisodeReader(third).info.code_version == "9.9.9"


def test_size_per_step_within_budget(recording: Path, episode: Episode) -> None:
    assert episode.records[0].observation.rgb.shape == (224, 224, 3)
    assert recording.stat().st_size / len(episode.records) <= 60_000


def test_unknown_major_version_is_refused(episode: Episode, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(T, "FORMAT_VERSION", "2.0")
    path = record_episode(tmp_path / "v2", episode, separate_process=False)  # the patch is in this process
    monkeypatch.setattr(T, "FORMAT_VERSION", "1.0")
    with pytest.raises(UnsupportedFormatError, match=r"format version '2.0' is not readable") as caught:
        EpisodeReader(path).info  # noqa: B018
    assert isinstance(caught.value, RecordingError)


def test_newer_minor_version_reads_with_a_note(episode: Episode, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(T, "FORMAT_VERSION", "1.7")
    path = record_episode(tmp_path / "v17", episode, separate_process=False)
    monkeypatch.setattr(T, "FORMAT_VERSION", "1.0")
    reader = EpisodeReader(path)
    assert len(list(reader)) == len(episode.records)
    assert any("1.7" in p for p in reader.problems)


def test_manifest_is_valid_json_after_every_episode_event(episode: Episode, tmp_path: Path) -> None:
    manifest = tmp_path / T.MANIFEST_NAME
    second = dataclasses.replace(episode.info, spec=dataclasses.replace(episode.info.spec, episode="ep1"))

    def entries() -> list[dict[str, object]]:
        data = json.loads(manifest.read_text())
        assert data["format"] == T.MANIFEST_FORMAT and data["run_config"] == {"seed": 3, "detector": "gt"}
        return list(data["episodes"])

    with EpisodeRecorder(tmp_path, run_config={"seed": 3, "detector": "gt"}) as recorder:
        assert entries() == []
        recorder.on_episode_start(episode.info)
        assert [(e["file"], e["status"]) for e in entries()] == [("on-ep0.mcap", "running")]
        for record in episode.records[:3]:
            recorder.on_step(record)
        recorder.on_episode_end(episode.result)
        first = entries()[0]
        assert first["status"] == "finished" and first["steps"] == 3 and first["result"] == episode.result.to_dict()
        assert json.loads(manifest.read_text())["code_version"] == episode.info.code_version
        recorder.on_episode_start(second)
        assert [e["status"] for e in entries()] == ["finished", "running"]
        recorder.on_step(episode.records[0])
        assert recorder.abort("simulator crashed") is not None
        assert [e["status"] for e in entries()] == ["finished", "aborted"]
        assert entries()[1]["abort_reason"] == "simulator crashed"
    assert not list(tmp_path.glob(".*.tmp"))
    assert EpisodeReader(tmp_path / "on-ep1.mcap").status == T.STATUS_ABORTED


def test_recorder_refuses_a_directory_of_another_run(episode: Episode, tmp_path: Path) -> None:
    record_episode(tmp_path, episode)
    with pytest.raises(RecordingError, match="another configuration"):
        EpisodeRecorder(tmp_path, run_config={"test": False}).open()
    again = EpisodeRecorder(tmp_path, run_config={"test": True}).open()  # same run: entries kept
    assert [e["status"] for e in again.episodes] == ["finished"]


def test_an_episode_name_is_recorded_once_per_run(episode: Episode, tmp_path: Path) -> None:
    with EpisodeRecorder(tmp_path, run_config={}) as recorder:
        recorder.on_episode_start(episode.info)
        recorder.on_episode_end(episode.result)
        with pytest.raises(RecordingError, match="already recorded in this run"):
            recorder.on_episode_start(episode.info)


def test_observer_calls_out_of_order_raise(episode: Episode, tmp_path: Path) -> None:
    recorder = EpisodeRecorder(tmp_path, run_config={})
    with pytest.raises(RecordingError, match="without an open episode"):
        recorder.on_step(episode.records[0])
    recorder.on_episode_start(episode.info)
    with pytest.raises(RecordingError, match="still open"):
        recorder.on_episode_start(episode.info)
    recorder.close()
    assert EpisodeReader(tmp_path / "on-ep0.mcap").status == T.STATUS_ABORTED


def test_bad_step_data_raises_before_anything_is_written(episode: Episode, tmp_path: Path) -> None:
    first, second, third = episode.records[:3]
    path = tmp_path / "bad.mcap"
    with EpisodeWriter(path, episode.info) as writer:
        writer.write_step(first)
        writer.sync()
        size = path.stat().st_size
        with pytest.raises(RecordingError, match="step indices must increase"):
            writer.write_step(first)
        far = dataclasses.replace(second.observation, depth=np.full_like(second.observation.depth, 70.0))
        with pytest.raises(RecordingError, match=r"depth must be metres in \[0, 65.535\]"):
            writer.write_step(dataclasses.replace(second, observation=far))
        grey = dataclasses.replace(second.observation, rgb=second.observation.rgb[..., 0])
        with pytest.raises(RecordingError, match="H x W x 3 uint8"):
            writer.write_step(dataclasses.replace(second, observation=grey))
        atom = second.belief.probabilities[0][0]
        nan_belief = dataclasses.replace(second.belief, probabilities=((atom, float("nan")),))
        with pytest.raises(RecordingError, match="cannot write step 1 /belief as JSON"):
            writer.write_step(dataclasses.replace(second, belief=nan_belief))
        writer.sync()
        assert path.stat().st_size == size  # nothing of a rejected step reached the file
        writer.write_step(second)
        with pytest.raises(RecordingError, match="must not go back"):
            writer.write_step(dataclasses.replace(third, time=second.time / 2))
        writer.write_step(third)
    assert [s.step for s in EpisodeReader(path)] == [0, 1, 2]


def test_writer_options_are_checked(episode: Episode, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="jpeg_quality"):
        EpisodeWriter(tmp_path / "x.mcap", episode.info, jpeg_quality=0)
    with pytest.raises(ValueError, match="jpeg_quality"):
        EpisodeRecorder(tmp_path, run_config={}, jpeg_quality=101)
    with pytest.raises(RecordingError, match="needs an open writer"):
        EpisodeWriter(tmp_path / "x.mcap", episode.info).write_step(episode.records[0])


def test_ground_truth_can_be_left_out(episode: Episode, tmp_path: Path) -> None:
    path = record_episode(tmp_path, episode, record_ground_truth=False)
    reader = EpisodeReader(path)
    assert not set(T.GROUND_TRUTH_TOPICS) & set(reader.topics())
    assert all(s.observation.ground_truth is None for s in reader)


def test_a_write_that_fails_beside_the_caller_is_raised_at_the_next_call(episode: Episode, tmp_path: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    from recorder.writer import McapSink

    path = tmp_path / "full-disk.mcap"
    writer = EpisodeWriter(path, episode.info).open()
    writer.write_step(episode.records[0])
    writer.sync()

    def full(self: McapSink) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(McapSink, "end_step", full)
    writer.write_step(episode.records[1])  # accepted: the write happens on the writer's thread
    with pytest.raises(RecordingError, match=r"writing step 1 failed: OSError: .*No space left") as caught:
        writer.write_step(episode.records[2])
    assert isinstance(caught.value.__cause__, OSError)
    monkeypatch.undo()
    writer.close()  # the file is still finished; step 0 survives
    assert [s.step for s in EpisodeReader(path)][:1] == [0]
