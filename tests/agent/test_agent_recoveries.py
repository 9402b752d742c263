"""End-to-end: held-out episodes that each need one of the agent's recovery rules (and failed without it).

Copied from the shipped test set (``datasets/tasks/test_on.json``) so they do not move when it is
regenerated. Each test checks that the episode succeeds *and* that the rule it exists for was used.
"""

from __future__ import annotations

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.agent.testing import StepCollector
from ogamus.core.types import ActionKind, Atom, EpisodeSpec, SceneSpec, StepRecord
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig


def on_spec(layout: str, seed: int, item: str, receptacle: str, xy: tuple[float, float], yaw: float) -> EpisodeSpec:
    goal = f"(exists (?o1 - {item} ?o2 - {receptacle}) (on ?o1 ?o2))"
    return EpisodeSpec(f"on-{layout}-{seed}-0", "on", SceneSpec(layout, seed), goal, "on", (xy[0], xy[1], 0.0), yaw,
                       max_steps=200)


@pytest.fixture(scope="module")
def env() -> HouseholdEnv:
    with HouseholdEnv(SimConfig()) as e:
        yield e  # type: ignore[misc]


def run(env: HouseholdEnv, spec: EpisodeSpec) -> list[StepRecord]:
    steps = StepCollector()
    result = run_episode(Agent(AgentConfig()), env, spec, [steps])
    assert result.success, f"{spec.episode}: {result.reason} after {result.steps} steps"
    return steps.records


def test_a_bed_seen_only_in_part_is_still_anchored(env: HouseholdEnv) -> None:
    # from beside the bed, its box always touches the image border
    records = run(env, on_spec("bedroom", 2019, "cloth", "bed", (3.775, 2.825), 180.0))
    assert any(o.cls == "bed" for o in records[-1].belief.objects)


def test_a_put_that_lands_on_something_else_is_seen_and_put_right(env: HouseholdEnv) -> None:
    # the nearer burner carries a pan: aimed at that burner, the phone lands on the pan
    records = run(env, on_spec("kitchen", 2019, "cellphone", "stoveburner", (2.825, 1.375), 0.0))
    puts = [i for i, r in enumerate(records) if r.action.kind is ActionKind.PUT and r.result.success]
    assert len(puts) == 2, "the phone is put twice: once on the pan, then on a free burner"
    first, second = (records[i].action.object_id for i in puts)
    assert first != second
    # the frame after the first Put shows the phone on the pan: the goal is not believed, so no look, no Stop
    after_first = records[puts[0] + 1]
    assert Atom("on", ("cellphone_0", first)) not in after_first.belief.state
    assert after_first.plan.subgoal == "(pickup cellphone_0)"
    assert records[puts[1] + 1].plan.subgoal == "looking where the put object landed"
    assert records[puts[1] + 2].action.kind is ActionKind.STOP


def test_a_put_off_the_receptacle_is_retried_above_its_seen_face(env: HouseholdEnv) -> None:
    # the side table's estimated box reaches past it; carried at a slant the clock would not fit on it
    records = run(env, on_spec("bathroom", 2001, "alarmclock", "sidetable", (1.125, 2.425), 270.0))
    puts = [r for r in records if r.action.kind is ActionKind.PUT]
    assert [r.result.success for r in puts] == [False, True]
    assert "no object within" in puts[0].result.reason and puts[0].action.target != puts[1].action.target


def test_a_pickup_aimed_off_the_apple_on_a_plate_takes_the_plate(env: HouseholdEnv) -> None:
    """A fresh scene's episode (no task set holds it): the apple lies on the plate's middle, where the plate's
    seen face is. Aimed there, the PickUp took the apple, the agent carried it to a chair believing it held the
    plate and stopped (tests/eval/test_eval_diagnose_live.py diagnoses that run). Aimed off the apple, the
    plate is taken."""
    records = run(env, PLATE_UNDER_APPLE)
    picks = [i for i, r in enumerate(records) if r.action.kind is ActionKind.PICK_UP and r.result.success]
    truth = records[picks[0] + 1].observation.ground_truth
    assert truth is not None and [o.type for o in truth.objects if o.held] == ["plate"]


PLATE_UNDER_APPLE = on_spec("kitchen", 1500, "plate", "chair", (0.675, 1.525), 180.0)
