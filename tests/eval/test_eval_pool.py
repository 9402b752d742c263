import json
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest
from eval_helpers import ROWS, write_suite

from ogamus.core.errors import ConfigError
from ogamus.core.types import Detection, Observation
from ogamus.core.workers import InProcess, LocalPool, make_backend
from ogamus.eval.pool import EvalRunError, JobOutcome, ResultStore, plan, run_jobs
from ogamus.eval.suite import Job, load_suite

pytestmark = pytest.mark.slow  # worker processes and whole suites


class CountingBackend:
    """In-process backend that remembers which jobs it was asked to run."""

    name = "counting"
    workers = 1

    def __init__(self) -> None:
        self.ran: list[str] = []

    def run(self, jobs: Sequence[Job]) -> Iterator[JobOutcome]:
        self.ran.extend(job.key for job in jobs)
        yield from InProcess().run(jobs)


class ExplodingDetector:
    """A detector plug-in (``test_eval_pool:ExplodingDetector``) that fails on the third frame."""

    requires_ground_truth = False

    def detect(self, observation: Observation) -> list[Detection]:
        if observation.step >= 2:
            raise RuntimeError("detector exploded on purpose")
        return []


def results_by_key(outcomes: dict[str, JobOutcome]) -> dict[str, dict[str, object]]:
    return {k: o.result.to_dict() for k, o in outcomes.items() if o.result is not None}


def test_resume_skips_finished_episodes(tmp_path: Path) -> None:
    path = write_suite(tmp_path)
    out = tmp_path / "out"
    rows = ["random", "gt"]
    first = CountingBackend()
    summary = run_jobs(load_suite(path, episodes=1, rows=rows).jobs(), first, out, progress=False)
    assert len(first.ran) == 4 and summary.ran == 4 and summary.reused == 0 and not summary.errors
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 4 and {json.loads(line)["key"] for line in lines} == set(first.ran)

    second = CountingBackend()
    jobs = load_suite(path, episodes=2, rows=rows).jobs()
    summary = run_jobs(jobs, second, out, progress=False)
    assert len(second.ran) == 4 and not set(second.ran) & set(first.ran)
    assert summary.reused == 4 and len(summary.outcomes) == 8

    third = CountingBackend()
    summary = run_jobs(jobs, third, out, progress=False)
    assert third.ran == [] and summary.ran == 0 and summary.reused == 8

    # a run killed while writing leaves half a line: that one episode runs again, nothing else
    text = (out / "results.jsonl").read_text()
    cut = text.rstrip("\n").rfind("\n") + 1
    lost = json.loads(text[cut:])["key"]
    (out / "results.jsonl").write_text(text[: cut + 25])
    todo, reused, notes = plan(jobs, ResultStore(out))
    assert [j.key for j in todo] == [lost] and len(reused) == 7 and "incomplete last line" in notes[0]
    fourth = CountingBackend()
    run_jobs(jobs, fourth, out, progress=False)
    assert fourth.ran == [lost]
    assert len(ResultStore(out).load().outcomes) == 8


def test_stored_results_of_another_configuration_are_refused(tmp_path: Path) -> None:
    path = write_suite(tmp_path)
    out = tmp_path / "out"
    run_jobs(load_suite(path, episodes=1, rows=["random"], tasks=["open"]).jobs(), InProcess(), out, progress=False)
    changed = load_suite(path, episodes=1, rows=["random"], tasks=["open"], max_steps=9).jobs()
    with pytest.raises(ConfigError, match="another configuration") as caught:
        run_jobs(changed, InProcess(), out, progress=False)
    assert "choose another --out-dir, or delete" in str(caught.value) and "results.jsonl" in str(caught.value)


def test_stored_results_of_other_code_are_refused_saying_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import ogamus.eval.pool
    import ogamus.eval.suite

    path = write_suite(tmp_path)
    out = tmp_path / "out"
    jobs = load_suite(path, episodes=1, rows=["random"], tasks=["open"]).jobs()
    run_jobs(jobs, InProcess(), out, progress=False)
    made_by = ResultStore(out).load().outcomes[jobs[0].key].code_version
    assert made_by == ogamus.eval.pool.code_version()  # each line says which code made it
    for module in (ogamus.eval.pool, ogamus.eval.suite):
        monkeypatch.setattr(module, "code_version", lambda: "0.1.0+edited")
    with pytest.raises(ConfigError, match=r"made by other code") as caught:
        plan(jobs, ResultStore(out))
    text = str(caught.value)
    assert made_by in text and "this is 0.1.0+edited" in text and "choose another --out-dir, or delete" in text


