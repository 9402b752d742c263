from pathlib import Path

import pytest
from eval_helpers import write_suite

from ogamus.core.workers import InProcess, RayPool
from ogamus.eval.pool import run_jobs
from ogamus.eval.suite import load_suite

pytestmark = pytest.mark.slow  # a Ray instance

ray = pytest.importorskip("ray", reason="ray is an optional extra: pip install 'ogamus[ray]'")


def test_ray_tasks_give_the_same_episodes_as_in_process(tmp_path: Path) -> None:
    jobs = load_suite(write_suite(tmp_path), episodes=1, max_steps=8, rows=["random", "gt"]).jobs()
    alone = run_jobs(jobs, InProcess(), tmp_path / "one", progress=False)
    backend = RayPool("local", num_cpus=2)
    remote = run_jobs(jobs, backend, tmp_path / "ray", progress=False)
    assert not remote.errors and len(remote.outcomes) == len(jobs) == 4
    assert {k: o.result.to_dict() for k, o in remote.outcomes.items() if o.result is not None} == {
        k: o.result.to_dict() for k, o in alone.outcomes.items() if o.result is not None
    }
    assert backend.workers == 2
    assert not ray.is_initialized()  # the pool shut down the instance it started


def test_replay_diagnose_and_branch_on_ray_equal_them_in_process(tmp_path: Path) -> None:
    """The analyzer's fan-out is eval's: the same units on Ray give the same outcomes."""
    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.core.types import EpisodeSpec, SceneSpec
    from ogamus.eval.branch import BranchJob, BranchPlugins, branch_many
    from ogamus.eval.runner import run_episode
    from ogamus.sim import HouseholdEnv, SimConfig
    from recorder import EpisodeRecorder
    from replay.diagnose import diagnose_paths, recordings_in
    from replay.runner import ReplayOptions, replay_directory

    spec = EpisodeSpec("ray-open", "open", SceneSpec("living_room", 2000), "(exists (?o - box) (open ?o))",
                       "open_close", (3.375, 2.525, 0.0), 90.0, max_steps=20)
    with HouseholdEnv(SimConfig()) as env, EpisodeRecorder(tmp_path / "rec", run_config={}) as recorder:
        run_episode(Agent(AgentConfig()), env, spec, [recorder])
    assert recorder.last_file is not None
    source = recorder.last_file

    options = ReplayOptions(predictor="geometric")
    here = replay_directory(tmp_path / "rec", tmp_path / "r1", options)
    there = replay_directory(tmp_path / "rec", tmp_path / "r2", options, workers=None, ray="local")
    assert [o.diff.to_dict() for o in here if o.diff] == [o.diff.to_dict() for o in there if o.diff]

    found = recordings_in(tmp_path / "rec")
    assert diagnose_paths(found) == diagnose_paths(found, workers=None, ray="local")

    def jobs(folder: str) -> list[BranchJob]:
        return [BranchJob(str(source), str(tmp_path / folder / f"b{at}.mcap"), at, BranchPlugins(detector="noisy-gt"),
                          modules=()) for at in (2, 4)]

    alone = branch_many(jobs("b1"), InProcess(), progress=False)
    remote = branch_many(jobs("b2"), RayPool("local", num_cpus=2), progress=False)
    assert [o["result"] for o in alone] == [o["result"] for o in remote]
    assert not ray.is_initialized()
