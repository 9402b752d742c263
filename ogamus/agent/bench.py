"""``ogamus bench agent``: end-to-end agent steps per second with ``gt`` perception, time per stage."""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path
from typing import Any

BENCH_TASKS = ("test_objnav", "test_on")  # shipped task sets, by name
AGENT_TARGET = 40.0  # steps/s end to end with gt perception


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
        "headline": [{"what": "agent steps/s, gt perception", "measured": round(steps / wall, 1), "unit": "steps/s",
                      "reference": "environment " + f"{1000 * stages.get('environment', 0.0) / max(1, steps):.1f} ms "
                                   "a step of it", "target": AGENT_TARGET, "met": steps / wall >= AGENT_TARGET}],
    }


class _Timed:
    """An observer's calls timed on the caller's thread: what it costs the agent directly."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.seconds = 0.0

    def _timed(self, method: str, arg: Any) -> None:
        start = time.perf_counter()
        getattr(self.inner, method)(arg)
        self.seconds += time.perf_counter() - start

    def on_episode_start(self, info: Any) -> None:
        self._timed("on_episode_start", info)

    def on_step(self, record: Any) -> None:
        self._timed("on_step", record)

    def on_episode_end(self, result: Any) -> None:
        self._timed("on_episode_end", result)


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


RECORD_EPISODES = 12  # paired episodes of ``bench record`` (objnav and on, alternating)
RECORD_OVERHEAD_TARGET = 0.05
RECORD_BYTES_TARGET = 40_000


def bench_record(args: argparse.Namespace) -> dict[str, Any]:
    """Recording's cost to the agent, as a paired comparison: each episode runs without and with the MCAP
    recorder, in alternating order (plain first for even episodes, recorded first for odd ones, so a drift of
    the machine's speed cancels), and the overhead is the mean of the per-episode ratios, with its spread."""
    import statistics
    import tempfile

    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.sim import HouseholdEnv, SimConfig
    from ogamus.sim.tasks import load_tasks
    from recorder import EpisodeRecorder
    from recorder.bench import bench_record as bench_recorder_only

    episodes = int(args.steps or RECORD_EPISODES)
    pools = [load_tasks(Path(name)) for name in BENCH_TASKS]
    specs = [pools[i % len(pools)][i // len(pools)] for i in range(episodes)]
    agent = Agent(AgentConfig(seed=args.seed))
    ratios: list[float] = []
    seconds = {"plain": 0.0, "recorded": 0.0}
    steps = 0
    collect = _Collect()
    with HouseholdEnv(SimConfig()) as env, tempfile.TemporaryDirectory(prefix="ogamus-bench-") as tmp:
        # one recorder for the whole run, as `ogamus run --record` has: its writer process starts once
        recorder = EpisodeRecorder(Path(tmp) / "recorded", run_config={"bench": "record"})
        writer_start = recorder.writer_start_seconds()
        timed = _Timed(recorder)
        for k, spec in enumerate(specs):
            env.reset(spec)  # the scene is built once, before either run is timed
            order = ("plain", "recorded") if k % 2 == 0 else ("recorded", "plain")
            took: dict[str, float] = {}
            for mode in order:
                observers: list[Any] = [timed] if mode == "recorded" else []
                if k == 0 and mode == "plain":
                    observers.append(collect)
                start = time.perf_counter()
                outcome = agent.run(env, spec, observers=observers)
                if mode == "recorded":
                    timed.on_episode_end(_result(spec, outcome))
                took[mode] = time.perf_counter() - start
            steps += outcome.steps
            ratios.append(took["recorded"] / took["plain"] - 1.0)
            for mode, value in took.items():
                seconds[mode] += value
        recorder.close()
        recorded_bytes = sum(p.stat().st_size for p in (Path(tmp) / "recorded").glob("*.mcap"))
    overhead = statistics.fmean(ratios)
    bytes_per_step = recorded_bytes / max(1, steps)
    recorder_only = bench_recorder_only(args, frames=collect.records, info=collect.info)
    return {
        "episodes": episodes,
        "steps": steps,
        "steps_per_second_plain": steps / seconds["plain"],
        "steps_per_second_recorded": steps / seconds["recorded"],
        "recording_overhead": overhead,
        "recording_overhead_per_episode": [round(r, 4) for r in ratios],
        "recording_overhead_stdev": statistics.stdev(ratios) if len(ratios) > 1 else 0.0,
        "bytes_per_step": bytes_per_step,
        "writer_process_start_s": round(writer_start, 3),
        "recorder_calls_share": timed.seconds / seconds["plain"],
        "recorder_calls_ms_per_step": timed.seconds / max(1, steps) * 1e3,
        "recorder_only": recorder_only,
        "method": "paired: each episode without and with the recorder, alternating which runs first",
        "headline": [
            {"what": "recording overhead (paired episodes)", "measured": round(overhead, 4), "unit": "ratio",
             "spread": round(statistics.stdev(ratios), 4) if len(ratios) > 1 else 0.0,
             "reference": "the same episodes without the recorder", "target": RECORD_OVERHEAD_TARGET,
             "met": overhead < RECORD_OVERHEAD_TARGET},
            {"what": "recorder calls on the agent's thread", "measured": round(timed.seconds / seconds["plain"], 4),
             "unit": "ratio", "reference": "the plain episodes' time", "target": RECORD_OVERHEAD_TARGET,
             "met": timed.seconds / seconds["plain"] < RECORD_OVERHEAD_TARGET},
            {"what": "recorded bytes a step", "measured": round(bytes_per_step), "unit": "B",
             "target": RECORD_BYTES_TARGET, "met": bytes_per_step <= RECORD_BYTES_TARGET},
            {"what": "agent steps/s, gt perception, recording on", "measured": round(steps / seconds["recorded"], 1),
             "unit": "steps/s", "reference": f"{steps / seconds['plain']:.1f} without recording",
             "target": AGENT_TARGET, "met": steps / seconds["recorded"] >= AGENT_TARGET},
        ],
    }


def _result(spec: Any, outcome: Any) -> Any:
    from ogamus.core.types import EpisodeResult

    return EpisodeResult(spec.episode, spec.task, outcome.stopped, outcome.steps, outcome.reason)
