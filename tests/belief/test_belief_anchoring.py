import pytest

from ogamus.belief import AnchoringConfig, anchor, confirmed, follow_manipulation, next_object_id
from ogamus.core import ConfigError, Detection, Intrinsics, ObjectBelief, Pose, Vec3

SMALL: Vec3 = (0.1, 0.1, 0.1)


def _det(cls: str, score: float = 0.9, box: tuple[int, int, int, int] = (0, 0, 10, 10)) -> Detection:
    return Detection(cls, score, box)


def _one(cls: str, position: Vec3, objects: tuple[ObjectBelief, ...] = (), step: int = 0,
         size: Vec3 = SMALL, **kwargs: object) -> tuple[ObjectBelief, ...]:
    return anchor([_det(cls)], [position], [size], objects, step, **kwargs)  # type: ignore[arg-type]


def test_a_detection_within_twenty_centimetres_merges() -> None:
    first = _one("apple", (1.0, 0.0, 0.8))
    assert [(o.id, o.sightings, o.seen_now) for o in first] == [("apple_0", 1, True)]
    second = anchor([_det("apple", 0.95, (5, 5, 9, 9))], [(1.15, 0.0, 0.8)], [SMALL], first, 3)
    (apple,) = second
    assert apple.id == "apple_0" and apple.sightings == 2
    assert apple.position == pytest.approx((1.075, 0.0, 0.8))  # running mean
    assert apple.score == 0.95 and apple.last_seen == 3 and apple.first_seen == 0
    assert apple.bbox == (5, 5, 9, 9) and apple.seen_now
    third = anchor([_det("apple", 0.5)], [(1.075, 0.1, 0.8)], [SMALL], second, 4)
    assert third[0].sightings == 3 and third[0].score == 0.95  # the best score is kept


def test_a_detection_beyond_twenty_centimetres_or_of_another_class_is_a_new_object() -> None:
    objects = _one("apple", (1.0, 0.0, 0.8))
    objects = _one("apple", (1.25, 0.0, 0.8), objects, step=1)
    objects = _one("mug", (1.0, 0.0, 0.8), objects, step=1)
    assert [o.id for o in objects] == ["apple_0", "apple_1", "mug_0"]
    assert objects[0].seen_now is False and objects[0].bbox is None  # not seen at step 1
    assert [o.sightings for o in objects] == [1, 1, 1]


def test_fresh_ids_continue_after_the_highest_index() -> None:
    existing = (ObjectBelief("apple_4", "apple", (5, 5, 0), SMALL, 2, 0.9, 0, 0),
                ObjectBelief("apple_juice_0", "apple_juice", (9, 9, 0), SMALL, 1, 0.9, 0, 0))
    assert next_object_id("apple", existing) == "apple_5"
    assert next_object_id("pan", existing) == "pan_0"
    objects = anchor([_det("apple"), _det("apple", 0.8)], [(0, 0, 0), (1, 0, 0)], [SMALL, SMALL], existing, 1)
    assert [o.id for o in objects] == ["apple_4", "apple_juice_0", "apple_5", "apple_6"]


def test_each_object_takes_at_most_one_detection_greedily_by_distance() -> None:
    objects = _one("apple", (1.0, 0.0, 0.8))
    objects = _one("apple", (1.3, 0.0, 0.8), objects)
    dets = [_det("apple", 0.9), _det("apple", 0.8), _det("apple", 0.7)]
    # pairs by distance: (1.02, apple_0) 0.02, (1.12, apple_0) 0.12, (1.45, apple_1) 0.15, (1.12, apple_1) 0.18
    result = anchor(dets, [(1.12, 0.0, 0.8), (1.02, 0.0, 0.8), (1.45, 0.0, 0.8)], [SMALL] * 3, objects, 1)
    by_id = {o.id: o for o in result}
    assert by_id["apple_0"].position[0] == pytest.approx(1.01)  # took the nearest, 1.02
    assert by_id["apple_1"].position[0] == pytest.approx(1.375)  # took 1.45 before 1.12 could
    assert by_id["apple_2"].position[0] == pytest.approx(1.12)  # both objects taken: a new one
    assert [o.sightings for o in result] == [2, 2, 1]


def test_duplicate_detections_in_one_frame_are_one_sighting() -> None:
    dets = [_det("apple", 0.6), _det("apple", 0.9)]
    result = anchor(dets, [(1.0, 0.0, 0.8), (1.03, 0.0, 0.8)], [SMALL, SMALL], (), 0)
    assert len(result) == 1 and result[0].score == 0.9 and result[0].position[0] == 1.03
    side_by_side = anchor(dets, [(1.0, 0.0, 0.8), (1.08, 0.0, 0.8)], [SMALL, SMALL], (), 0)
    assert [o.id for o in side_by_side] == ["apple_0", "apple_1"]


def test_detections_without_depth_are_not_anchored() -> None:
    assert anchor([_det("apple")], [None], [None], (), 0) == ()
    with pytest.raises(ValueError, match="one position"):
        anchor([_det("apple")], [], [], (), 0)


