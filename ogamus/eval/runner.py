"""Run episodes and score them against ground truth.

Distance to success (DTS) and the shortest path for SPL follow the goal's structure, not the task
label: the objects a goal quantifies over are its variables' types ``t1, t2, ...``.

* One type (objnav, open, close): DTS is the geodesic distance from the agent's final position to the
  nearest navigable point within 1.0 m of an object of type ``t1``; the shortest path is the same
  distance measured from the start.
* Two or more types (on): DTS is the smallest 3-D distance between an object of ``t1`` and one of ``t2``
  (the paper's definition); the shortest path is the geodesic distance to the nearest ``t1`` plus the
  horizontal distance from there to the nearest ``t2`` (a lower bound of the true shortest tour).

Success is judged as the reference's evaluator judges it: the goal's world predicates in the simulator's
state, with the agent's bookkeeping predicates (``discovered``, ``inspected``, ``manipulated``) left out
(ground truth has no such state; ``ogamus.eval.bookkeeping`` checks those claims separately and the result
reports ``bookkeeping_claims`` and ``bookkeeping_false``). A task with a success distance
(``EpisodeSpec.success_distance``: ``objnav_robothor``, 1.0 m) also needs an object of the goal's first type
in view and within that distance, horizontally to its centre, when the agent stops: the RoboTHOR rule.

DTS is 0 for a successful episode. The path length is what the simulator measured, never the agent's own
account: the horizontal distance between the camera's successive world positions, summed over the episode.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from ogamus.agent.agent import Agent, AgentOutcome, BranchPoint
from ogamus.agent.loop import simulator_name
from ogamus.belief.vocabulary import DERIVED
from ogamus.core.types import (
    Action,
    ActionResult,
    EpisodeResult,
    EpisodeSpec,
    GroundTruth,
    GTObject,
    Observation,
    Observer,
)
from ogamus.eval.bookkeeping import BookkeepingAudit
from ogamus.eval.metrics import PerceptionScore, soft_spl, spl
from ogamus.planning import Goal

REACH = 1.0


class MeasurableEnv(Protocol):
    """An ``Env`` that can also measure geodesic distances (the simulator does)."""

    def reset(self, episode: EpisodeSpec) -> Observation: ...

    def step(self, action: Action) -> tuple[Observation, ActionResult]: ...

    def close(self) -> None: ...

    def geodesic_distance(self, object_ids: Sequence[str], within: float = 1.0) -> float: ...


@dataclass
class _Start:
    distance: float = math.inf
    shortest: float = math.inf


class _MeasuredEnv:
    """Passes through to the env, measuring the start distances right after ``reset``."""

    def __init__(self, env: MeasurableEnv, goal: Goal) -> None:
        self.env = env
        self.goal = goal
        self.start = _Start()
        self.walked = 0.0  # metres the agent moved, measured between successive observations
        self._where: tuple[float, float] | None = None

    @property
    def description(self) -> str:
        """The measured env's own description, for the episode metadata."""
        return simulator_name(self.env)

    def reset(self, episode: EpisodeSpec) -> Observation:
        observation = self.env.reset(episode)
        self.walked, self._where = 0.0, _position(observation)
        truth = _truth(observation)
        distance = self.agent_distance(truth)
        self.start = _Start(distance, distance + _pair_gap(self.goal, truth))
        return observation

    def step(self, action: Action) -> tuple[Observation, ActionResult]:
        observation, result = self.env.step(action)
        where = _position(observation)
        if self._where is not None:
            self.walked += math.dist(self._where, where)
        self._where = where
        return observation, result

    def close(self) -> None:
        self.env.close()

    def agent_distance(self, truth: GroundTruth) -> float:
        types = self.goal.variable_types()
        if not types:
            return 0.0
        ids = [g.id for g in truth.objects if g.type == types[0]]
        return self.env.geodesic_distance(ids, within=REACH) if ids else math.inf


