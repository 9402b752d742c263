"""``ogamus bench eval``: episodes per hour of the evaluation harness with 1 and 2 local worker processes.

The same few short episodes (the smoke suite's ``gt`` row, first two episodes of each task, step budget
``--steps``, default 30) run twice in spawned pools, each into a fresh temporary output directory.
Wall time includes starting the workers, so it is what ``ogamus eval --workers N`` costs.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from typing import Any

BENCH_SUITE = "smoke"
BENCH_ROW = "gt"
EPISODES_PER_TASK = 2


def bench_eval(args: argparse.Namespace) -> dict[str, Any]:
    from ogamus.core.workers import LocalPool
    from ogamus.eval.pool import run_jobs
    from ogamus.eval.suite import load_suite

    max_steps = args.steps or 30
    suite = load_suite(BENCH_SUITE, episodes=EPISODES_PER_TASK, max_steps=max_steps, rows=[BENCH_ROW])
    jobs = suite.jobs()
    out: dict[str, Any] = {"suite": BENCH_SUITE, "row": BENCH_ROW, "episodes": len(jobs), "max_steps": max_steps,
                           "cpu_count": os.cpu_count()}
    per_episode: dict[int, dict[str, Any]] = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory(prefix="ogamus-bench-eval-") as tmp:
            start = time.perf_counter()
            summary = run_jobs(jobs, LocalPool(workers), tmp, progress=False)
            wall = time.perf_counter() - start
        steps = sum(o.result.steps for o in summary.outcomes.values() if o.result is not None)
        per_episode[workers] = {k: o.result.to_dict() for k, o in summary.outcomes.items() if o.result is not None}
        out[f"workers_{workers}"] = {
            "wall_seconds": wall, "episodes_per_hour": 3600.0 * len(jobs) / wall, "steps": steps,
            "steps_per_second": steps / wall, "errors": len(summary.errors),
            "episode_seconds_mean": sum(o.wall_seconds for o in summary.outcomes.values()) / max(1, len(jobs)),
        }
    out["speedup_2_over_1"] = out["workers_2"]["episodes_per_hour"] / out["workers_1"]["episodes_per_hour"]
    out["identical_results"] = per_episode[1] == per_episode[2]
    out["note"] = ("wall includes spawning the workers and building scenes; on a machine shared with other jobs "
                   "the 2-worker speedup is bounded by the free cores")
    return out