def test_large_objects_merge_across_viewpoints_by_their_extent() -> None:
    # a countertop 3 m long, seen from its left end, its middle, its right end: points 0.85 m apart
    views = [((0.6, 2.0, 0.9), ((0.0, 1.7, 0.0), (1.8, 2.3, 0.9))),
             ((1.45, 2.0, 0.9), ((0.6, 1.7, 0.0), (2.4, 2.3, 0.9))),
             ((2.3, 2.0, 0.9), ((1.5, 1.7, 0.0), (3.0, 2.3, 0.9)))]
    objects: tuple[ObjectBelief, ...] = ()
    for step, (point, box) in enumerate(views):
        objects = anchor([_det("countertop")], [point], [None], objects, step, bounds=[box])
    assert [o.id for o in objects] == ["countertop_0"]
    assert objects[0].sightings == 3
    assert objects[0].bounds == ((0.0, 1.7, 0.0), (3.0, 2.3, 0.9))  # the union of what was seen
    assert objects[0].size == pytest.approx((3.0, 0.6, 0.9))
    strict: tuple[ObjectBelief, ...] = ()
    for step, (point, box) in enumerate(views):
        strict = anchor([_det("countertop")], [point], [None], strict, step, bounds=[box],
                        config=AnchoringConfig(extent_merge=False))
    assert len(strict) == 3


def test_neighbouring_cabinets_stay_apart() -> None:
    left, right = ((0.0, 1.95, 0.0), (0.5, 2.0, 0.9)), ((0.52, 1.95, 0.0), (1.05, 2.0, 0.9))
    first = anchor([_det("cabinet")], [(0.25, 2.0, 0.45)], [None], (), 0, bounds=[left])
    both = anchor([_det("cabinet")], [(0.8, 2.0, 0.45)], [None], first, 1, bounds=[right])
    assert [o.id for o in both] == ["cabinet_0", "cabinet_1"]


def test_stacked_drawers_stay_apart() -> None:
    objects: tuple[ObjectBelief, ...] = ()
    for step in range(2):
        for z in (0.15, 0.40, 0.65):  # drawer fronts 0.25 m apart; boxes that took in part of a neighbour
            box = ((3.6, 0.8, z - 0.16), (3.62, 1.4, z + 0.16))
            objects = anchor([_det("drawer")], [(3.6, 1.1, z + 0.03 * step)], [None], objects, step, bounds=[box])
    assert [(o.id, o.sightings) for o in objects] == [("drawer_0", 2), ("drawer_1", 2), ("drawer_2", 2)]


def test_pickupables_keep_the_strict_rule_even_inside_a_big_estimated_box() -> None:
    apples = anchor([_det("apple")], [(1.0, 0.0, 0.8)], [None], (), 0, bounds=[((0.5, -0.5, 0.5), (1.5, 0.5, 1.0))])
    again = anchor([_det("apple")], [(1.3, 0.0, 0.8)], [SMALL], apples, 1)
    assert [o.id for o in again] == ["apple_0", "apple_1"]


def test_the_held_object_follows_the_camera_and_is_not_duplicated() -> None:
    camera = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    objects = _one("apple", (2.0, 0.0, 0.8))
    moved = follow_manipulation(objects, holding="apple_0", placed=None, camera=camera)
    assert moved[0].position == pytest.approx(tuple(0.5 * v + p for v, p in zip(camera.forward(), (0, 0, 1.5),
                                                                                   strict=True)))
    seen = anchor([_det("apple", 0.7)], [(0.3, 0.0, 1.2)], [SMALL], moved, 5, held="apple_0", camera=camera)
    assert [o.id for o in seen] == ["apple_0"]
    assert seen[0].position == (0.3, 0.0, 1.2) and seen[0].seen_now and seen[0].sightings == 1
    far = anchor([_det("apple", 0.7)], [(2.0, 0.0, 0.8)], [SMALL], moved, 5, held="apple_0", camera=camera)
    assert [o.id for o in far] == ["apple_0", "apple_1"]  # another apple where the held one used to be


def test_a_placed_object_rests_on_its_target_point() -> None:
    in_hand = ((0.25, -0.05, 1.15), (0.35, 0.05, 1.25))
    objects = anchor([_det("apple")], [(0.3, 0.0, 1.2)], [None], (), 0, bounds=[in_hand])
    placed = follow_manipulation(objects, holding=None, placed=("apple_0", (2.0, 1.0, 0.75)),
                                 camera=Pose(0, 0, 1.5, 0, 0))
    assert placed[0].bounds is not None
    assert placed[0].bounds[0] == pytest.approx((1.95, 0.95, 0.75))
    assert placed[0].bounds[1] == pytest.approx((2.05, 1.05, 0.85))
    assert placed[0].position == pytest.approx((2.0, 1.0, 0.8))


