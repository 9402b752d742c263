"""End-to-end: the agent with ground-truth perception must solve one short episode of each task.

The episodes are written out here (copied from the shipped test sets) so the tests do not move
when the task files are regenerated.
"""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.agent.testing import StepCollector
from ogamus.belief.predictors import PredicatePredictor
from ogamus.core.classes import OPENABLE
from ogamus.core.types import ActionKind, Atom, Belief, EpisodeSpec, ObjectBelief, Observation, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.perception.pipeline import PerceptionPipeline
from ogamus.sim import HouseholdEnv, SimConfig

EPISODES = {
    "objnav": ("apartment", 2000, "(exists (?o - garbagecan) (and (viewing ?o) (close_to ?o)))", "objnav",
               (6.625, 8.475), 180.0, ()),
    "close": ("living_room", 2001, "(exists (?o - laptop) (not (open ?o)))", "open_close",
              (2.325, 1.025), 90.0, ("laptop",)),
    "open": ("living_room", 2000, "(exists (?o - box) (open ?o))", "open_close", (3.375, 2.525), 90.0, ()),
    "on": ("bathroom", 2006, "(exists (?o1 - cloth ?o2 - toilet) (on ?o1 ?o2))", "on", (4.425, 2.375), 180.0, ()),
}


def spec_for(task: str, max_steps: int = 120) -> EpisodeSpec:
    layout, seed, goal, domain, (x, y), yaw, open_at_start = EPISODES[task]
    return EpisodeSpec(f"{task}-test", task, SceneSpec(layout, seed), goal, domain, (x, y, 0.0), yaw,
                       max_steps=max_steps, open_at_start=open_at_start)


@pytest.fixture(scope="module")
def env() -> HouseholdEnv:
    with HouseholdEnv(SimConfig()) as e:
        yield e  # type: ignore[misc]


@pytest.mark.parametrize("task", sorted(EPISODES))
def test_agent_solves_a_short_episode_with_ground_truth(env: HouseholdEnv, task: str) -> None:
    steps = StepCollector()
    result = run_episode(Agent(AgentConfig()), env, spec_for(task), [steps])
    assert result.success, f"{task}: {result.reason} after {result.steps} steps"
    assert steps.ended and len(steps.records) == result.steps
    assert steps.records[-1].action is not None and steps.records[-1].action.kind is ActionKind.STOP
    assert [r.step for r in steps.records] == list(range(result.steps))
    assert 0.0 < result.spl <= 1.0 and result.dts == 0.0
    # the planner is called only when needed, far less than once a step
    assert 1 <= result.planner_calls <= max(2, result.steps // 5)
    assert result.metrics["P_Y"] > 0.9 and result.metrics["P_C"] > 0.8


def test_agent_is_deterministic(env: HouseholdEnv) -> None:
    runs = []
    for _ in range(2):
        steps = StepCollector()
        run_episode(Agent(AgentConfig()), env, spec_for("open", max_steps=25), [steps])
        runs.append([(str(r.action), r.belief.to_dict()) for r in steps.records])
    assert runs[0] == runs[1]


def test_budget_exhausted_is_a_failure(env: HouseholdEnv) -> None:
    result = run_episode(Agent(AgentConfig()), env, spec_for("on", max_steps=5))
    assert not result.success and result.reason == "budget" and result.steps == 5
    assert result.spl == 0.0 and result.dts > 0.0


class SureOfOpen:
    """Ground truth, except that every openable in view is reported ``open`` (or closed) with p 0.99."""

    requires_ground_truth = True

    def __init__(self, inner: PredicatePredictor, p_open: float) -> None:
        self.inner, self.p_open = inner, p_open

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        out = self.inner.predict(observation, belief, objects)
        out.update({Atom("open", (o.id,)): self.p_open for o in objects if o.seen_now and o.cls in OPENABLE})
        return out


@pytest.mark.parametrize(("task", "p_open", "action"), [("open", 0.99, ActionKind.OPEN),
                                                        ("close", 0.01, ActionKind.CLOSE)])
def test_perception_wrong_about_the_goal_state_does_not_stop_the_agent(
    env: HouseholdEnv, task: str, p_open: float, action: ActionKind
) -> None:
    # a box "seen open" from the start, an open laptop "seen closed": the agent still goes and acts
    agent = Agent(AgentConfig())
    pipeline = agent.pipeline
    agent.pipeline = PerceptionPipeline(pipeline.detector, SureOfOpen(pipeline.predictor, p_open), pipeline.config)
    steps = StepCollector()
    result = run_episode(agent, env, spec_for(task), [steps])
    assert result.success, f"{task}: {result.reason} after {result.steps} steps"
    assert any(r.action is not None and r.action.kind is action and r.result is not None and r.result.success
               for r in steps.records)
