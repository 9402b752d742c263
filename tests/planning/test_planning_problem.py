from pathlib import Path

import pytest
from planning_helpers import PICK_AND_PLACE_GOAL, pick_and_place_belief

from ogamus.core import Atom, GoalParseError
from ogamus.planning import PlanStep, ProblemError, build_problem, load_domain, parse_domain, parse_goal
from ogamus.planning.problem import plan_still_valid, planning_state

GOLDEN = Path(__file__).parent / "golden"


def test_pick_and_place_problem_matches_the_golden_file() -> None:
    objects, state = pick_and_place_belief()
    problem = build_problem(load_domain("on"), objects, state, parse_goal(PICK_AND_PLACE_GOAL))
    assert problem.text == (GOLDEN / "pick_and_place.pddl").read_text(encoding="utf-8")
    assert problem.dropped == (Atom("visible", ("pan_1",)),)
    assert problem.objects == (("countertop_1", "countertop"), ("pan_1", "pan"), ("tomato_1", "tomato"))


def test_problem_text_does_not_depend_on_input_order() -> None:
    objects, state = pick_and_place_belief()
    goal = parse_goal(PICK_AND_PLACE_GOAL)
    domain = load_domain("on")
    first = build_problem(domain, objects, state, goal)
    shuffled = build_problem(domain, dict(reversed(list(objects.items()))), sorted(state, reverse=True), goal)
    assert shuffled.text == first.text and shuffled.key == first.key
    other = build_problem(domain, objects, state - {Atom("viewing", ("tomato_1",))}, goal)
    assert other.key != first.key


def test_domain_text_declares_the_classes_of_the_belief_and_the_goal() -> None:
    objects, state = pick_and_place_belief()
    goal = parse_goal("(exists (?o1 - tomato ?o2 - fridge) (inside ?o1 ?o2))")  # no fridge seen yet
    problem = build_problem(load_domain("on"), objects, state, goal)
    assert {"countertop", "pan", "tomato", "fridge"} <= set(problem.domain.types)
    assert "countertop fridge pan tomato - object" in problem.domain_text


def test_derived_facts_follow_the_domain_and_the_state() -> None:
    on = load_domain("on")
    holding = {Atom("holding", ("tomato_1",))}
    init, _ = planning_state(on, {"tomato_1": "tomato", "fridge_1": "fridge"}, holding)
    assert Atom("hand_free") not in init  # the hand is not free while holding
    assert {Atom("openable", ("fridge_1",)), Atom("container", ("fridge_1",)), Atom("receptacle", ("fridge_1",)),
            Atom("pickupable", ("tomato_1",)), Atom("discovered", ("fridge_1",))} <= set(init)
    lean = parse_domain("(define (domain lean) (:predicates (close_to ?o) (openable ?o)))")
    init, dropped = planning_state(lean, {"fridge_1": "fridge"}, {Atom("close_to", ("fridge_1",)), Atom("hand_free")})
    assert init == (Atom("close_to", ("fridge_1",)), Atom("openable", ("fridge_1",)))
    assert dropped == (Atom("hand_free"),)


def test_inconsistent_inputs_raise_problem_errors() -> None:
    domain = load_domain("on")
    goal = parse_goal(PICK_AND_PLACE_GOAL)
    objects = {"tomato_1": "tomato"}
    with pytest.raises(ProblemError, match=r"\(on tomato_1\) has 1 argument"):
        build_problem(domain, objects, {Atom("on", ("tomato_1",))}, goal)
    with pytest.raises(ProblemError, match=r"about \['pan_9'\]"):
        build_problem(domain, objects, {Atom("on", ("tomato_1", "pan_9"))}, goal)
    with pytest.raises(ProblemError, match="lower-case PDDL names"):
        build_problem(domain, {"Tomato_1": "tomato"}, (), goal)
    with pytest.raises(ProblemError, match="classes must be"):
        build_problem(domain, {"tomato_1": "Tomato"}, (), goal)
    with pytest.raises(ProblemError, match=r"names \['fridge_1'\]"):
        build_problem(domain, objects, (), parse_goal("(open fridge_1)"))
    with pytest.raises(ProblemError, match="problem name"):
        build_problem(domain, objects, (), goal, name="my episode")
    with pytest.raises(GoalParseError, match="'near' is not declared"):
        build_problem(domain, objects, (), parse_goal("(exists (?t - tomato) (near ?t))"))


def test_plan_still_valid_follows_the_belief() -> None:
    objects, state = pick_and_place_belief()
    domain = load_domain("on")
    goal = parse_goal(PICK_AND_PLACE_GOAL)
    plan = [PlanStep("pickup", ("tomato_1",)), PlanStep("get_close_and_look_at", ("pan_1",)),
            PlanStep("put_on", ("tomato_1", "pan_1"))]
    assert plan_still_valid(domain, plan, objects, state, goal)
    assert not plan_still_valid(domain, plan[1:], objects, state, goal)  # nothing held: put_on fails
    assert not plan_still_valid(domain, plan[:2], objects, state, goal)  # runs, but the goal does not hold
    looked_away = state - {Atom("viewing", ("tomato_1",))}
    assert not plan_still_valid(domain, plan, objects, looked_away, goal)
