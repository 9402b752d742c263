"""Helpers shared by the planning tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ogamus.core import Atom

PICK_AND_PLACE_GOAL = "(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))"


def pick_and_place_belief() -> tuple[dict[str, str], frozenset[Atom]]:
    """Three objects: a tomato on the countertop the agent is looking at, a pan somewhere else."""
    objects = {"tomato_1": "tomato", "pan_1": "pan", "countertop_1": "countertop"}
    state = frozenset({
        Atom("on", ("tomato_1", "countertop_1")),
        Atom("close_to", ("tomato_1",)),
        Atom("close_to", ("countertop_1",)),
        Atom("viewing", ("tomato_1",)),
        Atom("viewing", ("countertop_1",)),
        Atom("hand_free"),
        Atom("visible", ("pan_1",)),  # a predicate no shipped domain declares: dropped
    })
    return objects, state


# makes a stand-in for fast-downward.py from a script body (the conftest fixture ``fake_driver``)
FakeDriver = Callable[[str], Path]
