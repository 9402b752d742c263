"""The semantic explorer: inspections and frontiers by the priors' chance per step, on tiny synthetic maps."""

import math

import numpy as np
import pytest

from ogamus.core import Belief, ObjectBelief, Pose
from ogamus.core.errors import ConfigError
from ogamus.core.priors import SemanticPriors
from ogamus.mapping import (
    Candidate,
    Explorer,
    GoalDirectedExplorer,
    NavigationGoal,
    SemanticExplorer,
    plan_path,
)
from ogamus.mapping.testing import START, ExplorerContract, enclosed_world, partly_explored_world

# 10 kitchens: apples in the fridge of 8, on one of 40 chairs (a chair almost never holds one)
TABLE = SemanticPriors(
    rooms={"kitchen": 10, "bedroom": 10},
    presence={"kitchen": {"fridge": 10, "chair": 10, "apple": 10}, "bedroom": {"bed": 10, "chair": 5, "apple": 1}},
    instances={"kitchen": {"fridge": 10, "chair": 40, "countertop": 30}, "bedroom": {"bed": 10, "chair": 5}},
    hosting={"kitchen": {"apple": {"fridge": 8, "chair": 0, "countertop": 3}}, "bedroom": {"apple": {"bed": 1}}},
)


def semantic(**overrides: object) -> SemanticExplorer:
    explorer = SemanticExplorer(priors_table=TABLE, look_around_first=False, **overrides)  # type: ignore[arg-type]
    explorer.reset()
    return explorer


def seen(cls: str, x: float, y: float, z: float = 0.5) -> ObjectBelief:
    return ObjectBelief(f"{cls}_0", cls, (x, y, z), (0.5, 0.5, 0.5), sightings=3, score=1.0, first_seen=0,
                        last_seen=0)


KITCHEN = Belief(objects=(seen("fridge", -1.5, 1.5, 0.9), seen("chair", -1.5, -0.3)))


class TestSemanticExplorerContract(ExplorerContract):
    def make_explorer(self) -> Explorer:
        return semantic()


def test_it_is_goal_directed_and_the_plain_explorers_are_not() -> None:
    from ogamus.mapping import FrontierExplorer

    assert isinstance(semantic(), GoalDirectedExplorer)
    assert not isinstance(FrontierExplorer(), GoalDirectedExplorer)


def test_the_fridge_beats_a_nearer_chair_for_an_apple() -> None:
    fridge = Candidate("fridge_0", "fridge", (-1.5, 1.5, 0.9), closed=True)
    chair = Candidate("chair_0", "chair", (-1.5, -0.3, 0.5))
    choice = semantic().choose(partly_explored_world(), KITCHEN, START, np.random.default_rng(0),
                               frozenset({"apple"}), [chair, fridge])
    assert choice == fridge


def test_close_views_wear_out_an_open_surface_but_not_a_closed_inside() -> None:
    explorer = semantic()
    fresh = Candidate("countertop_0", "countertop", (0.0, 0.0, 0.9))
    looked = Candidate("countertop_0", "countertop", (0.0, 0.0, 0.9), close_views=3)
    closed = Candidate("fridge_0", "fridge", (0.0, 0.0, 0.9), closed=True, close_views=3)
    chances = explorer.candidate_chances([fresh, looked, closed], list(KITCHEN.objects), frozenset({"apple"}))
    assert chances[1] == pytest.approx(chances[0] * 0.5**3, rel=1e-6)
    assert chances[2] > chances[0] > chances[1]


def test_the_room_it_believes_it_is_in_changes_the_chances() -> None:
    explorer = semantic()
    bed = Candidate("bed_0", "bed", (0.0, 0.0, 0.5))
    bedroom = [seen("bed", 0.5, 0.5)]
    kitchen = [seen("fridge", 0.5, 0.5)]
    rooms_bed = explorer.room_posterior(bedroom, (0.0, 0.0))
    assert rooms_bed["bedroom"] > 0.9
    # only objects within room_radius tell the room: a fridge 10 m away says nothing about this bed
    far = explorer.room_posterior([seen("fridge", 10.0, 10.0)], (0.0, 0.0))
    assert far["kitchen"] == pytest.approx(0.5)
    in_bedroom = explorer.candidate_chances([bed], bedroom, frozenset({"apple"}))[0]
    in_kitchen = explorer.candidate_chances([bed], kitchen, frozenset({"apple"}))[0]
    assert in_bedroom > in_kitchen


