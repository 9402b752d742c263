"""SIGKILL at random moments during ``ogamus run --record`` and ``ogamus eval``, then the same command again.

After the kill: the manifest is valid JSON, every episode it calls finished has a complete file, the one
that was running recovers to its last flushed step (steps 0..n-1, nothing else), and a re-run finishes the
rest without running the finished episodes again.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from ogamus.core import OgamusError
from recorder import EpisodeReader, recover
from recorder import topics as T

pytestmark = pytest.mark.slow  # subprocess kills

REPO = Path(__file__).resolve().parents[2]
EPISODES = 3
MAX_STEPS = 12


def episode(name: str) -> dict[str, Any]:
    return {"episode": name, "task": "open", "scene": {"layout": "living_room", "seed": 2000},
            "goal": "(exists (?o - box) (open ?o))", "domain": "open_close",
            "agent_position": {"x": 3.375, "y": 2.525, "z": 0.0}, "agent_rotation": {"x": 0, "y": 0, "z": 90.0},
            "max_steps": MAX_STEPS}


def task_file(directory: Path) -> Path:
    path = directory / "tasks.json"
    path.write_text(json.dumps([episode(f"k{i}") for i in range(EPISODES)]), encoding="utf-8")
    return path


def ogamus(*args: str) -> list[str]:
    return [sys.executable, "-m", "ogamus.cli", *args]


def kill_when(command: list[str], ready: Any, delay: float) -> None:
    """Start ``command``, wait until ``ready()`` holds (or the process ends), then ``delay`` s more, then SIGKILL."""
    process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while not ready() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(delay)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=30)


def manifest_steps(directory: Path) -> int:
    """Steps recorded so far according to the live files (0 while nothing is written)."""
    try:
        return sum(len(EpisodeReader(p)) for p in directory.glob("*.mcap"))
    except (OgamusError, OSError):  # a file being created while we look: not ready yet
        return 0


def check_recordings(directory: Path) -> dict[str, int]:
    """The invariants after a kill; returns what was found (finished, interrupted, recovered steps)."""
    manifests = list(directory.rglob(T.MANIFEST_NAME))
    found = {"finished": 0, "interrupted": 0, "recovered_steps": 0}
    for manifest in manifests:
        entries = json.loads(manifest.read_text(encoding="utf-8"))["episodes"]  # valid JSON at every moment
        for entry in entries:
            reader = EpisodeReader(manifest.parent / entry["file"])
            if entry["status"] == T.STATUS_FINISHED:
                assert not reader.recovered and reader.problems == [], entry
                assert reader.status == T.STATUS_FINISHED and reader.result is not None
                assert len(reader) == reader.result.steps == entry["steps"]
                found["finished"] += 1
                continue
            assert entry["status"] == T.STATUS_RUNNING, entry  # killed: nothing could mark it otherwise
            steps = [s.step for s in reader]
            assert steps == list(range(len(steps))), steps  # the flushed prefix, whole steps only
            report = recover(manifest.parent / entry["file"], manifest.parent / "recovered.mcap")
            assert report.steps_recovered == len(steps) and not report.result_recovered
            assert [s.step for s in EpisodeReader(report.output)] == steps
            (manifest.parent / "recovered.mcap").unlink()
            found["interrupted"] += 1
            found["recovered_steps"] += len(steps)
    return found


@pytest.mark.parametrize("trial", range(3))
def test_sigkill_during_run_record_then_rerun_resumes(tmp_path: Path, trial: int) -> None:
    rng = random.Random(trial)
    tasks, record = task_file(tmp_path), tmp_path / "rec"
    command = ogamus("run", "--tasks", str(tasks), "--record", str(record), "--json")
    target = rng.randint(1, (EPISODES - 1) * MAX_STEPS)  # kill once this many steps are on disk (+ up to 0.1 s)
    kill_when(command, lambda: manifest_steps(record) >= target, rng.uniform(0.0, 0.1))
    found = check_recordings(record)
    assert found["finished"] < EPISODES, "killed too late: the run had finished"
    finished_before = {p.name: p.read_bytes() for p in record.glob("*.mcap")
                       if EpisodeReader(p).status == T.STATUS_FINISHED}
    assert found["finished"] == len(finished_before)

    rerun = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    report = json.loads(rerun.stdout)
    assert len(report["episodes"]) == EPISODES
    assert sorted(report["reused"]) == sorted(EpisodeReader(record / n).info.spec.episode for n in finished_before)
    for name, data in finished_before.items():
        assert (record / name).read_bytes() == data  # not run again
    after = check_recordings(record)
    assert after == {"finished": EPISODES, "interrupted": 0, "recovered_steps": 0}


def suite(directory: Path, tasks: Path) -> Path:
    path = directory / "suite.json"
    path.write_text(json.dumps({
        "format": "ogamus.suite", "version": 1, "name": "kill", "split": "test",
        "settings": {"episodes": EPISODES, "max_steps": MAX_STEPS, "seed": 0},
        "tasks": [{"name": "open", "file": str(tasks)}],
        "rows": [{"name": "gt", "detector": "gt", "predictor": "gt"}],
    }), encoding="utf-8")
    return path


def result_lines(out: Path) -> list[dict[str, Any]]:
    path = out / "results.jsonl"
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    complete = text if text.endswith("\n") else text[: text.rfind("\n") + 1]
    return [json.loads(line) for line in complete.splitlines() if line.strip()]


@pytest.mark.parametrize("trial", range(2))
def test_sigkill_during_eval_then_rerun_resumes(tmp_path: Path, trial: int) -> None:
    rng = random.Random(100 + trial)
    tasks = task_file(tmp_path)
    out, record = tmp_path / "out", tmp_path / "rec"
    command = ogamus("eval", "--suite", str(suite(tmp_path, tasks)), "--workers", "1", "--record", str(record),
                     "--out-dir", str(out), "--no-plots", "--json")
    wanted = rng.randint(0, EPISODES - 1)  # kill after this many episodes are in results.jsonl
    kill_when(command, lambda: len(result_lines(out)) >= wanted and manifest_steps_deep(record) > 0,
              rng.uniform(0.0, 0.3))
    before = result_lines(out)
    assert len(before) < EPISODES, "killed too late: the evaluation had finished"
    assert len({line["key"] for line in before}) == len(before)
    found = check_recordings(record)
    assert found["finished"] >= len(before)  # a result line is written after its recording is finished

    rerun = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    after = result_lines(out)
    assert len(after) == EPISODES and after[: len(before)] == before  # kept, not run again
    assert len({line["key"] for line in after}) == EPISODES
    assert check_recordings(record)["interrupted"] == 0


def manifest_steps_deep(directory: Path) -> int:
    return sum(manifest_steps(folder) for folder in directory.rglob("worker-*"))
