"""Memory stays flat while the agent runs: RSS growth per step is bounded (the map and belief grow a little).

The full measurement (500 steps; peak RSS of run, replay and view) is ``ogamus bench memory --json``.
"""

from __future__ import annotations

import mmap

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.eval.memory import RssSampler, long_episode, rss_bytes
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig

pytestmark = pytest.mark.slow  # a long episode, measured

# generous: a leak that kept one 224x224 RGB-D observation per step would add ~350 KB per step
MAX_GROWTH_PER_STEP = 64 * 1024


def test_rss_per_step_stays_flat_over_a_100_step_episode() -> None:
    sampler = RssSampler()
    with HouseholdEnv(SimConfig()) as env:
        # a first, short episode pays what a process pays once (lazy imports, the planner's first call, caches
        # filling): in a fresh test worker that alone measured up to 100 KiB a step; a leak is what stays
        run_episode(Agent(AgentConfig()), env, long_episode(30), [])
        result = run_episode(Agent(AgentConfig()), env, long_episode(100), [sampler])
    assert result.steps == 100 and len(sampler.samples) == 100
    assert sampler.slope() < MAX_GROWTH_PER_STEP, f"{sampler.slope() / 1024:.1f} KiB per step"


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
