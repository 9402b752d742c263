"""``EpisodeReader``: a recording back as typed ``StepRecord``s, with filters and seeking.

A finished file is read through its summary: ``step(i)``, ``seek(i)`` and the time/step filters look up
the step's log time in the ``ogamus.steps`` index and the chunk index opens only the chunks that
hold it. A file without a summary (a killed run) is scanned front to back instead, keeping its intact
whole-step prefix (see ``recorder.recovery``); the reader then says ``recovered = True`` and explains in
``problems``.

Images decode lazily: observations are ``RecordedObservation``s (an ``Observation`` subclass) whose
``rgb`` is decoded from its JPEG the first time it is read. Depth and the instance mask are raw 16-bit
images and decode with the step. A ``topics`` filter reads only those topics (plus ``/agent/state`` and
``/action``, which every step needs); the fields of topics left out take empty values: ``rgb`` a
0x0x3 array, ``depth`` 0x0, no detections, ``Belief()``, no grid, plan, navigation or ground truth.
Files of format 1.0 (before ``/nav/target``) read with ``navigation`` None at every step.
"""

from __future__ import annotations

import bisect
import io
import json
import os
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError, UnsupportedCompressionError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, ChunkIndex, Message, Metadata, MetadataIndex, Schema, Statistics
from mcap.stream_reader import CRCValidationError
from mcap.summary import Summary
from numpy.typing import NDArray

from ogamus.core import (
    Action,
    ActionResult,
    Atom,
    Belief,
    Detection,
    EpisodeInfo,
    EpisodeResult,
    EpisodeSpec,
    GroundTruth,
    GTObject,
    Intrinsics,
    Observation,
    PlanRecord,
    Pose,
    RecordingError,
    SceneSpec,
    StepRecord,
)
from ogamus.core.types import NavigationRecord
from recorder import codec
from recorder import topics as T
from recorder.errors import DamagedRecordingError, UnsupportedFormatError
from recorder.recovery import ScanResult, _damage_errors, _describe, scan

MCAP_MAGIC = b"\x89MCAP0\r\n"


