"""The agent's own goal check for goals that only negate a predicate (the close task)."""

from __future__ import annotations

from ogamus.agent.agent import Agent, AgentConfig, _Episode
from ogamus.core.types import Atom, Belief, EpisodeSpec, ObjectBelief, SceneSpec
from ogamus.planning import Goal, load_domain

GOAL = "(exists (?o - drawer) (not (open ?o)))"


def episode() -> _Episode:
    spec = EpisodeSpec("close-check", "close", SceneSpec("bedroom", 1), GOAL, "open_close", (0.0, 0.0, 0.0), 0.0)
    return _Episode(Agent(AgentConfig()), load_domain("open_close"), Goal.parse(GOAL), spec)


def belief(p_open: float, *extra: Atom) -> Belief:
    drawer = ObjectBelief("drawer_0", "drawer", (1.0, 0.0, 0.5), (0.5, 0.4, 0.2), 3, 1.0, 0, 3)
    state = frozenset({Atom("discovered", ("drawer_0",)), *extra})
    return Belief(step=3, objects=(drawer,), probabilities=((Atom("open", ("drawer_0",)), p_open),), state=state)


def test_a_closed_report_counts_only_for_an_inspected_object() -> None:
    check = episode()
    assert not check.goal_reached(belief(0.01))  # reported closed from afar: not trusted yet
    assert check.goal_reached(belief(0.01, Atom("inspected", ("drawer_0",))))
    assert not check.goal_reached(belief(0.5, Atom("inspected", ("drawer_0",))))  # uncertain: not proven
    assert check.goal_reached(belief(0.5, Atom("manipulated", ("drawer_0",))))  # closed it ourselves
