"""A corpus of damaged recordings made from one real recording: inspect, replay and view never crash.

The source is a 12-step episode recorded as the agent records it (the live perception pipeline over
synthetic frames, ``replay.testing.record_live``). From it the corpus cuts, flips, drops, rewrites and
empties bytes. For every file: ``inspect`` / ``EpisodeReader`` / ``replay`` / ``view`` either work or raise
one of our own errors; every step whose bytes are intact is recovered and equals the original; and when a
step is missing, the reader's problems say so.
"""

from __future__ import annotations

import io
import random
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.records import Chunk, Footer, Metadata
from mcap.stream_reader import StreamReader, breakup_chunk

from ogamus.core import OgamusError, StepRecord
from recorder import EpisodeReader, EpisodeWriter, recover
from recorder import topics as T
from recorder.cli import inspect_recording
from replay.runner import ReplayOptions, replay_recording
from replay.testing import record_live

pytestmark = pytest.mark.slow  # the commands run as subprocesses over a corpus of files

STEPS = 12
REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Damaged:
    name: str
    data: bytes
    intact: frozenset[int]  # steps whose bytes are untouched and readable before any damage: must come back
    error_ok: bool = False  # the damage may leave nothing usable (our error is then the right answer)


@dataclass(frozen=True)
class Layout:
    """Where the records of the source file lie: (start, end, steps in it) per chunk; end of the header part."""

    chunks: tuple[tuple[int, int, frozenset[int]], ...]
    metadata_end: int  # offset after the last metadata record before the first chunk
    records: tuple[tuple[int, int], ...]  # every record's span


def layout_of(data: bytes) -> Layout:
    stream = io.BytesIO(data)
    chunks: list[tuple[int, int, frozenset[int]]] = []
    records: list[tuple[int, int]] = []
    metadata_end = 0
    reader = StreamReader(stream, emit_chunks=True).records
    while True:
        start = stream.tell()
        try:
            record = next(reader)
        except (StopIteration, EndOfFile):  # a live file ends without a footer
            break
        records.append((start, stream.tell()))
        if isinstance(record, Chunk):
            steps = frozenset(r.sequence for r in breakup_chunk(record) if hasattr(r, "sequence"))
            chunks.append((start, stream.tell(), steps))
        elif isinstance(record, Metadata) and not chunks:
            metadata_end = stream.tell()
        if isinstance(record, Footer):
            break
    return Layout(tuple(chunks), metadata_end, tuple(records))


def steps_before(layout: Layout, offset: int) -> frozenset[int]:
    """Steps all of whose chunks end at or before ``offset`` and come before any chunk that does not."""
    if offset < layout.metadata_end:
        return frozenset()
    done: set[int] = set()
    for _, end, steps in layout.chunks:
        if end > offset:
            break
        done |= steps
    return frozenset(done)


def corpus(finished: bytes, live: list[tuple[bytes, int]], rng: random.Random) -> Iterator[Damaged]:
    """>= 100 damaged files. ``live`` holds (bytes, steps flushed) of a file taken while its writer was open."""
    layout = layout_of(finished)
    size = len(finished)
    for i in range(40):  # truncated at random offsets (anywhere, including the header and the summary)
        cut = rng.randrange(0, size)
        yield Damaged(f"cut-{i}-at-{cut}", finished[:cut], steps_before(layout, cut),
                      error_ok=cut < layout.metadata_end)
    for i, (data, flushed) in enumerate(live):  # a file still being written, and cuts of it
        yield Damaged(f"live-{i}-{flushed}-steps", data, frozenset(range(flushed)))
        cut = rng.randint(min(layout.metadata_end, len(data)), len(data))
        yield Damaged(f"live-{i}-cut-{cut}", data[:cut], steps_before(layout_of(data), cut))
    for i in range(30):  # bytes flipped in a chunk of 1-64 bytes somewhere
        start = rng.randrange(0, size - 1)
        end = min(size, start + rng.randint(1, 64))
        data = bytearray(finished)
        for k in range(start, end):
            data[k] ^= rng.randint(1, 255)
        yield Damaged(f"flip-{i}-{start}-{end}", bytes(data), steps_before(layout, start),
                      error_ok=start < layout.metadata_end)
    chunk_records = [k for k, (a, _) in enumerate(layout.records) if any(a == c[0] for c in layout.chunks)]
    for i in range(15):  # whole records dropped: a step's chunk, or any other record
        k = rng.choice(chunk_records) if i % 2 == 0 else rng.randrange(1, len(layout.records))
        a, b = layout.records[k]
        yield Damaged(f"drop-{i}-record-{k}", finished[:a] + finished[b:], steps_before(layout, a),
                      error_ok=a < layout.metadata_end)
    yield Damaged("empty", b"", frozenset(), error_ok=True)
    yield Damaged("magic-only", finished[:8], frozenset(), error_ok=True)
    yield Damaged("not-mcap", b"PK\x03\x04 a zip file, not a recording" * 20, frozenset(), error_ok=True)
    yield Damaged("header-only", finished[:layout.metadata_end], frozenset())
    for name, old, new in (("future-major", b'"version": "1.0"', b'"version": "9.0"'),
                           ("wrong-format-record", T.METADATA_FORMAT.encode(), b"other.format!"),
                           ("schema-renamed", T.SCHEMA_BELIEF.encode(), b"ogamus.Belie?")):
        yield Damaged(f"schema-{name}", finished.replace(old, new), frozenset(), error_ok=True)


