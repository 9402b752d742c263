"""Planner failures and misbehaving plug-ins: the agent explores on or stops with a reason; errors name the step."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.agent.testing import StepCollector
from ogamus.cli import main
from ogamus.core import PluginError, RegistryError
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig

SPEC = EpisodeSpec("plan", "open", SceneSpec("living_room", 2000), "(exists (?o - box) (open ?o))", "open_close",
                   (3.375, 2.525, 0.0), 90.0, max_steps=16)


@pytest.fixture(scope="module")
def env() -> Iterator[HouseholdEnv]:
    with HouseholdEnv(SimConfig()) as e:
        yield e


@pytest.mark.timeout(90)  # the sleeping driver must be killed at the planner timeout, not after its 120 s
@pytest.mark.parametrize("planner, status, says", [
    ("hardening_plugins:missing_driver", "error", "driver not found"),
    ("hardening_plugins:missing_python", "error", "cannot start Fast Downward"),
    ("hardening_plugins:crashing_driver", "error", "segfault in the search"),
    ("hardening_plugins:sleeping_driver", "timeout", "no plan within 0.5 s"),
    ("hardening_plugins:Unsolvable", "unsolvable", "fake planner"),
])
def test_a_failing_planner_is_recorded_and_the_agent_explores_on(env: HouseholdEnv, planner: str, status: str,
                                                                   says: str) -> None:
    steps = StepCollector()
    result = run_episode(Agent(AgentConfig(planner=planner, planner_timeout=0.5)), env, SPEC, [steps])
    assert result.steps == SPEC.max_steps and result.reason == "budget" and not result.success
    called = [r for r in steps.records if r.plan is not None and r.plan.replanned]
    assert called, "the goal object was in view: the planner must have been asked"
    assert all(r.plan is not None and r.plan.status == status and says in r.plan.message for r in called)
    after = steps.records[called[0].step + 1:]
    assert after and all(r.plan is not None and r.plan.subgoal.startswith(("explore", "idle")) for r in after)
    assert {r.action.kind.value for r in after if r.action is not None} - {"RotateLeft"}, "it moves, not just idles"


@pytest.mark.parametrize("spec, needle", [
    ("no_such_module_anywhere:Planner", "cannot import module 'no_such_module_anywhere'"),
    ("hardening_plugins:NoSuchPlanner", "has no attribute 'NoSuchPlanner'"),
    ("hardening_plugins:NotAPlanner", "does not follow the planner protocol"),
    ("hardening_plugins:broken_constructor", "raised while being created: ValueError: cannot open the planner's"),
])
def test_a_bad_plugin_is_a_clear_error_before_the_run(spec: str, needle: str) -> None:
    with pytest.raises((RegistryError, PluginError)) as caught:
        Agent(AgentConfig(planner=spec))
    assert needle in str(caught.value)
    with pytest.raises((RegistryError, PluginError)) as caught:
        Agent(AgentConfig(detector=spec.replace("Planner", "Detector")))
    assert "detector" in str(caught.value)


def test_the_cli_reports_a_bad_plugin_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "--goal", "(exists (?o - box) (open ?o))", "--domain", "open_close", "--layout",
                 "living_room", "--max-steps", "3", "--detector", "hardening_plugins:NotAPlanner"])
    err = capsys.readouterr().err.strip()
    assert code == 1 and err.startswith("ogamus run: error:") and "does not follow the detector protocol" in err


def test_a_planner_that_raises_mid_run_is_an_error_naming_the_step(env: HouseholdEnv) -> None:
    with pytest.raises(PluginError, match=r"planner .*hardening_plugins:Raising.* step 1"):
        run_episode(Agent(AgentConfig(planner="hardening_plugins:Raising")), env, SPEC, [StepCollector()])


def test_a_detector_that_raises_mid_run_is_an_error_naming_the_step(env: HouseholdEnv) -> None:
    with pytest.raises(PluginError, match=r"detector .*LateFailingDetector.* step 3"):
        run_episode(Agent(AgentConfig(detector="hardening_plugins:LateFailingDetector")), env, SPEC, [StepCollector()])


def test_replay_names_the_step_where_a_plugin_raised(tmp_path: Path) -> None:
    from replay.runner import ReplayOptions, replay_recording
    from replay.testing import record_live

    source = tmp_path / "gt.mcap"
    record_live(source, "gt", "gt", steps=6, seed=1)
    outcome = replay_recording(source, tmp_path / "out.mcap",
                               ReplayOptions(detector="hardening_plugins:LateFailingDetector"))
    assert outcome.status == "stopped" and outcome.stopped_at == 3 and outcome.steps_written == 3
    assert outcome.error is not None and "step 3" in outcome.error and "lost its GPU" in outcome.error
