"""Belief: anchoring detections to symbols, predicate predictors, and the thresholded state.

Imports only ``ogamus.core`` (and the stdlib).
"""

from ogamus.belief.anchoring import AnchoringConfig, anchor, confirmed, follow_manipulation, next_object_id
from ogamus.belief.predictors import (
    PREDICTORS,
    GeometricPredictor,
    GroundTruthPredictor,
    PredicatePredictor,
    match_ground_truth,
)
from ogamus.belief.state import ActionEffect, StateConfig, resolve_action_effect, update_state

__all__ = [
    "PREDICTORS",
    "ActionEffect",
    "AnchoringConfig",
    "GeometricPredictor",
    "GroundTruthPredictor",
    "PredicatePredictor",
    "StateConfig",
    "anchor",
    "confirmed",
    "follow_manipulation",
    "match_ground_truth",
    "next_object_id",
    "resolve_action_effect",
    "update_state",
]
