"""``ogamus bench agent``: end-to-end agent steps per second with ``gt`` perception, time per stage."""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path
from typing import Any

BENCH_TASKS = ("test_objnav", "test_on")  # shipped task sets, by name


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


class _Collect:
    """Observer keeping the step records of one episode (to replay them into the recorder bench)."""

    def __init__(self) -> None:
        self.records: list[Any] = []
        self.info: Any = None

    def on_episode_start(self, info: Any) -> None:
        self.info = info

    def on_step(self, record: Any) -> None:
        self.records.append(record)

    def on_episode_end(self, result: Any) -> None:
        return None


def bench_record(args: argparse.Namespace) -> dict[str, Any]:
    """Agent steps/s with and without the MCAP recorder on real simulator episodes, and bytes/step."""
    import tempfile

    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.sim import HouseholdEnv, SimConfig
    from ogamus.sim.tasks import load_tasks
    from recorder import EpisodeRecorder
    from recorder.bench import bench_record as bench_recorder_only

    specs = load_tasks(Path(BENCH_TASKS[0]))[:2]
    agent = Agent(AgentConfig(seed=args.seed))
    timings: dict[str, float] = {}
    steps: dict[str, int] = {}
    collect = _Collect()
    with HouseholdEnv(SimConfig()) as env, tempfile.TemporaryDirectory(prefix="ogamus-bench-") as tmp:
        for spec in specs:  # warm the scene cache so both passes pay the same
            env.reset(spec)
        for mode in ("plain", "recorded", "plain again"):
            recorder = EpisodeRecorder(Path(tmp) / mode.replace(" ", "-"), run_config={"bench": mode})
            start = time.perf_counter()
            count = 0
            for spec in specs:
                observers: list[Any] = [recorder] if mode == "recorded" else []
                if mode == "plain" and spec is specs[0]:
                    observers.append(collect)
                outcome = agent.run(env, spec, observers=observers)
                if mode == "recorded":
                    recorder.on_episode_end(_result(spec, outcome))
                count += outcome.steps
            timings[mode] = time.perf_counter() - start
            steps[mode] = count
            recorder.close()
        recorded_bytes = sum(p.stat().st_size for p in (Path(tmp) / "recorded").glob("*.mcap"))
    plain = (timings["plain"] + timings["plain again"]) / (steps["plain"] + steps["plain again"])
    recorded = timings["recorded"] / steps["recorded"]
    recorder_only = bench_recorder_only(args, frames=collect.records, info=collect.info)
    return {
        "episodes": len(specs),
        "steps_per_second_plain": 1.0 / plain,
        "steps_per_second_recorded": 1.0 / recorded,
        "recording_overhead": recorded / plain - 1.0,
        "bytes_per_step": recorded_bytes / steps["recorded"],
        "recorder_only": recorder_only,
    }


def _result(spec: Any, outcome: Any) -> Any:
    from ogamus.core.types import EpisodeResult

    return EpisodeResult(spec.episode, spec.task, outcome.stopped, outcome.steps, outcome.reason)
