"""The sim's commands through the real ``ogamus`` dispatcher: view, tasks generate/check, bench."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import pytest

from ogamus.cli import main
from ogamus.sim.bench import bench_sim
from ogamus.sim.tasks import load_tasks


def test_sim_view_writes_a_readable_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "view.png"
    assert main(["sim", "view", "--layout", "bathroom", "--seed", "2", "--yaw", "90", "--out", str(out),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["out"] == str(out) and summary["objects"] > 20
    image = cv2.imread(str(out))
    assert image is not None and image.shape[0] >= 900 and image.shape[1] >= 1300
    assert image.std() > 20  # not a blank canvas


def test_tasks_generate_then_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "open.json"
    assert main(["tasks", "generate", "--task", "open", "--layout", "bedroom", "--layout", "kitchen",
                 "--seeds", "4-5", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    episodes = load_tasks(out)
    assert summary["episodes"] == len(episodes) == 4
    assert {e.scene.layout for e in episodes} == {"bedroom", "kitchen"}
    assert main(["tasks", "check", str(out)]) == 0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([{"episode": 1}]))
    assert main(["tasks", "check", str(bad), "--json"]) == 1
    capsys.readouterr()
    assert main(["tasks", "generate", "--task", "open", "--layout", "kitchen", "--seeds", "x", "--out",
                 str(out)]) == 1  # an OgamusError is reported, not raised
    assert "seeds must look like" in capsys.readouterr().err


def test_bench_sim_reports_per_layout() -> None:
    result = bench_sim(argparse.Namespace(steps=4, layout=["bathroom"], seed=1))
    row = result["layouts"]["bathroom"]
    assert set(row) >= {"median_ms", "p90_ms", "objects", "bodies", "floor_median_ms", "ratio_to_floor"}
    assert row["floor_median_ms"] > 0
    assert row["ratio_to_floor"] == pytest.approx(row["median_ms"] / row["floor_median_ms"], rel=0.01)
    (headline,) = result["headline"]
    assert headline["measured"] == row["ratio_to_floor"] and headline["target"] == 1.25
    assert row["objects"] > 20 and row["median_ms"] > 0


def test_bench_json_on_stdout_is_clean(capfd: pytest.CaptureFixture[str]) -> None:
    """pybullet prints on connect at the C level; none of it may reach the JSON."""
    assert main(["bench", "sim", "--json", "--steps", "2", "--layout", "bedroom"]) == 0
    data = json.loads(capfd.readouterr().out)
    assert data["layouts"]["bedroom"]["objects"] > 20
