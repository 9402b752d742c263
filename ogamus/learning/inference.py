"""The learned plug-ins: predicate predictor ``learned`` and detector ``learned`` (torch imported here).

Built by the factories in ``ogamus.learning.plugins``, which import this module only when called.

Each model indexes classes by its own class list (``ModelClasses``, from its checkpoint): weights trained
before the catalog grew keep working. The detector never reports a class its weights do not know; the open
classifier is asked only about the openables it had labels for; a pair the relation model lacks a class of
gets the ``geometric`` predictor's ``on``/``inside`` instead.

* ``LearnedPredictor``: ``open`` from the crop classifier for every seen openable (its log-odds plus
  ``open_memory`` times those the belief holds from the object's earlier views, unless the agent opened
  or closed it), ``on``/``inside``
  from the relation MLP for every (item, receptacle) pair seen now (items: ``RELATION_ITEMS``), and
  ``close_to``/``viewing`` from the ``geometric`` predictor. With ``one_support`` (default) each item keeps
  one support, as in ``geometric``: its candidates are ranked and scaled by the chance that none ranked above holds.
* ``LearnedDetector``: the CenterNet-style model on the frame resized to 224 x 224, and again at half size
  for the things that fill the frame (boxes of half its side or more); with a ``SecondStage`` (the box
  classifier, as Faster R-CNN's second stage) every box scoring at least its ``floor`` is re-classified
  on its crop (``second_stage``) before the same-class suppression and the score threshold.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import nn

from ogamus.belief.predictors import GeometricPredictor, believed_atoms
from ogamus.belief.vocabulary import CLOSE_TO, INSIDE, MANIPULATED, ON, OPEN, VIEWING
from ogamus.core.classes import CONTAINER, OPENABLE, RECEPTACLE
from ogamus.core.errors import ConfigError
from ogamus.core.types import Atom, Belief, Detection, ObjectBelief, Observation
from ogamus.learning.checkpoints import ModelClasses
from ogamus.learning.features import (
    BOX_CROP_SIZE,
    RELATION_ITEMS,
    FrameBoxes,
    box_crop_pixels,
    box_features_many,
    open_crop,
    open_features,
    relation_features,
)
from ogamus.learning.models import (
    DETECTOR_INPUT,
    DETECTOR_NMS_IOU,
    HALF_SCALE_MIN_SIDE,
    Scored,
    detect_batch,
    for_inference,
    pixel_box,
    same_class_suppressed,
    second_stage,
)
from ogamus.perception.detectors import detection_sort_key

if TYPE_CHECKING:
    from ogamus.learning.config import LearnedDetectorConfig, LearnedPredictorConfig

# the box classifier's outputs for a box are the same in every batch of at least this many (checked on this
# torch's kernels; smaller batches round differently in the last bits)
SAME_ROWS_BATCH = 4
# ``open``: the log-odds the belief holds from the object's earlier views, times this, add to the crop's: an
# open drawer or door seen edge-on looks closed in one view, not in all (chosen on validation recordings)
OPEN_MEMORY = 0.7
LOGIT_CLIP = 1e-4  # probabilities are read back as log-odds within [1e-4, 1 - 1e-4]


def _check_probability(name: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:
        raise ConfigError(f"{name} must be in [0, 1], got {value}")


class LearnedPredictor:
    requires_ground_truth = False

    def __init__(self, open_model: nn.Module, relation_model: nn.Module, geometric: GeometricPredictor,
                 report_floor: float = 0.05, one_support: bool = True, open_memory: float = OPEN_MEMORY,
                 open_classes: ModelClasses | None = None, relation_classes: ModelClasses | None = None) -> None:
        # the values come checked: LearnedPredictorConfig's own check
        self.open_classes = open_classes or ModelClasses.current()
        self.relation_classes = relation_classes or ModelClasses.current()
        self.open_memory = open_memory
        self.one_support = one_support
        self.open_model = open_model
        self.relation_model = relation_model
        self.geometric = geometric
        self.report_floor = report_floor

    @torch.no_grad()
    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        base = self.geometric.predict(observation, belief, objects)
        out = {a: p for a, p in base.items() if a.predicate in (CLOSE_TO, VIEWING)}
        visible = [o for o in objects if o.seen_now and o.bbox is not None and _nonempty(o.bbox)]
        out.update(self._open(observation, belief, visible))
        out.update(self._relations(observation, belief, visible))
        # pairs the relation model was not trained on: the geometric predictor's relations
        classes = {o.id: o.cls for o in objects}
        known = self.relation_classes
        out.update({a: p for a, p in base.items() if a.predicate in (ON, INSIDE)
                    and not all(classes.get(arg) in known for arg in a.args)})
        return out

    def _open(self, observation: Observation, belief: Belief, visible: Sequence[ObjectBelief]) -> dict[Atom, float]:
        openables = [o for o in visible if o.cls in OPENABLE and o.cls in self.open_classes.openable
                     and o.cls in self.open_classes]
        if not openables:
            return {}
        crops = np.stack([open_crop(observation.rgb, observation.depth, o.bbox) for o in openables])  # type: ignore[arg-type]
        geometry = np.stack([open_features(observation.depth, o.bbox, observation.intrinsics, observation.pose)  # type: ignore[arg-type]
                             for o in openables])
        classes = torch.tensor([self.open_classes.index(o.cls) for o in openables])
        logits = self.open_model(torch.from_numpy(crops).to(memory_format=torch.channels_last),
                                 torch.from_numpy(geometry), classes)
        atoms = [Atom(OPEN, (o.id,)) for o in openables]
        if self.open_memory > 0:
            previous = belief.probability()
            # 0.5 (log-odds 0) where there is no earlier view to add, or it saw the state before the agent's action
            earlier = torch.tensor([0.5 if Atom(MANIPULATED, a.args) in belief.state else previous.get(a, 0.5)
                                    for a in atoms], dtype=torch.float64)
            logits = logits.double() + self.open_memory * torch.logit(earlier, eps=LOGIT_CLIP)
        p = torch.sigmoid(logits).tolist()
        return {a: float(v) for a, v in zip(atoms, p, strict=True)}

    def _relations(self, observation: Observation, belief: Belief,
                   visible: Sequence[ObjectBelief]) -> dict[Atom, float]:
        known = self.relation_classes
        items = [o for o in visible if o.cls in RELATION_ITEMS and o.cls in known and o.id != belief.holding]
        receptacles = [o for o in visible if o.cls in RECEPTACLE and o.cls in known]
        pairs = [(a, r) for a in items for r in receptacles if a.id != r.id]
        if not pairs:
            return {}
        frame = FrameBoxes(observation.depth, observation.intrinsics, observation.pose)
        feats = np.stack([relation_features(observation.depth, a.bbox, r.bbox, observation.intrinsics,  # type: ignore[arg-type]
                                            observation.pose, frame) for a, r in pairs])
        item_idx = torch.tensor([known.index(a.cls) for a, _ in pairs])
        rec_idx = torch.tensor([known.index(r.cls) for _, r in pairs])
        probs = torch.softmax(self.relation_model(torch.from_numpy(feats), item_idx, rec_idx), dim=1).tolist()
        ranked: dict[str, list[tuple[float, str, Atom]]] = {}
        for (a, r), (_, p_on, p_inside) in zip(pairs, probs, strict=True):
            ranked.setdefault(a.id, []).append((p_on, r.id, Atom(ON, (a.id, r.id))))
            if r.cls in CONTAINER:
                ranked.setdefault(a.id, []).append((p_inside, r.id, Atom(INSIDE, (a.id, r.id))))
        previous = believed_atoms(belief)
        out: dict[Atom, float] = {}
        for candidates in ranked.values():
            candidates.sort(key=lambda t: (-t[0], t[1], t[2]))
            none_above = 1.0
            for p_raw, _, atom in candidates:
                p = min(1.0, max(0.0, p_raw * none_above if self.one_support else p_raw))
                none_above *= 1.0 - p_raw
                if p >= self.report_floor or atom in previous:
                    out[atom] = float(p)
        return out


def _nonempty(box: tuple[int, int, int, int]) -> bool:
    return box[2] > box[0] and box[3] > box[1]


@dataclass(frozen=True)
class SecondStage:
    """The box classifier that re-classifies the detector's boxes (``ogamus train classifier``)."""

    model: nn.Module
    alpha: float  # the detector score's weight in the combined score (``second_stage``)
    floor: float  # detector boxes scoring lower are not classified (nor kept)
    classes: ModelClasses = field(default_factory=ModelClasses.current)  # its outputs, background aside

    def __post_init__(self) -> None:
        _check_probability("alpha", self.alpha)
        _check_probability("floor", self.floor)


