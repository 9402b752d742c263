"""Routines: the low-level work the executive does for one abstract action or one exploration goal."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from enum import StrEnum

from ogamus.core.types import Action, ActionKind
from ogamus.mapping import NavigationGoal
from ogamus.planning import PlanStep


class RoutineKind(StrEnum):
    """What a routine does in the world."""

    NAVIGATE = "navigate"  # go to a goal region (an object's, a frontier's)
    PRIMITIVE = "primitive"  # a manipulation, after navigating and facing the object
    LOOK_AROUND = "look_around"  # turn in place to see more
    STOP = "stop"


@dataclass
class Routine:
    """Low-level work for one abstract action (``step``) or for exploration (``step`` None)."""

    label: str
    step: PlanStep | None
    kind: RoutineKind
    goal: NavigationGoal | None = None
    target_id: str | None = None
    queue: deque[Action] = field(default_factory=deque)
    primitive: Action | None = None  # the manipulation this routine exists for, done after navigating
    done: bool = False  # the primitive succeeded
    faced: bool = False
    failures: int = 0
    viewpoint: bool = False  # goal is a chosen standing point, not a disk round the target
    second_looks: int = 0  # new views taken before a PickUp because the target was in doubt
    steps: int = 0  # low-level actions it has given so far
    nearest: float = float("inf")  # the shortest path to its goal it has had so far (metres)
    stalled: int = 0  # actions since that path last got 0.25 m shorter


# the low-level action of each manipulating abstract action of the shipped domains
PRIMITIVES: dict[str, ActionKind] = {
    "pickup": ActionKind.PICK_UP,
    "put": ActionKind.PUT,
    "put_on": ActionKind.PUT,
    "put_into": ActionKind.PUT,
    "open": ActionKind.OPEN,
    "close": ActionKind.CLOSE,
}


def primitive_of(action_name: str) -> ActionKind | None:
    """The low-level action an abstract action (any case, ``-`` or ``_``) does in the world; None for
    those that only move or look (``goto``, ``inspect``) or change nothing in the world."""
    return PRIMITIVES.get(action_name.lower().replace("-", "_"))
