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
