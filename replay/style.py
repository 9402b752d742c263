"""Colours and goal relevance shared by the Rerun export and the plot."""

from __future__ import annotations

import colorsys
import re
import zlib
from collections.abc import Iterable, Mapping

from ogamus.core import Atom, Belief
from ogamus.core.classes import CLASSES

_GOLDEN = 0.618033988749895


def class_colour(cls: str) -> tuple[int, int, int]:
    """A stable colour per class: the same in every recording, file and run (no hash randomisation)."""
    index = CLASSES.index(cls) if cls in CLASSES else zlib.crc32(cls.encode()) % 997
    hue = (0.07 + index * _GOLDEN) % 1.0
    saturation = 0.70 if index % 2 else 0.85
    value = 0.95 if index % 3 else 0.78
    r, g, b = colorsys.hsv_to_rgb(hue, saturation, value)
    return round(255 * r), round(255 * g), round(255 * b)


def goal_tokens(goal: str) -> set[str]:
    """Lower-case words of a PDDL goal formula (types, constants, predicates)."""
    return set(re.findall(r"[a-z][a-z0-9_\-]*", goal.lower()))


def goal_classes(goal: str, classes: Iterable[str]) -> set[str]:
    """The ``classes`` named in ``goal``: as a type (``?o - apple``) or in a constant (``countertop_0``)."""
    tokens = goal_tokens(goal)
    found = set()
    for cls in classes:
        if cls in tokens or any(t.startswith(cls + "_") and t[len(cls) + 1:].isdigit() for t in tokens):
            found.add(cls)
    return found


def goal_relevant(atom: Atom, object_classes: Mapping[str, str], relevant: set[str]) -> bool:
    """An atom over at least one object whose class the goal names."""
    return bool(atom.args) and any(object_classes.get(arg) in relevant for arg in atom.args)


def atoms_of(belief: Belief) -> set[Atom]:
    return {a for a, _ in belief.probabilities} | set(belief.state)
