"""``ogamus inspect`` and ``ogamus bench record`` (shape of the output, never timings)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
from recorder_helpers import Episode

from ogamus.cli import main
from recorder import topics as T
from recorder.bench import bench_record


def test_inspect_json_of_a_finished_recording(recording: Path, episode: Episode,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(recording), "--json", "--check"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "finished" and report["steps"] == len(episode.records)
    assert report["problems"] == []
    assert report["topics"][T.TOPIC_RGB] == {"schema": T.SCHEMA_COMPRESSED_IMAGE, "messages": len(episode.records)}
    assert report["result"] == episode.result.to_dict()
    assert report["episode"]["goal"] == episode.info.spec.goal
    assert report["plugins"]["detector"] == "gt"
    assert T.METADATA_FORMAT in report["metadata"]


def test_inspect_text_and_recovery_of_a_truncated_file(recording: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    data = recording.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["inspect", str(cut)]) == 0
    text = capsys.readouterr().out
    assert "status incomplete (recovered" in text and "no footer" in text and "result: none recorded" in text
    assert main(["inspect", str(cut), "--json", "--recover"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["recovered"] and report["problems"]
    assert report["recovery"]["steps_recovered"] == report["steps"] > 0
    assert Path(report["recovery"]["output"]).is_file()


def test_inspect_of_a_missing_file_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(tmp_path / "nothing.mcap")]) == 1
    assert "no such recording" in capsys.readouterr().err


def test_bench_record_reports_size_and_time() -> None:
    result = bench_record(argparse.Namespace(steps=3, layout=None, seed=1))
    assert result["steps"] == 3 and result["image"] == "224x224" and result["frames"] == "synthetic"
    assert result["bytes_per_step"] * 3 == pytest.approx(result["file_bytes"], abs=3)
    assert result["ms_per_step"] > 0
    assert set(result["uncompressed_bytes_per_step_by_topic"]) >= {T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_ACTION}
