from collections.abc import Iterator
from dataclasses import replace

import pytest
from eval_helpers import TASKS_DIR

from ogamus.core.errors import ConfigError, RegistryError
from ogamus.core.types import ActionKind, EpisodeInfo, EpisodeResult, EpisodeSpec, StepRecord
from ogamus.eval.baselines import AGENTS, ROBOTHOR_RANDOM_ACTIONS, RandomAgent, RandomAgentConfig, agent_kind
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig
from ogamus.sim.tasks import load_tasks


class ActionLog:
    def __init__(self) -> None:
        self.started: list[EpisodeInfo] = []
        self.actions: list[str] = []
        self.moved = 0
        self.ended: list[EpisodeResult] = []

    def on_episode_start(self, info: EpisodeInfo) -> None:
        self.started.append(info)

    def on_step(self, record: StepRecord) -> None:
        assert record.action is not None
        self.actions.append(record.action.kind.value)
        if record.action.kind is ActionKind.MOVE_AHEAD and record.result is not None and record.result.success:
            self.moved += 1

    def on_episode_end(self, result: EpisodeResult) -> None:
        self.ended.append(result)


@pytest.fixture(scope="module")
def env() -> Iterator[HouseholdEnv]:
    with HouseholdEnv(SimConfig()) as household:
        yield household


@pytest.fixture(scope="module")
def spec() -> EpisodeSpec:
    return replace(load_tasks(TASKS_DIR / "test_objnav.json")[0], max_steps=30)


def run(agent: RandomAgent, env: HouseholdEnv, spec: EpisodeSpec) -> tuple[EpisodeResult, ActionLog]:
    log = ActionLog()
    result = run_episode(agent, env, spec, [log])  # type: ignore[arg-type]  # run_episode is typed for Agent
    return result, log


def test_random_agent_runs_scored_episodes_until_stop(env: HouseholdEnv, spec: EpisodeSpec) -> None:
    result, log = run(RandomAgent(RandomAgentConfig(seed=3)), env, spec)
    assert len(log.started) == 1 and log.ended == [result]
    assert log.started[0].config["agent"] == "random"
    assert set(log.actions) <= set(ROBOTHOR_RANDOM_ACTIONS)
    assert result.steps == len(log.actions) <= spec.max_steps
    assert result.planner_calls == 0
    if result.reason != "budget":  # it drew Stop: the last action, and nothing after it
        assert log.actions[-1] == "Stop" and log.actions.count("Stop") == 1
    assert result.path_length == pytest.approx(0.25 * log.moved)


def test_random_agent_is_seeded_per_episode(env: HouseholdEnv, spec: EpisodeSpec) -> None:
    no_stop = ("MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown")
    first, log_a = run(RandomAgent(RandomAgentConfig(seed=5, actions=no_stop)), env, spec)
    again, log_b = run(RandomAgent(RandomAgentConfig(seed=5, actions=no_stop)), env, spec)
    _, log_c = run(RandomAgent(RandomAgentConfig(seed=6, actions=no_stop)), env, spec)
    assert log_a.actions == log_b.actions and first.to_dict() == again.to_dict()
    assert log_a.actions != log_c.actions  # 30 draws from 5 actions: equal sequences would be a seeding bug
    assert first.steps == spec.max_steps and first.reason == "budget" and not first.success
    assert "Stop" not in log_a.actions


def test_random_agent_config_refuses_manipulation_and_unknown_actions() -> None:
    with pytest.raises(ConfigError, match="target-free"):
        RandomAgentConfig(actions=("MoveAhead", "PickUp"))
    with pytest.raises(ConfigError, match="target-free"):
        RandomAgentConfig(actions=("Fly",))
    with pytest.raises(ConfigError, match="non-empty"):
        RandomAgentConfig(actions=())
    assert RandomAgentConfig().kinds()[-1] is ActionKind.STOP


def test_agents_are_registered_by_name() -> None:
    assert {"ogamus", "random"} <= set(AGENTS.names())
    assert agent_kind("random").perceives is False and agent_kind("ogamus").perceives is True
    assert agent_kind("random").check_args({"actions": ["Jump"]})
    with pytest.raises(RegistryError, match="unknown agent"):
        agent_kind("dd-ppo")