class StepNotFoundError(RecordingError, KeyError):
    """The recording has no step with that index."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


# --------------------------------------------------------------------------- messages


@dataclass(frozen=True)
class RecordedMessage:
    """One message of a recording, undecoded; ``step`` is its MCAP sequence number."""

    topic: str
    schema: str
    step: int
    log_time: int  # simulation time in nanoseconds
    data: bytes

    @property
    def time(self) -> float:
        return self.log_time / 1e9

    def decode(self) -> Any:
        """A foxglove protobuf message, or the JSON object for JSON topics."""
        proto = codec.PROTOBUF_TYPES.get(self.schema)
        if proto is not None:
            return proto.FromString(self.data)
        if self.schema in T.JSON_SCHEMA_FILES:
            return codec.load_json(self.data, self.topic)
        raise RecordingError(f"{self.topic}: no decoder for schema {self.schema!r}")


class _Source(Protocol):
    def metadata(self) -> list[tuple[str, dict[str, str]]]: ...

    def topic_counts(self) -> dict[str, int]: ...

    def messages(self, topics: frozenset[str] | None, starting_at: int | None,
                 ending_at: int | None) -> Iterator[RecordedMessage]: ...


class _IndexedSource:
    """A finished file, read through its summary; each query opens the file for itself.

    Chunks are read one by one through the chunk index with their CRCs checked: a damaged chunk is skipped
    (and said in ``problems``, once), the others are still read.
    """

    def __init__(self, path: Path, problems: list[str]) -> None:
        self.path = path
        self.problems = problems
        self._damaged: set[int] = set()
        with open(path, "rb") as stream:
            summary = _read_summary(stream, path)
            if summary is None or (not summary.chunk_indexes and summary.statistics is None):
                raise RecordingError(f"{path}: the file has a footer but no summary")
            self._summary = summary
            self._chunks = sorted(summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset))
            self._metadata = [(m.name, dict(m.metadata)) for m in _read_metadata(stream, summary.metadata_indexes)]
            counts: dict[str, int] = {}
            if summary.statistics is not None:
                for channel_id, count in summary.statistics.channel_message_counts.items():
                    topic = summary.channels[channel_id].topic
                    counts[topic] = counts.get(topic, 0) + count
            self._counts = counts

    def metadata(self) -> list[tuple[str, dict[str, str]]]:
        return list(self._metadata)

    def topic_counts(self) -> dict[str, int]:
        return dict(self._counts)

    @property
    def damaged(self) -> bool:
        return bool(self._damaged)

    def messages(self, topics: frozenset[str] | None, starting_at: int | None,
                 ending_at: int | None) -> Iterator[RecordedMessage]:
        summary = self._summary
        wanted = None if topics is None else {cid for cid, ch in summary.channels.items() if ch.topic in topics}
        decompressor = _decompressor()  # one per pass (a context is not shared between threads)
        with open(self.path, "rb") as stream:
            for index in self._chunks:
                if (starting_at is not None and index.message_end_time < starting_at) or (
                        ending_at is not None and index.message_start_time > ending_at):
                    continue
                if wanted is not None and index.message_index_offsets and not wanted & set(index.message_index_offsets):
                    continue
                for message in sorted(self._read_chunk(stream, index, decompressor), key=lambda m: m.log_time):
                    if (wanted is not None and message.channel_id not in wanted) or (
                            starting_at is not None and message.log_time < starting_at) or (
                            ending_at is not None and message.log_time > ending_at):
                        continue
                    channel = summary.channels.get(message.channel_id)
                    if channel is None:
                        continue  # cannot happen in a CRC-checked chunk of ours; never guess a topic
                    schema = summary.schemas.get(channel.schema_id)
                    yield RecordedMessage(channel.topic, "" if schema is None else schema.name, message.sequence,
                                          message.log_time, message.data)

    def _read_chunk(self, stream: Any, index: ChunkIndex, decompressor: Any = None) -> list[Message]:
        try:
            stream.seek(index.chunk_start_offset + 1 + 8)  # past the record's opcode and length
            messages = chunk_messages(Chunk.read(ReadDataStream(stream)), decompressor)
        except _damage_errors() as exc:
            offset = index.chunk_start_offset
            if offset not in self._damaged:
                self._damaged.add(offset)
                self.problems.append(f"skipped the damaged chunk at byte {offset} (log times {index.message_start_time}"
                                     f"..{index.message_end_time} ns; {_describe(exc)}): its steps are lost")
            return []
        return messages


_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time: then the data
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length


def _decompressor() -> Any:
    import zstandard

    return zstandard.ZstdDecompressor()


def chunk_messages(chunk: Chunk, decompressor: Any = None) -> list[Message]:
    """The message records of one chunk, its CRC checked: what ``mcap``'s ``breakup_chunk`` gives, parsed with
    one ``struct`` call per record instead of a stream read per field (a third of a replay's reading time).
    A torn record raises ``EOFError``; a wrong CRC, ``mcap``'s ``CRCValidationError``. ``decompressor``: a
    ``zstandard.ZstdDecompressor`` to reuse across chunks (else one is made for this chunk)."""
    if chunk.compression == "zstd":
        data: bytes = (decompressor or _decompressor()).decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise UnsupportedCompressionError(chunk.compression)  # ogamus writes zstd
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise CRCValidationError(expected=chunk.uncompressed_crc, actual=zlib.crc32(data), record=chunk)
    view = memoryview(data)
    out: list[Message] = []
    position, size = 0, len(data)
    head, message_head = _RECORD_HEAD.size, _MESSAGE_HEAD.size
    while position < size:
        if position + head > size:
            raise EOFError(f"a record's header is cut at byte {position} of a {size}-byte chunk")
        opcode, length = _RECORD_HEAD.unpack_from(data, position)
        start, end = position + head, position + head + length
        if end > size:
            raise EOFError(f"a {length}-byte record at byte {position} runs past the {size}-byte chunk")
        if opcode == Opcode.MESSAGE:
            if length < message_head:
                raise EOFError(f"a message record of {length} bytes at byte {position} has no room for its header")
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, start)
            out.append(Message(channel_id=channel_id, sequence=sequence, log_time=log_time,
                               publish_time=publish_time, data=bytes(view[start + message_head:end])))
        position = end
    return out


class _ScannedSource:
    """The intact whole-step prefix of a file without a summary, held in memory."""

    def __init__(self, found: ScanResult) -> None:
        self.found = found

    def metadata(self) -> list[tuple[str, dict[str, str]]]:
        return [(m.name, dict(m.metadata)) for m in self.found.metadata]

    def topic_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for message in self.found.messages:
            topic = self.found.topic(message)
            counts[topic] = counts.get(topic, 0) + 1
        return counts

    def messages(self, topics: frozenset[str] | None, starting_at: int | None,
                 ending_at: int | None) -> Iterator[RecordedMessage]:
        found = self.found
        for message in found.messages:
            channel = found.channels[message.channel_id]
            if topics is not None and channel.topic not in topics:
                continue
            if (starting_at is not None and message.log_time < starting_at) or (
                    ending_at is not None and message.log_time > ending_at):
                continue
            schema = found.schemas.get(channel.schema_id)
            yield RecordedMessage(channel.topic, "" if schema is None else schema.name, message.sequence,
                                  message.log_time, message.data)


# --------------------------------------------------------------------------- observations


_EMPTY_RGB: NDArray[np.uint8] = np.zeros((0, 0, 3), dtype=np.uint8)
_EMPTY_DEPTH: NDArray[np.float32] = np.zeros((0, 0), dtype=np.float32)
_EMPTY_MASK: NDArray[np.int32] = np.zeros((0, 0), dtype=np.int32)


class RecordedObservation(Observation):
    """An ``Observation`` read from a recording. ``rgb`` decodes its JPEG on first access, then stays.

    Still a frozen dataclass instance (``dataclasses.fields``, ``replace`` and pickling work; ``replace``
    decodes the image). ``rgb_loaded`` says whether the decode has happened; ``rgb_jpeg`` holds the JPEG as
    recorded (None when that topic was not read), so re-recording keeps the same bytes.
    """

    @classmethod
    def from_recording(cls, *, rgb_message: bytes | None, step: int, time: float, depth: NDArray[np.float32],
                       intrinsics: Intrinsics, pose: Pose, world_pose: Pose | None, last_action: Action | None,
                       last_result: ActionResult | None, ground_truth: GroundTruth | None) -> RecordedObservation:
        obs = cls.__new__(cls)
        values: dict[str, Any] = {
            "step": step, "time": time, "depth": depth, "intrinsics": intrinsics, "pose": pose,
            "world_pose": world_pose, "last_action": last_action, "last_result": last_result,
            "ground_truth": ground_truth, "_rgb_message": rgb_message,
            "rgb_jpeg": None if rgb_message is None else bytes(CompressedImage.FromString(rgb_message).data),
        }
        if rgb_message is None:
            values["rgb"] = _EMPTY_RGB
        for name, value in values.items():
            object.__setattr__(obs, name, value)  # frozen dataclass: set once, here
        return obs

    def __getattr__(self, name: str) -> Any:
        # only reached while 'rgb' is not yet in the instance dict (dataclass fields have no class attribute)
        if name == "rgb":
            message = self.__dict__.get("_rgb_message")
            if message is not None:
                rgb = codec.decode_jpeg(message)
                object.__setattr__(self, "rgb", rgb)
                return rgb
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def rgb_loaded(self) -> bool:
        return "rgb" in self.__dict__


# --------------------------------------------------------------------------- metadata parsing


def spec_from_dict(d: Mapping[str, Any]) -> EpisodeSpec:
    """Inverse of ``EpisodeSpec.to_dict``."""
    position = d["agent_position"]
    return EpisodeSpec(
        episode=str(d["episode"]), task=str(d["task"]),
        scene=SceneSpec(str(d["scene"]["layout"]), int(d["scene"]["seed"])), goal=str(d["goal"]),
        domain=str(d["domain"]),
        agent_position=(float(position["x"]), float(position["y"]), float(position["z"])),
        agent_rotation=float(d["agent_rotation"]["z"]), initial_horizon=float(d["initial_horizon"]),
        agent_fov=float(d["agent_fov"]), max_steps=int(d["max_steps"]),
        open_at_start=tuple(str(t) for t in d.get("open_at_start", ())),
        success_distance=None if d.get("success_distance") is None else float(d["success_distance"]),
        origin=str(d.get("origin", "")),
    )


def _json_field(record: Mapping[str, str], key: str, where: str) -> Any:
    try:
        return json.loads(record[key])
    except KeyError:
        raise RecordingError(f"metadata record {where!r} lacks {key!r}") from None
    except json.JSONDecodeError as exc:
        raise RecordingError(f"metadata record {where!r}: {key!r} is not valid JSON: {exc}") from exc


@dataclass
class _Loaded:
    source: _Source
    recovered: bool
    problems: list[str]
    metadata: dict[str, dict[str, str]]
    format_version: str
    index: list[tuple[int, int]]  # (step, log_time) in file order
    calibrations: list[tuple[int, Intrinsics]] | None = None


# --------------------------------------------------------------------------- the reader


class EpisodeReader:
    """Reads one episode recording. Cheap to construct; the file is opened on first use.

    Iterating gives every step as a ``StepRecord``; ``steps(...)`` filters by topic, simulation time
    (seconds, ``[start_time, end_time)``) and step index (``[start_step, end_step)``); ``step(i)`` and
    ``seek(i)`` jump to a step through the chunk index. Raises ``UnsupportedFormatError`` (a
    ``RecordingError``) for another format major version.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._loaded: _Loaded | None = None

    # ------------------------------------------------------------------ loading
    def _load(self) -> _Loaded:
        if self._loaded is not None:
            return self._loaded
        if not self.path.is_file():
            raise RecordingError(f"no recording at {self.path}")
        problems: list[str] = []
        source: _Source
        recovered = False
        if _ends_with_magic(self.path):
            try:
                source = _IndexedSource(self.path, problems)
            except (McapError, RecordingError, struct.error, ValueError) as exc:
                problems.append(f"the summary cannot be read ({type(exc).__name__}: {exc}); read front to back")
                source, recovered = self._scan(problems), True
        else:
            problems.append("the file has no footer (the writer did not finish: killed or still running)")
            source, recovered = self._scan(problems), True
        metadata = dict(source.metadata())
        version = _check_format(self.path, metadata, problems)
        index = _step_index(metadata, source)
        self._loaded = _Loaded(source, recovered, problems, metadata, version, index)
        return self._loaded

    def _scan(self, problems: list[str]) -> _ScannedSource:
        found = scan(self.path)
        lost = f"; {found.file_size - found.intact_bytes} trailing bytes unreadable" if found.stopped_by else ""
        dropped = (f"; dropped the partly written step(s) {', '.join(map(str, found.dropped_steps))}"
                   if found.dropped_steps else "")
        if found.damaged_chunks:
            dropped += f"; skipped {len(found.damaged_chunks)} damaged chunk(s): {'; '.join(found.damaged_chunks)}"
        problems.append(f"recovered {len(found.complete_steps)} complete step(s) from the intact prefix{lost}{dropped}"
                        + (f" (stopped at {found.stopped_by})" if found.stopped_by else ""))
        return _ScannedSource(found)

    # ------------------------------------------------------------------ what the file says
    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """The metadata records by name (``recorder.topics.METADATA_*``)."""
        return {name: dict(record) for name, record in self._load().metadata.items()}

    @property
    def format_version(self) -> str:
        return self._load().format_version

    @property
    def recovered(self) -> bool:
        """True when the file had no usable summary and was read front to back."""
        return self._load().recovered

    @property
    def problems(self) -> list[str]:
        """What was wrong with the file when it was opened (empty for a healthy recording)."""
        return list(self._load().problems)

    @property
    def info(self) -> EpisodeInfo:
        md = self._load().metadata
        for name in (T.METADATA_EPISODE, T.METADATA_DOMAIN, T.METADATA_CONFIG):
            if name not in md:
                raise RecordingError(f"{self.path}: no {name!r} metadata record")
        episode = md[T.METADATA_EPISODE]
        spec = spec_from_dict(_json_field(episode, "spec", T.METADATA_EPISODE))
        config = _json_field(md[T.METADATA_CONFIG], "json", T.METADATA_CONFIG)
        return EpisodeInfo(spec=spec, domain_text=md[T.METADATA_DOMAIN].get("text", ""), config=config,
                           code_version=episode.get("code_version", ""), simulator=episode.get("simulator", ""))

    @property
    def result(self) -> EpisodeResult | None:
        """The episode result written at the end (aborted episodes have one too); None if never written."""
        record = self._load().metadata.get(T.METADATA_RESULT)
        return None if record is None else EpisodeResult.from_dict(_json_field(record, "json", T.METADATA_RESULT))

    @property
    def status(self) -> str:
        """``finished``, ``aborted``, or ``incomplete`` (no result: a killed run or a recovered prefix)."""
        record = self._load().metadata.get(T.METADATA_RESULT)
        return T.STATUS_INCOMPLETE if record is None else record.get("status", T.STATUS_FINISHED)

    def topics(self) -> dict[str, int]:
        """Message count per topic."""
        return dict(sorted(self._load().source.topic_counts().items()))

    @property
    def step_indices(self) -> list[int]:
        return [step for step, _ in self._load().index]

    def __len__(self) -> int:
        return len(self._load().index)

    # ------------------------------------------------------------------ messages and steps
    def messages(self, topics: Iterable[str] | None = None, *, start_time: float | None = None,
                 end_time: float | None = None, start_step: int | None = None,
                 end_step: int | None = None) -> Iterator[RecordedMessage]:
        """Raw messages in log-time order, filtered like ``steps``; ``.decode()`` gives the payload."""
        selected = self._topic_filter(topics)
        bounds = self._bounds(start_time, end_time, start_step, end_step)
        if bounds is None:
            return
        for message in self._load().source.messages(selected, *bounds):
            if (start_step is None or message.step >= start_step) and (end_step is None or message.step < end_step):
                yield message

    def steps(self, topics: Iterable[str] | None = None, *, start_time: float | None = None,
              end_time: float | None = None, start_step: int | None = None,
              end_step: int | None = None) -> Iterator[StepRecord]:
        """The recorded steps as ``StepRecord``s; see the module docstring for what a topic filter leaves out."""
        for record, _ in self.steps_with_messages(topics, start_time=start_time, end_time=end_time,
                                                  start_step=start_step, end_step=end_step):
            yield record

    def steps_with_messages(self, topics: Iterable[str] | None = None, *, start_time: float | None = None,
                            end_time: float | None = None, start_step: int | None = None,
                            end_step: int | None = None, undecoded: Iterable[str] = ()
                            ) -> Iterator[tuple[StepRecord, Mapping[str, RecordedMessage]]]:
        """``steps``, each with its raw messages by topic (what a replay copies byte for byte): one pass over
        the file for both. Topics in ``undecoded`` are read and handed over raw but left out of the records
        (their fields take the empty values, as under a topic filter): for a caller that may not need them
        decoded (``decode_belief`` decodes a ``/belief`` later, as the step would have)."""
        selected = self._topic_filter(topics)
        if selected is not None:
            selected = selected | frozenset(T.REQUIRED_TOPICS)
        skip = frozenset(undecoded) - frozenset(T.REQUIRED_TOPICS)
        group: dict[str, RecordedMessage] = {}
        current: int | None = None
        for message in self.messages(selected, start_time=start_time, end_time=end_time, start_step=start_step,
                                     end_step=end_step):
            if message.step != current:
                if group and current is not None:
                    yield from self._assembled(current, group, skip)
                group, current = {}, message.step
            group[message.topic] = message
        if group and current is not None:
            yield from self._assembled(current, group, skip)

    def decode_belief(self, step: int, message: RecordedMessage | None) -> Belief:
        """A step's ``/belief`` message (None: the step has none) as the step's record holds it, raising what
        decoding the step raises when it does not decode."""
        return self._decoding(step, lambda: Belief() if message is None else _belief(message))

    def _assembled(self, step: int, group: Mapping[str, RecordedMessage], skip: frozenset[str] = frozenset()
                   ) -> Iterator[tuple[StepRecord, Mapping[str, RecordedMessage]]]:
        """The step, or nothing when a damaged chunk took part of it (that loss is already in ``problems``)."""
        source = self._load().source
        if isinstance(source, _IndexedSource) and source.damaged and not all(t in group for t in T.REQUIRED_TOPICS):
            note = f"step {step} lost part of its messages to a damaged chunk and was left out"
            if note not in self._load().problems:
                self._load().problems.append(note)
            return
        decoded = {t: m for t, m in group.items() if t not in skip} if skip else group
        yield self._assemble(step, decoded), group

    def __iter__(self) -> Iterator[StepRecord]:
        return self.steps()

    def step(self, index: int, topics: Iterable[str] | None = None) -> StepRecord:
        """Step ``index``, read from its own chunk(s) only."""
        for record in self.steps(topics, start_step=index, end_step=index + 1):
            return record
        known = self.step_indices
        span = f"steps {known[0]}..{known[-1]}" if known else "no steps"
        raise StepNotFoundError(f"{self.path}: no step {index}; the recording holds {span}")

    def seek(self, index: int, topics: Iterable[str] | None = None) -> Iterator[StepRecord]:
        """Steps from ``index`` on, without decoding anything before it."""
        if index not in set(self.step_indices):
            self.step(index)  # raises with the recorded range
        return self.steps(topics, start_step=index)

    # ------------------------------------------------------------------ checks
    def check(self, deep: bool = False) -> list[str]:
        """Problems found: those at opening, inconsistent message counts, gaps; ``deep`` also decodes every
        message, validates every JSON message against its shipped schema and assembles every step."""
        loaded = self._load()
        deep_problems = self._deep_check() if deep else []  # first: reading every chunk may find damage
        problems = list(loaded.problems)
        steps = [s for s, _ in loaded.index]
        if steps and steps != list(range(steps[0], steps[0] + len(steps))):
            missing = sorted(set(range(steps[0], steps[-1] + 1)) - set(steps))
            problems.append(f"step indices are not contiguous: missing {_abbreviate(missing)}")
        counts = loaded.source.topic_counts()
        per_step = (T.TOPIC_TF, T.TOPIC_POSE, T.TOPIC_STATE, T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_DETECTIONS,
                    T.TOPIC_ANNOTATIONS, T.TOPIC_BELIEF, T.TOPIC_ACTION)
        for topic in per_step:
            if counts.get(topic, 0) != len(steps):
                problems.append(f"{topic} has {counts.get(topic, 0)} messages for {len(steps)} steps")
        if steps and not counts.get(T.TOPIC_CALIBRATION):
            problems.append(f"no {T.TOPIC_CALIBRATION} message: intrinsics unknown")
        truth = {counts.get(t, 0) for t in T.GROUND_TRUTH_TOPICS}
        if len(truth) > 1:
            problems.append("ground-truth topics disagree: " + ", ".join(
                f"{t} {counts.get(t, 0)}" for t in T.GROUND_TRUTH_TOPICS))
        if T.METADATA_STEPS not in loaded.metadata and not loaded.recovered:
            problems.append(f"no {T.METADATA_STEPS!r} index: seeking reads every /action message")
        return problems + deep_problems

    def _deep_check(self) -> list[str]:
        from recorder.jsonschemas import validate

        problems: list[str] = []
        for message in self.messages():
            try:
                payload = message.decode()
                if message.schema in T.JSON_SCHEMA_FILES:
                    validate(message.schema, payload)
                elif message.topic == T.TOPIC_RGB:
                    codec.decode_jpeg(message.data)
            except (RecordingError, ValueError) as exc:  # protobuf DecodeError is not one of ours
                problems.append(f"step {message.step} {message.topic}: {exc}")
            except Exception as exc:
                problems.append(f"step {message.step} {message.topic}: {type(exc).__name__}: {exc}")
        try:
            for _ in self.steps():
                pass
        except RecordingError as exc:
            problems.append(f"steps do not assemble: {exc}")
        return problems

    # ------------------------------------------------------------------ internals
    def _topic_filter(self, topics: Iterable[str] | None) -> frozenset[str] | None:
        if topics is None:
            return None
        chosen = frozenset([topics] if isinstance(topics, str) else topics)
        unknown = chosen - set(T.TOPIC_SCHEMAS) - set(self._load().source.topic_counts())
        if unknown:
            raise ValueError(f"unknown topic(s) {sorted(unknown)}; recording topics: {', '.join(T.STEP_TOPIC_ORDER)}")
        return chosen

    def _bounds(self, start_time: float | None, end_time: float | None, start_step: int | None,
                end_step: int | None) -> tuple[int | None, int | None] | None:
        """Inclusive log-time bounds covering the request, or None when nothing can match."""
        low = None if start_time is None else codec.time_ns(start_time)
        high = None if end_time is None else codec.time_ns(end_time) - 1
        if start_step is not None or end_step is not None:
            chosen = [t for s, t in self._load().index
                      if (start_step is None or s >= start_step) and (end_step is None or s < end_step)]
            if not chosen:
                return None
            low = chosen[0] if low is None else max(low, chosen[0])
            high = chosen[-1] if high is None else min(high, chosen[-1])
        if low is not None and high is not None and low > high:
            return None
        return low, high

    def _intrinsics_at(self, step: int) -> Intrinsics:
        loaded = self._load()
        if loaded.calibrations is None:
            loaded.calibrations = [(m.step, codec.decode_calibration(m.data))
                                   for m in loaded.source.messages(frozenset({T.TOPIC_CALIBRATION}), None, None)]
        steps = [s for s, _ in loaded.calibrations]
        i = bisect.bisect_right(steps, step) - 1
        if i < 0:
            raise RecordingError(f"{self.path}: step {step} comes before any {T.TOPIC_CALIBRATION} message")
        return loaded.calibrations[i][1]

    def _assemble(self, step: int, group: Mapping[str, RecordedMessage]) -> StepRecord:
        for topic in T.REQUIRED_TOPICS:
            if topic not in group:
                raise RecordingError(f"{self.path}: step {step} has no {topic} message: the step is incomplete")
        return self._decoding(step, lambda: self._decode_step(step, group))

    def _decoding(self, step: int, decode: Callable[[], _Decoded]) -> _Decoded:
        try:
            return decode()
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            if isinstance(exc, RecordingError):
                raise
            raise RecordingError(f"{self.path}: step {step} does not decode ({type(exc).__name__}: {exc}); the "
                                 f"messages do not follow the recording's schemas") from exc

    def _decode_step(self, step: int, group: Mapping[str, RecordedMessage]) -> StepRecord:

        def payload(topic: str) -> dict[str, Any]:
            return codec.load_json(group[topic].data, topic)

        state = codec.parse_state(payload(T.TOPIC_STATE))
        action, result = codec.parse_action(payload(T.TOPIC_ACTION))
        intrinsics = (codec.decode_calibration(group[T.TOPIC_CALIBRATION].data) if T.TOPIC_CALIBRATION in group
                      else self._intrinsics_at(step))
        truth = None
        if any(t in group for t in T.GROUND_TRUTH_TOPICS):
            truth = GroundTruth(
                instance_mask=codec.decode_mask(group[T.TOPIC_GT_MASK].data) if T.TOPIC_GT_MASK in group
                else _EMPTY_MASK,
                objects=tuple(GTObject.from_dict(o) for o in payload(T.TOPIC_GT_OBJECTS)["objects"])
                if T.TOPIC_GT_OBJECTS in group else (),
                atoms=frozenset(Atom.parse(a) for a in payload(T.TOPIC_GT_ATOMS)["atoms"])
                if T.TOPIC_GT_ATOMS in group else frozenset(),
            )
        observation = RecordedObservation.from_recording(
            rgb_message=group[T.TOPIC_RGB].data if T.TOPIC_RGB in group else None,
            step=state.observation_step, time=state.observation_time,
            depth=codec.decode_depth(group[T.TOPIC_DEPTH].data) if T.TOPIC_DEPTH in group else _EMPTY_DEPTH,
            intrinsics=intrinsics, pose=state.pose, world_pose=state.world_pose, last_action=state.last_action,
            last_result=state.last_result, ground_truth=truth,
        )
        return StepRecord(
            step=state.step, time=state.time, observation=observation,
            detections=tuple(Detection.from_dict(d) for d in payload(T.TOPIC_DETECTIONS)["detections"])
            if T.TOPIC_DETECTIONS in group else (),
            belief=_belief(group[T.TOPIC_BELIEF]) if T.TOPIC_BELIEF in group else Belief(),
            grid=codec.decode_grid(group[T.TOPIC_GRID].data) if T.TOPIC_GRID in group else None,
            plan=PlanRecord.from_dict(payload(T.TOPIC_PLAN)["plan"]) if T.TOPIC_PLAN in group else None,
            action=action, result=result, navigation=self._navigation(group),
        )

    @staticmethod
    def _navigation(group: Mapping[str, RecordedMessage]) -> NavigationRecord | None:
        """``/nav/target`` holds the whole record (format 1.1; absent in 1.0 files and at steps the navigator was
        not asked); ``/nav/path`` alone (a topic filter) gives the path only."""
        if T.TOPIC_NAV_TARGET in group:
            return NavigationRecord.from_dict(codec.load_json(group[T.TOPIC_NAV_TARGET].data,
                                                              T.TOPIC_NAV_TARGET)["navigation"])
        if T.TOPIC_NAV_PATH in group:
            return NavigationRecord(path=codec.decode_nav_path(group[T.TOPIC_NAV_PATH].data))
        return None


def _belief(message: RecordedMessage) -> Belief:
    return Belief.from_dict(codec.load_json(message.data, T.TOPIC_BELIEF)["belief"])


_Decoded = TypeVar("_Decoded")
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, summary_crc


def _read_summary(stream: Any, path: Path) -> Summary | None:
    """The summary section's records, what ``SeekingReader.get_summary`` gives (None for a file without one),
    once the footer's CRC of them is checked (``SeekingReader`` does not check it: a mismatch raises
    ``RecordingError`` and the caller reads the file front to back instead). Chunk indexes are parsed with a
    ``struct`` call per group of fields: mcap's read per field was most of opening a recording."""
    stream.seek(0, os.SEEK_END)
    size = stream.tell()
    footer_at = size - len(MCAP_MAGIC) - _FOOTER_SIZE
    if footer_at < len(MCAP_MAGIC):
        raise RecordingError(f"{path}: too short for a footer")
    stream.seek(footer_at)
    footer = stream.read(_FOOTER_SIZE)
    summary_start, _, crc = struct.unpack("<QQI", footer[9:])
    if footer[0] != Opcode.FOOTER or not 0 <= summary_start <= footer_at:
        raise RecordingError(f"{path}: the footer record is damaged")
    if summary_start == 0:
        return None
    stream.seek(summary_start)
    data = stream.read(footer_at - summary_start)
    if crc != 0 and zlib.crc32(footer[:-4], zlib.crc32(data)) != crc:  # the writer may not compute one
        raise RecordingError(f"{path}: the summary section fails its CRC check (damaged index)")
    summary = Summary()
    position, end = 0, len(data)
    while position < end:
        opcode, length = _RECORD_HEAD.unpack_from(data, position)
        start, position = position + _RECORD_HEAD.size, position + _RECORD_HEAD.size + length
        if position > end:
            raise RecordingError(f"{path}: a summary record runs past the summary section")
        if opcode == Opcode.CHUNK_INDEX:
            summary.chunk_indexes.append(_chunk_index(data, start))
        elif opcode in _SUMMARY_RECORDS:
            record = _SUMMARY_RECORDS[opcode].read(ReadDataStream(io.BytesIO(data[start:position])))
            if isinstance(record, Schema):
                summary.schemas[record.id] = record
            elif isinstance(record, Channel):
                summary.channels[record.id] = record
            elif isinstance(record, Statistics):
                summary.statistics = record
            else:
                summary.metadata_indexes.append(record)
    return summary


_SUMMARY_RECORDS: dict[int, Any] = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.STATISTICS: Statistics,
                                    Opcode.METADATA_INDEX: MetadataIndex}  # attachment indexes, offsets: not read
