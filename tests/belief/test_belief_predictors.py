from dataclasses import replace

import pytest

from ogamus.belief import PREDICTORS, GeometricPredictor, match_ground_truth
from ogamus.core import Atom, Belief, ConfigError, ObjectBelief, Observation, Pose, Vec3
from ogamus.perception import PerceptionPipeline
from ogamus.perception.testing import (
    PredictorContract,
    SyntheticObject,
    synthetic_observation,
    three_object_room,
    without_ground_truth,
)

TABLE_VIEW = Pose(0.6, 0.0, 1.5, 0.0, 30.0)


class TestEveryRegisteredPredictor(PredictorContract):
    @pytest.fixture(autouse=True, params=PREDICTORS.names())
    def _predictor_name(self, request: pytest.FixtureRequest) -> None:
        self.name = request.param

    def make_predictor(self):  # type: ignore[no-untyped-def]
        return PREDICTORS.create(self.name)


def _obj(oid: str, cls: str, lo: Vec3, hi: Vec3, seen: bool = True, position: Vec3 | None = None) -> ObjectBelief:
    centre = position or ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
    size = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
    return ObjectBelief(oid, cls, centre, size, 3, 0.9, 0, 0, (0, 0, 5, 5) if seen else None, seen, (lo, hi))


def _room_observation(**kwargs: object) -> Observation:
    return synthetic_observation(three_object_room(), TABLE_VIEW, **kwargs)  # type: ignore[arg-type]


def test_gt_translates_ground_truth_atoms_to_belief_ids() -> None:
    obs = _room_observation()
    objects = (
        _obj("apple_7", "apple", (1.75, -0.04, 0.75), (1.84, 0.04, 0.85)),
        _obj("diningtable_2", "diningtable", (1.5, -0.36, 0.05), (1.9, 0.36, 0.75)),
        _obj("fridge_0", "fridge", (2.0, 1.0, 0.3), (2.5, 1.5, 1.7), seen=False),
        _obj("apple_8", "apple", (1.76, -0.03, 0.75), (1.85, 0.05, 0.85)),  # a second symbol for the same apple
        _obj("mug_0", "mug", (0.0, 0.0, 0.0), (0.1, 0.1, 0.1)),  # a false positive: no GT mug
    )
    previous = Belief(probabilities=((Atom("on", ("apple_7", "fridge_0")), 0.95),),
                      state=frozenset({Atom("on", ("apple_7", "fridge_0"))}))
    out = PREDICTORS.create("gt").predict(obs, previous, objects)
    assert out[Atom("on", ("apple_7", "diningtable_2"))] == 1.0
    assert out[Atom("hand_free")] == 1.0
    assert out[Atom("close_to", ("apple_7",))] == 1.0 and out[Atom("viewing", ("fridge_0",))] == 1.0
    assert out[Atom("on", ("apple_7", "fridge_0"))] == 0.0  # believed before, false now: retracted
    assert Atom("open", ("fridge_0",)) not in out  # fridge not seen: no opinion, memory keeps its state
    assert not any("apple_8" in a.args or "mug_0" in a.args for a in out)  # unmatched symbols: no opinion
    assert set(out.values()) <= {0.0, 1.0}


def test_gt_reports_open_of_seen_openables_both_ways() -> None:
    objects = (_obj("fridge_0", "fridge", (2.0, 1.0, 0.3), (2.5, 1.5, 1.7)),)
    closed = PREDICTORS.create("gt").predict(_room_observation(), Belief(), objects)
    assert closed[Atom("open", ("fridge_0",))] == 0.0
    room = tuple(o if o.id != "fridge_a" else SyntheticObject(o.id, o.type, o.aabb_min, o.aabb_max, is_open=True)
                 for o in three_object_room())
    opened = PREDICTORS.create("gt").predict(synthetic_observation(room, TABLE_VIEW), Belief(), objects)
    assert opened[Atom("open", ("fridge_0",))] == 1.0


def test_matching_is_one_to_one_and_measures_to_the_box() -> None:
    gt = _room_observation().ground_truth
    assert gt is not None
    objects = (
        _obj("apple_1", "apple", (1.7, 0.0, 0.7), (1.8, 0.1, 0.8), position=(1.9, 0.3, 0.8)),  # 0.25 m off
        _obj("apple_0", "apple", (1.7, 0.0, 0.7), (1.8, 0.1, 0.8), position=(1.8, 0.0, 0.8)),  # on the apple
        _obj("fridge_0", "fridge", (2.0, 1.0, 0.3), (2.1, 1.7, 1.7), position=(2.0, 1.05, 1.7)),  # a corner
        _obj("countertop_0", "countertop", (0, 0, 0), (1, 1, 1)),
    )
    matched = match_ground_truth(objects, gt)
    # the fridge point is 0.8 m from the fridge's centre but on its surface
    assert matched == {"apple_0": "apple_a", "fridge_0": "fridge_a"}
    assert match_ground_truth(objects, gt, max_distance=0.01) == {"apple_0": "apple_a", "fridge_0": "fridge_a"}


