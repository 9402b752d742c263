"""Plug-ins with one injected fault each, for the diagnose tests (named as ``diagnose_plugins:NAME``).

Each wraps the ground-truth plug-in and breaks exactly one thing, so the diagnosis of an episode run
with it has one right answer.
"""

from __future__ import annotations

from collections.abc import Sequence

from ogamus.belief.predictors import PREDICTORS
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    Detection,
    ObjectBelief,
    Observation,
)
from ogamus.perception.detectors import DETECTORS
from ogamus.planning import PlanResult, PlanStatus
from ogamus.planning.problem import Problem
from ogamus.sim import HouseholdEnv


class BlindDetector:
    """``gt``, except that it never reports the class ``hidden``."""

    requires_ground_truth = True

    def __init__(self, hidden: str = "box") -> None:
        self.inner = DETECTORS.create("gt")
        self.hidden = hidden

    def detect(self, observation: Observation) -> list[Detection]:
        return [d for d in self.inner.detect(observation) if d.cls != self.hidden]


class EagerPredictor:
    """``gt``, except that ``predicate`` is reported true (p 0.99) of every seen object of class ``cls``."""

    requires_ground_truth = True

    def __init__(self, cls: str = "box", predicate: str = "close_to") -> None:
        self.inner = PREDICTORS.create("gt")
        self.cls, self.predicate = cls, predicate

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        out = dict(self.inner.predict(observation, belief, objects))
        out.update({Atom(self.predicate, (o.id,)): 0.99 for o in objects if o.seen_now and o.cls == self.cls})
        return out


class FailingPlanner:
    """Every call ends in an error, as a planner that crashes would report it."""

    def solve(self, problem: Problem, timeout: float) -> PlanResult:
        return PlanResult(PlanStatus.ERROR, message="the search crashed (injected fault)")


class StuckEnv(HouseholdEnv):
    """The simulator with wheels that do not turn: every ``MoveAhead`` fails the way a blocked one does
    (the pose stays, the observation says so); everything else is the simulator's own."""

    def _execute(self, action: Action) -> ActionResult:
        if action.kind is ActionKind.MOVE_AHEAD:
            return ActionResult.failed("MoveAhead blocked: the wheels are stuck (injected fault)")
        return super()._execute(action)
