"""The OGAMUS agent (Lamanna et al., KR 2022, Algorithm 1).

plan -> (no plan) explore -> compile the first abstract action into low-level actions -> execute ->
perceive -> update belief and map -> check the goal -> STOP.

The agent knows the world only through the ``Env`` protocol and reports every step to its observers.
Per step it runs perception (``PerceptionPipeline``) and then the ``Executive``; the episode loop is
``ogamus.agent.loop.run_loop``, shared with the baselines.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ogamus.agent.config import PIPELINE_KEY, AgentConfig, ExecutiveConfig
from ogamus.agent.executive import Executive
from ogamus.agent.loop import AgentOutcome, Decision, StageClock, run_loop, simulator_name
from ogamus.agent.replanning import ExecutiveStatus
from ogamus.agent.routines import RoutineKind
from ogamus.core.errors import ConfigError
from ogamus.core.types import Action, ActionResult, Belief, Env, EpisodeInfo, EpisodeSpec, Observation, Observer
from ogamus.core.version import code_version
from ogamus.perception.pipeline import PerceptionPipeline
from ogamus.planning import PLANNERS, Goal, load_domain

__all__ = [
    "PIPELINE_KEY", "Agent", "AgentConfig", "AgentOutcome", "BranchPoint", "ExecutiveConfig", "ExecutiveStatus",
    "RoutineKind",
]


@dataclass(frozen=True)
class BranchPoint:
    """From step ``at`` on, perception and exploration use ``config``'s plug-ins (detector, predictor,
    explorer); the steps before run with the agent's own. The belief, map, plan and every other piece of
    executive state at ``at`` are therefore those the original run had (a what-if branch of an episode)."""

    at: int
    config: AgentConfig

    def __post_init__(self) -> None:
        if self.at < 0:
            raise ConfigError(f"a branch point is a step index >= 0, got {self.at}")


class Agent:
    """One agent, reusable across episodes; all per-episode state lives in ``run``."""

    def __init__(self, config: AgentConfig) -> None:
        self.config = config
        self.pipeline = _pipeline(config)
        self.planner = PLANNERS.create(config.planner)

    def run(
        self,
        env: Env,
        spec: EpisodeSpec,
        *,
        observers: Sequence[Observer] = (),
        info: EpisodeInfo | None = None,
        on_progress: Callable[[int], None] | None = None,
        branch: BranchPoint | None = None,
    ) -> AgentOutcome:
        # built before the episode starts, so a plug-in that cannot be built fails before any step
        branch_pipeline = None if branch is None else _pipeline(branch.config)
        domain = load_domain(spec.domain)
        goal = Goal.parse(spec.goal)
        goal.check(domain)
        executive = Executive(self.config, self.planner, domain, goal, spec)
        policy = _PerceiveAndDecide(self.config, self.pipeline, executive, branch, branch_pipeline)
        # a branch's recording names the plug-ins its outcome is due to
        recorded = self.config if branch is None else branch.config

        def episode_info(env: Env) -> EpisodeInfo:
            if info is not None:
                return info
            return EpisodeInfo(spec, domain.text, recorded.to_dict(), code_version(), simulator_name(env))

        return run_loop(env, spec, policy, episode_info, observers=observers, on_progress=on_progress)


class _PerceiveAndDecide:
    """The agent's policy for one episode: perception updates the belief, the executive picks the action."""

    def __init__(self, config: AgentConfig, pipeline: PerceptionPipeline, executive: Executive,
                 branch: BranchPoint | None, branch_pipeline: PerceptionPipeline | None) -> None:
        self.config = config
        self.pipeline = pipeline
        self.executive = executive
        self.branch = branch
        self.branch_pipeline = branch_pipeline
        self.belief = Belief()

    @property
    def planner_calls(self) -> int:
        return self.executive.planner_calls

    def decide(self, t: int, observation: Observation, clock: StageClock) -> Decision:
        branch = self.branch
        if branch is not None and self.branch_pipeline is not None and t == branch.at:
            self.pipeline = self.branch_pipeline
            if (branch.config.explorer, branch.config.explorer_args) != (self.config.explorer,
                                                                         self.config.explorer_args):
                self.executive.exploration.use_explorer(branch.config)
        with clock("perception"):
            perception = self.pipeline.perceive(observation, self.belief)
        self.belief = perception.belief
        with clock("mapping"):
            grid_changed = self.executive.update_map(observation)
        with clock("planning"):
            action, plan = self.executive.decide(observation, self.belief)
        grid = self.executive.grid.snapshot() if grid_changed else None
        return Decision(action, self.belief, perception.detections, grid, plan, self.executive.navigation,
                        self.executive.step_kind)

    def after(self, action: Action, result: ActionResult) -> None:
        self.executive.after(action, result)


def _pipeline(config: AgentConfig) -> PerceptionPipeline:
    return PerceptionPipeline.from_names(
        detector=config.detector, predictor=config.predictor,
        detector_args=dict(config.detector_args), predictor_args=dict(config.predictor_args),
        config=config.pipeline_config(),
    )
