"""Many recordings at once: a directory, a process pool, a summary over the episodes."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import textwrap
import threading
import types
from dataclasses import dataclass
from pathlib import Path

import pytest

from ogamus.cli import main
from ogamus.core.workers import LocalPool, Worker, make_backend
from recorder.reader import EpisodeReader
from replay.errors import MissingSensorsError, ReplayError
from replay.runner import SUMMARY_NAME, ReplayOptions, replay_directory, summary, summary_table
from replay.testing import record_live


@pytest.fixture(scope="module")
def episodes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("episodes")
    for i, (detector, predictor) in enumerate((("gt", "gt"), ("noisy-gt", "geometric"), ("gt", "geometric"))):
        record_live(directory / f"ep{i}.mcap", detector, predictor, steps=6, seed=10 + i, episode=f"ep{i}")
    return directory


def test_two_workers_give_the_same_per_episode_diffs_as_one(episodes: Path, tmp_path: Path) -> None:
    options = ReplayOptions(predictor="gt")
    serial = replay_directory(episodes, tmp_path / "one", options, workers=1)
    pooled = replay_directory(episodes, tmp_path / "two", options, workers=2)
    assert [o.source.name for o in serial] == [o.source.name for o in pooled] == ["ep0.mcap", "ep1.mcap", "ep2.mcap"]
    for a, b in zip(serial, pooled, strict=True):
        assert a.status == b.status == "complete"
        assert a.diff is not None and b.diff is not None
        assert a.diff.to_dict() == b.diff.to_dict()
        assert a.output.parent == tmp_path / "one" and b.output.parent == tmp_path / "two"
        beliefs = [[r.belief for r in EpisodeReader(o.output).steps()] for o in (a, b)]
        assert beliefs[0] == beliefs[1]
        assert a.output.read_bytes() == b.output.read_bytes()  # forked workers write what this process writes
    # ep0 was recorded with gt + gt: replaying with the gt predictor reproduces it, the others change
    identical = {o.source.name: o.diff.totals["identical_steps"] == o.diff.totals["steps"]
                 for o in serial if o.diff is not None}
    assert identical == {"ep0.mcap": True, "ep1.mcap": False, "ep2.mcap": False}
    total = summary(serial)
    assert total["episodes"] == 3 and total["steps"] == 18
    assert total["atoms_added"] == sum(o.diff.totals["atoms_added"] for o in serial if o.diff is not None)
    table = summary_table(serial)
    assert all(name in table for name in ("ep0.mcap", "ep1.mcap", "ep2.mcap", "all"))


def test_directory_cli_writes_outputs_and_a_summary(episodes: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    assert main(["replay", str(episodes), "--out", str(out), "--workers", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [Path(e["source"]).name for e in report["episodes"]] == ["ep0.mcap", "ep1.mcap", "ep2.mcap"]
    assert report["summary"]["status"] == {"complete": 3, "stopped": 0, "failed": 0}
    # no plug-in swapped: every episode reproduces its own recording
    assert report["summary"]["identical_steps"] == report["summary"]["steps"] == 18
    assert json.loads((out / SUMMARY_NAME).read_text())["summary"] == report["summary"]
    assert sorted(p.name for p in out.glob("*.mcap")) == ["ep0.mcap", "ep1.mcap", "ep2.mcap"]


def test_directory_checks_every_recording_before_starting(episodes: Path, tmp_path: Path,
                                                          no_truth_recording: Path) -> None:
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for name in ("ep0.mcap", "ep1.mcap"):
        (mixed / name).write_bytes((episodes / name).read_bytes())
    (mixed / "zz-no-truth.mcap").write_bytes(no_truth_recording.read_bytes())
    with pytest.raises(MissingSensorsError, match=r"zz-no-truth\.mcap"):
        replay_directory(mixed, tmp_path / "out", ReplayOptions(predictor="gt"), workers=2)
    assert not (tmp_path / "out").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ReplayError, match=r"no \.mcap recordings"):
        replay_directory(empty, tmp_path / "o")
    with pytest.raises(ReplayError, match="source directory"):
        replay_directory(mixed, mixed)


def test_a_rerun_keeps_complete_outputs_and_gives_the_same_diffs(episodes: Path, tmp_path: Path) -> None:
    options = ReplayOptions(predictor="gt")
    first = replay_directory(episodes, tmp_path / "out", options)
    stamps = {o.output: o.output.stat().st_mtime_ns for o in first}
    again = replay_directory(episodes, tmp_path / "out", options)
    assert {o.output: o.output.stat().st_mtime_ns for o in again} == stamps  # not written again
    assert [o.diff.to_dict() for o in again if o.diff] == [o.diff.to_dict() for o in first if o.diff]
    other = replay_directory(episodes, tmp_path / "out", ReplayOptions(predictor="geometric"))
    assert all(o.output.stat().st_mtime_ns != stamps[o.output] for o in other)  # other plug-ins: replayed anew


def test_recordings_in_sub_folders_keep_their_relative_paths(episodes: Path, tmp_path: Path) -> None:
    nested = tmp_path / "run"
    for i, name in enumerate(("ep0.mcap", "ep1.mcap")):
        folder = nested / "gt" / f"worker-{i}"
        folder.mkdir(parents=True)
        (folder / name).write_bytes((episodes / name).read_bytes())
    outcomes = replay_directory(nested, tmp_path / "out", ReplayOptions())
    assert [o.output.relative_to(tmp_path / "out").as_posix() for o in outcomes] == [
        "gt/worker-0/ep0.mcap", "gt/worker-1/ep1.mcap"]


@dataclass(frozen=True)
class WhereAmI:
    """A unit of work that says which worker ran it, in which process."""

    n: int

    def run_in(self, worker: Worker) -> tuple[int, str, int]:
        return self.n, worker.label, os.getpid()


FORKED_POOL = textwrap.dedent("""
    import os
    from dataclasses import dataclass
    from ogamus.core.workers import LocalPool

    @dataclass(frozen=True)
    class WhereAmI:
        n: int

        def run_in(self, worker):
            return self.n, worker.label, os.getpid()

    pool = LocalPool(2, fork=True)
    print(pool.start_method())
    out = sorted(pool.run([WhereAmI(i) for i in range(6)]))
    print([n for n, _, _ in out] == list(range(6)), {label for _, label, _ in out} <= {"0", "1"},
          os.getpid() not in {p for _, _, p in out})
