"""Predicate names of the goal vocabulary (the authors' reference domains) and how the belief treats them.

* Memory predicates (``on``, ``inside``, ``open`` and any predicate a user's predictor adds): an atom
  keeps its last value until a predictor reports it again.
* Recomputed predicates (``close_to``, ``viewing``): from the current pose and detections, every step.
* Tracked predicates (``holding``, ``hand_free``): from the effects of successful actions.
* Derived predicates (``discovered``, ``inspected``, ``manipulated``): computed by the state update.
"""

from __future__ import annotations

ON = "on"
INSIDE = "inside"
OPEN = "open"
CLOSE_TO = "close_to"
VIEWING = "viewing"
HOLDING = "holding"
HAND_FREE = "hand_free"
DISCOVERED = "discovered"
INSPECTED = "inspected"
MANIPULATED = "manipulated"

SUPPORT: frozenset[str] = frozenset({ON, INSIDE})
RECOMPUTED: frozenset[str] = frozenset({CLOSE_TO, VIEWING})
TRACKED: frozenset[str] = frozenset({HOLDING, HAND_FREE})
DERIVED: frozenset[str] = frozenset({DISCOVERED, INSPECTED, MANIPULATED})


def is_memory(predicate: str) -> bool:
    return predicate not in RECOMPUTED and predicate not in TRACKED and predicate not in DERIVED
