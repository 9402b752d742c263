"""What a planner returns: one result type for every outcome, with the planner's log riding along."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from ogamus.planning.sexpr import SExprError, Symbol, read_one


class PlanStatus(StrEnum):
    SOLVED = "solved"  # a plan (possibly empty: the goal already holds)
    UNSOLVABLE = "unsolvable"  # no plan from this state: explore to find more objects
    TIMEOUT = "timeout"  # the planner ran out of time
    ERROR = "error"  # the planner failed or could not run; ``message`` says why


@dataclass(frozen=True)
class PlanStep:
    """One ground abstract action, e.g. ``PlanStep("pickup", ("tomato_1",))``; ``str`` gives ``(pickup tomato_1)``."""

    name: str
    args: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a plan step needs an action name, got {self.name!r}")
        if not isinstance(self.args, tuple) or not all(isinstance(a, str) and a for a in self.args):
            raise ValueError(f"plan step arguments must be a tuple of non-empty strings, got {self.args!r}")

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"

    @staticmethod
    def parse(text: str) -> PlanStep:
        """Inverse of ``str``: ``"(put_on tomato_1 pan_1)"`` -> ``PlanStep("put_on", ("tomato_1", "pan_1"))``."""
        try:
            node = read_one(text, "plan step")
        except SExprError as exc:
            raise ValueError(f"bad plan step {text!r}: {exc}") from None
        if not node.items or not all(isinstance(item, Symbol) for item in node.items):
            raise ValueError(f"a plan step looks like '(action arg ...)', got {text!r}")
        names = [item.value for item in node.items if isinstance(item, Symbol)]
        return PlanStep(names[0], tuple(names[1:]))


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer. Only ``SOLVED`` carries steps; every other status carries a ``message``."""

    status: PlanStatus
    plan: tuple[PlanStep, ...] = ()
    message: str = ""
    wall_time: float = 0.0  # seconds, the whole call including process start
    log: str = ""  # the planner's stdout and stderr (tail), for the recording
    exit_code: int | None = None  # the planner process's exit code, when one ran

    def __post_init__(self) -> None:
        if not isinstance(self.status, PlanStatus):
            raise ValueError(f"status must be a PlanStatus, got {self.status!r}")
        if not isinstance(self.plan, tuple) or not all(isinstance(s, PlanStep) for s in self.plan):
            raise ValueError(f"plan must be a tuple of PlanStep, got {self.plan!r}")
        if self.status is not PlanStatus.SOLVED and self.plan:
            raise ValueError(f"a {self.status.value} result carries no plan, got {len(self.plan)} step(s)")
        if self.status is not PlanStatus.SOLVED and not self.message:
            raise ValueError(f"a {self.status.value} result needs a message saying why")
        if not (math.isfinite(self.wall_time) and self.wall_time >= 0.0):
            raise ValueError(f"wall_time must be a finite number of seconds >= 0, got {self.wall_time!r}")

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    def to_dict(self) -> dict[str, Any]:
        """JSON-able, without the log (the recorder decides whether to keep it)."""
        return {"status": self.status.value, "plan": [str(s) for s in self.plan], "message": self.message,
                "wall_time": self.wall_time, "exit_code": self.exit_code}
