"""A synthetic 10-step episode written and read back: every field, seeking, filters, lazy images."""

from __future__ import annotations

import dataclasses
import itertools
import pickle
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from recorder_helpers import Episode, assert_same_step

import recorder.reader
from ogamus.core import Belief, Observation, StepRecord
from recorder import EpisodeReader, RecordedObservation, StepNotFoundError
from recorder import topics as T


def test_every_field_round_trips(recording: Path, episode: Episode) -> None:
    reader = EpisodeReader(recording)
    steps = list(reader)
    assert [s.step for s in steps] == [r.step for r in episode.records]
    for got, want in zip(steps, episode.records, strict=True):
        assert isinstance(got, StepRecord) and isinstance(got.observation, Observation)
        assert_same_step(got, want)
    assert reader.problems == [] and not reader.recovered and reader.status == T.STATUS_FINISHED


def test_last_action_is_the_previous_steps_action(recording: Path) -> None:
    steps = list(EpisodeReader(recording))
    assert steps[0].observation.last_action is None
    for before, after in itertools.pairwise(steps):
        assert after.observation.last_action == before.action
        assert after.observation.last_result == before.result


def test_metadata_info_and_result(recording: Path, episode: Episode) -> None:
    reader = EpisodeReader(recording)
    info = reader.info
    assert info.spec == episode.info.spec
    assert info.domain_text == episode.info.domain_text
    assert info.config == episode.info.config
    assert (info.code_version, info.simulator) == (episode.info.code_version, episode.info.simulator)
    assert reader.result == episode.result
    metadata = reader.metadata
    assert metadata[T.METADATA_FORMAT]["version"] == T.FORMAT_VERSION
    assert metadata[T.METADATA_EPISODE]["goal"] == episode.info.spec.goal
    assert metadata[T.METADATA_EPISODE]["layout"] == episode.info.spec.scene.layout
    assert metadata[T.METADATA_EPISODE]["seed"] == str(episode.info.spec.scene.seed)
    assert metadata[T.METADATA_CONFIG]["detector"] == "gt"
    assert metadata[T.METADATA_CONFIG]["predictor"] == "geometric"
    assert metadata[T.METADATA_CONFIG]["explorer"] == "random"
    assert metadata[T.METADATA_DOMAIN]["text"] == episode.info.domain_text


def test_topic_counts(recording: Path, episode: Episode) -> None:
    counts = EpisodeReader(recording).topics()
    n = len(episode.records)
    for topic in (T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_TF, T.TOPIC_POSE, T.TOPIC_BELIEF, T.TOPIC_ACTION,
                  T.TOPIC_DETECTIONS, *T.GROUND_TRUTH_TOPICS):
        assert counts[topic] == n, topic
    assert counts[T.TOPIC_CALIBRATION] == 1  # intrinsics never change in this episode
    assert counts[T.TOPIC_GRID] == sum(r.grid is not None for r in episode.records)
    assert counts[T.TOPIC_PLAN] == sum(r.plan is not None for r in episode.records)


def test_grid_only_on_steps_that_wrote_one(recording: Path, episode: Episode) -> None:
    with_grid = [s.step for s in EpisodeReader(recording) if s.grid is not None]
    assert with_grid == [r.step for r in episode.records if r.grid is not None]
    assert 0 < len(with_grid) < len(episode.records)


def test_step_reads_the_same_record_as_iterating(recording: Path) -> None:
    reader = EpisodeReader(recording)
    iterated = list(reader)[7]
    sought = EpisodeReader(recording).step(7)
    assert_same_step(sought, iterated, exact_rgb=iterated.observation.rgb)
    assert [s.step for s in EpisodeReader(recording).seek(7)] == [7, 8, 9]


def test_steps_with_messages_give_each_steps_raw_messages_in_one_pass(recording: Path) -> None:
    """What a replay copies byte for byte comes with the step it decoded, from the same single read."""
    reader = EpisodeReader(recording)
    paired = list(reader.steps_with_messages())
    raw: dict[int, dict[str, bytes]] = {}
    for message in EpisodeReader(recording).messages():
        raw.setdefault(message.step, {})[message.topic] = message.data
    assert [record.step for record, _ in paired] == sorted(raw)
    for (record, messages), iterated in zip(paired, EpisodeReader(recording), strict=True):
        assert {t: m.data for t, m in messages.items()} == raw[record.step]
        assert all(m.step == record.step for m in messages.values())
        assert_same_step(record, iterated, exact_rgb=iterated.observation.rgb)


