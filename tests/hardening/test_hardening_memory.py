"""Memory stays flat while the agent runs: RSS growth per step is bounded (the map and belief grow a little).

The full measurement (500 steps; peak RSS of run, replay and view) is ``ogamus bench memory --json``.
"""

from __future__ import annotations

import mmap
import subprocess
import sys

import pytest

from ogamus.eval.memory import RssSampler, rss_bytes

pytestmark = pytest.mark.slow  # a long episode, measured

# generous: a leak that kept one 224x224 RGB-D observation per step would add ~350 KB per step
MAX_GROWTH_PER_STEP = 64 * 1024


# measured in a process of its own: in a pytest worker, what the worker's earlier tests left behind (heap
# arenas, caches) once moved the slope of a healthy episode to 141 KiB a step, and the next run to 10
MEASURE = """
from ogamus.agent.agent import Agent, AgentConfig
from ogamus.eval.memory import RssSampler, long_episode
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig

sampler = RssSampler()
with HouseholdEnv(SimConfig()) as env:
    # a first, short episode pays what a process pays once (lazy imports, the planner's first call, caches
    # filling): that alone measured up to 100 KiB a step; a leak is what stays
    run_episode(Agent(AgentConfig()), env, long_episode(30), [])
    result = run_episode(Agent(AgentConfig()), env, long_episode(100), [sampler])
print(result.steps, len(sampler.samples), sampler.slope())
"""


def test_rss_per_step_stays_flat_over_a_100_step_episode() -> None:
    done = subprocess.run([sys.executable, "-c", MEASURE], capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    steps, samples, slope = done.stdout.split()[-3:]
    assert int(steps) == 100 and int(samples) == 100
    assert float(slope) < MAX_GROWTH_PER_STEP, f"{float(slope) / 1024:.1f} KiB per step"


def test_the_sampler_sees_growth() -> None:
    sampler = RssSampler()
    kept = []
    for _ in range(40):
        # 1 MiB a step, a fresh anonymous mapping (the allocator could hand back pages freed earlier in
        # the session), touched page by page so it is resident
        kept.append(mmap.mmap(-1, 1 << 20))
        for offset in range(0, 1 << 20, 4096):
            kept[-1][offset] = 1
        sampler.on_step(None)  # type: ignore[arg-type]
    assert rss_bytes() > 0 and sampler.slope(warmup=5) > 0.5 * (1 << 20)