@pytest.mark.slow  # spawned worker processes
def test_two_pool_workers_give_the_same_episodes_as_one(tmp_path: Path) -> None:
    from eval_plugin_helpers import ALIAS_DETECTOR

    rows = [*ROWS[:2], {"name": "alias", "detector": ALIAS_DETECTOR, "predictor": "gt"}]
    jobs = load_suite(write_suite(tmp_path, rows=rows, reference=[]), max_steps=8).jobs()
    assert all("eval_plugin_helpers" in j.plugins for j in jobs if j.row.name == "alias")  # registered on import
    alone = run_jobs(jobs, InProcess(), tmp_path / "one", progress=False)
    pooled = run_jobs(jobs, LocalPool(2), tmp_path / "two", progress=False)
    assert not alone.errors and not pooled.errors
    assert len(alone.outcomes) == len(jobs) == 12
    assert results_by_key(pooled.outcomes) == results_by_key(alone.outcomes)
    assert {o.worker for o in pooled.outcomes.values()} == {"0", "1"}  # both workers took jobs


def test_an_episode_that_raises_is_recorded_and_retried(tmp_path: Path) -> None:
    rows = [{"name": "boom", "detector": "test_eval_pool:ExplodingDetector", "predictor": "geometric"},
            {"name": "gt"}]
    path = write_suite(tmp_path, rows=rows, reference=[])
    jobs = load_suite(path, episodes=1, tasks=["open"]).jobs()
    out = tmp_path / "out"
    summary = run_jobs(jobs, InProcess(), out, progress=False)
    assert list(summary.errors) == ["boom/open/" + jobs[0].spec.episode]
    assert "detector exploded on purpose" in (out / "errors.jsonl").read_text()
    assert list(summary.outcomes) == ["gt/open/" + jobs[0].spec.episode]
    again = CountingBackend()
    run_jobs(jobs, again, out, progress=False)
    assert again.ran == list(summary.errors)
    with pytest.raises(EvalRunError, match="exploded"):
        run_jobs(jobs, InProcess(), tmp_path / "fresh", progress=False, fail_fast=True)


def test_backend_choice() -> None:
    assert isinstance(make_backend(1), InProcess)
    pool = make_backend(3)
    assert isinstance(pool, LocalPool) and pool.workers == 3
    with pytest.raises(ConfigError, match="not both"):
        make_backend(2, "auto")
    with pytest.raises(ConfigError, match="positive"):
        LocalPool(0)
    assert isinstance(two := make_backend(2), LocalPool) and two.start_method() == "spawn"  # simulators



def test_recordings_go_to_one_folder_per_row_and_worker(tmp_path: Path) -> None:
    jobs = load_suite(write_suite(tmp_path), episodes=1, max_steps=4, rows=["gt"]).jobs(tmp_path / "rec")
    summary = run_jobs(jobs, InProcess(), tmp_path / "out", progress=False)
    assert not summary.errors
    folder = tmp_path / "rec" / "gt" / "worker-0"
    manifest = json.loads((folder / "manifest.json").read_text())
    assert len(manifest["episodes"]) == len(jobs) == 2
    for outcome in summary.outcomes.values():
        assert outcome.recording is not None and Path(outcome.recording).parent == folder
        assert Path(outcome.recording).stat().st_size > 0


PARENT_SCRIPT = """
import multiprocessing, os, sys, time
from concurrent.futures import ProcessPoolExecutor
from ogamus.core.workers import exit_with_parent

def watched() -> None:
    exit_with_parent(poll_seconds=0.1)

if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=watched)
    print(pool.submit(os.getpid).result(), flush=True)
    time.sleep(60)
"""


def test_pool_workers_end_when_their_eval_is_killed(tmp_path: Path) -> None:
    """Killed with SIGKILL (or SIGTERM), the eval runs no ``finally``: its workers must notice by themselves."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(PARENT_SCRIPT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    assert parent.stdout is not None
    worker = int(parent.stdout.readline())
    os.kill(worker, 0)  # alive
    parent.send_signal(signal.SIGKILL)
    parent.wait(timeout=10)
    deadline = time.monotonic() + 10.0
    stat = Path(f"/proc/{worker}/stat")
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
            if stat.exists() and stat.read_text().rsplit(")", 1)[1].split()[0] == "Z":
                return  # exited; a container's init may not reap it at once
        except (ProcessLookupError, FileNotFoundError):
            return
        time.sleep(0.1)
    os.kill(worker, signal.SIGKILL)
    raise AssertionError(f"worker {worker} still running 10 s after its parent was killed")


def test_a_folder_in_use_by_another_eval_is_refused(tmp_path: Path) -> None:
    from ogamus.core.workers import FolderInUseError, FolderLock

    jobs = load_suite(write_suite(tmp_path), episodes=1, max_steps=4, rows=["random"], tasks=["open"]).jobs()
    out = tmp_path / "out"
    with FolderLock(out, "eval"), pytest.raises(FolderInUseError, match=r"in use by pid \d+"):
        run_jobs(jobs, InProcess(), out, progress=False)
    assert not (out / "results.jsonl").exists()  # nothing ran
    summary = run_jobs(jobs, InProcess(), out, progress=False)  # the lock went with its holder
    assert summary.ran == 1
