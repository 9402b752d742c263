"""Scoring a belief against ground truth: which symbol is which real object, and which atoms agree.

Pure functions of the core types, shared by the evaluation harness (``ogamus.eval.metrics``) and the replay
analyzer (diffs, plots, diagnosis), so both judge a belief the same way.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ogamus.core.types import Atom, GTObject, ObjectBelief

EVALUATED_PREDICATES: frozenset[str] = frozenset({"on", "inside", "open", "close_to", "viewing", "holding"})


def match_objects(
    objects: Sequence[ObjectBelief], truth: Sequence[GTObject], max_distance: float = 0.5
) -> dict[str, str]:
    """One-to-one greedy matching of belief objects to GT objects of the same class by 3-D distance."""
    by_type: dict[str, list[GTObject]] = {}
    for g in truth:
        by_type.setdefault(g.type, []).append(g)
    pairs: list[tuple[float, str, str]] = []
    for o in objects:
        for g in by_type.get(o.cls, ()):
            d = _distance_to_box(o.position, g.aabb_min, g.aabb_max)
            if d <= max_distance:
                pairs.append((d, o.id, g.id))
    pairs.sort()
    matched: dict[str, str] = {}
    used: set[str] = set()
    for _, oid, gid in pairs:
        if oid not in matched and gid not in used:
            matched[oid] = gid
            used.add(gid)
    return matched


def _distance_to_box(point: Sequence[float], lo: Sequence[float], hi: Sequence[float]) -> float:
    """0 inside the box: a belief position sits on the visible surface, not at the centre."""
    return math.dist(point, [min(max(p, a), b) for p, a, b in zip(point, lo, hi, strict=True)])


@dataclass
class PrecisionRecall:
    true_positives: int = 0
    predicted: int = 0
    actual: int = 0

    @property
    def precision(self) -> float:
        return self.true_positives / self.predicted if self.predicted else 1.0

    @property
    def recall(self) -> float:
        return self.true_positives / self.actual if self.actual else 1.0

    def add(self, predicted: set[Atom], actual: set[Atom]) -> None:
        self.true_positives += len(predicted & actual)
        self.predicted += len(predicted)
        self.actual += len(actual)


def compare_atoms(
    state: Iterable[Atom], truth: Iterable[Atom], matching: Mapping[str, str]
) -> tuple[set[Atom], set[Atom]]:
    """Belief atoms translated to GT ids, and GT atoms restricted to matched objects (evaluated predicates)."""
    matched_gt = set(matching.values())
    predicted = {
        Atom(a.predicate, tuple(matching[x] for x in a.args))
        for a in state
        if a.predicate in EVALUATED_PREDICATES and a.args and all(x in matching for x in a.args)
    }
    actual = {
        a for a in truth if a.predicate in EVALUATED_PREDICATES and a.args and all(x in matched_gt for x in a.args)
    }
    return predicted, actual
