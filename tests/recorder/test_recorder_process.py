"""The writer process: the same files as the in-process writer, bad steps refused at the call, its failures
raised at the next call with what happened."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import pytest
from recorder_helpers import Episode, assert_same_step, record_episode

from ogamus.core import Atom, RecordingError
from recorder import EpisodeReader, EpisodeRecorder
from recorder.process import ProcessEpisodeWriter, WriterProcess, WriterProcessError


def test_the_process_writes_what_the_in_process_writer_writes(tmp_path: Path, episode: Episode) -> None:
    there = EpisodeReader(record_episode(tmp_path / "process", episode))
    here = EpisodeReader(record_episode(tmp_path / "thread", episode, separate_process=False))
    assert there.status == here.status == "finished" and there.result == here.result == episode.result
    assert there.metadata.keys() == here.metadata.keys()
    for a, b, want in zip(there, here, episode.records, strict=True):
        assert_same_step(a, want)
        assert_same_step(b, want)
        assert a.belief == b.belief and a.detections == b.detections


def test_a_bad_step_is_refused_at_the_call(tmp_path: Path, episode: Episode) -> None:
    with EpisodeRecorder(tmp_path, run_config={"test": True}) as recorder:
        recorder.on_episode_start(episode.info)
        recorder.on_step(episode.records[1])
        with pytest.raises(RecordingError, match="step indices must increase"):
            recorder.on_step(episode.records[0])
        recorder.on_step(episode.records[2])  # the refused step changed nothing
        recorder.on_episode_end(episode.result)
    assert [s.step for s in EpisodeReader(tmp_path / "on-ep0.mcap")] == [1, 2]


def test_an_episode_the_child_cannot_open_fails_at_the_next_call(tmp_path: Path, episode: Episode) -> None:
    (tmp_path / "blocked").write_text("a file where the recording's directory would be")
    process = WriterProcess()
    try:
        writer = ProcessEpisodeWriter(process, tmp_path / "blocked" / "ep.mcap", episode.info).open()
        with pytest.raises(WriterProcessError, match=r"opening .*blocked/ep.mcap failed in the writer process"):
            writer.write_step(episode.records[0])  # the open's reply is read before the step is sent
    finally:
        process.close()


def test_a_dead_child_is_reported_and_the_written_steps_stay(tmp_path: Path, episode: Episode) -> None:
    recorder = EpisodeRecorder(tmp_path, run_config={"test": True}).open()
    recorder.on_episode_start(episode.info)
    for record in episode.records[:3]:
        recorder.on_step(record)
    recorder.sync()
    child = recorder._process._child  # type: ignore[union-attr]
    assert child is not None
    child.kill()
    child.wait()
    with pytest.raises(WriterProcessError, match="writer process is gone"):
        for record in episode.records[3:]:
            recorder.on_step(record)
        recorder.sync()
    steps = list(EpisodeReader(tmp_path / "on-ep0.mcap"))
    assert [s.step for s in steps] == [0, 1, 2]


def test_step_values_cross_the_pipe_unchanged(episode: Episode) -> None:
    record = episode.records[2]
    truth = record.observation.ground_truth
    assert truth is not None and truth.objects and record.belief.objects
    back = pickle.loads(pickle.dumps(record, protocol=pickle.HIGHEST_PROTOCOL))
    assert back.belief == record.belief and back.detections == record.detections
    assert back.observation.ground_truth is not None
    assert back.observation.ground_truth.objects == truth.objects and back.observation.ground_truth.atoms == truth.atoms
    moved = dataclasses.replace(truth.objects[0], held=True)
    assert pickle.loads(pickle.dumps(moved)) == moved and pickle.loads(pickle.dumps(Atom("on", ("a", "b")))) == Atom(
        "on", ("a", "b"))
