"""Format 1.1: the navigator's record (/nav/target, /nav/path) and the Foxglove scenes; 1.0 files still read."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from recorder_helpers import Episode, record_episode

from ogamus.core.types import NavigationRecord
from recorder import EpisodeReader
from recorder import topics as T
from recorder.writer import StepEncoder

NEW_IN_1_1 = (T.TOPIC_NAV_TARGET, T.TOPIC_NAV_PATH, T.TOPIC_SCENE_BELIEF, T.TOPIC_SCENE_GT)


def test_navigation_round_trips(recording: Path, episode: Episode) -> None:
    steps = list(EpisodeReader(recording))
    assert [s.navigation for s in steps] == [r.navigation for r in episode.records]
    with_path = [r for r in episode.records if r.navigation is not None and r.navigation.path]
    assert with_path and any(r.navigation is None for r in episode.records)
    counts = EpisodeReader(recording).topics()
    assert counts[T.TOPIC_NAV_TARGET] == sum(r.navigation is not None for r in episode.records)
    assert counts[T.TOPIC_NAV_PATH] == len(with_path)


def test_a_blocked_move_alone_and_the_path_topic_alone(episode: Episode, tmp_path: Path) -> None:
    blocked = NavigationRecord(blocked=((1.25, -0.5),))
    records = list(episode.records[:3])
    records[1] = dataclasses.replace(records[1], navigation=blocked)
    path = record_episode(tmp_path / "blocked", dataclasses.replace(episode, records=tuple(records)))
    got = list(EpisodeReader(path))
    assert got[1].navigation == blocked
    only_path = list(EpisodeReader(path).steps([T.TOPIC_NAV_PATH]))
    want = records[0].navigation
    assert want is not None and only_path[0].navigation == NavigationRecord(path=want.path)
    assert only_path[1].navigation is None  # no path at that step, and /nav/target was not read


def test_scene_updates_for_foxglove(recording: Path, episode: Episode) -> None:
    reader = EpisodeReader(recording)
    beliefs = list(reader.messages([T.TOPIC_SCENE_BELIEF]))
    assert len(beliefs) == len(episode.records)
    for message, record in zip(beliefs, episode.records, strict=True):
        scene = message.decode()
        assert [d.type for d in scene.deletions] == [SceneEntityDeletion.ALL]  # the scene is replaced each step
        assert [e.id for e in scene.entities] == [o.id for o in record.belief.objects]
        assert all(len(e.cubes) == 1 and e.texts[0].text == e.id and e.frame_id == T.FRAME_MAP
                   for e in scene.entities)
    truths = list(reader.messages([T.TOPIC_SCENE_GT]))
    assert len(truths) == 1  # the synthetic objects never move: written once
    first = episode.records[0].observation.ground_truth
    assert first is not None
    assert [e.id for e in truths[0].decode().entities] == [f"gt/{o.id}" for o in first.objects]


def test_a_format_1_0_file_reads_with_no_navigation(episode: Episode, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """A file as the 1.0 writer made it: no 1.1 topics, version 1.0."""
    encode = StepEncoder.encode
    monkeypatch.setattr(StepEncoder, "encode", lambda self, record: [
        (topic, data) for topic, data in encode(self, record) if topic not in NEW_IN_1_1])
    monkeypatch.setattr(T, "FORMAT_VERSION", "1.0")
    path = record_episode(tmp_path / "v10", episode, separate_process=False)  # the patch is in this process
    monkeypatch.undo()
    reader = EpisodeReader(path)
    assert reader.format_version == "1.0" and not set(NEW_IN_1_1) & set(reader.topics())
    steps = list(reader)
    assert len(steps) == len(episode.records) and all(s.navigation is None for s in steps)
    assert [s.belief for s in steps] == [r.belief for r in episode.records]
    assert reader.problems == [] and reader.check(deep=True) == []
