"""Conformance suite every planner plug-in must pass (after dm_env's test_utils).

A planner's test subclasses ``PlannerContract`` and overrides ``make_planner``::

    class TestMyPlanner(PlannerContract):
        def make_planner(self) -> Planner:
            return MyPlanner()
"""

from __future__ import annotations

import pytest
from planning_helpers import PICK_AND_PLACE_GOAL, pick_and_place_belief

from ogamus.core import Atom
from ogamus.planning import Planner, PlanResult, PlanStatus, build_problem, load_domain, parse_goal
from ogamus.planning.problem import plan_still_valid

TIMEOUT = 20.0  # generous: the contract is about outcomes, never speed


class PlannerContract:
    def make_planner(self) -> Planner:
        raise NotImplementedError("override make_planner to return the planner under test")

    @pytest.fixture
    def planner(self) -> Planner:
        return self.make_planner()

    def test_follows_the_protocol(self, planner: Planner) -> None:
        assert isinstance(planner, Planner)

    def test_solves_pick_and_place_with_a_plan_that_runs(self, planner: Planner) -> None:
        objects, state = pick_and_place_belief()
        goal = parse_goal(PICK_AND_PLACE_GOAL)
        problem = build_problem(load_domain("on"), objects, state, goal)
        result = planner.solve(problem, TIMEOUT)
        assert isinstance(result, PlanResult)
        assert result.status is PlanStatus.SOLVED, result.message
        assert result.plan and result.wall_time > 0
        assert plan_still_valid(problem.domain, result.plan, objects, state, goal)

    def test_reports_unsolvable_without_a_plan(self, planner: Planner) -> None:
        objects, state = pick_and_place_belief()
        goal = parse_goal("(exists (?a - apple ?p - pan) (on ?a ?p))")  # no apple in the belief
        result = planner.solve(build_problem(load_domain("on"), objects, state, goal), TIMEOUT)
        assert result.status is PlanStatus.UNSOLVABLE
        assert result.plan == () and result.message

    def test_a_goal_that_already_holds_is_solved_by_the_empty_plan(self, planner: Planner) -> None:
        objects, state = pick_and_place_belief()
        goal = parse_goal("(exists (?t - tomato ?c - countertop) (on ?t ?c))")
        assert goal.holds(objects, state | {Atom("on", ("tomato_1", "countertop_1"))})
        result = planner.solve(build_problem(load_domain("on"), objects, state, goal), TIMEOUT)
        assert result.status is PlanStatus.SOLVED, result.message
        assert result.plan == ()