_CHUNK_INDEX_HEAD = struct.Struct("<QQQQI")  # message start and end time, chunk offset and length, offsets' length
_CHUNK_INDEX_OFFSET = struct.Struct("<HQ")  # channel id, offset of its message index
_CHUNK_INDEX_TAIL = struct.Struct("<QI")  # message index length, compression name's length


def _chunk_index(data: bytes, at: int) -> ChunkIndex:
    start_time, end_time, chunk_offset, chunk_length, offsets_length = _CHUNK_INDEX_HEAD.unpack_from(data, at)
    at += _CHUNK_INDEX_HEAD.size
    offsets = dict(_CHUNK_INDEX_OFFSET.iter_unpack(data[at:at + offsets_length]))
    at += offsets_length
    index_length, name_length = _CHUNK_INDEX_TAIL.unpack_from(data, at)
    at += _CHUNK_INDEX_TAIL.size
    compression = str(data[at:at + name_length], "utf-8")
    compressed_size, uncompressed_size = struct.unpack_from("<QQ", data, at + name_length)
    return ChunkIndex(message_start_time=start_time, message_end_time=end_time, chunk_start_offset=chunk_offset,
                      chunk_length=chunk_length, message_index_offsets=offsets, message_index_length=index_length,
                      compression=compression, compressed_size=compressed_size, uncompressed_size=uncompressed_size)


