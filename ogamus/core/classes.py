"""The agent's prior knowledge of object classes: names and affordances.

Shared by the simulator's catalog (which must build every class here), the planner's problem
generator (static facts such as ``(openable cabinet_1)``) and the learned models' class lists.
Names are AI2-THOR class names in lower case.
"""

from __future__ import annotations

OPENABLE: frozenset[str] = frozenset({"fridge", "cabinet", "drawer", "microwave", "box", "laptop"})

RECEPTACLE: frozenset[str] = frozenset({
    "countertop", "diningtable", "coffeetable", "sidetable", "shelf", "sinkbasin", "sofa", "armchair",
    "bed", "desk", "dresser", "toilet", "stoveburner", "garbagecan", "pan", "pot", "bowl", "plate",
    "fridge", "cabinet", "drawer", "microwave", "box",
})

# receptacles an object goes *into* (inside) rather than *onto* (on)
CONTAINER: frozenset[str] = frozenset({"fridge", "cabinet", "drawer", "microwave", "box", "garbagecan"})

PICKUPABLE: frozenset[str] = frozenset({
    "apple", "tomato", "bread", "potato", "egg", "mug", "cup", "book", "cellphone", "keychain", "pen",
    "pencil", "remotecontrol", "pillow", "cloth", "soapbar", "towel", "alarmclock", "vase",
    "pan", "pot", "bowl", "plate", "laptop",
})

# present in scenes for realism and as obstacles / navigation goals; no affordance
STATIC: frozenset[str] = frozenset({"television", "houseplant", "floorlamp", "chair"})

CLASSES: tuple[str, ...] = tuple(sorted(OPENABLE | RECEPTACLE | PICKUPABLE | STATIC))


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
