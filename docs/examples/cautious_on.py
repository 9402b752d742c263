"""An example predictor plug-in: the geometric predictor, less sure of ``on``.

Use it by ``module:attr`` from the folder that holds this file (or anywhere on ``PYTHONPATH``)::

    ogamus replay recordings/ --predictor cautious_on:CautiousOn --predictor-arg factor=0.5 --out replayed/
    ogamus run --tasks test_on --episodes 3 --predictor cautious_on:CautiousOn

A predictor is any object with ``requires_ground_truth`` and ``predict(observation, belief, objects)``
returning ``{Atom: probability}`` for the objects it is given (``ogamus.belief.predictors.PredicatePredictor``).
It must be deterministic: replay with unchanged plug-ins reproduces the logged belief exactly.
"""

from __future__ import annotations

from collections.abc import Sequence

from ogamus.belief.predictors import PREDICTORS
from ogamus.core.types import Atom, Belief, ObjectBelief, Observation


class CautiousOn:
    """Every ``on`` probability of the geometric predictor times ``factor``; the other atoms as they are."""

    requires_ground_truth = False

    def __init__(self, factor: float = 0.8) -> None:
        if not 0.0 <= factor <= 1.0:
            raise ValueError(f"factor must be in [0, 1], got {factor}")
        self.factor = factor
        self.inner = PREDICTORS.create("geometric")

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        atoms = self.inner.predict(observation, belief, objects)
        return {atom: p * self.factor if atom.predicate == "on" else p for atom, p in atoms.items()}
