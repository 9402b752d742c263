"""Where the agent aims a manipulation, rule by rule."""

from __future__ import annotations

import math

import pytest

from ogamus.agent.compiler import aim, approach_radius
from ogamus.agent.config import ExecutiveConfig
from ogamus.core.types import ActionKind, Belief, ObjectBelief


def belief(objects: list[ObjectBelief]) -> Belief:
    return Belief(step=5, objects=tuple(objects))


def test_a_put_is_aimed_clear_of_what_stands_there_then_straight_above_the_face_then_at_it() -> None:
    """The estimated box of a side table may reach past it, or a plate may stand where the Put aims:
    each retry aims more conservatively (test_agent_recoveries runs one such episode end to end)."""
    table = ObjectBelief("sidetable_0", "sidetable", (1.0, 0.0, 0.3), (0.8, 0.8, 0.5), 5, 0.9, 0, 5,
                         bounds=((0.6, -0.4, 0.0), (1.4, 0.4, 0.5)))
    plate = ObjectBelief("plate_0", "plate", (1.0, 0.0, 0.51), (0.1, 0.1, 0.02), 5, 0.9, 0, 5,
                         bounds=((0.95, -0.05, 0.5), (1.05, 0.05, 0.52)))
    seen = belief([table, plate])
    first, second, third = (aim(ActionKind.PUT, table, seen, attempt) for attempt in range(3))
    assert first[2] == pytest.approx(0.49) and math.dist(first[:2], (1.0, 0.0)) > 0.1  # beside the plate
    assert math.dist(first[:2], (1.0, 0.0)) <= 0.35 + 1e-9
    assert second == pytest.approx((1.0, 0.0, 0.49)) and third == (1.0, 0.0, 0.3)
    assert aim(ActionKind.PUT, table, belief([table])) == pytest.approx((1.0, 0.0, 0.49))  # nothing there
    assert aim(ActionKind.PICK_UP, plate, seen) == plate.position


def test_furniture_beside_a_table_does_not_crowd_its_surface() -> None:
    """Chairs round a table: their boxes reach over it from below, they do not stand on it."""
    table = ObjectBelief("diningtable_0", "diningtable", (1.0, 0.0, 0.3), (2.0, 1.6, 0.76), 8, 0.9, 0, 5,
                         bounds=((0.0, -0.8, 0.0), (2.0, 0.8, 0.76)))
    plate = ObjectBelief("plate_0", "plate", (1.05, 0.05, 0.76), (0.24, 0.24, 0.02), 9, 0.9, 0, 5,
                         bounds=((0.93, -0.07, 0.75), (1.17, 0.17, 0.77)))
    chairs = [ObjectBelief(f"chair_{k}", "chair", (cx, 0.0, 0.4), (1.0, 1.6, 0.58), 9, 0.9, 0, 5,
                           bounds=((cx - 0.5, -0.8, 0.25), (cx + 0.5, 0.8, 0.83))) for k, cx in enumerate((0.5, 1.5))]
    point = aim(ActionKind.PUT, table, belief([table, plate, *chairs]))
    assert point[2] == pytest.approx(0.75)
    assert math.hypot(max(0.93 - point[0], 0.0, point[0] - 1.17), max(-0.07 - point[1], 0.0, point[1] - 0.17)) >= 0.1


def test_a_put_into_a_cup_aims_at_its_middle_not_its_near_rim() -> None:
    cup = ObjectBelief("cup_0", "cup", (0.19, 0.83, 1.0), (0.08, 0.08, 0.1), 30, 0.9, 0, 5,
                       bounds=((0.14, 0.87, 0.92), (0.22, 0.95, 1.02)))
    first, second = (aim(ActionKind.PUT, cup, belief([cup]), attempt) for attempt in range(2))
    assert first == pytest.approx((0.18, 0.91, 1.01))
    assert second == pytest.approx((0.19, 0.83, 1.01))  # the retry: straight above the seen face


def camera_distance(radius: float, camera_height: float, obj: ObjectBelief) -> float:
    return math.hypot(radius, camera_height - obj.position[2])


