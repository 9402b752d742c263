"""``EpisodeWriter``: one episode into one MCAP file, crash-safe step by step.

Every step is encoded completely first (so a bad value raises before anything of the step is written),
then its messages are added and ``McapSink.end_step()`` closes the chunk and flushes the file
(no fsync). ``chunk_size`` is far above one step, so a chunk never closes in the middle of a step:
each step is one ZSTD chunk, and a run killed at any moment leaves every flushed step readable.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from functools import cache
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC as MCAP_MAGIC

from ogamus.core import EpisodeInfo, EpisodeResult, GTObject, Intrinsics, RecordingError, StepRecord
from ogamus.core.types import Vec3
from recorder import codec
from recorder import topics as T
from recorder.jsonschemas import schema_bytes

DEFAULT_CHUNK_SIZE = 64 * 1024 * 1024  # far above any step: chunks close only at the per-step flush
DEFAULT_JPEG_QUALITY = 85
MAX_SEQUENCE = 2**32 - 1  # MCAP message sequence numbers (= step index) are uint32


@cache
def _protobuf_schema(name: str) -> bytes:
    from mcap_protobuf.schema import build_file_descriptor_set

    data: bytes = build_file_descriptor_set(codec.PROTOBUF_TYPES[name]).SerializeToString()
    return data


def topic_schema(topic: str) -> tuple[str, str, bytes, str]:
    """(schema name, schema encoding, schema data, message encoding) of one of our topics."""
    name = T.TOPIC_SCHEMAS[topic]
    if name in T.JSON_SCHEMA_FILES:
        return name, T.SCHEMA_ENCODING_JSON, schema_bytes(name), T.ENCODING_JSON
    return name, T.ENCODING_PROTOBUF, _protobuf_schema(name), T.ENCODING_PROTOBUF


class McapSink:
    """Our MCAP writer: what ``mcap.writer.Writer`` writes with ZSTD chunks, every index, statistics, summary
    offsets and chunk CRCs, byte for byte, with channels by topic and a chunk per ``end_step``.

    Messages are packed straight into the open chunk and its message indexes, one ``struct`` call each: the
    library's record building, a stream write per field, was most of a replay's writing time. The file's other
    records (header, schemas, channels, metadata, summary) are the library's own. The caller owns ``stream``
    (``finish`` leaves it open)."""

    def __init__(self, stream: IO[bytes], chunk_size: int = DEFAULT_CHUNK_SIZE) -> None:
        self._stream = stream
        self._chunk_size = chunk_size
        self._schemas: dict[tuple[str, str, bytes], Schema] = {}
        self._channels: dict[str, Channel] = {}
        self._chunk: list[bytes] = []  # the open chunk's records
        self._chunk_bytes = 0
        self._chunk_messages = 0
        self._chunk_start = self._chunk_end = 0  # log times of the open chunk's messages
        self._message_indexes: dict[int, list[tuple[int, int]]] = {}  # channel -> (log time, offset in the chunk)
        self._chunk_indexes: list[ChunkIndex] = []
        # one context for every chunk (``zstandard.compress`` makes one a call): the same bytes, level 3
        self._compressor = zstandard.ZstdCompressor(level=3)
        self._metadata_indexes: list[MetadataIndex] = []
        self._statistics = Statistics(attachment_count=0, channel_count=0, channel_message_counts={}, chunk_count=0,
                                      message_count=0, metadata_count=0, message_start_time=0, message_end_time=0,
                                      schema_count=0)

    def start(self) -> None:
        self._stream.write(MCAP_MAGIC)
        self._write_record(Header(profile=T.PROFILE, library=T.LIBRARY))

    def channel(self, topic: str, schema_name: str, schema_encoding: str, schema_data: bytes,
                message_encoding: str, metadata: Mapping[str, str] | None = None) -> int:
        existing = self._channels.get(topic)
        if existing is not None:
            return existing.id
        key = (schema_name, schema_encoding, schema_data)
        schema = self._schemas.get(key)
        if schema is None:
            schema = self._schemas[key] = Schema(id=len(self._schemas) + 1, name=schema_name,
                                                 encoding=schema_encoding, data=schema_data)
            self._statistics.schema_count += 1
            self._add_to_chunk(_record_bytes(schema))
        channel = self._channels[topic] = Channel(id=len(self._channels) + 1, topic=topic,
                                                  message_encoding=message_encoding, schema_id=schema.id,
                                                  metadata=dict(metadata or {}))
        self._statistics.channel_count += 1
        self._add_to_chunk(_record_bytes(channel))
        return channel.id

    def add(self, channel_id: int, log_time: int, data: bytes, sequence: int) -> None:
        stats = self._statistics
        if stats.message_count == 0:
            stats.message_start_time = log_time
        else:
            stats.message_start_time = min(log_time, stats.message_start_time)
        stats.message_end_time = max(log_time, stats.message_end_time)
        counts = stats.channel_message_counts
        counts[channel_id] = counts.get(channel_id, 0) + 1
        stats.message_count += 1
        if self._chunk_messages == 0:
            self._chunk_start = log_time
        else:
            self._chunk_start = min(self._chunk_start, log_time)
        self._chunk_end = max(self._chunk_end, log_time)
        self._message_indexes.setdefault(channel_id, []).append((log_time, self._chunk_bytes))
        self._chunk_messages += 1
        self._add_to_chunk(_MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log_time,
                                              log_time) + data)

    def metadata(self, name: str, data: Mapping[str, str]) -> None:
        offset = self._stream.tell()
        self._statistics.metadata_count += 1
        record = _record_bytes(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record), name=name))
        self._stream.write(record)

    def end_step(self) -> None:
        """Close the open chunk and flush it to the file: everything so far survives a kill."""
        self._finish_chunk()
        self._stream.flush()

    def finish(self) -> None:
        self._finish_chunk()
        self._write_record(DataEnd(data_section_crc=0))
        summary_start = self._stream.tell()
        summary = RecordBuilder()
        offsets: list[SummaryOffset] = []
        groups: tuple[tuple[Opcode, Sequence[Any]], ...] = (
            (Opcode.SCHEMA, list(self._schemas.values())), (Opcode.CHANNEL, list(self._channels.values())),
            (Opcode.STATISTICS, [self._statistics]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, []), (Opcode.METADATA_INDEX, self._metadata_indexes))
        for opcode, records in groups:
            group_start = summary.count
            for record in records:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                         group_length=summary.count - group_start))
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data: bytes = summary.end()  # type: ignore[no-untyped-call]
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offset_start),
                         zlib.crc32(data))
        self._stream.write(data)
        self._write_record(Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc))
        self._stream.write(MCAP_MAGIC)

    def _add_to_chunk(self, record: bytes) -> None:
        self._chunk.append(record)
        self._chunk_bytes += len(record)
        if self._chunk_bytes > self._chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        """Write the open chunk and its message indexes; a chunk without messages stays open (its schema and
        channel records go out with the next messages)."""
        if self._chunk_messages == 0:
            return
        self._statistics.chunk_count += 1
        data = b"".join(self._chunk)
        compressed = self._compressor.compress(data)
        start = self._stream.tell()
        head = _CHUNK_HEAD.pack(Opcode.CHUNK, 44 + len(compressed), self._chunk_start, self._chunk_end, len(data),
                                zlib.crc32(data), 4, b"zstd", len(compressed))
        self._stream.write(head)
        self._stream.write(compressed)
        index_start = start + len(head) + len(compressed)
        offsets: dict[int, int] = {}
        parts: list[bytes] = []
        length = 0
        for channel_id, entries in self._message_indexes.items():
            offsets[channel_id] = index_start + length
            part = _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + 16 * len(entries), channel_id, 16 * len(entries)) + \
                b"".join(_INDEX_ENTRY.pack(t, o) for t, o in entries)
            parts.append(part)
            length += len(part)
        self._stream.write(b"".join(parts))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end, chunk_start_offset=start,
            chunk_length=len(head) + len(compressed), message_index_offsets=offsets, message_index_length=length,
            compression="zstd", compressed_size=len(compressed), uncompressed_size=len(data)))
        self._chunk, self._chunk_bytes, self._chunk_messages = [], 0, 0
        self._chunk_start = self._chunk_end = 0
        self._message_indexes = {}

    def _write_record(self, record: McapRecord) -> None:
        self._stream.write(_record_bytes(record))


_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel id, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<BQQQQII4sQ")  # opcode, length, times, sizes, CRC, "zstd" and its length, data length
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, length, channel id, entries' length
_INDEX_ENTRY = struct.Struct("<QQ")  # log time, offset of the message record in the chunk


def _record_bytes(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    data: bytes = builder.end()  # type: ignore[no-untyped-call]
    return data


def _plugin(config: Mapping[str, Any], kind: str) -> tuple[str, Any]:
    """Name and settings of a plug-in in an agent config, whichever of the usual shapes it has:
    ``{"detector": "gt", "detector_args": {...}}`` or ``{"detector": {"name": "gt", "config": {...}}}``."""
    value = config.get(kind)
    if isinstance(value, str):
        return value, config.get(f"{kind}_args", config.get(f"{kind}_config", {}))
    if isinstance(value, Mapping):
        name = value.get("name", value.get("type", ""))
        settings = value.get("config", value.get("args", {k: v for k, v in value.items() if k not in ("name", "type")}))
        return str(name), settings
    return "", {}


def episode_metadata(info: EpisodeInfo) -> list[tuple[str, dict[str, str]]]:
    """The metadata records written when an episode starts, in order."""
    spec = info.spec
    config = codec.to_jsonable(info.config, "EpisodeInfo.config")
    records: list[tuple[str, dict[str, str]]] = [
        (T.METADATA_FORMAT, {"version": T.FORMAT_VERSION, "library": T.LIBRARY}),
        (T.METADATA_EPISODE, {
            "episode": spec.episode, "task": spec.task, "goal": spec.goal, "domain": spec.domain,
            "layout": spec.scene.layout, "seed": str(spec.scene.seed),
            "spec": codec.dump_json(spec.to_dict(), "the episode spec", sort_keys=True),
            "simulator": info.simulator, "code_version": info.code_version,
        }),
        (T.METADATA_DOMAIN, {"name": spec.domain, "text": info.domain_text}),
    ]
    plugins: dict[str, str] = {}
    for kind in ("detector", "predictor", "explorer", "planner"):
        name, settings = _plugin(config, kind)
        plugins[kind] = name
        plugins[f"{kind}_config"] = codec.dump_json({"config": settings}, f"the {kind} config", sort_keys=True)
    plugins["json"] = codec.dump_json(config, "the agent config", sort_keys=True)
    records.append((T.METADATA_CONFIG, plugins))
    return records


def result_metadata(result: EpisodeResult, status: str) -> dict[str, str]:
    return {"status": status, "success": str(result.success).lower(), "steps": str(result.steps),
            "reason": result.reason,
            "json": codec.dump_json(result.to_dict(), "the episode result", sort_keys=True, allow_nan=True)}


def steps_metadata(index: list[tuple[int, int]]) -> dict[str, str]:
    return {"count": str(len(index)), "json": codec.dump_json({"steps": index}, "the step index")}


class StepEncoder:
    """Turns one ``StepRecord`` into ``(topic, bytes)`` pairs in ``STEP_TOPIC_ORDER``."""

    def __init__(self, jpeg_quality: int = DEFAULT_JPEG_QUALITY, record_ground_truth: bool = True) -> None:
        self.jpeg_quality = jpeg_quality
        self.record_ground_truth = record_ground_truth
        self.calibration: Intrinsics | None = None  # last written, updated by the caller once written
        self.truth_boxes: tuple[tuple[str, str, Vec3, Vec3], ...] | None = None  # last /scene/ground_truth, likewise
        self.entities = codec.SceneEntities()  # the scene topics' objects, serialised once per content

    def encode(self, record: StepRecord) -> list[tuple[str, bytes]]:
        ns = codec.time_ns(record.time)
        obs = record.observation
        k = obs.intrinsics
        step = record.step
        out: list[tuple[str, bytes]] = []
        if k != self.calibration:
            out.append((T.TOPIC_CALIBRATION, codec.encode_calibration(k, ns)))
        out.append((T.TOPIC_TF, codec.encode_tf(obs.pose, ns)))
        out.append((T.TOPIC_POSE, codec.encode_pose(obs.pose, ns)))
        out.append(_json(T.TOPIC_STATE, codec.state_payload(record)))
        out.append((T.TOPIC_RGB, codec.encode_jpeg(obs.rgb, self.jpeg_quality, ns, obs.rgb_jpeg)))
        out.append((T.TOPIC_DEPTH, codec.encode_depth(obs.depth, ns)))
        out.append(_json(T.TOPIC_DETECTIONS, {"step": step, "detections": [d.to_dict() for d in record.detections]}))
        out.append((T.TOPIC_ANNOTATIONS, codec.encode_annotations(record.detections, ns)))
        out.append((T.TOPIC_BELIEF, codec.encode_belief(step, record.belief)))
        out.append((T.TOPIC_SCENE_BELIEF, codec.encode_scene_belief(record.belief, ns, self.entities)))
        if record.grid is not None:
            out.append((T.TOPIC_GRID, codec.encode_grid(record.grid, ns)))
        if record.plan is not None:
            out.append(_json(T.TOPIC_PLAN, {"step": step, "plan": record.plan.to_dict()}))
        navigation = record.navigation
        if navigation is not None:
            out.append(_json(T.TOPIC_NAV_TARGET, {"step": step, "navigation": navigation.to_dict()}))
            if navigation.path:
                out.append((T.TOPIC_NAV_PATH, codec.encode_nav_path(navigation, ns)))
        truth = obs.ground_truth
        if truth is not None and self.record_ground_truth:
            out.append(_json(T.TOPIC_GT_OBJECTS, {"step": step, "objects": [o.to_dict() for o in truth.objects]}))
            out.append(_json(T.TOPIC_GT_ATOMS, {"step": step, "atoms": sorted(str(a) for a in truth.atoms)}))
            out.append((T.TOPIC_GT_MASK, codec.encode_mask(truth.instance_mask, ns)))
            if truth_boxes(truth.objects) != self.truth_boxes:
                out.append((T.TOPIC_SCENE_GT, codec.encode_scene_truth(truth.objects, ns, self.entities)))
        out.append(_json(T.TOPIC_ACTION, codec.action_payload(record)))
        return out


def check_frame(record: StepRecord) -> None:
    """The frame's images must have the size its intrinsics describe."""
    obs = record.observation
    k = obs.intrinsics
    for what, shape in (("rgb", obs.rgb.shape[:2]), ("depth", obs.depth.shape[:2])):
        if tuple(shape) != (k.height, k.width):
            raise RecordingError(f"step {record.step}: observation.{what} is {shape[0]}x{shape[1]} (HxW) but the "
                                 f"intrinsics describe {k.height}x{k.width}")


