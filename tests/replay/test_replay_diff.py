"""The diff: what changed against the logged belief, and precision/recall of both against ground truth."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ogamus.belief.predictors import GroundTruthPredictor
from ogamus.core import Atom, Belief, GroundTruth, GTObject, ObjectBelief, Observation
from recorder.reader import EpisodeReader
from replay.diff import ALL, EpisodeDiff, diff_beliefs, score_belief
from replay.runner import ReplayOptions, replay_recording


class BrokenPredictor:
    """A deliberately bad user predictor: every object is on every other one, and nothing is ever viewed."""

    requires_ground_truth = False

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        return {Atom("on", (a.id, b.id)): 1.0 for a in objects for b in objects if a.id != b.id}


class HalfTruthPredictor:
    """The GT predictor with every probability scaled: below the threshold, so nothing enters the state."""

    requires_ground_truth = True

    def __init__(self, scale: float = 0.5) -> None:
        self.scale = scale
        self.inner = GroundTruthPredictor()

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        return {a: p * self.scale for a, p in self.inner.predict(observation, belief, objects).items()}


def _obj(oid: str, cls: str, x: float, sightings: int = 3) -> ObjectBelief:
    return ObjectBelief(oid, cls, (x, 0.0, 0.5), (0.1, 0.1, 0.1), sightings, 1.0, 0, 1)


def _gt(gid: str, cls: str, x: float) -> GTObject:
    return GTObject(gid, cls, 0, (x, 0.0, 0.5), (x - 0.05, -0.05, 0.45), (x + 0.05, 0.05, 0.55))


def test_diff_beliefs_names_every_kind_of_change() -> None:
    apple, mug, cup = _obj("apple_0", "apple", 0.0), _obj("mug_0", "mug", 1.0), _obj("cup_0", "cup", 2.0)
    on, view, close = Atom("on", ("apple_0", "mug_0")), Atom("viewing", ("apple_0",)), Atom("close_to", ("mug_0",))
    logged = Belief(3, (apple, mug), ((on, 0.95), (view, 1.0)), frozenset({on, view}))
    replayed = Belief(3, (apple, cup), ((on, 0.5), (close, 1.0)), frozenset({close}))
    d = diff_beliefs(logged, replayed)
    assert d.step == 3 and not d.identical
    assert d.added == (("(close_to mug_0)", 1.0),)
    assert d.removed == (("(viewing apple_0)", 1.0),)
    assert d.changed == (("(on apple_0 mug_0)", 0.95, 0.5),)
    assert d.state_added == ("(close_to mug_0)",)
    assert d.state_removed == ("(on apple_0 mug_0)", "(viewing apple_0)")
    assert (d.objects_appeared, d.objects_vanished) == (("cup_0",), ("mug_0",))
    assert d.logged_score is None  # no ground truth given
    assert diff_beliefs(logged, logged).identical


def test_score_belief_counts_per_predicate_over_matched_objects() -> None:
    apple, table = _obj("apple_0", "apple", 0.0), _obj("diningtable_0", "diningtable", 1.0)
    unconfirmed = _obj("mug_0", "mug", 2.0, sightings=1)
    state = frozenset({Atom("viewing", ("apple_0",)), Atom("on", ("apple_0", "diningtable_0")),
                       Atom("viewing", ("mug_0",))})
    truth = GroundTruth(instance_mask=__import__("numpy").zeros((1, 1), "int32"),
                        objects=(_gt("apple_7", "apple", 0.1), _gt("table_2", "diningtable", 1.0),
                                 _gt("mug_1", "mug", 2.0)),
                        atoms=frozenset({Atom("viewing", ("apple_7",)), Atom("viewing", ("table_2",)),
                                         Atom("viewing", ("mug_1",))}))
    score = score_belief(Belief(0, (apple, table, unconfirmed), (), state), truth)
    assert (score["viewing"].true_positives, score["viewing"].predicted, score["viewing"].actual) == (1, 1, 2)
    assert (score["on"].true_positives, score["on"].predicted, score["on"].actual) == (0, 1, 0)
    assert score[ALL].precision == 0.5 and score[ALL].recall == 0.5


def test_a_broken_user_predictor_scores_worse_than_the_one_that_made_the_recording(
        gt_recording: Path, tmp_path: Path) -> None:
    faithful = replay_recording(gt_recording, tmp_path / "same.mcap").diff
    broken = replay_recording(gt_recording, tmp_path / "broken.mcap",
                              ReplayOptions(predictor=f"{__name__}:BrokenPredictor")).diff
    assert faithful is not None and broken is not None
    assert faithful.totals["identical_steps"] == faithful.totals["steps"]
    assert faithful.totals["logged"] == faithful.totals["replayed"]
    old, new = broken.totals["logged"][ALL], broken.totals["replayed"][ALL]
    assert old["actual"] > 0 and old["tp"] > 0
    assert new["recall"] < old["recall"] and new["precision"] < old["precision"]
    assert broken.totals["logged"] == faithful.totals["logged"]  # the logged side does not depend on the replay
    assert broken.totals["atoms_removed"] > 0 and broken.totals["identical_steps"] < broken.totals["steps"]
    assert broken.predictor == f"{__name__}:BrokenPredictor" and broken.logged_predictor == "gt"


def test_predictor_args_reach_the_user_predictor(gt_recording: Path, tmp_path: Path) -> None:
    name = f"{__name__}:HalfTruthPredictor"
    low = replay_recording(gt_recording, tmp_path / "low.mcap",
                           ReplayOptions(predictor=name, predictor_args={"scale": 0.5})).diff
    full = replay_recording(gt_recording, tmp_path / "full.mcap",
                            ReplayOptions(predictor=name, predictor_args={"scale": 1.0})).diff
    assert low is not None and full is not None
    assert full.totals["identical_steps"] == full.totals["steps"]  # scale 1 is the GT predictor
    assert low.totals["atoms_changed"] > 0
    assert low.totals["replayed"][ALL]["recall"] < full.totals["replayed"][ALL]["recall"]


def test_episode_diff_round_trips_through_json(gt_recording: Path, tmp_path: Path) -> None:
    import json

    diff = replay_recording(gt_recording, tmp_path / "o.mcap", ReplayOptions(predictor="geometric")).diff
    assert diff is not None
    again = EpisodeDiff.from_dict(json.loads(json.dumps(diff.to_dict())))
    assert again.to_dict() == diff.to_dict()


def test_a_belief_diffed_with_itself_is_what_an_equal_copy_gives(gt_recording: Path) -> None:
    """``diff_beliefs(b, b)`` (a faithful replay's) takes a short way: the same step diff as an equal copy's."""
    for record in EpisodeReader(gt_recording).steps():
        copy = Belief.from_dict(record.belief.to_dict())
        truth = record.observation.ground_truth
        for gt in (truth, None):
            assert diff_beliefs(record.belief, record.belief, gt, skipped="x") == \
                diff_beliefs(copy, record.belief, gt, skipped="x")