""")


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="no fork on this platform")
def test_a_forking_pool_forks_only_from_a_single_threaded_process() -> None:
    # a fresh interpreter: this one may hold other tests' threads and torch
    result = subprocess.run([sys.executable, "-c", FORKED_POOL], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["fork", "True True True"]
    assert isinstance(replaying := make_backend(2, fork=True), LocalPool) and replaying.fork
    pool = LocalPool(2, fork=True)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:  # another thread's locks would stay held in a forked child: spawned then
        assert pool.start_method() == "spawn"
        outcomes = sorted(pool.run([WhereAmI(i) for i in range(4)]))
        assert [n for n, _, _ in outcomes] == list(range(4)) and os.getpid() not in {p for _, _, p in outcomes}
    finally:
        stop.set()
        other.join()


PROGRESS_REPLAY = textwrap.dedent("""
    import sys
    from ogamus.core.workers import LocalPool
    from replay.runner import ReplayOptions, replay_directory

    chosen = []
    plain = LocalPool.start_method
    LocalPool.start_method = lambda self: chosen.append(plain(self)) or chosen[-1]
    outcomes = replay_directory(sys.argv[1], sys.argv[2], ReplayOptions(predictor="gt"), workers=2, progress=True)
    print(chosen, [o.status for o in outcomes])
""")


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="no fork on this platform")
def test_a_directory_replay_with_a_progress_bar_still_forks(episodes: Path, tmp_path: Path) -> None:
    """The bar's monitor thread, made before the workers, made the pool spawn them: it is made at the first
    outcome (a fresh interpreter, as above)."""
    result = subprocess.run([sys.executable, "-c", PROGRESS_REPLAY, str(episodes), str(tmp_path / "out")],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["['fork'] ['complete', 'complete', 'complete']"]
    assert "replay" in result.stderr  # the bar was shown


def test_a_forking_pool_spawns_once_torch_is_imported(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "torch", types.ModuleType("torch"))
    assert LocalPool(2, fork=True).start_method() == "spawn"
