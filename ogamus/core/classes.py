"""The agent's prior knowledge of object classes: names and affordances.

Shared by the simulator's catalog (which must build every class here), the planner's problem
generator (static facts such as ``(openable cabinet_1)``) and the learned models' class lists.
Names are AI2-THOR class names in lower case. The sets are views of the one table in
``ogamus.core.object_types``, which also says where each class rests and in which rooms.
"""

from __future__ import annotations

import difflib

from ogamus.core.object_types import TYPES

OPENABLE: frozenset[str] = frozenset(t.name for t in TYPES if t.openable)

RECEPTACLE: frozenset[str] = frozenset(t.name for t in TYPES if t.receptacle)

# receptacles an object goes *into* (inside) rather than *onto* (on)
CONTAINER: frozenset[str] = frozenset(t.name for t in TYPES if t.container)

PICKUPABLE: frozenset[str] = frozenset(t.name for t in TYPES if t.pickupable)

# present in scenes for realism and as obstacles / navigation goals; no affordance
STATIC: frozenset[str] = frozenset(t.name for t in TYPES) - OPENABLE - RECEPTACLE - PICKUPABLE

CLASSES: tuple[str, ...] = tuple(sorted(t.name for t in TYPES))


def affordances(cls: str) -> frozenset[str]:
    """Static unary facts the planner may use for an object of class ``cls``."""
    facts = set()
    if cls in OPENABLE:
        facts.add("openable")
    if cls in RECEPTACLE:
        facts.add("receptacle")
    if cls in CONTAINER:
        facts.add("container")
    if cls in PICKUPABLE:
        facts.add("pickupable")
    return frozenset(facts)


def nearest_classes(name: str, n: int = 3) -> list[str]:
    """The catalog's names closest to ``name`` (difflib's ratio), best first; may be empty."""
    return difflib.get_close_matches(name.lower(), CLASSES, n=n, cutoff=0.5)


_GOLDEN = 0.618033988749895
FIRST_UNKNOWN_CLASS_ID = 1000  # class ids of names outside CLASSES start here (a plug-in's own classes)


_CLASS_IDS = {cls: i for i, cls in enumerate(CLASSES, 1)}


def class_id(cls: str) -> int:
    """A stable positive id per class name (``CLASSES`` order, 1-based; others hashed above 1000): the class id
    of a segmentation image and its legend, the same in every recording and run."""
    known = _CLASS_IDS.get(cls)
    if known is not None:
        return known
    import zlib

    return FIRST_UNKNOWN_CLASS_ID + zlib.crc32(cls.encode()) % 997


def class_colour(cls: str) -> tuple[int, int, int]:
    """A stable colour per class (RGB 0-255): the same in every recording, file and run (no hash randomisation)."""
    import colorsys
    import zlib

    index = CLASSES.index(cls) if cls in CLASSES else zlib.crc32(cls.encode()) % 997
    hue = (0.07 + index * _GOLDEN) % 1.0
    saturation = 0.70 if index % 2 else 0.85
    value = 0.95 if index % 3 else 0.78
    r, g, b = colorsys.hsv_to_rgb(hue, saturation, value)
    return round(255 * r), round(255 * g), round(255 * b)
