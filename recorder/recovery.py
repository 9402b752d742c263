"""Reading what a killed run left behind, and rewriting it as a proper MCAP file.

A recording without a footer (the writer was killed) has no summary, so ``SeekingReader`` cannot open
it. The file is read front to back instead (``mcap.stream_reader.StreamReader``, the reader under
``NonSeekingReader``, which also yields the metadata records): every intact chunk is kept. A chunk whose
framing is intact but whose content is damaged (a CRC mismatch, a torn ZSTD frame) is skipped and reading
goes on with the next record; reading stops at the first record that cannot be framed (``EndOfFile``, a
bad length). The messages of a step whose closing ``/action`` message is missing are dropped, and so is a
step that began in a skipped chunk, so only whole steps remain.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from ogamus.core import RecordingError
from recorder import topics as T
from recorder.errors import DamagedRecordingError
from recorder.writer import DEFAULT_CHUNK_SIZE, McapSink, steps_metadata


def _damage_errors() -> tuple[type[BaseException], ...]:
    import zstandard

    # ValueError covers mcap's CRCValidationError and UnicodeDecodeError on torn strings
    return (McapError, ValueError, struct.error, zstandard.ZstdError, EOFError)


@dataclass
class ScanResult:
    """Everything intact in a recording, read front to back."""

    path: Path
    file_size: int
    header: Header | None = None
    metadata: list[Metadata] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)  # intact chunks only, complete steps only
    complete_steps: list[int] = field(default_factory=list)
    dropped_steps: list[int] = field(default_factory=list)  # steps with some messages but no /action
    dropped_messages: int = 0
    intact_bytes: int = 0  # offset just past the last intact record
    had_footer: bool = False
    stopped_by: str = ""  # what ended reading early ("" when the file ended with its footer)
    damaged_chunks: list[str] = field(default_factory=list)  # chunks skipped: where and why
    damaged_bytes: int = 0  # bytes of the skipped chunks (inside the intact part)

    def topic(self, message: Message) -> str:
        return self.channels[message.channel_id].topic

    def metadata_dict(self) -> dict[str, dict[str, str]]:
        return {m.name: dict(m.metadata) for m in self.metadata}


def scan(path: str | os.PathLike[str]) -> ScanResult:
    """Read every intact record of ``path``; never raises for damage after a valid MCAP header."""
    source = Path(path)
    result = ScanResult(source, source.stat().st_size)
    damage = _damage_errors()
    raw: list[_Placed] = []
    chunk = -1  # ordinal of the chunk being read
    damaged: set[int] = set()
    with open(source, "rb") as stream:
        records: Iterator[Any] = StreamReader(stream, emit_chunks=True).records
        while True:
            position = stream.tell()
            try:
                record = next(records)
            except StopIteration:
                break
            except damage as exc:
                if result.header is None:
                    raise DamagedRecordingError(f"{source}: not a readable MCAP file ({type(exc).__name__}: "
                                                f"{exc})") from exc
                result.stopped_by = f"{_describe(exc)} in the record at byte {position} of {result.file_size}"
                break
            inner = [record]
            if isinstance(record, Chunk):
                chunk += 1
                try:
                    inner = list(breakup_chunk(record, validate_crc=True))
                except damage as exc:  # the framing held: skip this chunk, read on
                    damaged.add(chunk)
                    result.damaged_chunks.append(f"the chunk at bytes {position}..{stream.tell()} ({_describe(exc)})")
                    result.damaged_bytes += stream.tell() - position
                    result.intact_bytes = stream.tell()
                    continue
            for index, item in enumerate(inner):
                if isinstance(item, Header):
                    result.header = item
                elif isinstance(item, Schema):
                    result.schemas.setdefault(item.id, item)
                elif isinstance(item, Channel):
                    result.channels.setdefault(item.id, item)
                elif isinstance(item, Message):
                    if item.channel_id not in result.channels:
                        raise DamagedRecordingError(f"{source}: a message on channel {item.channel_id} comes before "
                                                    f"that channel is defined")
                    raw.append(_Placed(item, chunk, index))
                elif isinstance(item, Metadata):
                    result.metadata.append(item)
                elif isinstance(item, Footer):
                    result.had_footer = True
            result.intact_bytes = stream.tell()
    _keep_complete_steps(result, raw, damaged)
    return result


@dataclass(frozen=True)
class _Placed:
    """A message and where it was read: the ordinal of its chunk and its index inside it."""

    message: Message
    chunk: int
    index: int


def _describe(exc: BaseException) -> str:
    kind = type(exc)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
    return f"{name}: {exc}" if str(exc) else name


def _keep_complete_steps(result: ScanResult, raw: list[_Placed], damaged: set[int]) -> None:
    """Steps with their ``/action``; after a skipped chunk, a step whose first message opens the next chunk
    may have begun in the skipped one, so it is kept only if it has every topic the unsuspected steps share."""
    action_channels = {cid for cid, ch in result.channels.items() if ch.topic == T.TOPIC_ACTION}
    complete = {p.message.sequence for p in raw if p.message.channel_id in action_channels}
    first: dict[int, _Placed] = {}
    topics: dict[int, set[str]] = {}
    for placed in raw:
        first.setdefault(placed.message.sequence, placed)
        topics.setdefault(placed.message.sequence, set()).add(result.channels[placed.message.channel_id].topic)
    suspect = {step for step, p in first.items() if p.index == 0 and p.chunk - 1 in damaged}
    trusted = [topics[s] for s in complete - suspect]
    shared = set.intersection(*trusted) if trusted else set(T.REQUIRED_TOPICS)
    complete -= {s for s in suspect if not shared <= topics[s]}
    messages = [p.message for p in raw]
    result.messages = [m for m in messages if m.sequence in complete]
    result.dropped_messages = len(messages) - len(result.messages)
    result.dropped_steps = sorted(set(topics) - complete)
    result.complete_steps = sorted(complete)


@dataclass(frozen=True)
class RecoveryReport:
    """What ``recover`` kept and what it lost."""

    source: Path
    output: Path
    was_complete: bool  # the source had its footer: nothing was lost, the copy is a plain rewrite
    steps_recovered: int
    first_step: int | None
    last_step: int | None
    messages_recovered: int
    dropped_steps: tuple[int, ...]  # steps cut off part-way (their messages are not in the output)
    dropped_messages: int
    bytes_total: int
    bytes_intact: int
    stopped_by: str
    result_recovered: bool  # the episode result record was in the intact part
    damaged_chunks: tuple[str, ...] = ()  # chunks skipped inside the intact part: where and why
    damaged_bytes: int = 0

    @property
    def bytes_lost(self) -> int:
        return self.bytes_total - self.bytes_intact + self.damaged_bytes

    def describe(self) -> str:
        if self.was_complete and not self.damaged_chunks:
            return f"{self.source} was complete: {self.steps_recovered} steps copied to {self.output}"
        kept = (f"steps {self.first_step}..{self.last_step} ({self.steps_recovered})" if self.steps_recovered
                else "no complete step")
        trailing = self.bytes_total - self.bytes_intact
        lost = [f"{trailing} trailing bytes" if trailing else "", "" if self.was_complete else "the summary and index"]
        if self.damaged_chunks:
            lost.append(f"{len(self.damaged_chunks)} damaged chunk(s) of {self.damaged_bytes} bytes: "
                        + "; ".join(self.damaged_chunks))
        if self.dropped_steps:
            lost.append(f"the partly written step(s) {', '.join(map(str, self.dropped_steps))} "
                        f"({self.dropped_messages} messages)")
        if not self.result_recovered:
            lost.append("the episode result (never written)")
        reason = f"; reading stopped at {self.stopped_by}" if self.stopped_by else ""
        return f"recovered {kept} into {self.output}; lost {', '.join(x for x in lost if x)}{reason}"

    def to_dict(self) -> dict[str, Any]:
        return {"source": str(self.source), "output": str(self.output), "was_complete": self.was_complete,
                "steps_recovered": self.steps_recovered, "first_step": self.first_step, "last_step": self.last_step,
                "messages_recovered": self.messages_recovered, "dropped_steps": list(self.dropped_steps),
                "dropped_messages": self.dropped_messages, "bytes_total": self.bytes_total,
                "bytes_intact": self.bytes_intact, "bytes_lost": self.bytes_lost, "stopped_by": self.stopped_by,
                "result_recovered": self.result_recovered, "damaged_chunks": list(self.damaged_chunks),
                "damaged_bytes": self.damaged_bytes, "description": self.describe()}


def default_output(path: Path) -> Path:
    stem = path.name[: -len(".mcap")] if path.name.endswith(".mcap") else path.name
    return path.with_name(f"{stem}.recovered.mcap")


def recover(path: str | os.PathLike[str], out_path: str | os.PathLike[str] | None = None) -> RecoveryReport:
    """Rewrite the intact, whole-step prefix of ``path`` as a finished MCAP file.

    ``out_path`` defaults to ``NAME.recovered.mcap`` next to the source; it may be ``path`` itself (the
    file is replaced atomically). Messages are copied byte for byte, one chunk per step, with the
    original metadata, a fresh step index and an ``ogamus.recovery`` record saying what was lost.
    """
    source = Path(path)
    output = default_output(source) if out_path is None else Path(out_path)
    found = scan(source)
    if not any(m.name == T.METADATA_FORMAT for m in found.metadata):
        raise DamagedRecordingError(f"{source}: no {T.METADATA_FORMAT!r} metadata record in the intact part: not an "
                                    f"ogamus recording, or damaged at its start")
    result_recovered = any(m.name == T.METADATA_RESULT for m in found.metadata)
    report = RecoveryReport(
        source=source, output=output, was_complete=found.had_footer, steps_recovered=len(found.complete_steps),
        first_step=found.complete_steps[0] if found.complete_steps else None,
        last_step=found.complete_steps[-1] if found.complete_steps else None,
        messages_recovered=len(found.messages), dropped_steps=tuple(found.dropped_steps),
        dropped_messages=found.dropped_messages, bytes_total=found.file_size, bytes_intact=found.intact_bytes,
        stopped_by=found.stopped_by, result_recovered=result_recovered,
        damaged_chunks=tuple(found.damaged_chunks), damaged_bytes=found.damaged_bytes,
    )
    _rewrite(found, output, report)
    return report


def _rewrite(found: ScanResult, output: Path, report: RecoveryReport) -> None:
    output.parent.mkdir(parents=True, exist_ok=True)
    temporary = output.with_name(f".{output.name}.tmp")
    try:
        with open(temporary, "wb") as stream:
            sink = McapSink(stream, DEFAULT_CHUNK_SIZE)
            sink.start()
            for record in found.metadata:
                if record.name not in (T.METADATA_STEPS, T.METADATA_RECOVERY):
                    sink.metadata(record.name, record.metadata)
            if not found.had_footer or found.damaged_chunks:
                sink.metadata(T.METADATA_RECOVERY, {"source": found.path.name, "json": _recovery_json(report)})
            sink.end_step()
            index: list[tuple[int, int]] = []
            for message in found.messages:
                if index and message.sequence != index[-1][0]:
                    sink.end_step()
                if not index or message.sequence != index[-1][0]:
                    index.append((message.sequence, message.log_time))
                channel = found.channels[message.channel_id]
                schema = found.schemas.get(channel.schema_id)
                if schema is None and channel.schema_id != 0:
                    raise RecordingError(f"{found.path}: channel {channel.topic!r} names schema {channel.schema_id}, "
                                         f"which is not in the intact part")
                name, encoding, data = (schema.name, schema.encoding, schema.data) if schema else ("", "", b"")
                channel_id = sink.channel(channel.topic, name, encoding, data, channel.message_encoding,
                                          channel.metadata)
                sink.add(channel_id, message.log_time, message.data, message.sequence)
            sink.end_step()
            sink.metadata(T.METADATA_STEPS, steps_metadata(index))
            sink.finish()
        os.replace(temporary, output)
    finally:
        if temporary.exists():
            temporary.unlink()


def _recovery_json(report: RecoveryReport) -> str:
    import json

    payload = report.to_dict()
    payload.pop("output")
    payload.pop("source")
    return json.dumps(payload, sort_keys=True, separators=(",", ":"))
