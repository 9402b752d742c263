import math

import numpy as np
import pytest

from ogamus.core.types import Atom, Belief, EpisodeResult, GroundTruth, GTObject, ObjectBelief
from ogamus.eval.metrics import PerceptionScore, aggregate, match_objects, soft_spl, spl, wilson_interval


def test_wilson_interval_matches_published_values() -> None:
    # Wilson (1927) / Newcombe (1998) table: 81/263 -> 0.2553-0.3662; 8/10 -> 0.4902-0.9433
    lo, hi = wilson_interval(81, 263)
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)
    lo, hi = wilson_interval(8, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.4902, 0.9433)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(0, 20)
    assert lo == 0.0 and 0.16 < hi < 0.17
    with pytest.raises(ValueError):
        wilson_interval(5, 3)


def test_spl_and_soft_spl_by_hand() -> None:
    assert spl(True, 4.0, 8.0) == 0.5
    assert spl(True, 4.0, 2.0) == 1.0  # a path shorter than the shortest is clipped
    assert spl(False, 4.0, 4.0) == 0.0
    assert spl(True, 0.0, 3.0) == 1.0
    # progress 1 - 1/4 = 0.75, efficiency 4/8
    assert soft_spl(4.0, 1.0, 4.0, 8.0) == pytest.approx(0.375)
    assert soft_spl(4.0, 6.0, 4.0, 8.0) == 0.0


def _gt(oid: str, cls: str, pos: tuple[float, float, float], pixels: int = 100) -> GTObject:
    lo = tuple(p - 0.05 for p in pos)
    hi = tuple(p + 0.05 for p in pos)
    return GTObject(oid, cls, 0, pos, lo, hi, visible_pixels=pixels)  # type: ignore[arg-type]


def _obj(oid: str, cls: str, pos: tuple[float, float, float], sightings: int = 3) -> ObjectBelief:
    return ObjectBelief(oid, cls, pos, (0.1, 0.1, 0.1), sightings, 1.0, 0, 0)


def test_matching_is_one_to_one_by_class_and_distance() -> None:
    objects = [_obj("apple_0", "apple", (0, 0, 1)), _obj("apple_1", "apple", (0.1, 0, 1)),
               _obj("mug_0", "mug", (2, 0, 1))]
    truth = [_gt("apple_7", "apple", (0.08, 0, 1)), _gt("mug_3", "mug", (2.6, 0, 1))]
    assert match_objects(objects, truth) == {"apple_1": "apple_7"}


def test_perception_score_by_hand() -> None:
    truth = GroundTruth(
        np.zeros((2, 2), np.int32),
        (_gt("apple_7", "apple", (0, 0, 1)), _gt("table_2", "diningtable", (0, 0, 0.7)),
         _gt("mug_3", "mug", (3, 0, 1), pixels=50)),
        frozenset({Atom("on", ("apple_7", "table_2")), Atom("close_to", ("apple_7",)),
                   Atom("close_to", ("mug_3",))}),
    )
    belief = Belief(
        0, (_obj("apple_0", "apple", (0.1, 0, 1)), _obj("diningtable_0", "diningtable", (0, 0.1, 0.7)),
            _obj("cup_0", "cup", (5, 5, 1))),
        state=frozenset({Atom("on", ("apple_0", "diningtable_0")), Atom("viewing", ("apple_0",)),
                         Atom("hand_free")}),
    )
    score = PerceptionScore()
    score.add(belief, truth)
    summary = score.summary()
    # predicted {on, viewing}; actual over matched objects {on, close_to(apple)}: 1 hit each way
    assert summary["P_Y"] == 0.5 and summary["R_Y"] == 0.5
    assert summary["P_Y[on]"] == 1.0 and summary["R_Y[close_to]"] == 0.0
    # 2 of 3 confirmed objects match; 2 of 3 seen GT objects are matched
    assert summary["P_C"] == pytest.approx(2 / 3) and summary["R_C"] == pytest.approx(2 / 3)


def test_aggregate_means_and_interval() -> None:
    results = [EpisodeResult("a", "t", True, 10, "stop", spl=1.0, planner_calls=1),
               EpisodeResult("b", "t", False, 30, "budget", spl=0.0, dts=2.0, planner_calls=3)]
    agg = aggregate(results)
    assert agg.successes == 1 and agg.success_rate == 0.5
    assert agg.means["spl"] == 0.5 and agg.means["steps"] == 20.0
    assert agg.means["planner_calls_per_step"] == pytest.approx((0.1 + 0.1) / 2)
    assert math.isclose(sum(agg.success_interval) / 2, 0.5, abs_tol=0.01)
