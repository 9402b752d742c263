"""Plug-ins that misbehave, for the hardening tests (named as ``hardening_plugins:NAME``)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from ogamus.core.types import Detection, Observation
from ogamus.perception.detectors import DETECTORS
from ogamus.planning import FastDownward, PlanResult, PlanStatus
from ogamus.planning.problem import Problem

_SCRIPTS = Path(tempfile.mkdtemp(prefix="ogamus-hardening-"))


def _driver(name: str, body: str) -> str:
    path = _SCRIPTS / f"{name}.py"
    path.write_text(f"import sys, time\n{body}\n", encoding="utf-8")
    return str(path)


def missing_driver() -> FastDownward:
    return FastDownward(driver=str(_SCRIPTS / "no-such-fast-downward.py"))


def crashing_driver() -> FastDownward:
    return FastDownward(driver=_driver("crash", "print('segfault in the search'); sys.exit(-11 % 256)"))


def sleeping_driver() -> FastDownward:
    return FastDownward(driver=_driver("sleep", "time.sleep(120)"))


def missing_python() -> FastDownward:
    return FastDownward(python=str(_SCRIPTS / "no-such-python"))


class Unsolvable:

    def solve(self, problem: Problem, timeout: float) -> PlanResult:
        return PlanResult(PlanStatus.UNSOLVABLE, message="no plan from this belief (fake planner)")


class Raising:
    def solve(self, problem: Problem, timeout: float) -> PlanResult:
        raise RuntimeError("the planner plug-in broke")


class NotAPlanner:
    def plan(self, problem: Problem) -> None:
        return None


def broken_constructor() -> Any:
    raise ValueError("cannot open the planner's license file")


class LateFailingDetector:
    """Detects like ``gt`` for ``good_steps`` steps, then raises."""

    requires_ground_truth = True

    def __init__(self, good_steps: int = 3) -> None:
        self.inner = DETECTORS.create("gt")
        self.good_steps = good_steps

    def detect(self, observation: Observation) -> list[Detection]:
        if observation.step >= self.good_steps:
            raise RuntimeError(f"detector lost its GPU at step {observation.step}")
        return list(self.inner.detect(observation))


