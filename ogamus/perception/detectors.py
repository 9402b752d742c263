"""Object detectors: ``detect(observation) -> list[Detection]``, registered by name in ``DETECTORS``.

* ``gt``: the tight box of every object's pixels in the ground-truth instance mask, score 1.
* ``noisy-gt``: ``gt`` degraded to a chosen object-level precision and recall (defaults: the paper's
  Faster-RCNN, precision 0.51 and recall 0.65), with class confusion, box jitter and false positives.
  A pure function of ``(observation, seed)``: the random stream of step ``t`` is
  ``numpy.random.default_rng([seed, t])``, so replaying a single step gives the same detections.

A learned detector lives in its own module (torch imported inside it) and registers the same way.
Every detector returns its detections sorted by ``detection_sort_key`` so that output order never
depends on dictionary or mask-id order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ogamus.core.classes import CLASSES
from ogamus.core.config import with_overrides
from ogamus.core.errors import ConfigError, PluginError
from ogamus.core.registry import Registry
from ogamus.core.types import Box, Detection, GroundTruth, GTObject, Observation
from ogamus.perception.boxes import box_iou


@runtime_checkable
class Detector(Protocol):
    """Finds objects in one observation.

    ``requires_ground_truth`` is True when ``detect`` reads ``observation.ground_truth``; the pipeline
    then refuses observations without it. ``detect`` must be deterministic: same observation, same
    detections, in ``detection_sort_key`` order, with boxes inside the image and scores in [0, 1].
    """

    @property
    def requires_ground_truth(self) -> bool: ...

    def detect(self, observation: Observation) -> list[Detection]: ...


DETECTORS: Registry[Detector] = Registry("detector", check=lambda obj: isinstance(obj, Detector))


def detection_sort_key(d: Detection) -> tuple[float, str, Box, int]:
    return (-d.score, d.cls, d.bbox, -1 if d.mask_id is None else d.mask_id)


def filter_detections(detections: Sequence[Detection], min_score: float, nms_iou: float) -> list[Detection]:
    """The reference agent's post-processing: drop scores below ``min_score``, then, across classes,
    drop the lower-scoring of any two boxes with IoU above ``nms_iou``. Order is kept."""
    kept: list[Detection] = []
    for det in sorted((d for d in detections if d.score >= min_score), key=detection_sort_key):
        if all(box_iou(det.bbox, k.bbox) <= nms_iou for k in kept):
            kept.append(det)
    survivors = {id(d) for d in kept}
    return [d for d in detections if id(d) in survivors]


@dataclass(frozen=True)
class GroundTruthBox:
    object: GTObject
    bbox: Box
    pixels: int  # visible pixels of the object in the instance mask


def instance_boxes(mask: NDArray[np.int32]) -> dict[int, tuple[Box, int]]:
    """Tight box and pixel count of every instance id (>= 0) in ``mask``, in id order.

    One pass over the pixels: which rows and which columns each id occupies (a small ids x rows table), the
    box's edges the first and last of them; sorting the pixels by id cost three times as much."""
    height, width = mask.shape
    flat = mask.ravel()
    where = np.flatnonzero(flat >= 0)
    if where.size == 0:
        return {}
    ids = flat[where]
    k = int(ids.max()) + 1
    counts = np.bincount(ids, minlength=k)
    ys, xs = np.divmod(where, width)
    rows = np.zeros((k, height), np.bool_)
    rows[ids, ys] = True
    cols = np.zeros((k, width), np.bool_)
    cols[ids, xs] = True
    present = np.flatnonzero(counts)
    r, c = rows[present], cols[present]
    y0, y1 = r.argmax(axis=1), height - r[:, ::-1].argmax(axis=1)
    x0, x1 = c.argmax(axis=1), width - c[:, ::-1].argmax(axis=1)
    return {
        int(i): ((int(a), int(b), int(c1), int(d)), int(n))
        for i, a, b, c1, d, n in zip(present, x0, y0, x1, y1, counts[present], strict=True)
    }