def test_the_approach_radius_puts_the_camera_within_close_to_of_an_openables_position() -> None:
    """close_to (1.5 m) is measured from the camera to an object's position: an open box on the floor,
    its top at 0.28 m but its position at 0.11 m, must be approached nearer than its top would say."""
    box = ObjectBelief("box_0", "box", (1.0, 0.0, 0.11), (0.4, 0.4, 0.28), 5, 0.9, 0, 5,
                       bounds=((0.8, -0.2, 0.0), (1.2, 0.2, 0.28)))
    radius = approach_radius(box, 1.5, 1.0)
    assert camera_distance(radius, 1.5, box) < 1.5
    top_reckoned = math.sqrt(1.4**2 - (1.5 - 0.28) ** 2)  # what a radius from the box top would allow
    assert camera_distance(top_reckoned, 1.5, box) > 1.5 and radius < top_reckoned
    fridge = ObjectBelief("fridge_0", "fridge", (1.0, 0.0, 1.0), (0.8, 0.8, 1.8), 5, 0.9, 0, 5,
                          bounds=((0.6, -0.4, 0.0), (1.4, 0.4, 1.8)))
    assert approach_radius(fridge, 1.5, 1.0) == 1.0  # eye level: the configured approach distance
    pen = ObjectBelief("pen_0", "pen", (1.0, 0.0, 0.9), (0.15, 0.02, 0.02), 5, 0.9, 0, 5,
                       bounds=((0.93, -0.01, 0.89), (1.07, 0.01, 0.91)))
    assert approach_radius(pen, 1.5, 1.0) == pytest.approx(0.7)  # small: nearer, to be detected at all
    floor_thing = ObjectBelief("rug_0", "box", (1.0, 0.0, 0.0), (1.0, 1.0, 0.01), 5, 0.9, 0, 5)
    assert approach_radius(floor_thing, 1.5, 1.0) == 0.5  # never inside the furniture
    table = ObjectBelief("coffeetable_0", "coffeetable", (1.0, 0.0, 0.2), (0.8, 0.5, 0.45), 5, 0.9, 0, 5,
                         bounds=((0.6, -0.25, 0.0), (1.4, 0.25, 0.45)))
    # not an openable: reckoned from its top, as before (the position rule for these cost `on` episodes)
    assert approach_radius(table, 1.5, 1.0) == pytest.approx(math.sqrt(1.4**2 - (1.5 - 0.45) ** 2))
    # furniture inspected while exploring keeps the box-top rule too, openable or not
    assert approach_radius(box, 1.5, 1.0, exploring=True) == pytest.approx(top_reckoned)


def box_distance(point: tuple[float, float, float], lo: tuple[float, ...], hi: tuple[float, ...]) -> float:
    return math.sqrt(sum(max(lo[i] - point[i], 0.0, point[i] - hi[i]) ** 2 for i in range(3)))


def test_a_pickup_is_aimed_off_the_other_things_there() -> None:
    """Estimates from a recorded episode: the seen face of a plate lay under the apple on it (in the apple's
    box), so the PickUp took the apple; the aim now keeps out of the apple's box, within the plate's."""
    plate = ObjectBelief("plate_0", "plate", (-1.849, -2.232, 0.93), (0.23, 0.22, 0.06), 13, 0.9, 0, 13,
                         bounds=((-1.993, -2.366, 0.905), (-1.765, -2.15, 0.964)))
    apple = ObjectBelief("apple_0", "apple", (-1.835, -2.228, 0.981), (0.12, 0.13, 0.08), 9, 0.9, 0, 9,
                         bounds=((-1.939, -2.335, 0.915), (-1.819, -2.208, 0.999)))
    seen = belief([plate, apple])
    point = aim(ActionKind.PICK_UP, plate, seen)
    assert point != plate.position
    (x0, y0, _), (x1, y1, _) = plate.bounds  # type: ignore[misc]
    assert x0 < point[0] < x1 and y0 < point[1] < y1 and point[2] == pytest.approx(0.93)
    room = box_distance(point, *apple.bounds)  # type: ignore[arg-type]
    # no point of the plate's box clears the apple by 0.1 m: the one with the most room, well past the 3 cm
    # within which the simulator takes the thing resting on the other
    assert room > 0.04
    assert aim(ActionKind.PICK_UP, apple, seen) == apple.position or box_distance(
        aim(ActionKind.PICK_UP, apple, seen), *plate.bounds) == 0.0  # type: ignore[arg-type]
    # a pot behind a vase: a point clear of the vase by 0.1 m exists, the nearest to the face is taken
    pot = ObjectBelief("pot_0", "pot", (-0.701, 3.325, 1.033), (0.24, 0.33, 0.17), 14, 0.9, 0, 14,
                       bounds=((-0.846, 3.256, 0.926), (-0.608, 3.588, 1.098)))
    vase = ObjectBelief("vase_0", "vase", (-0.73, 3.261, 1.07), (0.09, 0.05, 0.27), 14, 0.9, 0, 14,
                        bounds=((-0.771, 3.255, 0.921), (-0.684, 3.301, 1.189)))
    point = aim(ActionKind.PICK_UP, pot, belief([pot, vase]))
    assert box_distance(point, *vase.bounds) >= 0.1  # type: ignore[arg-type]
    assert math.dist(point[:2], pot.position[:2]) < 0.15
    # an apple whose estimated box took in the egg beside it: the aim moves a little, not to the box's far edge
    # (where the egg was); the simulator's box of the apple still holds it
    apple = ObjectBelief("apple_0", "apple", (-1.291, 0.105, 0.95), (0.25, 0.08, 0.08), 8, 0.9, 0, 8,
                         bounds=((-1.528, 0.077, 0.885), (-1.281, 0.158, 0.968)))
    egg = ObjectBelief("egg_0", "egg", (-1.407, 0.154, 0.919), (0.18, 0.05, 0.08), 1, 0.9, 0, 1,
                       bounds=((-1.489, 0.129, 0.885), (-1.311, 0.182, 0.969)))
    point = aim(ActionKind.PICK_UP, apple, belief([apple, egg]))
    assert math.dist(point[:2], apple.position[:2]) <= 0.12 + 1e-9
    assert -1.371 <= point[0] <= -1.269 and 0.057 <= point[1] <= 0.159
    # nothing else there, or the rule off: the seen face
    assert aim(ActionKind.PICK_UP, pot, belief([pot])) == pot.position
    off = ExecutiveConfig(pick_clearance=0.0)
    assert aim(ActionKind.PICK_UP, pot, belief([pot, vase]), config=off) == pot.position