def test_geometric_on_close_to_and_viewing_in_the_three_object_room() -> None:
    pipeline = PerceptionPipeline.from_names("gt", "geometric")
    belief = pipeline.step(_room_observation(step=0), Belief())
    belief = pipeline.step(synthetic_observation(three_object_room(), Pose(0.8, 0.3, 1.5, 40.0, 30.0), step=1),
                           belief)
    p = belief.probability()
    assert p[Atom("on", ("apple_0", "diningtable_0"))] >= 0.9
    assert Atom("on", ("apple_0", "diningtable_0")) in belief.state
    assert not any(a.predicate == "on" and a.args[0] != "apple_0" for a in p)  # only pickupables rest on things
    assert Atom("close_to", ("diningtable_0",)) in belief.state
    assert Atom("close_to", ("fridge_0",)) not in belief.state  # 1.9 m from the camera
    assert {a.args[0] for a in belief.state if a.predicate == "viewing"} == {"apple_0", "diningtable_0", "fridge_0"}
    # turn away: viewing goes, the apple stays on the table (memory)
    away = pipeline.step(synthetic_observation(three_object_room(), Pose(0.8, 0.3, 1.5, 200.0, 0.0), step=2), belief)
    assert not any(a.predicate == "viewing" for a in away.state)
    assert Atom("on", ("apple_0", "diningtable_0")) in away.state


def test_geometric_inside_and_one_support_per_object() -> None:
    predictor = GeometricPredictor()
    fridge = _obj("fridge_0", "fridge", (2.0, 1.0, 0.0), (2.7, 1.7, 1.8), seen=False)
    in_fridge = _obj("apple_0", "apple", (2.3, 1.3, 0.9), (2.38, 1.38, 0.98))
    table = _obj("diningtable_0", "diningtable", (0.0, 0.0, 0.0), (1.0, 1.0, 0.75), seen=False)
    plate = _obj("plate_0", "plate", (0.3, 0.3, 0.75), (0.55, 0.55, 0.77), seen=False)
    on_plate = _obj("tomato_0", "tomato", (0.4, 0.4, 0.77), (0.47, 0.47, 0.84))
    out = predictor.predict(_room_observation(), Belief(), (fridge, in_fridge, table, plate, on_plate))
    assert out[Atom("inside", ("apple_0", "fridge_0"))] >= 0.9
    assert out.get(Atom("on", ("apple_0", "fridge_0")), 0.0) < 0.1
    assert out[Atom("on", ("tomato_0", "plate_0"))] >= 0.9
    assert out.get(Atom("on", ("tomato_0", "diningtable_0")), 0.0) < 0.1
    assert Atom("on", ("plate_0", "diningtable_0")) not in out  # neither plate nor table is seen: no opinion


def test_geometric_retracts_stale_atoms_and_ignores_the_held_object() -> None:
    table = _obj("diningtable_0", "diningtable", (0.0, 0.0, 0.0), (1.0, 1.0, 0.75))
    apple = _obj("apple_0", "apple", (3.0, 3.0, 1.0), (3.1, 3.1, 1.1))
    stale = Atom("on", ("apple_0", "diningtable_0"))
    previous = Belief(probabilities=((stale, 1.0),), state=frozenset({stale}))
    out = GeometricPredictor().predict(_room_observation(), previous, (table, apple))
    assert out[stale] == pytest.approx(0.0, abs=1e-6)
    held = Belief(holding="apple_0", probabilities=previous.probabilities, state=previous.state)
    assert stale not in GeometricPredictor().predict(_room_observation(), held, (table, apple))


def test_geometric_open_comes_only_from_ground_truth() -> None:
    fridge = _obj("fridge_0", "fridge", (2.0, 1.0, 0.3), (2.5, 1.5, 1.7))
    with_gt = GeometricPredictor().predict(_room_observation(), Belief(), (fridge,))
    assert with_gt[Atom("open", ("fridge_0",))] == 0.0
    without = GeometricPredictor().predict(without_ground_truth(_room_observation()), Belief(), (fridge,))
    assert not any(a.predicate == "open" for a in without)


def test_predictor_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="close_distance"):
        GeometricPredictor(close_distance=0.0)
    with pytest.raises(ConfigError, match="match_distance"):
        PREDICTORS.create("gt", match_distance=-1.0)


def _table(sightings: int) -> ObjectBelief:
    table = _obj("diningtable_0", "diningtable", (1.5, -0.4, 0.0), (2.3, 0.4, 0.75), False, (1.6, 0.0, 0.7))
    return replace(table, sightings=sightings)


def test_geometric_viewing_of_undetected_furniture_from_depth() -> None:
    obs = synthetic_observation(three_object_room(), Pose(0.9, 0.0, 1.5, 0.0, 30.0))
    viewing = Atom("viewing", ("diningtable_0",))
    # the table fills the lower part of the view, undetected: its box holds the depth points there
    assert GeometricPredictor().predict(obs, Belief(), (_table(3),))[viewing] == 1.0
    assert viewing not in GeometricPredictor().predict(obs, Belief(), (_table(2),))  # seen too rarely
    assert viewing not in GeometricPredictor(depth_view_share=0.0).predict(obs, Belief(), (_table(3),))  # off
    # turned away, the same table is not in view; nor is a small thing, whose box is not trusted for it
    away = synthetic_observation(three_object_room(), Pose(0.9, 0.0, 1.5, 180.0, 30.0))
    assert viewing not in GeometricPredictor().predict(away, Belief(), (_table(3),))
    apple = _obj("apple_0", "apple", (1.5, -0.4, 0.0), (2.3, 0.4, 0.75), seen=False, position=(1.6, 0.0, 0.7))
    assert Atom("viewing", ("apple_0",)) not in GeometricPredictor().predict(obs, Belief(), (apple,))
    # far from the camera (not close_to), depth is not asked
    far = GeometricPredictor(close_distance=0.5).predict(obs, Belief(), (_table(3),))
    assert viewing not in far


def test_depth_viewing_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="depth_view_share"):
        GeometricPredictor(depth_view_share=1.5)
    with pytest.raises(ConfigError, match="depth_view_sightings"):
        GeometricPredictor(depth_view_sightings=0)