def ground_truth_boxes(ground_truth: GroundTruth, min_pixels: int = 20) -> list[GroundTruthBox]:
    """Boxes of the GT objects with at least ``min_pixels`` visible pixels, in mask-id order."""
    by_mask = ground_truth.by_mask_id()
    boxes = instance_boxes(ground_truth.instance_mask)
    unknown = sorted(set(boxes) - set(by_mask))
    if unknown:
        raise PluginError(
            f"ground truth is inconsistent: instance mask ids {unknown[:10]} belong to no GTObject "
            f"(expected -1 or one of the {len(by_mask)} objects' mask_id)"
        )
    return [
        GroundTruthBox(by_mask[mask_id], box, pixels)
        for mask_id, (box, pixels) in sorted(boxes.items())
        if pixels >= min_pixels
    ]


def _require_ground_truth(observation: Observation, who: str) -> GroundTruth:
    if observation.ground_truth is None:
        raise PluginError(
            f"detector {who!r} needs observation.ground_truth (the simulator's privileged channel); "
            f"step {observation.step} has none"
        )
    return observation.ground_truth


@dataclass(frozen=True)
class GroundTruthDetectorConfig:
    """Settings of ``gt``: objects with fewer visible pixels than ``min_pixels`` are not reported."""

    min_pixels: int = 20

    def __post_init__(self) -> None:
        if self.min_pixels < 1:
            raise ConfigError(f"min_pixels must be >= 1, got {self.min_pixels}")


@DETECTORS.register("gt", config=GroundTruthDetectorConfig)
class GroundTruthDetector:
    """Perfect detections from the instance mask: one per object with >= ``min_pixels`` visible pixels."""

    requires_ground_truth = True

    def __init__(self, config: GroundTruthDetectorConfig | None = None, **overrides: Any) -> None:
        self.config = with_overrides(GroundTruthDetectorConfig, config, overrides, "detector 'gt'")
        self.min_pixels = self.config.min_pixels

    def detect(self, observation: Observation) -> list[Detection]:
        gt = _require_ground_truth(observation, "gt")
        boxes = ground_truth_boxes(gt, self.min_pixels)
        found = [Detection(b.object.type, 1.0, b.bbox, b.object.mask_id) for b in boxes]
        return sorted(found, key=detection_sort_key)


@dataclass(frozen=True)
class NoisyGTConfig:
    """Object-level error rates of ``noisy-gt`` (defaults: the paper's Faster-RCNN on AI2-THOR).

    Each visible object is reported with probability ``recall / (1 - confusion)``; a reported object
    gets a wrong class with probability ``confusion`` (a false positive and a miss at once), so the
    chance of a correct detection is ``recall``. Extra false positives, Poisson with mean
    ``(recall / precision - recall / (1 - confusion))`` per visible object, bring the expected
    precision to ``precision``; a share ``background_share`` of them are random boxes with a random
    class, the rest sit on a visible object with a wrong class. Boxes are jittered by ``jitter`` times
    their width/height per edge, never below IoU 0.55 with the true box, so matching at IoU 0.5 keeps
    the rates. True positives score higher on average (Beta(5, 2)) than errors (Beta(2, 3)).
    """

    precision: float = 0.51
    recall: float = 0.65
    confusion: float = 0.10
    jitter: float = 0.05
    seed: int = 0
    min_pixels: int = 20
    background_share: float = 0.5
    classes: tuple[str, ...] = CLASSES

    def __post_init__(self) -> None:
        if not 0.0 < self.precision <= 1.0:
            raise ConfigError(f"precision must be in (0, 1], got {self.precision}")
        if not 0.0 <= self.recall <= 1.0:
            raise ConfigError(f"recall must be in [0, 1], got {self.recall}")
        if not 0.0 <= self.confusion < 1.0:
            raise ConfigError(f"confusion must be in [0, 1), got {self.confusion}")
        if self.keep_probability > 1.0:
            raise ConfigError(
                f"recall {self.recall} with confusion {self.confusion} needs reporting "
                f"{self.keep_probability:.3f} > 1 of the objects; lower confusion to <= {1 - self.recall:.3f}"
            )
        if self.false_positive_rate < 0.0:
            raise ConfigError(
                f"confusion {self.confusion} alone makes precision below {self.precision}; "
                f"lower confusion to <= {1 - self.precision:.3f}"
            )
        if not 0.0 <= self.jitter <= 0.5:
            raise ConfigError(f"jitter must be in [0, 0.5], got {self.jitter}")
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.min_pixels < 1:
            raise ConfigError(f"min_pixels must be >= 1, got {self.min_pixels}")
        if not 0.0 <= self.background_share <= 1.0:
            raise ConfigError(f"background_share must be in [0, 1], got {self.background_share}")
        if len(self.classes) < 2:
            raise ConfigError(f"classes needs at least two names to confuse, got {self.classes!r}")

    @property
    def keep_probability(self) -> float:
        return self.recall / (1.0 - self.confusion)

    @property
    def false_positive_rate(self) -> float:
        """Expected extra false positives per visible object."""
        return self.recall / self.precision - self.keep_probability


