"""The agent's executive rules one at a time: the check before a PickUp, unseen arrivals, where the next
approach stands, where a Put is aimed."""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from ogamus.agent.agent import SECOND_LOOKS_BEFORE_PICKUP, Agent, AgentConfig, _aim, _Episode, _pickup_doubt, _Routine
from ogamus.core.types import Action, ActionKind, Atom, Belief, EpisodeSpec, ObjectBelief, Pose, SceneSpec
from ogamus.planning import Goal, PlanStep, load_domain

GOAL = "(exists (?o1 - cellphone ?o2 - bed) (on ?o1 ?o2))"


def episode() -> _Episode:
    spec = EpisodeSpec("pickup-check", "on", SceneSpec("bedroom", 1), GOAL, "on", (0.0, 0.0, 0.0), 0.0)
    return _Episode(Agent(AgentConfig()), load_domain("on"), Goal.parse(GOAL), spec)


def thing(oid: str, cls: str, sightings: int, bbox: tuple[int, int, int, int] | None,
          position: tuple[float, float, float] = (1.0, 0.0, 0.5)) -> ObjectBelief:
    return ObjectBelief(oid, cls, position, (0.1, 0.1, 0.05), sightings, 0.6, 0, 5, bbox=bbox,
                        seen_now=bbox is not None)


def belief(objects: Sequence[ObjectBelief], *atoms: Atom, step: int = 5) -> Belief:
    return Belief(step=step, objects=tuple(objects), state=frozenset(atoms))


PHONE = thing("cellphone_0", "cellphone", 3, (100, 120, 120, 130))
CUP_THERE = thing("cup_0", "cup", 5, (102, 121, 121, 131), position=(1.03, 0.02, 0.5))  # 5 > 1.5 x 3


def test_a_target_alone_at_its_place_is_picked_up() -> None:
    # a table under it (not pickupable), another phone there, a cup seen often 20 cm away: no doubt
    others = [thing("sidetable_0", "sidetable", 9, (60, 110, 180, 220), position=(1.0, 0.0, 0.45)),
              thing("cellphone_1", "cellphone", 9, (101, 120, 121, 130)),
              thing("cup_1", "cup", 9, (150, 100, 170, 130), position=(1.2, 0.0, 0.5))]
    assert _pickup_doubt("cellphone_0", belief([PHONE, *others])) == ""
    # not detected in this frame is no doubt by itself: small things up close often are not
    assert _pickup_doubt("cellphone_0", belief([thing("cellphone_0", "cellphone", 3, None)])) == ""


def test_a_target_seen_far_more_often_as_another_small_thing_is_in_doubt() -> None:
    assert "also seen as cup_0" in _pickup_doubt("cellphone_0", belief([PHONE, CUP_THERE]))
    unseen_cup = thing("cup_0", "cup", 5, None, position=(1.03, 0.02, 0.5))
    assert "also seen as cup_0" in _pickup_doubt("cellphone_0", belief([PHONE, unseen_cup]))
    as_often = thing("cup_0", "cup", 4, (102, 121, 121, 131), position=(1.03, 0.02, 0.5))
    assert _pickup_doubt("cellphone_0", belief([PHONE, as_often])) == ""


def pickup_routine(target: str) -> _Routine:
    return _Routine("pickup", PlanStep("pickup", (target,)), "primitive", target_id=target,
                    primitive=Action(ActionKind.PICK_UP, (1.0, 0.0, 0.5), target), faced=True)


def observation(horizon: float = 30.0) -> Any:
    return SimpleNamespace(pose=Pose(0.0, 0.0, 1.5, 0.0, horizon), step=5)


def test_a_pickup_in_doubt_looks_again_then_gives_up_on_the_target() -> None:
    check = episode()
    routine = check.routine = pickup_routine("cellphone_0")
    doubtful = belief([PHONE, CUP_THERE])
    looks = [check._routine_action(routine, doubtful, observation(h)) for h in (0.0, 30.0)]
    assert [a.kind if a else None for a in looks] == [ActionKind.LOOK_DOWN, ActionKind.LOOK_UP]
    assert len(looks) == SECOND_LOOKS_BEFORE_PICKUP
    assert check._routine_action(routine, doubtful, observation()) is None
    assert check.routine is None and check.failed_objects["cellphone_0"] == 1
    assert "also seen as cup_0" in check.plan_message