class _ReadSpy:
    """A file object that records which byte ranges were read."""

    def __init__(self, path: Path, reads: list[tuple[int, int]]) -> None:
        self._file = open(path, "rb")  # noqa: SIM115 - closed by __exit__/close
        self._reads = reads

    def read(self, size: int = -1) -> bytes:
        start = self._file.tell()
        data = self._file.read(size)
        self._reads.append((start, start + len(data)))
        return data

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._file.seek(offset, whence)

    def tell(self) -> int:
        return self._file.tell()

    def seekable(self) -> bool:
        return True

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> _ReadSpy:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def test_seeking_does_not_read_earlier_chunks(recording: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with open(recording, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    chunks = {c.message_start_time: (c.chunk_start_offset, c.chunk_start_offset + c.chunk_length)
              for c in summary.chunk_indexes}
    reader = EpisodeReader(recording)
    assert len(chunks) == len(reader)  # one chunk per step: what makes every flushed step survive a kill
    target_time = dict(zip(reader.step_indices, sorted(chunks), strict=True))[7]
    reads: list[tuple[int, int]] = []
    monkeypatch.setattr(recorder.reader, "open", lambda path, mode="rb": _ReadSpy(path, reads), raising=False)
    record = reader.step(7)
    assert record.step == 7
    touched = {time for time, (lo, hi) in chunks.items() if any(a < hi and b > lo for a, b in reads)}
    # the step's own chunk, plus the chunk holding the one calibration message (step 0)
    assert touched == {0, target_time}


def test_unknown_step_raises(recording: Path) -> None:
    with pytest.raises(StepNotFoundError, match=r"no step 42; the recording holds steps 0\.\.9"):
        EpisodeReader(recording).step(42)
    with pytest.raises(StepNotFoundError):
        EpisodeReader(recording).seek(-1)


def test_time_and_step_filters(recording: Path, episode: Episode) -> None:
    reader = EpisodeReader(recording)
    by_time = [s.step for s in reader.steps(start_time=0.5, end_time=1.5)]
    assert by_time == [r.step for r in episode.records if 0.5 <= r.time < 1.5]
    assert [s.step for s in reader.steps(start_step=3, end_step=6)] == [3, 4, 5]
    assert [s.step for s in reader.steps(start_step=3, end_time=1.0)] == [
        r.step for r in episode.records if r.step >= 3 and r.time < 1.0]
    assert list(reader.steps(start_time=100.0)) == []


def test_topic_filter_reads_only_those_topics(recording: Path, episode: Episode) -> None:
    reader = EpisodeReader(recording)
    steps = list(reader.steps(topics=[T.TOPIC_BELIEF]))
    assert len(steps) == len(episode.records)
    for got, want in zip(steps, episode.records, strict=True):
        assert got.belief == want.belief and got.action == want.action
        assert got.observation.pose == want.observation.pose
        assert got.observation.rgb.shape == (0, 0, 3) and got.observation.depth.shape == (0, 0)
        assert got.detections == () and got.grid is None and got.plan is None
        assert got.observation.ground_truth is None
    grids = list(reader.messages(topics=[T.TOPIC_GRID]))
    assert [m.step for m in grids] == [r.step for r in episode.records if r.grid is not None]
    assert {m.topic for m in grids} == {T.TOPIC_GRID}
    no_belief = next(reader.steps(topics=[T.TOPIC_RGB]))
    assert no_belief.belief == Belief()
    with pytest.raises(ValueError, match="unknown topic"):
        list(reader.steps(topics=["/camera/rbg"]))


def test_messages_decode_to_foxglove_and_json(recording: Path) -> None:
    reader = EpisodeReader(recording)
    rgb = next(reader.messages(topics=[T.TOPIC_RGB]))
    assert rgb.decode().format == "jpeg" and rgb.decode().frame_id == T.FRAME_CAMERA
    tf = next(reader.messages(topics=[T.TOPIC_TF])).decode()
    assert (tf.transforms[0].parent_frame_id, tf.transforms[0].child_frame_id) == (T.FRAME_MAP, T.FRAME_CAMERA)
    action = next(reader.messages(topics=[T.TOPIC_ACTION])).decode()
    assert action["step"] == 0


def test_rgb_decodes_lazily(recording: Path, episode: Episode) -> None:
    record = EpisodeReader(recording).step(2)
    obs = record.observation
    assert isinstance(obs, RecordedObservation)
    assert not obs.rgb_loaded
    assert obs.rgb_jpeg is not None and obs.rgb_jpeg[:2] == b"\xff\xd8"
    assert obs.rgb.shape == episode.records[2].observation.rgb.shape
    assert obs.rgb_loaded
    assert dataclasses.is_dataclass(obs) and {f.name for f in dataclasses.fields(obs)} >= {"rgb", "depth"}


def test_recorded_observation_survives_pickle_and_replace(recording: Path) -> None:
    obs = EpisodeReader(recording).step(4).observation
    copy = pickle.loads(pickle.dumps(obs))
    np.testing.assert_array_equal(copy.rgb, obs.rgb)
    moved = dataclasses.replace(obs, step=99)
    assert moved.step == 99
    np.testing.assert_array_equal(moved.rgb, obs.rgb)
    with pytest.raises(dataclasses.FrozenInstanceError):
        obs.step = 3  # type: ignore[misc]


def test_camera_pose_is_in_the_optical_frame(recording: Path, episode: Episode) -> None:
    from recorder.codec import matrix_from_quaternion

    for message in EpisodeReader(recording).messages(topics=[T.TOPIC_POSE]):
        pose = message.decode().pose
        q = pose.orientation
        want = episode.records[message.step].observation.pose
        np.testing.assert_allclose(matrix_from_quaternion(q.x, q.y, q.z, q.w), want.rotation(), atol=1e-9)
        assert (pose.position.x, pose.position.y, pose.position.z) == want.position


def test_scene_updates_from_cached_entities_decode_as_freshly_built_ones() -> None:
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    from recorder import codec
    from recorder.synthetic import synthetic_steps

    entities = codec.SceneEntities()
    records = list(synthetic_steps(6, 3))
    for k, record in enumerate(records):
        belief, ns = record.belief, 1_000_000 * (k + 1)
        built = []
        for o in belief.objects:
            lo, hi = o.bounds if o.bounds is not None else codec_bounds(o)
            built.append(codec._box_entity(o.id, ns, lo, hi,
                                           codec._rgba(codec.class_colour(o.cls), 0.75 if o.seen_now else 0.4),
                                           o.id, 13.0, {"class": o.cls, "sightings": str(o.sightings),
                                                        "score": f"{o.score:.3f}"}))
        expected = SceneUpdate.FromString(codec._scene(ns, built))
        cached = SceneUpdate.FromString(codec.encode_scene_belief(belief, ns, entities))
        assert cached == expected and len(cached.entities) == len(belief.objects) > 0
        assert all(e.timestamp.ToNanoseconds() == ns for e in cached.entities)  # this step's stamp, not a cached one
    truth = records[0].observation.ground_truth
    assert truth is not None
    again = SceneUpdate.FromString(codec.encode_scene_truth(truth.objects, 7, entities))
    assert [e.id for e in again.entities] == [f"gt/{o.id}" for o in truth.objects]
    assert again == SceneUpdate.FromString(codec.encode_scene_truth(truth.objects, 7))


def codec_bounds(o: object) -> tuple[tuple[float, ...], tuple[float, ...]]:
    position, size = o.position, o.size  # type: ignore[attr-defined]
    return (tuple(p - s / 2 for p, s in zip(position, size, strict=True)),
            tuple(p + s / 2 for p, s in zip(position, size, strict=True)))


def test_our_chunk_parser_gives_the_messages_mcaps_gives(recording: Path) -> None:
    from mcap.data_stream import ReadDataStream
    from mcap.reader import SeekingReader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import CRCValidationError, breakup_chunk

    from recorder.reader import chunk_messages

    with open(recording, "rb") as stream:
        summary = SeekingReader(stream).get_summary()
        assert summary is not None
        chunks = []
        for index in summary.chunk_indexes:
            stream.seek(index.chunk_start_offset + 1 + 8)
            chunks.append(Chunk.read(ReadDataStream(stream)))
    assert len(chunks) > 2
    import zstandard

    shared = zstandard.ZstdDecompressor()  # what a reader's pass reuses from chunk to chunk
    for chunk in chunks:
        theirs = [r for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]
        assert chunk_messages(chunk) == chunk_messages(chunk, shared) == theirs
    chunk = chunks[1]
    with pytest.raises(CRCValidationError):
        chunk_messages(dataclasses.replace(chunk, uncompressed_crc=chunk.uncompressed_crc ^ 1), shared)

    raw = zstandard.decompress(chunk.data, chunk.uncompressed_size)
    torn = dataclasses.replace(chunk, compression="", data=raw[:-3], uncompressed_crc=0)
    with pytest.raises(EOFError, match="runs past"):
        chunk_messages(torn)
