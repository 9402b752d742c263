"""Small suites for the evaluation-harness tests, written into a test's tmp_path."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

TASKS_DIR = Path(__file__).resolve().parents[2] / "datasets" / "tasks"

ROWS: list[dict[str, Any]] = [
    {"name": "random", "label": "uniform random actions", "agent": "random"},
    {"name": "noisy-gt", "detector": "noisy-gt", "predictor": "geometric"},
    {"name": "gt", "label": "ground truth", "detector": "gt", "predictor": "gt"},
]


def suite_data(**overrides: Any) -> dict[str, Any]:
    """A valid suite: open and objnav, two episodes each, 15 steps, rows random / noisy-gt / gt."""
    data: dict[str, Any] = {
        "format": "ogamus.suite", "version": 1, "name": "tiny", "split": "test",
        "settings": {"episodes": 2, "max_steps": 15, "seed": 0},
        "tasks": [{"name": "open", "file": str(TASKS_DIR / "{split}_open.json")},
                  {"name": "objnav", "file": str(TASKS_DIR / "{split}_objnav.json")}],
        "rows": [dict(r) for r in ROWS],
        "reference": [{"task": "objnav", "row": "random", "label": "paper random", "source": "Table 2",
                       "values": {"success_robothor": 0.0172, "spl": 0.0133}},
                      {"task": "objnav", "row": None, "label": "paper DD-PPO", "source": "Table 2",
                       "values": {"success_robothor": 0.3511, "spl": 0.1737}},
                      {"task": "open", "row": "gt", "label": "paper C_GT", "source": "Table 1",
                       "values": {"success": 0.87, "dts": 0.25, "P_Y": 0.81}}],
    }
    data.update(overrides)
    return data


def write_suite(directory: Path, name: str = "tiny.json", **overrides: Any) -> Path:
    path = directory / name
    path.write_text(json.dumps(suite_data(**overrides)), encoding="utf-8")
    return path