def test_a_target_seen_as_itself_again_after_a_look_is_picked_up() -> None:
    check = episode()
    routine = check.routine = pickup_routine("cellphone_0")
    first = check._routine_action(routine, belief([PHONE, CUP_THERE]), observation())
    assert first is not None and first.kind is ActionKind.LOOK_UP
    phone_again = thing("cellphone_0", "cellphone", 4, (100, 120, 120, 130))
    action = check._routine_action(routine, belief([phone_again, CUP_THERE]), observation(0.0))
    assert action is not None and action.kind is ActionKind.PICK_UP and action.object_id == "cellphone_0"


def test_unseen_arrivals_count_once_a_step() -> None:
    check = episode()
    for _ in range(10):  # one step's retries: the re-planned approach ends at once, again and again
        check._arrived("cellphone_0", belief([PHONE], step=7))
    assert check.unseen_arrivals["cellphone_0"] == 1 and check.failed_objects["cellphone_0"] == 0
    for step in range(8, 12):
        check._arrived("cellphone_0", belief([PHONE], step=step))
    assert check.failed_objects["cellphone_0"] == 1  # the fifth unseen arrival, on the fifth step
    seen = (Atom("viewing", ("cellphone_0",)), Atom("close_to", ("cellphone_0",)))
    check._arrived("cellphone_0", belief([PHONE], *seen, step=12))
    assert check.unseen_arrivals["cellphone_0"] == 0


@pytest.mark.parametrize("free_side", ["other", "same"])
def test_the_next_approach_stands_elsewhere(free_side: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Another side of the object when the map has one; else another distance on the side we failed from."""
    check = episode()
    target = thing("box_0", "box", 3, None, position=(2.0, 0.0, 0.2))
    check.failed_from["box_0"] = check.pose = (1.5, 0.0)  # failed 0.5 m west of it
    grid = check.grid
    free = np.zeros(grid.shape, np.bool_)
    for x in np.arange(-1.0, 4.0, grid.config.resolution):
        for y in np.arange(-1.0, 1.0, grid.config.resolution):
            if (x < 1.2) if free_side == "same" else (x > 2.6):  # only west of it, or only east
                free[grid.world_to_cell(float(x), float(y))] = True
    monkeypatch.setattr(grid, "free_mask", lambda: free)
    monkeypatch.setattr(grid, "traversable", lambda **_: free)
    point = check._other_viewpoint(target, 1.0)
    assert point is not None and math.dist(point, (2.0, 0.0)) <= 1.0 + 1e-9  # close_to holds there
    bearing = math.degrees(math.atan2(point[1] - 0.0, point[0] - 2.0)) % 360.0
    if free_side == "other":
        assert not 120.0 < bearing < 240.0
    else:
        assert 120.0 < bearing < 240.0 and math.dist(point, (1.5, 0.0)) >= 0.55 - 1e-9
    assert check._other_viewpoint(target, 0.5) is None  # nothing that near on the free side


def test_a_put_is_aimed_clear_of_what_stands_there_then_straight_above_the_face_then_at_it() -> None:
    """The estimated box of a side table may reach past it, or a plate may stand where the Put aims:
    each retry aims more conservatively (a scenario of this once ran end to end in test_agent_recoveries;
    the nearer approach of low things made its first Put succeed)."""
    table = ObjectBelief("sidetable_0", "sidetable", (1.0, 0.0, 0.3), (0.8, 0.8, 0.5), 5, 0.9, 0, 5,
                         bounds=((0.6, -0.4, 0.0), (1.4, 0.4, 0.5)))
    plate = ObjectBelief("plate_0", "plate", (1.0, 0.0, 0.51), (0.1, 0.1, 0.02), 5, 0.9, 0, 5,
                         bounds=((0.95, -0.05, 0.5), (1.05, 0.05, 0.52)))
    seen = belief([table, plate])
    first, second, third = (_aim(ActionKind.PUT, table, seen, attempt) for attempt in range(3))
    assert first[2] == pytest.approx(0.49) and math.dist(first[:2], (1.0, 0.0)) > 0.1  # beside the plate
    assert math.dist(first[:2], (1.0, 0.0)) <= 0.35 + 1e-9
    assert second == pytest.approx((1.0, 0.0, 0.49)) and third == (1.0, 0.0, 0.3)
    assert _aim(ActionKind.PUT, table, belief([table])) == pytest.approx((1.0, 0.0, 0.49))  # nothing there
    assert _aim(ActionKind.PICK_UP, plate, seen) == plate.position
