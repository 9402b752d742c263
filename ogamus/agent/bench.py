"""``ogamus bench agent``: end-to-end agent steps per second with ``gt`` perception, time per stage."""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path
from typing import Any

BENCH_TASKS = ("datasets/tasks/test_objnav.json", "datasets/tasks/test_on.json")


def bench_agent(args: argparse.Namespace) -> dict[str, Any]:
    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.sim import HouseholdEnv, SimConfig
    from ogamus.sim.tasks import load_tasks

    budget = args.steps or 400
    agent = Agent(AgentConfig(seed=args.seed))
    stages: Counter[str] = Counter()
    steps = planner_calls = episodes = 0
    start = time.perf_counter()
    with HouseholdEnv(SimConfig()) as env:
        for path in BENCH_TASKS:
            for spec in load_tasks(Path(path))[:3]:
                if steps >= budget:
                    break
                outcome = agent.run(env, spec)
                stages.update(outcome.stage_seconds)
                steps += outcome.steps
                planner_calls += outcome.planner_calls
                episodes += 1
    wall = time.perf_counter() - start
    staged = sum(stages.values())
    return {
        "episodes": episodes,
        "steps": steps,
        "steps_per_second": steps / wall,
        "wall_seconds": wall,
        "planner_calls_per_step": planner_calls / max(1, steps),
        "stage_share": {k: v / staged for k, v in sorted(stages.items())},
        "stage_ms_per_step": {k: 1000 * v / max(1, steps) for k, v in sorted(stages.items())},
        "note": "wall includes scene building at reset; stage shares are of the per-step loop",
    }