class LearnedDetector:
    requires_ground_truth = False

    def __init__(self, model: nn.Module, score_threshold: float = 0.3, max_detections: int = 50,
                 nms_iou: float = DETECTOR_NMS_IOU, half_scale_min_side: int = HALF_SCALE_MIN_SIDE,
                 second: SecondStage | None = None, classes: ModelClasses | None = None) -> None:
        # the values come checked: LearnedDetectorConfig's own check, of the checkpoint's values too
        self.model = model
        self.score_threshold = score_threshold
        self.max_detections = max_detections
        self.nms_iou = nms_iou
        self.half_scale_min_side = half_scale_min_side
        self.second = second
        self.classes = classes or ModelClasses.current()

    @torch.no_grad()
    def detect(self, observation: Observation) -> list[Detection]:
        h, w = observation.rgb.shape[:2]
        # H x W x 3 in [0, 1]: the first stage's input is read from it, and the second stage's crops
        frame = torch.from_numpy(observation.rgb).float() / 255.0
        image = frame
        if (h, w) != (DETECTOR_INPUT, DETECTOR_INPUT):
            rows = np.clip(((np.arange(DETECTOR_INPUT) + 0.5) * h / DETECTOR_INPUT).astype(int), 0, h - 1)
            cols = np.clip(((np.arange(DETECTOR_INPUT) + 0.5) * w / DETECTOR_INPUT).astype(int), 0, w - 1)
            image = frame[torch.from_numpy(rows)[:, None], torch.from_numpy(cols)[None, :]]
        # 1 x H x W x 3 seen as 1 x 3 x H x W is already channels last, the layout the network runs in
        x = image[None].permute(0, 3, 1, 2)
        floor = self.score_threshold if self.second is None else self.second.floor
        decoded = detect_batch(self.model, x, floor, self.max_detections, self.nms_iou, self.half_scale_min_side)[0]
        sx, sy = w / DETECTOR_INPUT, h / DETECTOR_INPUT
        boxes: list[Scored] = [(cls, score, pixel_box((x0 * sx, y0 * sy, x1 * sx, y1 * sy), w, h))
                               for cls, score, (x0, y0, x1, y1) in decoded]
        names = self.classes
        if self.second is not None and boxes:
            boxes = [b for b in self._reclassified(observation, frame, boxes, self.second)
                     if b[1] >= self.score_threshold]
            names = self.second.classes
        found = [Detection(names.name(cls), float(min(1.0, max(0.0, score))), (int(x0), int(y0), int(x1), int(y1)))
                 for cls, score, (x0, y0, x1, y1) in boxes]
        return sorted(found, key=detection_sort_key)

    def _reclassified(self, observation: Observation, frame: torch.Tensor, boxes: list[Scored],
                      second: SecondStage) -> list[Scored]:
        """``boxes`` re-classified on their crops of ``frame`` (``observation.rgb`` in [0, 1]) and box features."""
        pixels = [(int(x0), int(y0), int(x1), int(y1)) for _, _, (x0, y0, x1, y1) in boxes]
        # the classifier reads a box's crop and features, not its first-stage class, and the box size comes from
        # one map for every class: the peaks of several classes at one place are one box, classified once
        # (about 40 % of them). A batch of SAME_ROWS_BATCH or more gives each box the same outputs whatever else
        # is in it (fewer take other matrix kernels, different in the last bits), so the distinct boxes are
        # padded up to it, and fewer boxes than that are classified as they come.
        batch, rows = pixels, list(range(len(pixels)))
        if len(pixels) >= SAME_ROWS_BATCH:
            batch = list(dict.fromkeys(pixels))
            where = {b: i for i, b in enumerate(batch)}
            rows = [where[b] for b in pixels]
            batch += batch[:1] * (SAME_ROWS_BATCH - len(batch))
        h, w = frame.shape[:2]
        # N x 32 x 32 x 3 rows of the frame seen as N x 3 x 32 x 32: channels last, as the classifier runs
        where_pixels = torch.from_numpy(box_crop_pixels(batch, w, h).reshape(-1))
        crops = frame.reshape(-1, 3).index_select(0, where_pixels).reshape(len(batch), BOX_CROP_SIZE, BOX_CROP_SIZE,
                                                                           3).permute(0, 3, 1, 2)
        features = torch.from_numpy(box_features_many(observation.depth, batch, observation.intrinsics,
                                                      observation.pose))
        probabilities = torch.softmax(second.model(crops, features)[rows], dim=1)
        classes, scores = second_stage(torch.tensor([s for _, s, _ in boxes]), probabilities, second.alpha)
        return same_class_suppressed([(c, s, box) for c, s, (_, _, box) in zip(classes.tolist(), scores.tolist(),
                                                                               boxes, strict=True)], self.nms_iou)