@pytest.fixture(scope="module")
def source(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[StepRecord]]:
    path = tmp_path_factory.mktemp("source") / "gt-gt.mcap"
    return path, record_live(path, "gt", "gt", steps=STEPS, seed=1)


@pytest.fixture(scope="module")
def live_copies(source: tuple[Path, list[StepRecord]], tmp_path_factory: pytest.TempPathFactory
                ) -> list[tuple[bytes, int]]:
    """Snapshots of a file while its writer is still open, after 0, 1, 5 and 11 steps; also read in place."""
    path, records = source
    info = EpisodeReader(path).info
    live = tmp_path_factory.mktemp("live") / "writing.mcap"
    copies = []
    with EpisodeWriter(live, info) as writer:
        for flushed in range(STEPS):
            if flushed in (0, 1, 5, 11):
                writer.sync()  # steps are written beside the caller: the last one may still be in flight
                copies.append((live.read_bytes(), flushed))
                reader = EpisodeReader(live)  # the file as it is being written
                assert [s.step for s in reader] == list(range(flushed)) and reader.recovered
            writer.write_step(records[flushed])
    return copies


def same_step(got: StepRecord, want: StepRecord) -> None:
    assert got.step == want.step and got.belief == want.belief and got.detections == want.detections
    assert got.action == want.action and got.result == want.result and got.plan == want.plan
    np.testing.assert_array_equal(got.observation.depth, want.observation.depth)
    assert got.observation.rgb.shape == want.observation.rgb.shape


@pytest.mark.slow  # a corpus of 100 damaged files
def test_damaged_recordings_never_crash_inspect_replay_or_view(
    source: tuple[Path, list[StepRecord]], live_copies: list[tuple[bytes, int]], tmp_path: Path
) -> None:
    from replay.rerun_export import export_rrd

    path, records = source
    files = list(corpus(path.read_bytes(), live_copies, random.Random(8)))
    assert len(files) >= 100
    tally = {"files": len(files), "readable": 0, "refused": 0, "steps_recovered": 0, "steps_lost": 0}
    for index, damaged in enumerate(files):
        target = tmp_path / f"{damaged.name}.mcap"
        target.write_bytes(damaged.data)
        try:
            reader = EpisodeReader(target)
            got = list(reader)
            problems = reader.problems
            summary = inspect_recording(target, check=index % 3 == 0)  # the deep check validates every message
        except OgamusError as exc:
            assert damaged.error_ok or not damaged.intact, f"{damaged.name}: {exc}"
            assert str(exc), damaged.name
            tally["refused"] += 1
            continue
        tally["readable"] += 1
        steps = {s.step for s in got}
        assert damaged.intact <= steps, (damaged.name, sorted(damaged.intact - steps), problems)
        for step in got:
            same_step(step, records[step.step])
        lost = STEPS - len(steps)
        tally["steps_recovered"] += len(steps)
        tally["steps_lost"] += lost
        if lost:  # say what was lost
            assert problems, damaged.name
            assert summary["problems"] or (not summary["recovered"] and index % 3), damaged.name
        assert summary["steps"] >= len(steps) or reader.recovered, damaged.name
        if index % 3:
            continue  # replay, view and recover run on every third file: the reader is what they share
        for run, out in ((lambda src, dst: replay_recording(src, dst, ReplayOptions()), "replayed.mcap"),
                         (export_rrd, "view.rrd"), (recover, "recovered.mcap")):
            try:
                outcome = run(target, tmp_path / out)
            except OgamusError as exc:
                assert str(exc), damaged.name
                continue
            if hasattr(outcome, "steps_written"):
                assert outcome.steps_written == len(steps), damaged.name
                if lost:
                    assert outcome.problems, damaged.name
    assert tally["readable"] > 0.7 * tally["files"], tally


