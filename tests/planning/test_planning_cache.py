from dataclasses import dataclass, field

import pytest
from planning_helpers import PICK_AND_PLACE_GOAL, pick_and_place_belief

from ogamus.core import Atom
from ogamus.planning import PlanCache, PlanResult, PlanStatus, PlanStep, build_problem, load_domain, parse_goal
from ogamus.planning.problem import Problem


@dataclass
class CountingPlanner:
    """Answers with a fixed status and counts its calls."""

    status: PlanStatus = PlanStatus.SOLVED
    config: str = "default"  # part of the repr, as a real planner's configuration is
    calls: list[str] = field(default_factory=list, repr=False)

    def solve(self, problem: Problem, timeout: float) -> PlanResult:
        self.calls.append(problem.key)
        if self.status is PlanStatus.SOLVED:
            return PlanResult(self.status, (PlanStep("pickup", ("tomato_1",)),), "plan found")
        return PlanResult(self.status, message=f"{self.status.value} on purpose")


def problems() -> tuple[Problem, Problem]:
    objects, state = pick_and_place_belief()
    domain, goal = load_domain("on"), parse_goal(PICK_AND_PLACE_GOAL)
    return (build_problem(domain, objects, state, goal),
            build_problem(domain, objects, state | {Atom("open", ("countertop_1",))}, goal))


def test_the_same_problem_is_planned_once() -> None:
    first, second = problems()
    planner, cache = CountingPlanner(), PlanCache()
    results = [cache.solve(planner, p, 5.0) for p in (first, first, second, first)]
    assert len(planner.calls) == 2 and (cache.hits, cache.misses) == (2, 2)
    assert results[1] is results[0] and results[3] is results[0]
    again = build_problem(first.domain, dict(first.objects), first.init, first.goal)  # equal text: same key
    assert cache.cached_solve(planner, again, 5.0) is results[0] and cache.hits == 3


@pytest.mark.parametrize("status", [PlanStatus.TIMEOUT, PlanStatus.ERROR])
def test_outcomes_that_may_change_on_retry_are_not_cached(status: PlanStatus) -> None:
    first, _ = problems()
    planner, cache = CountingPlanner(status), PlanCache()
    cache.solve(planner, first, 5.0)
    cache.solve(planner, first, 5.0)
    assert len(planner.calls) == 2 and len(cache) == 0


def test_unsolvable_is_cached_and_planners_do_not_share_entries() -> None:
    first, _ = problems()
    cache = PlanCache()
    no, yes = CountingPlanner(PlanStatus.UNSOLVABLE), CountingPlanner(PlanStatus.SOLVED, "other config")
    assert cache.solve(no, first, 5.0).status is PlanStatus.UNSOLVABLE
    assert cache.solve(no, first, 5.0).status is PlanStatus.UNSOLVABLE
    assert cache.solve(yes, first, 5.0).status is PlanStatus.SOLVED  # a different planner (repr) misses
    assert len(no.calls) == 1 and len(yes.calls) == 1


def test_least_recently_used_entries_go_first() -> None:
    first, second = problems()
    planner, cache = CountingPlanner(), PlanCache(max_entries=1)
    cache.solve(planner, first, 5.0)
    cache.solve(planner, second, 5.0)
    cache.solve(planner, first, 5.0)
    assert len(planner.calls) == 3 and len(cache) == 1
    with pytest.raises(ValueError, match="max_entries"):
        PlanCache(max_entries=0)
