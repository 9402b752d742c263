"""Errors raised by the mapping room (occupancy map, path planning, navigation)."""

from __future__ import annotations

from ogamus.core.errors import OgamusError


class MappingError(OgamusError, ValueError):
    """Input the map or the planner cannot use: a depth image of the wrong shape, a cell off the grid."""


class GoalUnreachable(OgamusError):
    """No path leads from the agent to the navigation goal on the current map.

    The caller decides what that means: an explorer blacklists the goal, a plan step is abandoned.
    """

    def __init__(self, goal: object, reason: str) -> None:
        self.goal = goal
        self.reason = reason
        super().__init__(f"navigation goal {goal!r} is unreachable: {reason}")