def check_writer_options(jpeg_quality: int, chunk_size: int) -> None:
    """What every episode writer takes: a JPEG quality in [1, 100], chunks of at least 1 KiB."""
    if not isinstance(jpeg_quality, int) or not 1 <= jpeg_quality <= 100:
        raise ValueError(f"jpeg_quality must be an integer in [1, 100], got {jpeg_quality!r}")
    if chunk_size < 1024:
        raise ValueError(f"chunk_size must be at least 1024 bytes (one step per chunk), got {chunk_size}")


class StepOrder:
    """The checks every writer makes before it takes a step: indices increase, simulation time does not go
    back, the frame has its intrinsics' size. ``index`` is (step, log_time) of every step taken."""

    def __init__(self) -> None:
        self.index: list[tuple[int, int]] = []

    def check(self, record: StepRecord) -> int:
        """The step's log time in nanoseconds, once the step passed every check."""
        if not isinstance(record.step, int) or not 0 <= record.step <= MAX_SEQUENCE:
            raise RecordingError(f"step index must be an integer in [0, 2^32), got {record.step!r}")
        if self.index and record.step <= self.index[-1][0]:
            raise RecordingError(f"step indices must increase: got step {record.step} after {self.index[-1][0]}")
        ns = codec.time_ns(record.time)
        last = self.index[-1][1] if self.index else 0
        if ns < last:
            raise RecordingError(f"simulation time must not go back: step {record.step} at {record.time} s comes "
                                 f"after {last / 1e9} s")
        check_frame(record)
        return ns

    def take(self, step: int, ns: int) -> None:
        self.index.append((step, ns))


