"""One episode loop for every agent: reset, then decide -> act -> report each step until Stop or the budget.

An agent is a ``Policy``: what it decides at a step (the action and what it made of the observation) and
what it learns from the action's result. The loop owns the environment, the observers, the step budget
and the stage clock, so the OGAMUS agent and the random baseline report, stop and time their episodes the
same way.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Belief,
    Detection,
    Env,
    EpisodeInfo,
    EpisodeSpec,
    GridSnapshot,
    NavigationRecord,
    Observation,
    Observer,
    PlanRecord,
    StepRecord,
)


@dataclass(frozen=True)
class AgentOutcome:
    """What the agent itself knows at the end of an episode (metrics need ground truth: see eval)."""

    steps: int
    stopped: bool  # the agent executed Stop (believing the goal reached)
    reason: str
    planner_calls: int
    final_observation: Observation
    final_belief: Belief
    stage_seconds: Mapping[str, float] = field(default_factory=dict)  # wall time per stage, for benchmarks
    # steps by what they were for (``STEP_KINDS``), for a policy that says (the baselines do not)
    step_kinds: Mapping[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Decision:
    """A policy's choice at one step and what it made of the step's observation."""

    action: Action
    belief: Belief
    detections: tuple[Detection, ...] = ()
    grid: GridSnapshot | None = None  # the map, when it changed at this step
    plan: PlanRecord | None = None
    navigation: NavigationRecord | None = None
    kind: str = ""  # what the step is for, one of STEP_KINDS; "" when the policy does not say


# what a step of the OGAMUS agent is for: exploring (frontiers, inspections of furniture while a goal object is
# missing), approaching an object of the plan, acting on it (the manipulation, Stop), recovering (retries after
# a failed action, second looks, setting a carried object down, turning while idle)
STEP_KINDS: tuple[str, ...] = ("explore", "approach", "act", "recover")


class StageClock:
    """Accumulates wall time per named stage (``with clock("mapping"): ...``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._stage = ""
        self._start = 0.0

    def __call__(self, stage: str) -> StageClock:
        self._stage = stage
        return self

    def __enter__(self) -> None:
        self._start = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        elapsed = time.perf_counter() - self._start
        self.seconds[self._stage] = self.seconds.get(self._stage, 0.0) + elapsed


class Policy(Protocol):
    @property
    def planner_calls(self) -> int: ...

    def decide(self, t: int, observation: Observation, clock: StageClock) -> Decision:
        """The action at loop index ``t`` (0-based) for ``observation``; stages timed on ``clock``."""
        ...

    def after(self, action: Action, result: ActionResult) -> None:
        """The result of the action just decided."""
        ...


def simulator_name(env: Env) -> str:
    """How recordings name the environment: its ``description`` if it has one, else its class."""
    return str(getattr(env, "description", f"{type(env).__module__}.{type(env).__name__}"))


def run_loop(
    env: Env,
    spec: EpisodeSpec,
    policy: Policy,
    info: Callable[[Env], EpisodeInfo],
    *,
    observers: Sequence[Observer] = (),
    on_progress: Callable[[int], None] | None = None,
) -> AgentOutcome:
    """Run one episode; ``info(env)`` gives the episode's record for the observers, after the reset."""
    observation = env.reset(spec)
    episode = info(env)
    for observer in observers:
        observer.on_episode_start(episode)
    belief = Belief()
    stopped, reason = False, "budget"
    steps = 0
    clock = StageClock()
    kinds: dict[str, int] = {}
    for t in range(spec.max_steps):
        decision = policy.decide(t, observation, clock)
        belief = decision.belief
        if decision.kind:
            kinds[decision.kind] = kinds.get(decision.kind, 0) + 1
        with clock("environment"):
            next_observation, result = env.step(decision.action)
        policy.after(decision.action, result)
        record = StepRecord(
            step=observation.step, time=observation.time, observation=observation, detections=decision.detections,
            belief=belief, grid=decision.grid, plan=decision.plan, action=decision.action, result=result,
            navigation=decision.navigation,
        )
        for observer in observers:
            observer.on_step(record)
        steps = t + 1
        if on_progress is not None:
            on_progress(steps)
        observation = next_observation
        if decision.action.kind is ActionKind.STOP:
            stopped, reason = True, "stop"
            break
    return AgentOutcome(steps, stopped, reason, policy.planner_calls, observation, belief, dict(clock.seconds),
                        kinds)