def test_a_worn_out_surface_loses_to_the_unexplored_room() -> None:
    worn = Candidate("chair_0", "chair", (-1.5, -0.3, 0.5), close_views=5)
    choice = semantic().choose(partly_explored_world(), KITCHEN, START, np.random.default_rng(0),
                               frozenset({"apple"}), [worn])
    assert isinstance(choice, NavigationGoal) and choice.label == "frontier"
    assert abs(choice.x - 1.0) < 0.15  # the doorway


def test_unreachable_and_blacklisted_candidates_are_not_chosen() -> None:
    grid = partly_explored_world()
    outside = Candidate("fridge_9", "fridge", (-3.0, -3.0, 0.9), closed=True)  # behind the outer wall
    explorer = semantic()
    choice = explorer.choose(grid, KITCHEN, START, np.random.default_rng(0), frozenset({"apple"}), [outside])
    assert choice != outside
    inside = Candidate("fridge_0", "fridge", (-1.5, 1.5, 0.9), closed=True)
    explorer.mark_unreachable(NavigationGoal(inside.position[0], inside.position[1]))
    again = explorer.choose(grid, KITCHEN, START, np.random.default_rng(0), frozenset({"apple"}), [inside])
    assert again != inside


def test_every_option_is_scored_by_chance_per_step_and_the_best_is_reachable() -> None:
    grid = partly_explored_world()
    explorer = semantic()
    fridge = Candidate("fridge_0", "fridge", (-1.5, 1.5, 0.9), closed=True)
    choice = explorer.choose(grid, KITCHEN, START, np.random.default_rng(0), frozenset({"apple"}), [fridge])
    options = explorer.last_options
    assert options and options[0].choice == choice
    assert [o.utility for o in options] == sorted((o.utility for o in options), reverse=True)
    for option in options:
        assert option.utility == pytest.approx(option.chance / (option.steps + 1.0))
        target = option.choice
        goal = target if isinstance(target, NavigationGoal) else NavigationGoal(target.position[0],
                                                                                target.position[1], 1.0)
        assert plan_path(grid, (START.x, START.y), goal) is not None


def test_nothing_missing_explores_like_frontier() -> None:
    from ogamus.mapping import FrontierExplorer

    grid = partly_explored_world()
    plain = FrontierExplorer(look_around_first=False)
    got = semantic().choose(grid, KITCHEN, START, np.random.default_rng(0), frozenset(), [])
    assert got == plain.next_goal(grid, KITCHEN, START, np.random.default_rng(0))


def test_nowhere_to_go_and_nothing_to_inspect_gives_none_or_a_reachable_goal() -> None:
    grid = enclosed_world()
    here = Pose(0.0, 0.0, 1.5, 0.0, 30.0)
    got = semantic().choose(grid, Belief(), here, np.random.default_rng(0), frozenset({"apple"}), [])
    assert got is None or (isinstance(got, NavigationGoal) and plan_path(grid, (0.0, 0.0), got) is not None)


@pytest.mark.parametrize(("key", "value"), [("miss_per_view", 1.5), ("room_radius", 0.0), ("detour", 0.5),
                                            ("priors", 3)])
def test_bad_settings_are_refused_with_what_came(key: str, value: object) -> None:
    with pytest.raises(ConfigError, match=key):
        SemanticExplorer(priors_table=TABLE, **{key: value})  # type: ignore[arg-type]


def test_turning_counts_in_the_steps() -> None:
    explorer = semantic()
    facing = Pose(0.0, 0.0, 1.5, 0.0, 30.0)  # yaw 0 looks along +x
    ahead = explorer._straight_steps(facing, 2.0, 0.0, 0.5)
    behind = explorer._straight_steps(facing, -2.0, 0.0, 0.5)
    assert behind - ahead == pytest.approx(180.0 / 30.0)
    assert math.isclose(ahead, 1.3 * 1.5 / 0.25)
