"""``ogamus replay / view / plot`` from the command line."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from replay_fixtures import STEPS

from ogamus.cli import build_parser, main


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def test_the_commands_are_registered_and_light_at_import() -> None:
    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert {"replay", "view", "plot"} <= set(commands)
    code = ("import sys, replay.cli; heavy = [m for m in ('rerun', 'matplotlib', 'mcap', 'ogamus.perception') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_replay_prints_a_diff_for_people_and_json_for_scripts(gt_recording: Path, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", str(gt_recording), "--predictor", "geometric", "--out", str(tmp_path / "a.mcap")]) == 0
    text = capsys.readouterr().out
    assert "predictor gt -> geometric" in text and "precision / recall" in text and "viewing" in text
    assert main(["replay", str(gt_recording), "--predictor", "geometric", "--predictor-arg", "close_distance=0.5",
                 "--out", str(tmp_path), "--json"]) == 0  # an existing directory: the source's name inside
    report = json.loads(capsys.readouterr().out)
    assert report["output"] == str(tmp_path / gt_recording.name)
    assert report["diff"]["predictor"] == "geometric(close_distance=0.5)"
    assert len(report["diff"]["per_step"]) == STEPS and report["steps_written"] == STEPS


def test_view_writes_an_rrd_and_plot_a_png(gt_recording: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    rrd = tmp_path / "ep.rrd"
    assert main(["view", str(gt_recording), "--rrd", str(rrd), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["rrd"] == str(rrd) and report["bytes"] == rrd.stat().st_size > 0
    png = tmp_path / "ep.png"
    assert main(["plot", str(gt_recording), "--out", str(png), "--size", "1000x600"]) == 0
    assert png_size(png) == (1000, 600)
    assert main(["plot", str(gt_recording), "--out", str(png), "--size", "big"]) == 1
    with pytest.raises(SystemExit):
        main(["view", str(gt_recording)])  # one of --rrd / --spawn / --serve is required
