"""End-to-end: a real episode recorded by the agent, diagnosed from the recording alone."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.agent.config import ExecutiveConfig
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig
from recorder import EpisodeRecorder
from replay.diagnose import diagnose_recording


def test_a_pickup_that_took_the_thing_on_the_goal_object_is_diagnosed_as_such(tmp_path: Path) -> None:
    """Aimed at the seen face of a plate under an apple (the rule that aims off it switched off), the PickUp
    takes the apple; the agent carries it to a chair believing it holds the plate and stops. The predicate the
    stop rested on is false, but the cause named is the PickUp, with what it meant and what it took."""
    spec = EpisodeSpec("on-kitchen-1500-0", "on", SceneSpec("kitchen", 1500),
                       "(exists (?o1 - plate ?o2 - chair) (on ?o1 ?o2))", "on", (0.675, 1.525, 0.0), 180.0,
                       max_steps=200)
    config = dataclasses.replace(AgentConfig(), executive=ExecutiveConfig(pick_clearance=0.0))
    with HouseholdEnv(SimConfig()) as env, \
            EpisodeRecorder(tmp_path, run_config=config.to_dict(), separate_process=False) as recorder:
        result = run_episode(Agent(config), env, spec, [recorder])
    assert not result.success and "goal false" in result.reason
    diagnosis = diagnose_recording(next(tmp_path.glob("*.mcap")))
    assert diagnosis.cause == "wrong_pickup", diagnosis.summary
    evidence = diagnosis.evidence
    assert evidence["meant"].startswith("plate_") and evidence["taken"].startswith("apple_")
    assert evidence["symbol"].startswith("plate_") and evidence["pickup_step"] < evidence["first_step"]