@DETECTORS.register("noisy-gt", config=NoisyGTConfig)
class NoisyGTDetector:
    """Ground truth degraded to a target precision/recall; see ``NoisyGTConfig`` for the noise model."""

    requires_ground_truth = True

    def __init__(self, config: NoisyGTConfig | None = None, **overrides: Any) -> None:
        self.config = with_overrides(NoisyGTConfig, config, overrides, "detector 'noisy-gt'")

    def detect(self, observation: Observation) -> list[Detection]:
        cfg = self.config
        gt = _require_ground_truth(observation, "noisy-gt")
        if observation.step < 0:
            raise PluginError(f"noisy-gt seeds its noise with the step index; it must be >= 0, got {observation.step}")
        rng = np.random.default_rng([cfg.seed, observation.step])
        width, height = observation.intrinsics.width, observation.intrinsics.height
        truth = ground_truth_boxes(gt, cfg.min_pixels)
        found: list[Detection] = []
        for item in truth:
            reported, confused = rng.random() < cfg.keep_probability, rng.random() < cfg.confusion
            if not reported:
                continue
            box = _jitter(rng, item.bbox, cfg.jitter, width, height)
            if confused:
                found.append(Detection(_other_class(rng, cfg.classes, item.object.type), _error_score(rng), box))
            else:
                found.append(Detection(item.object.type, float(rng.beta(5.0, 2.0)), box, item.object.mask_id))
        for _ in range(int(rng.poisson(cfg.false_positive_rate * len(truth)))):
            on_background = rng.random() < cfg.background_share
            if on_background:
                cls = str(cfg.classes[int(rng.integers(len(cfg.classes)))])
                found.append(Detection(cls, _error_score(rng), _random_box(rng, width, height)))
            else:
                item = truth[int(rng.integers(len(truth)))]
                box = _jitter(rng, item.bbox, cfg.jitter, width, height)
                found.append(Detection(_other_class(rng, cfg.classes, item.object.type), _error_score(rng), box))
        return sorted(found, key=detection_sort_key)


def _error_score(rng: np.random.Generator) -> float:
    return float(rng.beta(2.0, 3.0))


def _other_class(rng: np.random.Generator, classes: tuple[str, ...], true_class: str) -> str:
    others = [c for c in classes if c != true_class]
    return others[int(rng.integers(len(others)))]


def _random_box(rng: np.random.Generator, width: int, height: int) -> Box:
    w = max(2, round(rng.uniform(0.05, 0.4) * width))
    h = max(2, round(rng.uniform(0.05, 0.4) * height))
    x0 = int(rng.integers(0, width - w + 1))
    y0 = int(rng.integers(0, height - h + 1))
    return (x0, y0, x0 + w, y0 + h)


def _jitter(rng: np.random.Generator, box: Box, jitter: float, width: int, height: int) -> Box:
    """Move each edge by a normal offset relative to the box size; keep IoU with ``box`` >= 0.55."""
    x0, y0, x1, y1 = box
    sigma = jitter
    for _ in range(3):
        dx = rng.normal(0.0, sigma * (x1 - x0), 2)
        dy = rng.normal(0.0, sigma * (y1 - y0), 2)
        nx0 = min(max(0, round(x0 + dx[0])), width - 1)
        nx1 = max(min(width, round(x1 + dx[1])), nx0 + 1)
        ny0 = min(max(0, round(y0 + dy[0])), height - 1)
        ny1 = max(min(height, round(y1 + dy[1])), ny0 + 1)
        candidate = (nx0, ny0, nx1, ny1)
        if box_iou(candidate, box) >= 0.55:
            return candidate
        sigma /= 2.0
    return box
