"""Inspections while a small goal object is missing: likely hosts first (the semantic priors), long surfaces part
by part, every part once."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from types import SimpleNamespace
from typing import Any

import pytest

from ogamus.agent.config import AgentConfig, ExecutiveConfig
from ogamus.agent.executive import Executive
from ogamus.agent.exploring import inspection_points
from ogamus.core.errors import ConfigError
from ogamus.core.types import Atom, Belief, EpisodeSpec, ObjectBelief, Pose, SceneSpec, Vec3
from ogamus.planning import PLANNERS, Goal, load_domain

GOAL = "(exists (?o1 - creditcard ?o2 - coffeetable) (on ?o1 ?o2))"


def episode(**rules: Any) -> Executive:
    spec = EpisodeSpec("inspect-check", "on", SceneSpec("living_room", 1), GOAL, "on", (0.0, 0.0, 0.0), 0.0)
    config = AgentConfig(executive=replace(ExecutiveConfig(), **rules))
    return Executive(config, PLANNERS.create("fast-downward"), load_domain("on"), Goal.parse(GOAL), spec)


def furniture(oid: str, cls: str, lo: Vec3, hi: Vec3) -> ObjectBelief:
    centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2])
    size = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
    return ObjectBelief(oid, cls, centre, size, 9, 0.9, 0, 5, bounds=(lo, hi))


def belief(objects: Sequence[ObjectBelief]) -> Belief:
    return Belief(step=5, objects=tuple(objects), state=frozenset())


def observation() -> Any:
    return SimpleNamespace(pose=Pose(0.0, 0.0, 1.5, 0.0, 30.0), step=5)


SOFA = furniture("sofa_0", "sofa", (1.0, 2.0, 0.0), (3.4, 2.8, 0.6))  # 2.4 m long, 2.3 m away
BIN = furniture("garbagecan_0", "garbagecan", (0.4, -0.2, 0.0), (0.7, 0.1, 0.4))  # 0.6 m away


def next_target(check: Executive, seen: Belief) -> tuple[str, tuple[float, float] | None]:
    routine = check.exploration.receptacle_to_inspect(seen, observation(), check.confirmed(seen), {"creditcard"})
    assert routine is not None and routine.step is None and routine.goal is not None
    return routine.label, (routine.goal.x, routine.goal.y)


def test_a_long_surface_is_looked_at_from_the_middle_of_each_part() -> None:
    assert inspection_points(SOFA, 1.2) == [(1.6, 2.4, 0.6), (2.8, 2.4, 0.6)]
    assert [tuple(round(v, 6) for v in p) for p in inspection_points(SOFA, 1.0)] == [
        (1.4, 2.4, 0.6), (2.2, 2.4, 0.6), (3.0, 2.4, 0.6)]
    assert inspection_points(SOFA, 3.0) == [SOFA.position]  # short enough: once, where it was seen
    assert inspection_points(SOFA, 0.0) == [SOFA.position]  # 0: parts are off
    upright = furniture("shelf_0", "shelf", (0.0, 0.0, 0.0), (0.4, 2.0, 1.8))  # long along y
    assert [p[1] for p in inspection_points(upright, 1.2)] == [0.5, 1.5]


def test_likely_hosts_are_inspected_before_nearer_unlikely_furniture() -> None:
    """A credit card is found on sofas in the training scenes and never in a garbage can: the sofa first, part
    by part, nearest part first; the garbage can only when no likely host is left."""
    check = episode()
    seen = belief([BIN, SOFA])
    first, second, third = (next_target(check, seen) for _ in range(3))
    assert "sofa_0" in first[0] and "sofa_0" in second[0]
    assert first[1] is not None and second[1] is not None
    assert {round(first[1][0], 6), round(second[1][0], 6)} == {1.6, 2.8}
    assert math.dist((0, 0), first[1]) < math.dist((0, 0), second[1])  # the nearer part first
    assert "garbagecan_0" in third[0]
    assert check.exploration.receptacle_to_inspect(seen, observation(), check.confirmed(seen), {"creditcard"}) is None


def test_without_the_rules_the_nearest_receptacle_is_inspected_once_whole() -> None:
    check = episode(inspect_likely=0.0, inspect_span=0.0)
    seen = belief([BIN, SOFA])
    assert [next_target(check, seen)[0] for _ in range(2)] == ["explore: inspect garbagecan_0",
                                                               "explore: inspect sofa_0"]
    assert check.exploration.receptacle_to_inspect(seen, observation(), check.confirmed(seen), {"creditcard"}) is None


def test_a_surface_whose_box_grew_after_a_look_gets_its_new_part_looked_at() -> None:
    check = episode()
    short = furniture("sofa_0", "sofa", (1.0, 2.0, 0.0), (2.0, 2.8, 0.6))  # first seen 1 m long
    assert next_target(check, belief([short]))[0] == "explore: inspect sofa_0"
    assert check.exploration.receptacle_to_inspect(belief([short]), observation(), [short], {"creditcard"}) is None
    label, point = next_target(check, belief([SOFA]))  # then seen whole: its far part is still to look at
    assert "sofa_0 at" in label and point is not None and round(point[0], 6) == 2.8


def test_the_inspection_rules_are_checked() -> None:
    with pytest.raises(ConfigError, match="inspect_likely"):
        ExecutiveConfig(inspect_likely=1.5)
    with pytest.raises(ConfigError, match="inspect_span"):
        ExecutiveConfig(inspect_span=-1.0)


DRAWER = furniture("drawer_0", "drawer", (0.8, -0.3, 0.0), (1.2, 0.3, 0.8))  # 1 m away, closed


def test_what_an_inspection_opened_is_closed_once_looked_into() -> None:
    """An open drawer juts into the room and can close a passage: once its inside was seen and the goal
    object is still missing, the next routine closes it, once; not when the rule is off or it is found."""
    check = episode()
    closed = belief([DRAWER])
    routine = check.exploration.receptacle_to_inspect(closed, observation(), check.confirmed(closed), {"creditcard"})
    assert routine is not None and routine.primitive is not None and routine.primitive.kind.value == "Open"
    opened = replace(closed, state=frozenset({Atom("open", ("drawer_0",))}))
    shut = check.exploration.routine(opened, observation(), check.confirmed(opened), {"creditcard"})
    assert shut.label == "explore: close drawer_0 after looking in" and shut.step is None
    assert shut.primitive is not None and shut.primitive.kind.value == "Close"
    after = check.exploration.routine(opened, observation(), check.confirmed(opened), {"creditcard"})
    assert "close" not in after.label  # asked once
    for rules, missing in (({"close_after_look": False}, {"creditcard"}), ({}, set())):
        other = episode(**rules)
        other.exploration.receptacle_to_inspect(closed, observation(), other.confirmed(closed), {"creditcard"})
        again = other.exploration.routine(opened, observation(), other.confirmed(opened), missing)
        assert "close" not in again.label


SINK = furniture("sink_0", "sink", (2.0, -0.4, 0.0), (2.6, 0.4, 1.15))  # 2.3 m away


def test_a_known_host_of_a_missing_class_that_every_such_host_holds_is_inspected_first() -> None:
    """Every sink of the training scenes holds a basin: with the basin missing and a sink known, the sink is
    looked at before the explorer's next frontier, once; a class found on some sofas only waits."""
    check = episode()
    seen = belief([BIN, SOFA, SINK])
    routine = check.exploration.certain_host(seen, observation(), check.confirmed(seen), {"sinkbasin"})
    assert routine is not None and routine.label == "explore: inspect sink_0" and routine.step is None
    assert check.exploration.certain_host(seen, observation(), check.confirmed(seen), {"sinkbasin"}) is None
    assert check.exploration.certain_host(seen, observation(), check.confirmed(seen), {"creditcard"}) is None
    with pytest.raises(ConfigError, match="inspect_certain"):
        ExecutiveConfig(inspect_certain=0.0)