def _read_metadata(stream: Any, indexes: Iterable[MetadataIndex]) -> Iterator[Metadata]:
    """The metadata records the summary indexes, in its order (``SeekingReader.iter_metadata``)."""
    for index in indexes:
        stream.seek(index.offset)
        opcode, length = _RECORD_HEAD.unpack(stream.read(_RECORD_HEAD.size))
        if opcode != Opcode.METADATA:
            raise McapError(f"expected a metadata record at byte {index.offset}, got opcode {opcode}")
        yield Metadata.read(ReadDataStream(io.BytesIO(stream.read(length))))


def _ends_with_magic(path: Path) -> bool:
    with open(path, "rb") as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(MCAP_MAGIC):
            return False
        stream.seek(-len(MCAP_MAGIC), os.SEEK_END)
        return stream.read(len(MCAP_MAGIC)) == MCAP_MAGIC


def _check_format(path: Path, metadata: Mapping[str, Mapping[str, str]], problems: list[str]) -> str:
    record = metadata.get(T.METADATA_FORMAT)
    if record is None:
        raise DamagedRecordingError(f"{path}: no {T.METADATA_FORMAT!r} metadata record: not an ogamus recording "
                                    f"(or its start is damaged)")
    version = record.get("version", "")
    major, _, minor = version.partition(".")
    ours_major, _, ours_minor = T.FORMAT_VERSION.partition(".")
    if major != ours_major:
        raise UnsupportedFormatError(str(path), version, T.FORMAT_VERSION)
    if minor.isdigit() and ours_minor.isdigit() and int(minor) > int(ours_minor):
        problems.append(f"written in format {version}, newer than this reader's {T.FORMAT_VERSION}: "
                        f"additions are ignored")
    return version


def _step_index(metadata: Mapping[str, Mapping[str, str]], source: _Source) -> list[tuple[int, int]]:
    record = metadata.get(T.METADATA_STEPS)
    if record is not None and not isinstance(source, _ScannedSource):
        steps = _json_field(record, "json", T.METADATA_STEPS)["steps"]
        return [(int(s), int(t)) for s, t in steps]
    return [(m.step, m.log_time) for m in source.messages(frozenset({T.TOPIC_ACTION}), None, None)]


def _abbreviate(values: list[int], limit: int = 10) -> str:
    shown = ", ".join(map(str, values[:limit]))
    return shown + (f" ... ({len(values)} in all)" if len(values) > limit else "")