def use_threads(threads: int) -> None:
    """Torch's intra-op threads for this process (a process-wide torch setting). The agent runs one
    224x224 frame or a few dozen crops at a time: on 2 cores a second thread costs more in hand-offs than
    it gains (an episode took 45 s instead of 24 s), and pool workers would oversubscribe the cores.
    ``threads`` comes checked (>= 1) by the plug-ins' configs."""
    torch.set_num_threads(threads)


def make_predictor(open_weights: str, on_weights: str, config: LearnedPredictorConfig) -> LearnedPredictor:
    """The predictor of ``config`` with the models at ``open_weights`` and ``on_weights``."""
    from ogamus.learning.checkpoints import load_checkpoint

    use_threads(config.threads)
    open_model, open_meta = load_checkpoint(open_weights, "open")
    relation_model, relation_meta = load_checkpoint(on_weights, "on")
    memory = OPEN_MEMORY if config.open_memory is None else config.open_memory
    return LearnedPredictor(for_inference(open_model), relation_model, GeometricPredictor(config.geometric()),
                            config.report_floor, config.one_support, memory,
                            ModelClasses(open_meta), ModelClasses(relation_meta))


def make_detector(weights: str, classifier: str | None, config: LearnedDetectorConfig) -> LearnedDetector:
    """The detector of ``config`` with the model at ``weights`` and, as its second stage, the box classifier at
    ``classifier`` (trained on this detector's boxes, checked by the detector file's SHA-256; None: one stage).
    ``config.score_threshold`` None: the checkpoint's own (chosen on validation when trained; with a classifier
    the classifier's, chosen for the two stages together), else 0.3.
    ``config.nms_iou`` None: the one its threshold was chosen with (1.0, no suppression, for older checkpoints).
    ``config.half_scale_min_side`` None: the one its threshold was chosen with (0, one pass, for older
    checkpoints). The values taken from a checkpoint are checked as the config's own are."""
    from ogamus.learning.checkpoints import file_digest, load_checkpoint

    use_threads(config.threads)
    model, meta = load_checkpoint(weights, "detector")
    classes = ModelClasses(meta)
    second = None
    if classifier is not None:
        box_model, box_meta = load_checkpoint(classifier, "classifier")
        learned_on = box_meta.get("detector", {}).get("sha256")
        if learned_on != file_digest(weights):
            first_stage = (f"--detector learned --detector-arg weights={weights} --detector-arg "
                           f"score_threshold={box_meta.get('floor')} --detector-arg classifier=none")
            raise ConfigError(f"{classifier}: the box classifier was trained on the boxes of another detector "
                              f"({box_meta.get('detector', {}).get('path')}, SHA-256 {str(learned_on)[:12]}...) than "
                              f"{weights}; extract a dataset with its first stage ({first_stage}), train one on it "
                              f"('ogamus train classifier'), or run the detector alone (classifier 'none')")
        second = SecondStage(for_inference(box_model), float(box_meta["alpha"]), float(box_meta["floor"]),
                             ModelClasses(box_meta))
        meta = box_meta
    resolved = dataclasses.replace(
        config,
        score_threshold=float(meta.get("score_threshold", 0.3)) if config.score_threshold is None
        else config.score_threshold,
        nms_iou=float(meta.get("nms_iou", 1.0)) if config.nms_iou is None else config.nms_iou,
        half_scale_min_side=int(meta.get("half_scale_min_side", 0)) if config.half_scale_min_side is None
        else config.half_scale_min_side,
    )
    assert resolved.score_threshold is not None and resolved.nms_iou is not None  # filled in just above
    assert resolved.half_scale_min_side is not None
    return LearnedDetector(for_inference(model), resolved.score_threshold, resolved.max_detections,
                           resolved.nms_iou, resolved.half_scale_min_side, second, classes)
