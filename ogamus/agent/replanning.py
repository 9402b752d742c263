"""Plan bookkeeping and the replanning rule.

The planner (Fast Downward, ~0.13 s a call) is called only when the plan could have changed: at the
start, after an abstract action ended (done or failed) and the rest of the plan no longer holds, when an
exploration goal ends after a plan was dropped, and while exploring when the goal-relevant part of the
belief changed (its ``signature``). Predicates that
change with every move (``close_to``, ``viewing``) are not part of the signature.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from enum import StrEnum
from typing import Any

from ogamus.core.errors import PluginError, guarded
from ogamus.core.types import Atom, Belief, ObjectBelief, PlanRecord
from ogamus.planning import Goal, PlanCache, Planner, PlanResult, PlanStatus, PlanStep, build_problem, plan_still_valid

# predicates that change with every move of the agent: they do not make a new plan necessary
VOLATILE_PREDICATES: frozenset[str] = frozenset({"close_to", "viewing"})

Signature = tuple[Any, ...]


class ExecutiveStatus(StrEnum):
    """The executive's plan status as recorded in ``/plan``: the planner's answer, or why there is none."""

    NONE = "none"  # not planned yet
    EXPLORING = "exploring"  # goal objects missing (or something to set down first): no planner call
    SOLVED = PlanStatus.SOLVED.value
    UNSOLVABLE = PlanStatus.UNSOLVABLE.value
    TIMEOUT = PlanStatus.TIMEOUT.value
    ERROR = PlanStatus.ERROR.value


def signature(relevant: Iterable[ObjectBelief], belief: Belief) -> Signature:
    """What of the belief a plan depends on: the goal-relevant objects, the non-volatile atoms over them,
    and what the agent holds."""
    ids = {o.id for o in relevant}
    atoms = sorted(
        str(a) for a in belief.state
        if a.predicate not in VOLATILE_PREDICATES and all(x in ids for x in a.args)
    )
    return (tuple(sorted(ids)), tuple(atoms), belief.holding)


class PlanBook:
    """The current plan, its status and message, and the planner calls made for it."""

    def __init__(self, domain: Any, goal: Goal, planner: Planner, planner_name: str, timeout: float) -> None:
        self.domain = domain
        self.goal = goal
        self.planner = planner
        self.planner_name = planner_name
        self.timeout = timeout
        self.cache = PlanCache()
        self.steps: list[PlanStep] = []
        self.status = ExecutiveStatus.NONE
        self.message = ""
        self.planner_calls = 0
        self.need_plan = True  # set when a plan was dropped: plan again when the agent is next idle
        self.last_signature: Signature | None = None

    def due(self, *, idle: bool, exploring: bool, current: Signature) -> bool:
        """The replanning rule: idle with the plan dropped, or idle or exploring with the belief's
        goal-relevant part changed since the last planning."""
        return (idle and self.need_plan) or ((idle or exploring) and current != self.last_signature)

    def explore(self, message: str) -> None:
        """No planner call: the goal's objects are missing (or the hand must be freed first)."""
        self.steps, self.status, self.message = [], ExecutiveStatus.EXPLORING, message

    def solve(self, objects: Mapping[str, str], state: set[Atom], step: int) -> None:
        """Plan for the goal over ``objects`` in ``state`` (a cache hit is not a planner call)."""
        problem = build_problem(self.domain, objects, state, self.goal)
        before = self.cache.misses
        result = guarded("planner", self.planner_name, step,
                          lambda: self.cache.solve(self.planner, problem, self.timeout))
        if not isinstance(result, PlanResult):
            raise PluginError(f"planner {self.planner_name!r} returned {type(result).__name__} at step "
                              f"{step}, expected a PlanResult")
        if self.cache.misses != before:
            self.planner_calls += 1
        self.status = ExecutiveStatus(result.status.value)
        self.message = result.message
        solved = result.status is PlanStatus.SOLVED
        self.steps = [s for s in result.plan if s.name != "stop"] if solved else []

    def drop(self, message: str) -> None:
        """The plan failed: forget it and plan again when idle."""
        self.message = message
        self.steps = []
        self.need_plan = True

    def finished(self, step: PlanStep) -> None:
        """An abstract action of the plan ended."""
        if self.steps and self.steps[0] == step:
            self.steps.pop(0)

    def holds(self, objects: Mapping[str, str], state: set[Atom]) -> bool:
        """Whether the rest of the plan still reaches the goal from ``state``."""
        if not self.steps:
            return False
        if not all(x in objects for step in self.steps for x in step.args):
            return False
        return plan_still_valid(self.domain, self.steps, objects, state, self.goal)

    def record(self, subgoal: str, replanned: bool) -> PlanRecord:
        return PlanRecord(str(self.status), tuple(str(s) for s in self.steps), self.planner_calls, replanned,
                          self.message, subgoal)
