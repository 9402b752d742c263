"""``ogamus diagnose --what-if``: each failure branched with ground-truth components says which one fixes it.

The failures are injected (``diagnose_plugins``): a detector blind to the goal class is fixed by the gt detector
and not by gt predicates; a predictor that claims the goal's ``close_to`` too early, the other way round.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ogamus.agent.agent import Agent, AgentConfig
from ogamus.cli import main
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.eval.runner import run_episode
from ogamus.sim import HouseholdEnv, SimConfig
from ogamus.whatif import fixed_by
from recorder import EpisodeRecorder

pytestmark = pytest.mark.slow  # what-if branches of recorded episodes

ROOM = SceneSpec("living_room", 2000)
START = (3.375, 2.525, 0.0)
OPEN = EpisodeSpec("open-box", "open", ROOM, "(exists (?o - box) (open ?o))", "open_close", START, 90.0, max_steps=40)
REACH = EpisodeSpec("reach-box", "objnav", ROOM, "(exists (?o - box) (and (viewing ?o) (close_to ?o)))", "objnav",
                    START, 90.0, max_steps=40)
CASES = {
    "blind": (OPEN, AgentConfig(detector="diagnose_plugins:BlindDetector", detector_args={"hidden": "box"})),
    "eager": (REACH, AgentConfig(predictor="diagnose_plugins:EagerPredictor",
                                 predictor_args={"cls": "box", "predicate": "close_to"})),
}


@pytest.fixture(scope="module")
def failures(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("what-if")
    with HouseholdEnv(SimConfig()) as env:
        for name, (spec, config) in CASES.items():
            with EpisodeRecorder(folder / "runs" / name, run_config={"case": name}) as recorder:
                result = run_episode(Agent(config), env, spec, [recorder])
            assert not result.success and recorder.last_file is not None
            shutil.move(recorder.last_file, folder / f"{name}.mcap")
    shutil.rmtree(folder / "runs")
    return folder


def test_what_if_names_the_component_that_fixes_each_failure(failures: Path, tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "branches"
    assert main(["diagnose", str(failures), "--what-if", str(out), "--json", "--out", str(tmp_path / "r.md")]) == 0
    report = json.loads(capsys.readouterr().out)
    by_file = {e["file"]: e for e in report["episodes"]}
    blind, eager = by_file["blind.mcap"]["what_if"], by_file["eager.mcap"]["what_if"]
    assert (blind["gt_detector"], blind["gt_predicates"], blind["fixed_by"]) == (True, False, "gt detector")
    assert (eager["gt_detector"], eager["gt_predicates"], eager["fixed_by"]) == (False, True, "gt predicates")
    assert eager["at"] == by_file["eager.mcap"]["first_divergence_step"] > 0  # branched where the belief went wrong
    assert report["what_if"]["fixed_by"]["gt detector"] == report["what_if"]["fixed_by"]["gt predicates"] == 1
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.mcap")) == [
        f"{swap}/{case}.mcap" for swap in ("gt_both", "gt_detector", "gt_predicates") for case in ("blind", "eager")]
    assert "## What if" in (tmp_path / "r.md").read_text()
    # a second run finds the branches made and gives the same answer
    assert main(["diagnose", str(failures), "--what-if", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["what_if"] == report["what_if"]


@pytest.mark.parametrize(("detector", "predicates", "both", "expected"), [
    (True, True, True, "either"), (True, False, True, "gt detector"), (False, True, False, "gt predicates"),
    (False, False, True, "both"), (False, False, False, "neither"), (None, None, None, "neither")])
def test_fixed_by(detector: bool | None, predicates: bool | None, both: bool | None, expected: str) -> None:
    assert fixed_by({"gt_detector": detector, "gt_predicates": predicates, "gt_both": both}) == expected