def test_a_placed_object_that_came_to_rest_elsewhere_takes_its_detection_there() -> None:
    """A bowl aimed at a dresser's edge fell onto the bed by it: the put object is where it is seen next, not a
    new symbol beside the old one left at the aimed point."""
    objects = anchor([_det("bowl")], [(0.3, 0.0, 1.2)], [SMALL], (), 0)
    placed = follow_manipulation(objects, holding=None, placed=("bowl_0", (1.23, 1.07, 0.82)),
                                 camera=Pose(0, 0, 1.5, 0, 0))
    landed = (1.31, 0.93, 0.6)
    seen = anchor([_det("bowl")], [landed], [SMALL], placed, 31, placed="bowl_0")
    assert [(o.id, o.position, o.sightings, o.seen_now) for o in seen] == [("bowl_0", landed, 2, True)]
    without = anchor([_det("bowl")], [landed], [SMALL], placed, 31)
    assert [o.id for o in without] == ["bowl_0", "bowl_1"]
    # another bowl standing there already is that bowl, and one far away is another bowl
    other = anchor([_det("bowl")], [landed], [SMALL], (*placed, *_one("bowl", (1.33, 0.95, 0.6), placed)[1:]), 31,
                   placed="bowl_0")
    assert [(o.id, o.sightings) for o in other] == [("bowl_0", 1), ("bowl_1", 2)]
    far = anchor([_det("bowl")], [(2.5, 1.0, 0.8)], [SMALL], placed, 31, placed="bowl_0")
    assert [o.id for o in far] == ["bowl_0", "bowl_1"]


def test_confirmed_needs_two_sightings_by_default() -> None:
    objects = _one("apple", (1.0, 0.0, 0.8))
    objects = _one("mug", (0.0, 0.0, 0.8), objects)
    objects = _one("apple", (1.0, 0.05, 0.8), objects, step=1)
    assert [o.id for o in confirmed(objects)] == ["apple_0"]
    assert [o.id for o in confirmed(objects, 1)] == ["apple_0", "mug_0"]
    assert len(objects) == 2  # unconfirmed objects are stored all the same


def test_anchoring_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="merge_distance"):
        AnchoringConfig(merge_distance=0.0)
    with pytest.raises(ConfigError, match="min_sightings"):
        AnchoringConfig(min_sightings=0)


def test_truncated_boxes_refresh_objects_but_never_move_or_duplicate_them() -> None:
    fridge_box = ((2.0, -0.4, 0.1), (2.6, 0.4, 1.9))
    fridge = anchor([_det("fridge")], [(2.0, 0.0, 1.0)], [None], (), 0, bounds=[fridge_box])
    camera = Pose(1.0, 0.0, 1.0, 0.0, 0.0)  # 1 m in front: the fridge spans pixels 30..70 x 5..95
    k = Intrinsics.from_fov(100, 100, 90.0)
    cut = Detection("fridge", 0.95, (30, 0, 71, 60))  # a box cut by the top border
    seen = anchor([cut], [(2.0, 0.0, 1.3)], [None], fridge, 1, camera=camera, intrinsics=k)
    assert len(seen) == 1 and seen[0].seen_now and seen[0].bbox == cut.bbox and seen[0].last_seen == 1
    assert seen[0].position == (2.0, 0.0, 1.0) and seen[0].sightings == 2  # not moved; confirms it
    again = anchor([cut], [(2.0, 0.0, 1.3)], [None], seen, 2, camera=camera, intrinsics=k)
    assert again[0].sightings == 2  # a partial view confirms, it does not count on
    assert seen[0].score == 0.95
    elsewhere = Detection("fridge", 0.95, (0, 40, 10, 60))  # at the left border, where no known fridge is
    nothing = anchor([elsewhere], [(2.0, 2.0, 1.0)], [None], fridge, 1, camera=camera, intrinsics=k)
    assert len(nothing) == 1 and not nothing[0].seen_now
    assert len(anchor([elsewhere], [(2.0, 2.0, 1.0)], [None], fridge, 1)) == 2  # without a view: anchored as usual


def test_a_large_class_never_seen_whole_gets_one_symbol_from_a_truncated_box() -> None:
    camera = Pose(1.0, 0.0, 1.0, 0.0, 0.0)
    k = Intrinsics.from_fov(100, 100, 90.0)
    bed_box = ((1.5, -1.0, 0.0), (3.5, 1.0, 0.6))
    cut = Detection("bed", 1.0, (0, 50, 100, 100))  # a bed beside the agent fills the lower image
    first = anchor([cut], [(2.0, 0.0, 0.5)], [None], (), 0, bounds=[bed_box], camera=camera, intrinsics=k)
    assert [o.cls for o in first] == ["bed"] and first[0].sightings == 1
    later = anchor([cut], [(2.1, 0.0, 0.5)], [None], first, 1, bounds=[bed_box], camera=camera, intrinsics=k)
    assert len(later) == 1 and later[0].sightings == 2 and later[0].position == first[0].position
    far = anchor([cut], [(6.0, 3.0, 0.5)], [None], later, 2, camera=camera, intrinsics=k)
    assert len(far) == 1  # the class has a symbol: a truncated box never adds another
    apple = Detection("apple", 1.0, (0, 40, 8, 48))
    # a small thing cut by the border waits to be seen whole
    assert anchor([apple], [(2.0, 1.9, 1.0)], [None], (), 0, camera=camera, intrinsics=k) == ()
