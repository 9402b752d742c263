"""Crash safety: a killed writer leaves every flushed step readable; interrupts finish the file."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from recorder_helpers import Episode, assert_same_step

from recorder import DamagedRecordingError, EpisodeReader, EpisodeRecorder, EpisodeWriter, recover
from recorder import topics as T

REPO = Path(__file__).resolve().parents[2]

WRITER_SCRIPT = textwrap.dedent("""
    import signal, sys, time
    from recorder import EpisodeRecorder
    from recorder.synthetic import synthetic_info, synthetic_steps

    # a shell's background job may start us with SIGINT ignored; a user's Ctrl-C is what we test
    signal.signal(signal.SIGINT, signal.default_int_handler)

    directory, steps, use_with = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "with"
    wait = len(sys.argv) < 5 or sys.argv[4] == "sync"
    info = synthetic_info(seed=3)
    records = list(synthetic_steps(10, seed=3))

    def run(recorder):
        recorder.on_episode_start(info)
        for record in records[:steps]:
            recorder.on_step(record)
        if wait:  # steps are written beside the caller; without this the last may still be in flight
            recorder.sync()
        print("flushed", flush=True)
        time.sleep(60)

    if use_with:
        with EpisodeRecorder(directory, run_config={"test": True}) as recorder:
            run(recorder)
    else:
        run(EpisodeRecorder(directory, run_config={"test": True}))
