"""Registers ``learned`` in ``DETECTORS`` and ``PREDICTORS`` with factories that import torch only when called.

Importing this module (``import ogamus.learning`` does) costs nothing heavy; the factories load the
weights (default: the shipped ``weights/{detector,classifier,open,on}.pt``, ``ogamus.core.data``) and fail with a
``ConfigError`` naming the training command when they are missing or do not fit.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ogamus.belief.predictors import PREDICTORS
from ogamus.core.data import WEIGHTS, shipped
from ogamus.perception.detectors import DETECTORS

if TYPE_CHECKING:
    from ogamus.learning.inference import LearnedDetector, LearnedPredictor

WEIGHTS_DIR = shipped(WEIGHTS)
LEARNED = "learned"


def default_weights(kind: str) -> str:
    return str(WEIGHTS_DIR / f"{kind}.pt")


def learned_predictor(open_weights: str | None = None, on_weights: str | None = None, report_floor: float = 0.05,
                      one_support: bool = True, threads: int = 1, open_memory: float | None = None,
                      **geometric: Any) -> LearnedPredictor:
    """``open`` and ``on``/``inside`` from trained models, ``close_to``/``viewing`` from ``geometric``.
    ``open_memory``: the weight of the object's earlier views in its ``open`` (None: ``OPEN_MEMORY``, 0.7;
    0: this view alone)."""
    from ogamus.learning.inference import make_predictor

    return make_predictor(open_weights or default_weights("open"), on_weights or default_weights("on"),
                          report_floor, one_support, threads, open_memory, **geometric)


NO_CLASSIFIER = "none"


def learned_detector(weights: str | None = None, score_threshold: float | None = None,
                     max_detections: int = 50, threads: int = 1, nms_iou: float | None = None,
                     half_scale_min_side: int | None = None, classifier: str | None = None) -> LearnedDetector:
    """The CenterNet-style detector trained by ``ogamus train detector``, with the box classifier of
    ``ogamus train classifier`` as its second stage; the default ``score_threshold`` is the checkpoint's,
    chosen on validation by the training (the classifier's with a second stage), with the same-class
    suppression it was chosen with (``nms_iou``). ``half_scale_min_side``: a second pass on the frame at half
    size adds its boxes at least this long (pixels of the 224 input; None: the one its threshold was chosen
    with, 0: one pass). ``classifier``: weights of the second stage; None: the shipped one with the shipped
    detector weights and none with other weights; ``"none"``: one stage. ``threads``: torch's,
    for the process."""
    from ogamus.learning.inference import make_detector

    return make_detector(weights or default_weights("detector"), score_threshold, max_detections, threads, nms_iou,
                         half_scale_min_side, _classifier(weights, classifier))


def _classifier(weights: str | None, classifier: str | None) -> str | None:
    """The second stage's weights: the shipped classifier belongs to the shipped detector only."""
    if classifier == NO_CLASSIFIER:
        return None
    if classifier is None:
        shipped = weights is None or Path(weights).resolve() == Path(default_weights("detector")).resolve()
        return default_weights("classifier") if shipped else None
    return classifier


def predictor_weights(open_weights: str | None = None, on_weights: str | None = None, **_: Any) -> list[Path]:
    return [Path(open_weights or default_weights("open")), Path(on_weights or default_weights("on"))]


def detector_weights(weights: str | None = None, classifier: str | None = None, **_: Any) -> list[Path]:
    second = _classifier(weights, classifier)
    return [Path(weights or default_weights("detector")), *([] if second is None else [Path(second)])]


# this module runs once per process; a duplicate name raises
PREDICTORS.add(LEARNED, learned_predictor, data_files=predictor_weights)
DETECTORS.add(LEARNED, learned_detector, data_files=detector_weights)
