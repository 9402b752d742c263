"""``ogamus bench memory``: peak RSS of ``run --record``, ``replay`` and ``view`` on one long episode, and how
the resident set grows per step while the agent runs (it should stay flat beyond the map and the belief).

Each command runs in its own process, so its peak (``ru_maxrss`` from ``wait4``) is its own. The growth per
step is the least-squares slope of the RSS sampled after every step, past a warm-up.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ogamus.core.types import EpisodeSpec, SceneSpec, StepRecord

WARMUP_STEPS = 20
# a goal that is never reached (no such pair on the floor plan early), so the episode runs its whole budget
LONG_GOAL = "(exists (?o - garbagecan) (and (viewing ?o) (close_to ?o) (holding ?o)))"


def rss_bytes() -> int:
    """The current resident set size of this process (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm", encoding="ascii") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


class RssSampler:
    """An observer recording the RSS after every step."""

    def __init__(self) -> None:
        self.samples: list[int] = []

    def on_episode_start(self, info: object) -> None:
        self.samples.clear()

    def on_step(self, record: StepRecord) -> None:
        self.samples.append(rss_bytes())

    def on_episode_end(self, result: object) -> None:
        pass

    def slope(self, warmup: int = WARMUP_STEPS) -> float:
        """Bytes per step, least squares over the samples after ``warmup``; 0 with fewer than 2 samples."""
        ys = self.samples[warmup:]
        n = len(ys)
        if n < 2:
            return 0.0
        mean_x, mean_y = (n - 1) / 2.0, sum(ys) / n
        num = sum((i - mean_x) * (y - mean_y) for i, y in enumerate(ys))
        den = sum((i - mean_x) ** 2 for i in range(n))
        return num / den


def long_episode(steps: int, layout: str = "apartment", seed: int = 2000) -> EpisodeSpec:
    from ogamus.sim.starts import random_start

    position, yaw = random_start(SceneSpec(layout, seed), seed)
    return EpisodeSpec(f"memory-{layout}-{seed}", "objnav", SceneSpec(layout, seed), LONG_GOAL, "objnav", position,
                       yaw, max_steps=steps)


def _peak_rss(command: Sequence[str]) -> tuple[int, int]:
    """(exit code, peak RSS in bytes) of ``command`` run as a child process."""
    process = subprocess.Popen(list(command), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.stderr is not None:
        process.stderr.close()
    return process.returncode, usage.ru_maxrss * 1024  # kilobytes on Linux


def bench_memory(args: argparse.Namespace) -> dict[str, Any]:
    """Peak RSS of run/replay/view on a ``--steps`` (default 500) step episode, and RSS growth per step."""
    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.eval.runner import run_episode
    from ogamus.sim import HouseholdEnv, SimConfig
    from ogamus.sim.tasks import save_tasks

    steps = args.steps or 500
    layout = (args.layout or ["apartment"])[0]
    spec = long_episode(steps, layout, 2000 + args.seed)
    sampler = RssSampler()
    with HouseholdEnv(SimConfig()) as env:
        result = run_episode(Agent(AgentConfig()), env, spec, [sampler])
    out: dict[str, Any] = {"steps": result.steps, "layout": layout, "rss_slope_bytes_per_step": sampler.slope(),
                           "rss_first_mib": sampler.samples[0] / 2**20 if sampler.samples else None,
                           "rss_last_mib": sampler.samples[-1] / 2**20 if sampler.samples else None}
    with tempfile.TemporaryDirectory(prefix="ogamus-memory-") as work:
        folder = Path(work)
        save_tasks(folder / "tasks.json", [spec])
        cli = [sys.executable, "-m", "ogamus.cli"]
        commands = {
            "run": [*cli, "run", "--tasks", str(folder / "tasks.json"), "--record", str(folder / "rec"), "--json"],
            "replay": [*cli, "replay", str(folder / "rec"), "--out", str(folder / "replayed"), "--json"],
            "view": [*cli, "view", "", "--rrd", str(folder / "episode.rrd")],
        }
        for name, command in commands.items():
            if name == "view":
                command[command.index("")] = str(next((folder / "rec").glob("*.mcap")))
            code, peak = _peak_rss(command)
            out[f"{name}_peak_rss_mib"] = round(peak / 2**20, 1)
            out[f"{name}_exit_code"] = code
        out["recording_mib"] = round(sum(p.stat().st_size for p in (folder / "rec").glob("*.mcap")) / 2**20, 2)
    return out
