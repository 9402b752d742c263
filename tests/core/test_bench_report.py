"""``ogamus bench --save`` and ``ogamus bench-report``: the README's benchmark table comes from saved JSON."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ogamus.bench import TABLE_BEGIN, TABLE_END
from ogamus.cli import main


def _saved(tmp_path: Path, name: str, headline: list[dict[str, object]]) -> Path:
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"target": name, "command": f"ogamus bench {name}", "date": "2026-12-18",
                                "cpus": 2, "result": {"headline": headline, "other": 1}}))
    return path


def test_the_report_puts_every_headline_between_the_markers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sim = _saved(tmp_path, "sim", [{"what": "simulator step, kitchen", "measured": 1.1, "unit": "x floor",
                                    "floor": "20 ms pybullet camera call", "target": 1.25, "met": True}])
    record = _saved(tmp_path, "record", [{"what": "recording overhead", "measured": 0.07, "spread": 0.02,
                                          "unit": "ratio", "reference": "plain", "target": 0.05, "met": False}])
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\nbefore\n{TABLE_BEGIN}\nold table\n{TABLE_END}\nafter\n")
    assert main(["bench-report", str(sim), str(record), "--update", str(readme)]) == 0
    text = readme.read_text()
    assert "old table" not in text and text.startswith("# Title\n\nbefore\n") and text.endswith(f"{TABLE_END}\nafter\n")
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert rows == ["| `sim`: simulator step, kitchen | 1.1 x floor | 20 ms pybullet camera call | 1.25 | yes |",
                    "| `record`: recording overhead | 0.07 ± 0.02 ratio | plain | 0.05 | no |"]
    assert main(["bench-report", str(sim)]) == 0
    assert "| `sim`: simulator step, kitchen |" in capsys.readouterr().out


def test_the_report_refuses_what_bench_did_not_write(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps([1, 2]))
    assert main(["bench-report", str(wrong)]) == 1
    assert "expected the JSON 'ogamus bench TARGET --save' writes" in capsys.readouterr().err
    readme = tmp_path / "README.md"
    readme.write_text("no markers")
    assert main(["bench-report", str(_saved(tmp_path, "sim", [])), "--update", str(readme)]) == 1
    assert "no <!-- bench-table:begin -->" in capsys.readouterr().err


def test_bench_save_writes_the_result_with_its_command(tmp_path: Path) -> None:
    out = tmp_path / "bench" / "sim.json"
    assert main(["bench", "sim", "--steps", "3", "--layout", "bathroom", "--save", str(out)]) == 0
    saved = json.loads(out.read_text())
    assert saved["command"] == "ogamus bench sim --steps 3 --layout bathroom" and saved["target"] == "sim"
    assert saved["result"]["headline"][0]["what"].startswith("simulator step, bathroom")
