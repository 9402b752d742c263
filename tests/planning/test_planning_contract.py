import pytest
from planning_contract import PlannerContract

from ogamus.planning import PLANNERS, Planner


class TestEveryRegisteredPlanner(PlannerContract):
    @pytest.fixture(params=PLANNERS.names())
    def planner(self, request: pytest.FixtureRequest) -> Planner:
        return PLANNERS.create(request.param)


def test_fast_downward_is_registered() -> None:
    assert "fast-downward" in PLANNERS