def run_episode(
    agent: Agent,
    env: MeasurableEnv,
    spec: EpisodeSpec,
    observers: Sequence[Observer] = (),
    on_progress: Callable[[int], None] | None = None,
    branch: BranchPoint | None = None,
) -> EpisodeResult:
    """One episode: the agent acts, ground truth judges. Observers see start, every step and the result."""
    goal = Goal.parse(spec.goal)
    score = PerceptionScore(min_sightings=agent.config.min_sightings)
    audit = BookkeepingAudit(goal.types(), min_sightings=agent.config.min_sightings)
    measured = _MeasuredEnv(env, goal)
    all_observers = [*observers, score, audit]
    if branch is None:  # a baseline's run() need not know the argument: only the OGAMUS agent branches
        outcome = agent.run(measured, spec, observers=all_observers, on_progress=on_progress)
    else:
        outcome = agent.run(measured, spec, observers=all_observers, on_progress=on_progress, branch=branch)
    result = score_episode(spec, goal, outcome, measured, score, audit)
    for observer in all_observers:
        observer.on_episode_end(result)
    return result


def score_episode(
    spec: EpisodeSpec, goal: Goal, outcome: AgentOutcome, env: _MeasuredEnv, score: PerceptionScore,
    audit: BookkeepingAudit | None = None,
) -> EpisodeResult:
    truth = _truth(outcome.final_observation)
    world_goal = goal.ignoring(DERIVED) if goal.predicates() & DERIVED else goal
    success = outcome.stopped and world_goal.holds({g.id: g.type for g in truth.objects}, truth.atoms)
    if success and spec.success_distance is not None:
        success = _in_view_within(goal, truth, spec.success_distance)
    if success:
        dts = 0.0
    elif len(goal.variable_types()) >= 2:
        dts = _pair_distance(goal, truth)
    else:
        dts = env.agent_distance(truth)
    walked = round(env.walked, 6)  # to the micrometre: the sum of a hundred float steps carries noise below that
    metrics: dict[str, Any] = dict(score.summary())
    if audit is not None:
        metrics.update(audit.metrics())
    for kind, count in outcome.step_kinds.items():  # where the steps went (the OGAMUS agent says)
        metrics[f"steps_{kind}"] = float(count)
    if goal.variable_types() and len(goal.variable_types()) == 1:
        metrics["success_robothor"] = float(success and _robothor_success(goal, truth))
    return EpisodeResult(
        episode=spec.episode, task=spec.task, success=success, steps=outcome.steps,
        reason=outcome.reason if not outcome.stopped or success else "stopped, goal false in ground truth",
        path_length=walked, shortest_path=env.start.shortest,
        spl=spl(success, env.start.shortest, walked) if math.isfinite(env.start.shortest) else 0.0,
        soft_spl=soft_spl(env.start.distance, dts, env.start.shortest, walked)
        if math.isfinite(env.start.shortest) else 0.0,
        dts=dts if math.isfinite(dts) else -1.0, planner_calls=outcome.planner_calls, metrics=metrics,
    )


def _position(observation: Observation) -> tuple[float, float]:
    """Where the camera stands on the floor, as the simulator says (its world pose; the map pose is the same
    motion in the episode's start frame)."""
    pose = observation.world_pose or observation.pose
    return (pose.x, pose.y)


def _truth(observation: Observation) -> GroundTruth:
    if observation.ground_truth is None:
        from ogamus.core.errors import ConfigError

        raise ConfigError("scoring an episode needs ground truth in the observations (simulator ground_truth=True)")
    return observation.ground_truth


def _objects_of(truth: GroundTruth, cls: str) -> list[GTObject]:
    return [g for g in truth.objects if g.type == cls]


def _pair_distance(goal: Goal, truth: GroundTruth) -> float:
    t1, t2 = goal.variable_types()[:2]
    pairs = [math.dist(a.position, b.position) for a in _objects_of(truth, t1) for b in _objects_of(truth, t2)]
    return min(pairs, default=math.inf)


def _pair_gap(goal: Goal, truth: GroundTruth) -> float:
    types = goal.variable_types()
    if len(types) < 2:
        return 0.0
    gaps = [math.dist(a.position[:2], b.position[:2]) for a in _objects_of(truth, types[0])
            for b in _objects_of(truth, types[1])]
    return min(gaps, default=0.0)


def _robothor_success(goal: Goal, truth: GroundTruth) -> bool:
    """The stricter RoboTHOR 2021 rule: a target visible and within 1.0 m when the agent stops."""
    return _in_view_within(goal, truth, 1.0)


def _in_view_within(goal: Goal, truth: GroundTruth, distance: float) -> bool:
    """An object of the goal's first type in view and within ``distance`` (horizontally, to its centre)."""
    t1 = goal.variable_types()[0]
    return any(g.visible_pixels > 0 and g.distance <= distance for g in _objects_of(truth, t1))
