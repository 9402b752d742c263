"""Where the agent aims a manipulation, rule by rule."""

from __future__ import annotations

import math

import pytest

from ogamus.agent.agent import _aim
from ogamus.core.types import ActionKind, Belief, ObjectBelief


def belief(objects: list[ObjectBelief]) -> Belief:
    return Belief(step=5, objects=tuple(objects))


def test_a_put_is_aimed_clear_of_what_stands_there_then_straight_above_the_face_then_at_it() -> None:
    """The estimated box of a side table may reach past it, or a plate may stand where the Put aims:
    each retry aims more conservatively (test_agent_recoveries runs one such episode end to end)."""
    table = ObjectBelief("sidetable_0", "sidetable", (1.0, 0.0, 0.3), (0.8, 0.8, 0.5), 5, 0.9, 0, 5,
                         bounds=((0.6, -0.4, 0.0), (1.4, 0.4, 0.5)))
    plate = ObjectBelief("plate_0", "plate", (1.0, 0.0, 0.51), (0.1, 0.1, 0.02), 5, 0.9, 0, 5,
                         bounds=((0.95, -0.05, 0.5), (1.05, 0.05, 0.52)))
    seen = belief([table, plate])
    first, second, third = (_aim(ActionKind.PUT, table, seen, attempt) for attempt in range(3))
    assert first[2] == pytest.approx(0.49) and math.dist(first[:2], (1.0, 0.0)) > 0.1  # beside the plate
    assert math.dist(first[:2], (1.0, 0.0)) <= 0.35 + 1e-9
    assert second == pytest.approx((1.0, 0.0, 0.49)) and third == (1.0, 0.0, 0.3)
    assert _aim(ActionKind.PUT, table, belief([table])) == pytest.approx((1.0, 0.0, 0.49))  # nothing there
    assert _aim(ActionKind.PICK_UP, plate, seen) == plate.position
