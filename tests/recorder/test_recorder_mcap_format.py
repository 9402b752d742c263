"""Our MCAP writer and summary parser against the mcap library's own (the pinned ``mcap`` package).

``McapSink`` packs records itself for speed, and the reader parses the summary itself; both must stay
exactly what the library writes and reads, so any drift shows here first."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from recorder.reader import _read_summary
from recorder.writer import McapSink


def _script(chunk_size: int) -> list[tuple[str, tuple[object, ...]]]:
    """A mix of what an episode writes: two channels sharing a schema, one with metadata, steps of several
    messages (times out of order within a step), metadata records between steps, an empty step."""
    ops: list[tuple[str, tuple[object, ...]]] = [("start", ())]
    ops.append(("channel", ("/a", "S", "jsonschema", b'{"type": "object"}', "json", {"k": "v"})))
    ops.append(("channel", ("/b", "S", "jsonschema", b'{"type": "object"}', "json", None)))
    ops.append(("channel", ("/c", "T", "jsonschema", b'{"type": "string"}', "json", None)))
    seq = 0
    for step in range(6):
        ops.append(("metadata", (f"m{step}", {"step": str(step)})))
        if step == 3:
            ops.append(("end_step", ()))  # nothing added: a chunk without messages stays open
            continue
        for channel, size in ((1, 40), (2, 3 * chunk_size // 4), (3, 5)):
            seq += 1
            ops.append(("add", (channel, 1_000 * step + (7 - channel), bytes([step]) * size, seq)))
        ops.append(("end_step", ()))
    ops.append(("finish", ()))
    return ops


def _ours(ops: list[tuple[str, tuple[object, ...]]], chunk_size: int) -> bytes:
    stream = io.BytesIO()
    sink = McapSink(stream, chunk_size=chunk_size)
    for name, args in ops:
        getattr(sink, name)(*args)
    return stream.getvalue()


def _library(ops: list[tuple[str, tuple[object, ...]]], chunk_size: int) -> bytes:
    from recorder import topics as T

    stream = io.BytesIO()
    writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
    schemas: dict[tuple[object, ...], int] = {}
    for name, args in ops:
        if name == "start":
            writer.start(profile=T.PROFILE, library=T.LIBRARY)
        elif name == "channel":
            topic, schema_name, encoding, data, message_encoding, metadata = args
            key = (schema_name, encoding, data)
            if key not in schemas:
                schemas[key] = writer.register_schema(schema_name, encoding, data)  # type: ignore[arg-type]
            writer.register_channel(topic, message_encoding, schemas[key], dict(metadata or {}))  # type: ignore
        elif name == "add":
            channel, time, data, seq = args
            writer.add_message(channel, time, data, time, seq)  # type: ignore[arg-type]
        elif name == "metadata":
            writer.add_metadata(*args)  # type: ignore[arg-type]
        elif name == "end_step":
            writer.flush()  # type: ignore[no-untyped-call]
        else:
            writer.finish()  # type: ignore[no-untyped-call]
    return stream.getvalue()


@pytest.mark.parametrize("chunk_size", [1 << 20, 300])
def test_mcap_sink_writes_what_the_library_writes(chunk_size: int) -> None:
    ops = _script(chunk_size)
    assert _ours(ops, chunk_size) == _library(ops, chunk_size)


def test_summary_parser_reads_what_the_library_reads(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    path.write_bytes(_library(_script(300), 300))
    with path.open("rb") as stream:
        ours = _read_summary(stream, path)
    with path.open("rb") as stream:
        theirs = make_reader(stream).get_summary()
    assert ours is not None and theirs is not None
    assert ours.chunk_indexes == theirs.chunk_indexes
    assert ours.statistics == theirs.statistics
    assert ours.channels == theirs.channels and ours.schemas == theirs.schemas
    assert ours.metadata_indexes == theirs.metadata_indexes
