"""The planner protocol, the ``PLANNERS`` registry and a plan cache.

A planner turns a ``Problem`` into a ``PlanResult`` within ``timeout`` seconds and never raises for a
planning failure: a missing binary, a rejected domain or a crash come back as ``PlanStatus.ERROR`` with a
message, so the agent can keep exploring and the recording says what went wrong.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Protocol, runtime_checkable

from ogamus.core.registry import Registry
from ogamus.planning.problem import Problem
from ogamus.planning.result import PlanResult, PlanStatus


@runtime_checkable
class Planner(Protocol):
    def solve(self, problem: Problem, timeout: float) -> PlanResult:
        """Plan for ``problem`` within ``timeout`` seconds (wall clock, process start included)."""
        ...


PLANNERS: Registry[Planner] = Registry("planner", check=lambda planner: isinstance(planner, Planner))

# Outcomes that depend only on the input: worth reusing. TIMEOUT and ERROR may go away on a retry.
_CACHEABLE = frozenset({PlanStatus.SOLVED, PlanStatus.UNSOLVABLE})


class PlanCache:
    """Reuses results for problems seen before (the belief often returns to the same symbolic state).

    Keyed by a hash of the planner's ``repr`` (its configuration), the domain text and the problem text.
    Only SOLVED and UNSOLVABLE results are kept; the least recently used entry goes beyond ``max_entries``.
    """

    def __init__(self, max_entries: int = 1024) -> None:
        if max_entries < 1:
            raise ValueError(f"max_entries must be >= 1, got {max_entries}")
        self.max_entries = max_entries
        self.hits = 0
        self.misses = 0
        self._entries: OrderedDict[str, PlanResult] = OrderedDict()

    def __len__(self) -> int:
        return len(self._entries)

    def solve(self, planner: Planner, problem: Problem, timeout: float) -> PlanResult:
        """The cached result for this planner and problem, or the planner's (a miss calls the planner)."""
        key = f"{planner!r}\0{problem.key}"
        cached = self._entries.get(key)
        if cached is not None:
            self.hits += 1
            self._entries.move_to_end(key)
            return cached
        self.misses += 1
        result = planner.solve(problem, timeout)
        if result.status in _CACHEABLE:
            self._entries[key] = result
            if len(self._entries) > self.max_entries:
                self._entries.popitem(last=False)
        return result

    cached_solve = solve

    def clear(self) -> None:
        self._entries.clear()
        self.hits = 0
        self.misses = 0
