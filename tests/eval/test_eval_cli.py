import json
from pathlib import Path

import pytest
from eval_helpers import write_suite

from ogamus.cli import main


def test_eval_command_runs_a_suite_and_writes_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = write_suite(tmp_path)
    out = tmp_path / "out"
    args = ["eval", "--suite", str(suite), "--episodes", "1", "--max-steps", "6", "--rows", "random,gt",
            "--tasks", "objnav", "--workers", "1", "--out-dir", str(out), "--no-plots", "--json"]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert [t["task"] for t in report["tasks"]] == ["objnav"]
    assert [r["row"] for r in report["tasks"][0]["rows"]] == ["random", "gt"]
    assert report["run"]["ran"] == 2 and report["run"]["backend"] == "in-process"
    assert (out / "report.md").is_file() and (out / "report.json").is_file()
    assert len((out / "results.jsonl").read_text().splitlines()) == 2

    assert main([*args[:-1], "--check"]) == 0  # nothing left to do
    assert "0 to run" in capsys.readouterr().out


def test_eval_command_reports_every_suite_problem_at_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = write_suite(tmp_path, rows=[{"name": "a", "detector": "nope"}, {"name": "b", "predictor": 3}], reference=[])
    assert main(["eval", "--suite", str(suite), "--check"]) == 1
    err = capsys.readouterr().err
    assert "2 problem(s)" in err and "'nope' is not registered" in err and "'predictor' must be a non-empty" in err


def test_shipped_smoke_suite_plans(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["eval", "--suite", "smoke", "--check", "--out-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "suite smoke" in out and "objnav" in out