def truth_boxes(objects: Sequence[GTObject]) -> tuple[tuple[str, str, Vec3, Vec3], ...]:
    """What ``/scene/ground_truth`` shows of the true objects (it is written again only when this changed)."""
    return tuple((o.id, o.type, o.aabb_min, o.aabb_max) for o in objects)


def _json(topic: str, payload: Mapping[str, Any]) -> tuple[str, bytes]:
    return topic, codec.dump_json(payload, f"step {payload['step']} {topic}").encode()


class EpisodeWriter:
    """Writes one episode to ``path``; a context manager.

    ``open()`` (or entering the ``with``) creates the file and writes the episode metadata;
    ``write_step`` checks and encodes one step and hands it to the writer's thread, which adds and flushes
    it while the caller goes on (one step in flight at most: a kill loses no more than that step; ``sync``
    waits for it); ``recorder.process`` runs one of these in a child process, so that the encoding leaves
    the agent's process too; ``finish(result)`` writes the result, the step index, the summary and the footer;
    ``abort(reason)`` does the same with an aborted result. Leaving the ``with`` on an exception aborts,
    leaving it normally without ``finish`` closes the file with no result (status ``incomplete``).
    """

    def __init__(self, path: str | os.PathLike[str], info: EpisodeInfo, *,
                 jpeg_quality: int = DEFAULT_JPEG_QUALITY, record_ground_truth: bool = True,
                 chunk_size: int = DEFAULT_CHUNK_SIZE,
                 extra_metadata: Sequence[tuple[str, Mapping[str, str]]] = ()) -> None:
        check_writer_options(jpeg_quality, chunk_size)
        self.path = Path(path)
        self.info = info
        self.extra_metadata = [(name, dict(record)) for name, record in extra_metadata]  # e.g. a branch's origin
        self.chunk_size = chunk_size
        self._encoder = StepEncoder(jpeg_quality, record_ground_truth)
        self._file: IO[bytes] | None = None
        self._sink: McapSink | None = None
        self._order = StepOrder()  # (step, log_time) of every step written
        # compression and writing run beside the caller (zstd and the file write release the GIL)
        self._thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ogamus-recorder")
        self._pending: Future[None] | None = None
        self.status = "new"  # new -> running -> finished | aborted | incomplete

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> EpisodeWriter:
        if self.status != "new":
            raise RecordingError(f"{self.path}: EpisodeWriter.open() called twice (status {self.status})")
        metadata = episode_metadata(self.info) + self.extra_metadata  # validates the config before the file exists
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 - held until finish/abort
        try:
            self._sink = McapSink(self._file, self.chunk_size)
            self._sink.start()
            for name, data in metadata:
                self._sink.metadata(name, data)
            self._sink.end_step()
        except BaseException:
            self._file.close()
            raise
        self.status = T.STATUS_RUNNING
        return self

    def __enter__(self) -> EpisodeWriter:
        return self.open() if self.status == "new" else self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.status != T.STATUS_RUNNING:
            return
        if exc is not None:
            self.abort(describe_exception(exc))
        else:
            self.close()

    @property
    def steps_written(self) -> int:
        return len(self._order.index)

    @property
    def is_open(self) -> bool:
        return self.status == T.STATUS_RUNNING

    # ------------------------------------------------------------------ writing
    def write_step(self, record: StepRecord) -> None:
        sink = self._require_open("write_step")
        ns = self._order.check(record)
        messages = self._encoder.encode(record)  # everything that can fail on bad data fails here
        self._drain()  # at most one step in flight: a kill loses no more than that one
        self._pending = self._thread.submit(self._commit, sink, messages, ns, record.step)
        self._encoder.calibration = record.observation.intrinsics
        truth = record.observation.ground_truth
        if truth is not None and self._encoder.record_ground_truth:
            self._encoder.truth_boxes = truth_boxes(truth.objects)
        self._order.take(record.step, ns)

    def sync(self) -> None:
        """Return once every step handed to ``write_step`` is in the file (flushed), or raise its error."""
        self._require_open("sync")
        self._drain()

    @staticmethod
    def _commit(sink: McapSink, messages: list[tuple[str, bytes]], ns: int, step: int) -> None:
        """On the writer thread: add one encoded step and flush it (compression and the file write)."""
        for topic, data in messages:
            sink.add(sink.channel(topic, *topic_schema(topic)), ns, data, step)
        sink.end_step()

    def _drain(self) -> None:
        """Wait for the step in flight; its error, if the writer thread hit one, is raised here."""
        pending, self._pending = self._pending, None
        if pending is not None:
            try:
                pending.result()
            except Exception as exc:
                raise RecordingError(f"{self.path}: writing step {self._order.index[-1][0]} failed: "
                                     f"{describe_exception(exc)}") from exc

    def finish(self, result: EpisodeResult | None = None) -> None:
        """Write ``result`` (if any), the step index, summary and footer, and close the file."""
        self._require_open("finish")
        self._close(None if result is None else result_metadata(result, T.STATUS_FINISHED),
                    T.STATUS_FINISHED if result is not None else T.STATUS_INCOMPLETE)

    def abort(self, reason: str) -> EpisodeResult:
        """Finish the file properly with an aborted result; returns that result."""
        self._require_open("abort")
        spec = self.info.spec
        result = EpisodeResult(episode=spec.episode, task=spec.task, success=False, steps=self.steps_written,
                               reason=f"aborted: {reason}")
        self._close(result_metadata(result, T.STATUS_ABORTED), T.STATUS_ABORTED)
        return result

    def close(self) -> None:
        """Finish the file without a result, if it is still open."""
        if self.status == T.STATUS_RUNNING:
            self._close(None, T.STATUS_INCOMPLETE)

    def _close(self, result: dict[str, str] | None, status: str) -> None:
        sink, stream = self._sink, self._file
        if sink is None or stream is None:  # pragma: no cover - guarded by _require_open
            raise RecordingError(f"{self.path}: not open")
        self.status = status
        try:
            self._drain()
        finally:
            self._thread.shutdown(wait=True)
            self._finish_file(sink, stream, result)

    def _finish_file(self, sink: McapSink, stream: IO[bytes], result: dict[str, str] | None) -> None:
        try:
            if result is not None:
                sink.metadata(T.METADATA_RESULT, result)
            sink.metadata(T.METADATA_STEPS, steps_metadata(self._order.index))
            sink.finish()
        finally:
            stream.close()
            self._sink = self._file = None

    def _require_open(self, what: str) -> McapSink:
        if self.status != T.STATUS_RUNNING or self._sink is None:
            hint = "call open() or use 'with EpisodeWriter(...)'" if self.status == "new" else "it is closed"
            raise RecordingError(f"{self.path}: {what} needs an open writer (status {self.status}); {hint}")
        return self._sink


def describe_exception(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
