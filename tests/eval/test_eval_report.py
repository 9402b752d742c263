import json
from pathlib import Path

import pytest
from eval_helpers import write_suite

from ogamus.core.types import EpisodeResult
from ogamus.eval.metrics import wilson_interval
from ogamus.eval.pool import JobOutcome, RunSummary
from ogamus.eval.report import COLUMNS, PLOT_LENGTH, PLOT_SUCCESS, ROBOTHOR_COLUMN, build_report, write_report
from ogamus.eval.suite import Suite, load_suite

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def synthetic_summary(suite: Suite) -> RunSummary:
    """Made-up results: episode i of a row succeeds when i is even; gt always succeeds; one gt job raised."""
    outcomes: dict[str, JobOutcome] = {}
    errors: dict[str, JobOutcome] = {}
    jobs = suite.jobs()
    for i, job in enumerate(jobs):
        success = job.row.name == "gt" or i % 2 == 0
        result = EpisodeResult(
            episode=job.spec.episode, task=job.task, success=success, steps=5 + i,
            reason="stop" if success else "budget",
            path_length=1.0 + i, shortest_path=1.0, spl=0.5 if success else 0.0, soft_spl=0.25 + 0.01 * i,
            dts=0.0 if success else (-1.0 if i == 1 else 2.0), planner_calls=i,
            metrics={"P_C": 0.9, "R_C": 0.8, "P_Y": 0.7, "R_Y": 0.6, "success_robothor": float(success)},
        )
        perceives = job.row.agent != "random"
        outcome = JobOutcome(job.key, job.fingerprint, job.row.name, job.task, job.spec.episode, result,
                             perceives=perceives, worker="0")
        outcomes[job.key] = outcome
    raised = jobs[-1]
    del outcomes[raised.key]
    errors[raised.key] = JobOutcome(raised.key, raised.fingerprint, raised.row.name, raised.task,
                                    raised.spec.episode, None, error="Traceback ...\nRuntimeError: boom", worker="1")
    return RunSummary(jobs, outcomes, errors, ran=len(jobs), reused=0, wall_seconds=10.0, backend="test", workers=2)


@pytest.fixture
def suite(tmp_path: Path) -> Suite:
    rows = [{"name": "random", "agent": "random"}, {"name": "noisy-gt", "detector": "noisy-gt"},
            {"name": "later", "detector": "not-registered-yet", "optional": True}, {"name": "gt"}]
    return load_suite(write_suite(tmp_path, rows=rows))


def test_report_has_every_task_row_and_column(suite: Suite, tmp_path: Path) -> None:
    summary = synthetic_summary(suite)
    report, files = write_report(suite, summary, tmp_path / "out", plots=False)
    text = files.markdown.read_text()
    assert json.loads(files.json.read_text()) == json.loads(json.dumps(report))
    for task in suite.tasks:
        section = text.split(f"## Task `{task.name}`")[1].split("\n## ")[0]
        header = next(line for line in section.splitlines() if line.startswith("| row |"))
        for column in COLUMNS:
            assert column.title in header
        for row in suite.rows_for(task.name):
            assert f"| **{row.name}** |" in section
        for entry in suite.reference:
            if entry.task == task.name:
                assert entry.label in section
    objnav = text.split("## Task `objnav`")[1]
    assert ROBOTHOR_COLUMN.title in objnav.splitlines()[4]  # Table 2 gives the RoboTHOR-rule success
    assert "n/a" in text  # the random agent has no grounding metrics
    assert "**later**" in text and "not-registered-yet" in text  # the skipped optional row is explained
    assert "RuntimeError: boom" in text
    for name in ("random", "noisy-gt", "gt"):
        assert f"| **{name}** |" in text.split("## Overview")[1].split("## Task")[0]


def test_report_numbers_follow_the_results(suite: Suite, tmp_path: Path) -> None:
    summary = synthetic_summary(suite)
    report = build_report(suite, summary)
    for task in report["tasks"]:
        for row in task["rows"]:
            mine = [o.result for o in summary.outcomes.values()
                    if o.result is not None and o.row == row["row"] and o.task == task["task"]]
            wins = sum(r.success for r in mine)
            assert row["episodes"] == len(mine) and row["successes"] == wins
            assert row["success_ci95"] == list(wilson_interval(wins, len(mine)))
            assert row["episode_lengths"] == [r.steps for r in mine]
            defined = [r.dts for r in mine if r.dts >= 0]
            assert row["dts_undefined"] == len(mine) - len(defined)
            assert row["dts"] == pytest.approx(sum(defined) / len(defined))
            if len(mine) >= 2:
                lo, hi = row["spl_ci95"]
                assert 0.0 <= lo <= row["spl"] <= hi <= 1.0
            else:
                assert row["spl_ci95"] is None
            if row["row"] == "random":
                assert row["P_C"] is None and row["perceives"] is False
            else:
                assert row["P_C"] == pytest.approx(0.9)
            assert row["planned"] >= row["episodes"]
    gt_open = next(r for r in report["tasks"][0]["rows"] if r["row"] == "gt")
    assert gt_open["success"] == 1.0
    assert report["errors"][0]["error"] == "RuntimeError: boom"


def test_plots_are_written_as_png(suite: Suite, tmp_path: Path) -> None:
    report, files = write_report(suite, synthetic_summary(suite), tmp_path / "out", tmp_path / "md" / "r.md")
    assert [p.name for p in files.plots] == [PLOT_SUCCESS, PLOT_LENGTH]
    for png in files.plots:
        assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 10_000
    text = files.markdown.read_text()
    assert f"](../out/{PLOT_SUCCESS})" in text  # links relative to the markdown file
    assert report["plots"] == [str(p) for p in files.plots]
