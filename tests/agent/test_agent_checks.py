"""The agent's executive checks one at a time: before a PickUp (a target seen far more often as another
small thing at its place is looked at again, then given up on, not carried off as the wrong thing) and
on arriving at an object that is not in view."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from types import SimpleNamespace
from typing import Any

from ogamus.agent.compiler import approach_radius, outnumbered_by, pickup_doubt, put_doubt
from ogamus.agent.config import AgentConfig, ExecutiveConfig
from ogamus.agent.executive import Executive
from ogamus.agent.replanning import signature
from ogamus.agent.routines import Routine, RoutineKind
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    EpisodeSpec,
    Intrinsics,
    ObjectBelief,
    Pose,
    SceneSpec,
)
from ogamus.planning import PLANNERS, Goal, PlanStep, load_domain

GOAL = "(exists (?o1 - cellphone ?o2 - bed) (on ?o1 ?o2))"


SECOND_LOOKS_BEFORE_PICKUP = ExecutiveConfig().second_looks_before_pickup


def episode() -> Executive:
    spec = EpisodeSpec("pickup-check", "on", SceneSpec("bedroom", 1), GOAL, "on", (0.0, 0.0, 0.0), 0.0)
    return Executive(AgentConfig(), PLANNERS.create("fast-downward"), load_domain("on"), Goal.parse(GOAL), spec)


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
    assert pickup_doubt("cellphone_0", belief([PHONE, *others])) == ""
    # not detected in this frame is no doubt by itself: small things up close often are not
    assert pickup_doubt("cellphone_0", belief([thing("cellphone_0", "cellphone", 3, None)])) == ""


def test_a_target_seen_far_more_often_as_another_small_thing_is_in_doubt() -> None:
    assert "also seen as cup_0" in pickup_doubt("cellphone_0", belief([PHONE, CUP_THERE]))
    unseen_cup = thing("cup_0", "cup", 5, None, position=(1.03, 0.02, 0.5))
    assert "also seen as cup_0" in pickup_doubt("cellphone_0", belief([PHONE, unseen_cup]))
    as_often = thing("cup_0", "cup", 4, (102, 121, 121, 131), position=(1.03, 0.02, 0.5))
    assert pickup_doubt("cellphone_0", belief([PHONE, as_often])) == ""


def test_a_thing_believed_on_another_is_not_that_other_seen_twice() -> None:
    fork = thing("fork_0", "fork", 9, (100, 120, 120, 130))
    plate = thing("plate_1", "plate", 22, (95, 115, 130, 135), position=(1.04, 0.0, 0.5))
    assert "also seen as plate_1" in pickup_doubt("fork_0", belief([fork, plate]))
    assert pickup_doubt("fork_0", belief([fork, plate], Atom("on", ("fork_0", "plate_1")))) == ""
    egg = thing("egg_0", "egg", 6, (100, 120, 110, 130))
    bowl = thing("bowl_0", "bowl", 20, (95, 115, 120, 135), position=(1.05, 0.0, 0.5))
    assert pickup_doubt("egg_0", belief([egg, bowl], Atom("inside", ("egg_0", "bowl_0")))) == ""


def test_furniture_is_outnumbered_only_by_furniture() -> None:
    shelf = thing("shelf_0", "shelf", 4, (40, 100, 120, 200), position=(2.0, 1.0, 0.4))
    chair = thing("chair_1", "chair", 9, (41, 101, 121, 201), position=(2.03, 1.0, 0.42))  # 9 > 1.5 x 4
    book = thing("book_0", "book", 30, (60, 110, 80, 120), position=(2.0, 1.02, 0.4))  # a small thing on it
    assert outnumbered_by(shelf, belief([shelf, book])) is None
    rival = outnumbered_by(shelf, belief([shelf, book, chair]))
    assert rival is not None and rival.id == "chair_1"
    assert outnumbered_by(chair, belief([shelf, book, chair])) is None


def test_plans_leave_out_an_outnumbered_symbol_unless_held() -> None:
    rules = ExecutiveConfig()
    spec = EpisodeSpec("outnumbered", "on", SceneSpec("bedroom", 1), GOAL, "on", (0.0, 0.0, 0.0), 0.0)
    check = Executive(AgentConfig(executive=rules), PLANNERS.create("fast-downward"), load_domain("on"),
                      Goal.parse(GOAL), spec)
    bed = thing("bed_0", "bed", 9, (0, 150, 224, 224), position=(3.0, 0.0, 0.3))
    seen = belief([PHONE, CUP_THERE, bed])
    assert [o.id for o in check.relevant(seen)] == ["bed_0"]
    held = Belief(step=5, objects=seen.objects, state=seen.state, holding="cellphone_0")
    assert [o.id for o in check.relevant(held)] == ["cellphone_0", "bed_0"]
    off = Executive(AgentConfig(executive=ExecutiveConfig(plan_outnumbered=False)), PLANNERS.create("fast-downward"),
                    load_domain("on"), Goal.parse(GOAL), spec)
    assert [o.id for o in off.relevant(seen)] == ["cellphone_0", "bed_0"]


def test_a_thing_put_on_a_receptacle_is_not_that_receptacle_seen_twice() -> None:
    # until seen again, the put fork's symbol waits at the point aimed at, over the cup's middle; the fork fell
    # beside the cup, out of view, and the frame after the Put said it is not in it
    fork = thing("fork_0", "fork", 7, None, position=(0.19, 0.83, 1.04))
    cup = thing("cup_0", "cup", 25, (95, 115, 130, 135), position=(0.18, 0.85, 0.97))
    bed = thing("bed_0", "bed", 9, (0, 150, 224, 224), position=(3.0, 0.0, 0.3))
    spec = EpisodeSpec("put-on-cup", "on", SceneSpec("kitchen", 1), "(exists (?o1 - fork ?o2 - bed) (on ?o1 ?o2))",
                       "on", (0.0, 0.0, 0.0), 0.0)
    check = Executive(AgentConfig(), PLANNERS.create("fast-downward"), load_domain("on"),
                      Goal.parse(spec.goal), spec)
    after_put = belief([fork, cup, bed])
    assert outnumbered_by(fork, after_put) is not None and "fork_0" not in [o.id for o in check.relevant(after_put)]
    assert outnumbered_by(fork, after_put, put_on="cup_0") is None
    assert pickup_doubt("fork_0", after_put, put_on="cup_0") == ""
    check.routine = Routine("put", PlanStep("put_on", ("fork_0", "cup_0")), RoutineKind.PRIMITIVE, target_id="cup_0",
                            primitive=Action(ActionKind.PUT, (0.19, 0.83, 1.03), "cup_0"), faced=True)
    check.after(Action(ActionKind.PUT, (0.19, 0.83, 1.03), "cup_0"), ActionResult.ok())
    assert [o.id for o in check.relevant(after_put)] == ["fork_0", "bed_0"]
    # another thing seen far more often where the put one waits is still a rival (a pillow carried for a bat)
    towel = thing("towel_0", "towel", 25, (95, 115, 130, 135), position=(0.2, 0.84, 1.0))
    assert [o.id for o in check.relevant(belief([fork, cup, towel, bed]))] == ["bed_0"]


def furniture(oid: str, cls: str, sightings: int, lo: tuple[float, float, float], hi: tuple[float, float, float],
              seen: bool) -> ObjectBelief:
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi, strict=True))
    return ObjectBelief(oid, cls, centre, tuple(b - a for a, b in zip(lo, hi, strict=True)), sightings, 0.7, 0, 5,
                        bbox=(50, 100, 150, 200) if seen else None, seen_now=seen, bounds=(lo, hi))


AIMED = (2.45, -1.5, 0.96)
PHANTOM_COUNTER = furniture("countertop_6", "countertop", 3, (2.2, -1.8, 0.6), (2.8, -1.2, 0.95), seen=False)
BURNER = furniture("stoveburner_2", "stoveburner", 14, (2.1, -1.9, 0.9), (2.9, -1.1, 0.95), seen=True)


def test_a_put_on_a_receptacle_not_in_view_where_other_furniture_is_is_in_doubt() -> None:
    # a burner taken for a counter: the frame of the Put shows the burner at the point aimed at, not the counter
    assert "stoveburner_2" in put_doubt("countertop_6", AIMED, belief([PHANTOM_COUNTER, BURNER]))
    seen_counter = replace(PHANTOM_COUNTER, seen_now=True, bbox=(40, 90, 160, 210))
    assert put_doubt("countertop_6", AIMED, belief([seen_counter, BURNER])) == ""
    # another symbol of its class there is the same thing seen apart; nothing seen there is no reason
    other_counter = furniture("countertop_0", "countertop", 7, (2.1, -1.9, 0.6), (2.9, -1.1, 0.93), seen=True)
    assert put_doubt("countertop_6", AIMED, belief([PHANTOM_COUNTER, BURNER, other_counter])) == ""
    assert put_doubt("countertop_6", AIMED, belief([PHANTOM_COUNTER])) == ""
    far_burner = furniture("stoveburner_3", "stoveburner", 9, (3.3, -1.7, 0.9), (3.6, -1.4, 0.95), seen=True)
    assert put_doubt("countertop_6", AIMED, belief([PHANTOM_COUNTER, far_burner])) == ""
    # from close by a bathtub shows its basin: a part of the target is no rival
    tub = furniture("bathtub_1", "bathtub", 9, (0.4, -2.3, 0.0), (1.2, -1.5, 0.6), seen=False)
    basin = furniture("bathtubbasin_0", "bathtubbasin", 9, (0.5, -2.2, 0.1), (1.1, -1.6, 0.4), seen=True)
    aimed = (0.77, -1.87, 0.6)
    assert "bathtubbasin_0" in put_doubt("bathtub_1", aimed, belief([tub, basin]))
    assert put_doubt("bathtub_1", aimed, belief([tub, basin]),
                     lambda part, host: (part, host) == ("bathtubbasin", "bathtub")) == ""
    check = Executive(AgentConfig(), PLANNERS.create("fast-downward"), load_domain("on"),
                      Goal.parse("(exists (?o1 - soapbar ?o2 - bathtub) (on ?o1 ?o2))"),
                      EpisodeSpec("tub", "on", SceneSpec("bathroom", 1), "(exists (?o1 - soapbar ?o2 - bathtub) "
                                  "(on ?o1 ?o2))", "on", (0.0, 0.0, 0.0), 0.0))
    assert check._part_of("bathtubbasin", "bathtub") and not check._part_of("stoveburner", "countertop")


def test_a_put_in_doubt_looks_again_then_leaves_the_receptacle_out_and_keeps_the_thing() -> None:
    spec = EpisodeSpec("put-check", "on", SceneSpec("kitchen", 1), "(exists (?o1 - kettle ?o2 - countertop) "
                       "(on ?o1 ?o2))", "on", (0.0, 0.0, 0.0), 0.0)
    check = Executive(AgentConfig(), PLANNERS.create("fast-downward"), load_domain("on"), Goal.parse(spec.goal), spec)
    routine = check.routine = Routine("put", PlanStep("put_on", ("kettle_0", "countertop_6")), RoutineKind.PRIMITIVE,
                                      target_id="countertop_6", primitive=Action(ActionKind.PUT, AIMED, "countertop_6"),
                                      faced=True)
    kettle = thing("kettle_0", "kettle", 16, None, position=(2.0, -1.5, 1.3))
    carrying = Belief(step=5, objects=(PHANTOM_COUNTER, BURNER, kettle), holding="kettle_0")
    looks = [check.routine_action(routine, carrying, observation(h)) for h in (0.0, 30.0)]
    assert [a.kind if a else None for a in looks] == [ActionKind.LOOK_DOWN, ActionKind.LOOK_UP]
    assert check.routine_action(routine, carrying, observation()) is None
    assert check.routine is None and check.ledger.left_out("countertop_6") and not check.ledger.left_out("kettle_0")
    assert "stoveburner_2" in check.plans.message
    # seen at last, the Put goes ahead
    again = check.routine = Routine("put", PlanStep("put_on", ("kettle_0", "countertop_0")), RoutineKind.PRIMITIVE,
                                    target_id="countertop_0", primitive=Action(ActionKind.PUT, AIMED, "countertop_0"),
                                    faced=True)
    counter = furniture("countertop_0", "countertop", 7, (2.1, -1.9, 0.6), (2.9, -1.1, 0.93), seen=True)
    action = check.routine_action(again, Belief(step=6, objects=(counter, BURNER, kettle), holding="kettle_0"),
                                  observation())
    assert action is not None and action.kind is ActionKind.PUT


def pickup_routine(target: str) -> Routine:
    return Routine("pickup", PlanStep("pickup", (target,)), RoutineKind.PRIMITIVE, target_id=target,
                    primitive=Action(ActionKind.PICK_UP, (1.0, 0.0, 0.5), target), faced=True)


def observation(horizon: float = 30.0) -> Any:
    return SimpleNamespace(pose=Pose(0.0, 0.0, 1.5, 0.0, horizon), step=5)


def test_a_pickup_in_doubt_looks_again_then_gives_up_on_the_target() -> None:
    check = episode()
    routine = check.routine = pickup_routine("cellphone_0")
    doubtful = belief([PHONE, CUP_THERE])
    looks = [check.routine_action(routine, doubtful, observation(h)) for h in (0.0, 30.0)]
    assert [a.kind if a else None for a in looks] == [ActionKind.LOOK_DOWN, ActionKind.LOOK_UP]
    assert len(looks) == SECOND_LOOKS_BEFORE_PICKUP
    assert check.routine_action(routine, doubtful, observation()) is None
    assert check.routine is None and check.ledger.failures["cellphone_0"] == 1
    assert "also seen as cup_0" in check.plans.message


def test_a_target_seen_as_itself_again_after_a_look_is_picked_up() -> None:
    check = episode()
    routine = check.routine = pickup_routine("cellphone_0")
    first = check.routine_action(routine, belief([PHONE, CUP_THERE]), observation())
    assert first is not None and first.kind is ActionKind.LOOK_UP
    phone_again = thing("cellphone_0", "cellphone", 4, (100, 120, 120, 130))
    action = check.routine_action(routine, belief([phone_again, CUP_THERE]), observation(0.0))
    assert action is not None and action.kind is ActionKind.PICK_UP and action.object_id == "cellphone_0"


def test_unseen_arrivals_count_once_a_step() -> None:
    check = episode()
    for _ in range(10):  # one step's retries: the re-planned approach ends at once, again and again
        check.ledger.arrived("cellphone_0", belief([PHONE], step=7), (0.0, 0.0))
    assert check.ledger.unseen_arrivals["cellphone_0"] == 1 and check.ledger.failures["cellphone_0"] == 0
    for step in range(8, 12):
        check.ledger.arrived("cellphone_0", belief([PHONE], step=step), (0.0, 0.0))
    assert check.ledger.failures["cellphone_0"] == 1  # the fifth unseen arrival, on the fifth step
    seen = (Atom("viewing", ("cellphone_0",)), Atom("close_to", ("cellphone_0",)))
    check.ledger.arrived("cellphone_0", belief([PHONE], *seen, step=12), (0.0, 0.0))
    assert check.ledger.unseen_arrivals["cellphone_0"] == 0


BOX = ObjectBelief("box_0", "box", (0.6, 0.0, 0.15), (0.4, 0.4, 0.3), 9, 0.9, 0, 5, bbox=(90, 150, 140, 200),
                   seen_now=True, bounds=((0.4, -0.2, 0.0), (0.8, 0.2, 0.3)))
NEAR_BOX = (Atom("close_to", ("box_0",)), Atom("viewing", ("box_0",)))


def compiled(check: Executive, step: PlanStep, seen: Belief) -> Routine:
    return check.compiler.compile(step, seen, standing_at=check.pose, camera_height=check.camera_height,
                                  approach_ended=check.approach_ended)


def test_a_close_where_the_plans_approach_just_ended_acts_at_once_but_a_put_approaches_again() -> None:
    """The plan's approach ended with close_to and viewing: a Close there needs no new approach (one to the
    estimate of a moment later, into a disk 0.5 m round a box on the floor, found no path), a Put does."""
    check = episode()
    near = belief([BOX], *NEAR_BOX)
    check.approach_ended = ("box_0", near.step)
    close = compiled(check, PlanStep("close", ("box_0",)), near)
    assert close.faced and close.primitive is not None and close.primitive.kind is ActionKind.CLOSE
    assert not compiled(check, PlanStep("close", ("box_0",)), belief([BOX], NEAR_BOX[1])).faced  # not close_to
    assert not compiled(check, PlanStep("put_on", ("cellphone_0", "box_0")), near).faced


def test_a_close_of_a_thing_only_seen_from_where_the_agent_stands_approaches_first() -> None:
    """close_to and viewing at first sight, with no approach of the plan ending there: acting at once on a
    thing seen twice closed drawers taken for cabinets ("already closed"), and the agent stopped."""
    check = episode()
    near = belief([BOX], *NEAR_BOX)
    assert not compiled(check, PlanStep("close", ("box_0",)), near).faced
    check.approach_ended = ("box_0", near.step - 1)  # an approach of an earlier step
    assert not compiled(check, PlanStep("close", ("box_0",)), near).faced


def test_an_exploration_opening_approaches_afresh_even_where_close_to_and_viewing_hold() -> None:
    """Opening furniture to look inside while the goal's cellphone is missing is exploration: measured,
    acting at once there (from nearer) cost the `on` task episodes, so it keeps its approach."""
    check = episode()
    seen = belief([BOX], *NEAR_BOX)
    routine = check.exploration.receptacle_to_inspect(seen, observation(), check.confirmed(seen), {"cellphone"})
    assert routine is not None and routine.step is None and routine.target_id == "box_0"
    assert routine.primitive is not None and routine.primitive.kind is ActionKind.OPEN and not routine.faced
    limit = check.config.approach_distance  # and from as far as the box top allows, as before session 9
    assert routine.goal is not None
    assert routine.goal.radius == approach_radius(BOX, check.camera_height, limit, exploring=True)
    assert routine.goal.radius > approach_radius(BOX, check.camera_height, limit)


def test_a_small_receptacle_is_inspected_from_the_usual_distance_and_approached_near_only_to_act() -> None:
    """A bowl in the middle of a dining table cannot be stood 0.7 m from: its inspections circled the table
    30 steps each, bowl after cup after mug. Inspected from as far as close_to allows (its contents show
    from there); a plan step that acts on it still comes near, where the small thing is detected."""
    check = episode()
    bowl = ObjectBelief("bowl_0", "bowl", (2.0, 0.0, 0.8), (0.15, 0.15, 0.06), 9, 0.9, 0, 5,
                        bounds=((1.93, -0.07, 0.77), (2.07, 0.07, 0.83)))
    seen = belief([bowl])
    inspect = check.compiler.compile(PlanStep("inspect", ("bowl_0",)), seen, standing_at=check.pose,
                                     camera_height=check.camera_height, approach_ended=None, exploring=True)
    pickup = compiled(check, PlanStep("pickup", ("bowl_0",)), seen)
    assert inspect.goal is not None and pickup.goal is not None
    assert pickup.goal.radius == check.rules.small_approach
    assert inspect.goal.radius == approach_radius(bowl, check.camera_height, check.config.approach_distance,
                                                  exploring=True, small=False) > check.rules.small_approach


def test_a_dropped_plan_is_planned_again_when_an_exploration_goal_ends() -> None:
    """Exploration goals follow one another inside one step, so the agent is never idle at its start: a plan
    given up on (an approach that found no path once) was not planned again while the agent explored."""
    check = episode()
    bed = ObjectBelief("bed_0", "bed", (2.0, 1.0, 0.4), (2.0, 1.6, 0.6), 9, 0.9, 0, 5)
    phone = thing("cellphone_0", "cellphone", 4, None, position=(1.0, -1.0, 0.5))
    seen = belief([phone, bed])
    check.plans.drop("gave up on (get_close_and_look_at cellphone_0): no path")
    check.plans.last_signature = signature(check.relevant(seen), seen)  # nothing new seen since
    check.routine = Routine("explore: look around", None, RoutineKind.LOOK_AROUND)  # done: its turn is over
    now = SimpleNamespace(pose=Pose(0.0, 0.0, 1.5, 0.0, 30.0), step=5, last_action=None,
                          intrinsics=Intrinsics.from_fov(224, 224, 79.0))
    _, record = check.decide(now, seen)
    assert record.replanned and record.status == "solved"
    assert check.routine is not None and check.routine.step is not None
    assert check.routine.target_id == "cellphone_0"