def test_a_wrong_payload_is_our_error_naming_the_step(source: tuple[Path, list[StepRecord]], tmp_path: Path) -> None:
    path, records = source
    bad = tmp_path / "wrong-payload.mcap"
    info = EpisodeReader(path).info
    with EpisodeWriter(bad, info) as writer:
        for record in records[:3]:
            writer.write_step(record)
        writer.finish(EpisodeReader(path).result)  # type: ignore[arg-type]
    # copy it message by message with a /belief payload the schema does not allow
    from recorder.recovery import scan
    from recorder.writer import DEFAULT_CHUNK_SIZE, McapSink

    found = scan(bad)
    out = tmp_path / "wrong-belief.mcap"
    with open(out, "wb") as stream:
        sink = McapSink(stream, DEFAULT_CHUNK_SIZE)
        sink.start()
        for m in found.metadata:
            sink.metadata(m.name, m.metadata)
        for message in found.messages:
            channel = found.channels[message.channel_id]
            schema = found.schemas[channel.schema_id]
            data = b'{"belief": {"objects": 3}}' if channel.topic == T.TOPIC_BELIEF else message.data
            cid = sink.channel(channel.topic, schema.name, schema.encoding, schema.data, channel.message_encoding,
                               channel.metadata)
            sink.add(cid, message.log_time, data, message.sequence)
            if channel.topic == T.TOPIC_ACTION:
                sink.end_step()
        sink.finish()
    with pytest.raises(OgamusError, match="step 0"):
        list(EpisodeReader(out))
    problems = inspect_recording(out, check=True)["problems"]
    assert any(T.TOPIC_BELIEF in p for p in problems) and any("do not assemble" in p for p in problems)
    with pytest.raises(OgamusError, match="step 0"):
        replay_recording(out, tmp_path / "r.mcap", ReplayOptions())


@pytest.mark.parametrize("command", [["inspect", "{f}", "--check", "--json"], ["replay", "{f}", "--out", "{o}"],
                                     ["view", "{f}", "--rrd", "{o}.rrd"], ["inspect", "{f}", "--recover", "{o}"]])
def test_the_commands_report_damage_in_one_line_and_exit_cleanly(
    source: tuple[Path, list[StepRecord]], tmp_path: Path, command: list[str]
) -> None:
    path, _ = source
    data = path.read_bytes()
    flipped = data[:3000] + bytes(b ^ 0x5A for b in data[3000:3200]) + data[3200:]
    cases = {"cut": data[: len(data) // 2], "empty": b"", "flipped": flipped}
    for name, payload in cases.items():
        target = tmp_path / f"{name}.mcap"
        target.write_bytes(payload)
        args = [a.format(f=target, o=tmp_path / f"{name}-out") for a in command]
        run = subprocess.run([sys.executable, "-m", "ogamus.cli", *args], cwd=REPO, capture_output=True, text=True,
                             timeout=120)
        assert run.returncode in (0, 1), (name, run.stderr)
        assert "Traceback" not in run.stderr, (name, run.stderr)
        if run.returncode == 1:
            assert run.stderr.strip().startswith(f"ogamus {command[0]}: error:"), run.stderr
            assert len(run.stderr.strip().splitlines()) <= 3, run.stderr
