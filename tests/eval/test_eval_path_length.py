"""SPL's path length is what the simulator measured, not the agent's account of its moves."""

from __future__ import annotations

import dataclasses

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.agent.testing import StepCollector
from ogamus.core.types import Action, ActionKind, ActionResult, EpisodeSpec, Observation, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig

SPEC = EpisodeSpec("walk", "objnav", SceneSpec("living_room", 2000), "(exists (?o - box) (and (viewing ?o) "
                   "(close_to ?o)))", "objnav", (3.375, 2.525, 0.0), 90.0, max_steps=40)


def test_the_path_is_the_simulators_displacement() -> None:
    steps = StepCollector()
    with HouseholdEnv(SimConfig()) as env:
        result = run_episode(Agent(AgentConfig()), env, SPEC, [steps])
    moves = _moves(steps)
    assert moves > 0 and result.path_length == 0.25 * moves  # the simulator moves exactly 0.25 m a step


class _ShortSteps(HouseholdEnv):
    """Every successful MoveAhead reports a camera 0.1 m further along x than the simulator put it."""

    drift = 0.0

    def step(self, action: Action) -> tuple[Observation, ActionResult]:
        observation, result = super().step(action)
        if action.kind is ActionKind.MOVE_AHEAD and result.success:
            self.drift += 0.1
        assert observation.world_pose is not None
        moved = dataclasses.replace(observation.world_pose, x=observation.world_pose.x + self.drift)
        return dataclasses.replace(observation, world_pose=moved), result


def _moves(steps: StepCollector) -> int:
    return sum(r.action is not None and r.action.kind is ActionKind.MOVE_AHEAD and r.result is not None
               and r.result.success for r in steps.records)


def test_a_different_measured_displacement_changes_the_path() -> None:
    steps = StepCollector()
    with _ShortSteps(SimConfig()) as env:
        result = run_episode(Agent(AgentConfig()), env, SPEC, [steps])
    assert _moves(steps) > 0 and result.path_length != 0.25 * _moves(steps)  # the measured path, not 0.25 a move