""")


def _start_writer(tmp_path: Path, steps: int, mode: str, wait: str = "sync") -> subprocess.Popen[str]:
    script = tmp_path / "writer.py"
    script.write_text(WRITER_SCRIPT)
    process = subprocess.Popen([sys.executable, str(script), str(tmp_path / "run"), str(steps), mode, wait], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout is not None
    line = process.stdout.readline()
    if line.strip() != "flushed":
        process.kill()
        pytest.fail(f"writer did not start: {line!r} {process.communicate()[1]}")
    return process


def test_sigkill_leaves_every_flushed_step_readable(tmp_path: Path, episode: Episode) -> None:
    process = _start_writer(tmp_path, 6, "plain")
    os.kill(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    path = tmp_path / "run" / "on-ep0.mcap"
    manifest = json.loads((tmp_path / "run" / T.MANIFEST_NAME).read_text())
    assert [e["status"] for e in manifest["episodes"]] == ["running"]

    reader = EpisodeReader(path)
    assert reader.recovered and reader.status == T.STATUS_INCOMPLETE
    assert any("no footer" in p for p in reader.problems)
    steps = list(reader)
    assert len(steps) == 6 and len(reader) == 6
    for got, want in zip(steps, episode.records, strict=False):
        assert_same_step(got, want)
    assert reader.info.spec == episode.info.spec and reader.result is None

    report = recover(path)
    assert report.output == path.with_name("on-ep0.recovered.mcap")
    assert (report.steps_recovered, report.first_step, report.last_step) == (6, 0, 5)
    assert not report.was_complete and not report.result_recovered and report.dropped_steps == ()
    assert "steps 0..5" in report.describe() and "summary" in report.describe()
    rewritten = EpisodeReader(report.output)
    assert not rewritten.recovered and rewritten.problems == []
    assert T.METADATA_RECOVERY in rewritten.metadata
    assert len(rewritten) == 6
    for got, want in zip(rewritten, episode.records, strict=False):
        assert_same_step(got, want)
    assert_same_step(rewritten.step(5), episode.records[5])


def test_sigkill_with_a_step_in_flight_loses_at_most_that_step(tmp_path: Path, episode: Episode) -> None:
    process = _start_writer(tmp_path, 6, "plain", wait="nosync")  # killed as soon as the last on_step returns
    os.kill(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    reader = EpisodeReader(tmp_path / "run" / "on-ep0.mcap")
    steps = list(reader)
    assert reader.recovered and len(steps) in (5, 6)
    assert [s.step for s in steps] == list(range(len(steps)))
    for got, want in zip(steps, episode.records, strict=False):
        assert_same_step(got, want)


def test_sigint_finishes_the_file_and_marks_the_episode_aborted(tmp_path: Path) -> None:
    process = _start_writer(tmp_path, 4, "with")
    os.kill(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert "KeyboardInterrupt" in stderr
    reader = EpisodeReader(tmp_path / "run" / "on-ep0.mcap")
    assert not reader.recovered and reader.problems == []
    assert reader.status == T.STATUS_ABORTED and len(reader) == 4
    assert reader.result is not None and reader.result.reason.startswith("aborted: KeyboardInterrupt")
    manifest = json.loads((tmp_path / "run" / T.MANIFEST_NAME).read_text())
    assert manifest["episodes"][0]["status"] == "aborted"


def test_exception_finishes_the_file_and_marks_the_episode_aborted(tmp_path: Path, episode: Episode) -> None:
    with pytest.raises(RuntimeError, match="boom"), EpisodeRecorder(tmp_path, run_config={}) as recorder:
        recorder.on_episode_start(episode.info)
        for record in episode.records[:3]:
            recorder.on_step(record)
        raise RuntimeError("boom")
    reader = EpisodeReader(tmp_path / "on-ep0.mcap")
    assert not reader.recovered and reader.status == T.STATUS_ABORTED
    assert reader.result is not None and reader.result.reason == "aborted: RuntimeError: boom"
    assert reader.result.steps == 3 and [s.step for s in reader] == [0, 1, 2]
    entry = json.loads((tmp_path / T.MANIFEST_NAME).read_text())["episodes"][0]
    assert entry["status"] == "aborted" and entry["abort_reason"] == "RuntimeError: boom"


def _crashed_copy(tmp_path: Path, episode: Episode, steps: int) -> tuple[bytes, list[int]]:
    """The bytes a killed writer leaves after ``steps`` steps, and the file size after each step."""
    path = tmp_path / "live.mcap"
    sizes = []
    with EpisodeWriter(path, episode.info) as writer:
        sizes.append(path.stat().st_size)
        for record in episode.records[:steps]:
            writer.write_step(record)
            writer.sync()  # the step is written beside the caller: wait for it before measuring the file
            sizes.append(path.stat().st_size)
        data = path.read_bytes()
    return data, sizes


def test_truncation_anywhere_keeps_the_whole_steps_before_it(tmp_path: Path, episode: Episode) -> None:
    data, sizes = _crashed_copy(tmp_path, episode, 5)
    cuts = []
    for complete in range(5):
        start, end = sizes[complete], sizes[complete + 1]
        # a step's chunk is most of its bytes: these cuts fall before, at the head of and inside it
        cuts += [(start, complete), (start + 30, complete), ((start + end) // 2, complete)]
    cuts.append((sizes[5], 5))
    for cut, expected in cuts:
        path = tmp_path / f"cut-{cut}.mcap"
        path.write_bytes(data[:cut])
        reader = EpisodeReader(path)
        assert reader.recovered and len(reader) == expected, cut
        got = list(reader)
        assert [s.step for s in got] == list(range(expected))
        if expected:
            assert_same_step(got[-1], episode.records[expected - 1])
        report = recover(path, tmp_path / "out.mcap")
        assert report.steps_recovered == expected and report.bytes_lost == cut - report.bytes_intact
        assert len(EpisodeReader(tmp_path / "out.mcap")) == expected


def test_a_damaged_chunk_is_skipped_and_the_steps_after_it_kept(tmp_path: Path, episode: Episode) -> None:
    data, sizes = _crashed_copy(tmp_path, episode, 4)
    damaged = bytearray(data)
    middle = (sizes[2] + sizes[3]) // 2  # inside step 2's chunk
    damaged[middle] ^= 0xFF
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(damaged))
    report = recover(path)
    assert report.steps_recovered == 3 and len(report.damaged_chunks) == 1 and "crc" in report.describe().lower()
    assert [s.step for s in EpisodeReader(report.output)] == [0, 1, 3]


def test_recover_in_place_and_on_complete_files(tmp_path: Path, recording: Path, episode: Episode) -> None:
    report = recover(recording, tmp_path / "copy.mcap")
    assert report.was_complete and report.result_recovered and report.steps_recovered == len(episode.records)
    assert EpisodeReader(tmp_path / "copy.mcap").result == episode.result
    data, sizes = _crashed_copy(tmp_path, episode, 3)
    path = tmp_path / "crashed.mcap"
    path.write_bytes(data[: (sizes[2] + sizes[3]) // 2])
    report = recover(path, path)
    assert report.output == path and report.steps_recovered == 2
    assert not EpisodeReader(path).recovered and len(EpisodeReader(path)) == 2


def test_killed_before_the_first_step(tmp_path: Path, episode: Episode) -> None:
    data, sizes = _crashed_copy(tmp_path, episode, 0)
    path = tmp_path / "empty.mcap"
    path.write_bytes(data[: sizes[0]])
    reader = EpisodeReader(path)
    assert reader.recovered and len(reader) == 0 and list(reader) == []
    assert reader.info.spec == episode.info.spec
    assert recover(path).steps_recovered == 0


def test_not_a_recording(tmp_path: Path) -> None:
    path = tmp_path / "junk.mcap"
    path.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(DamagedRecordingError, match="not a readable MCAP file"):
        recover(path)
    with pytest.raises(DamagedRecordingError):
        EpisodeReader(path).info  # noqa: B018


def test_a_step_cut_between_its_chunks_is_dropped_whole(tmp_path: Path, episode: Episode) -> None:
    path = tmp_path / "small-chunks.mcap"
    sizes = []
    with EpisodeWriter(path, episode.info, chunk_size=1024) as writer:  # big messages close chunks mid-step
        for record in episode.records[:3]:
            writer.write_step(record)
            writer.sync()  # the step is written beside the caller: wait for it before measuring the file
            sizes.append(path.stat().st_size)
        data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: (sizes[1] + sizes[2]) // 2])
    report = recover(cut)
    assert report.steps_recovered == 2 and report.dropped_steps == (2,) and report.dropped_messages > 0
    assert "partly written step(s) 2" in report.describe()
    reader = EpisodeReader(cut)
    assert [s.step for s in reader] == [0, 1] and any("dropped" in p for p in reader.problems)


def test_writer_left_without_finish_is_closed_with_no_result(tmp_path: Path, episode: Episode) -> None:
    path = tmp_path / "open.mcap"
    with EpisodeWriter(path, episode.info) as writer:
        writer.write_step(episode.records[0])
    assert writer.status == T.STATUS_INCOMPLETE
    reader = EpisodeReader(path)
    assert not reader.recovered and reader.result is None and reader.status == T.STATUS_INCOMPLETE
    assert len(reader) == 1
