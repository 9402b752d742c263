"""Small plain-torch models (no torchvision): ``open`` classifier, relation MLP, CenterNet-style detector
and the box classifier of its second stage.

Imports torch at module level: only the learned plug-ins' factories and the training code import it.
Every model is built from a JSON-able ``arch`` dict (stored in the checkpoint sidecar) so that loading
rebuilds exactly the trained shape.
"""

from __future__ import annotations

import copy
import math
from typing import Any, cast

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.nn import functional as F

from ogamus.learning.features import BOX_FEATURES, CROP_CHANNELS, OPEN_FEATURES, RELATION_FEATURES
from ogamus.learning.features import DETECTOR_INPUT as DETECTOR_INPUT

DETECTOR_STRIDE = 4
# of two boxes of one class overlapping more than this, the lower-scoring goes: two heatmap peaks on one
# object (a long sofa, a table seen at a slant) are one detection; 0.5 as in Faster R-CNN's per-class NMS
DETECTOR_NMS_IOU = 0.5
# a second pass on the frame at half size adds the boxes at least this long (pixels of the 224 input): the
# backbone sees too little of a thing that fills the frame (an open fridge filling over a quarter of it was
# found in 26 of 349 such frames); at half size it looks like the same thing seen from further away
HALF_SCALE_MIN_SIDE = 112

Scored = tuple[int, float, tuple[float, float, float, float]]  # class index, score, (x0, y0, x1, y1)


def _conv(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class OpenClassifier(nn.Module):
    """Crop (``CROP_CHANNELS`` x 64 x 64), box geometry and the object's class -> logit of ``open``."""

    def __init__(self, num_classes: int, width: int = 16, embedding: int = 8) -> None:
        super().__init__()
        self.arch: dict[str, Any] = {"num_classes": num_classes, "width": width, "embedding": embedding}
        w = width
        # a second, stride-1 conv at 16, 8 and 4 px: four convs alone under-fitted (train loss = val loss)
        self.body = nn.Sequential(_conv(CROP_CHANNELS, w, 2), _conv(w, 2 * w, 2), _conv(2 * w, 2 * w),
                                  _conv(2 * w, 4 * w, 2), _conv(4 * w, 4 * w), _conv(4 * w, 4 * w, 2),
                                  _conv(4 * w, 4 * w), nn.AdaptiveAvgPool2d(1), nn.Flatten())
        self.cls = nn.Embedding(num_classes, embedding)
        self.geometry = nn.Sequential(nn.Linear(OPEN_FEATURES, 32), nn.ReLU(inplace=True))
        self.head = nn.Sequential(nn.Linear(4 * w + embedding + 32, 64), nn.ReLU(inplace=True), nn.Dropout(0.2),
                                  nn.Linear(64, 1))

    def forward(self, crops: torch.Tensor, geometry: torch.Tensor, classes: torch.Tensor) -> torch.Tensor:
        parts = [self.body(crops), self.cls(classes), self.geometry(geometry)]
        return self.head(torch.cat(parts, dim=1)).squeeze(1)  # type: ignore[no-any-return]


class RelationMLP(nn.Module):
    """Pair features + item/receptacle class embeddings -> logits over (none, on, inside)."""

    def __init__(self, num_classes: int, hidden: int = 128, embedding: int = 16) -> None:
        super().__init__()
        self.arch: dict[str, Any] = {"num_classes": num_classes, "hidden": hidden, "embedding": embedding}
        self.register_buffer("mean", torch.zeros(RELATION_FEATURES))
        self.register_buffer("std", torch.ones(RELATION_FEATURES))
        self.item = nn.Embedding(num_classes, embedding)
        self.receptacle = nn.Embedding(num_classes, embedding)
        self.net = nn.Sequential(nn.Linear(RELATION_FEATURES + 2 * embedding, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, 3))

    def forward(self, features: torch.Tensor, item: torch.Tensor, receptacle: torch.Tensor) -> torch.Tensor:
        mean, std = self.mean, self.std
        assert isinstance(mean, torch.Tensor) and isinstance(std, torch.Tensor)  # registered buffers
        x = (features - mean) / std
        return self.net(torch.cat([x, self.item(item), self.receptacle(receptacle)], dim=1))  # type: ignore[no-any-return]


class CenterNetDetector(nn.Module):
    """Single-stage detector: a per-class centre heatmap, box size and centre offset at stride 4.

    Backbone: strided 3x3 conv blocks down to stride 16, then two upsampling steps with skip
    connections back to stride 4 (56 x 56 for the 224 x 224 input).
    """

    def __init__(self, num_classes: int, width: int = 16) -> None:
        super().__init__()
        self.arch: dict[str, Any] = {"num_classes": num_classes, "width": width}
        w = width
        self.stage4 = nn.Sequential(_conv(3, w, 2), _conv(w, 2 * w, 2), _conv(2 * w, 2 * w))  # stride 4
        self.stage8 = nn.Sequential(_conv(2 * w, 4 * w, 2), _conv(4 * w, 4 * w))
        self.stage16 = nn.Sequential(_conv(4 * w, 6 * w, 2), _conv(6 * w, 6 * w))
        self.up8 = _conv(6 * w + 4 * w, 4 * w)
        self.up4 = _conv(4 * w + 2 * w, 4 * w)
        self.heatmap = nn.Sequential(_conv(4 * w, 4 * w), nn.Conv2d(4 * w, num_classes, 1))
        self.box = nn.Sequential(_conv(4 * w, 4 * w), nn.Conv2d(4 * w, 4, 1))  # log w, log h, dx, dy
        last = self.heatmap[-1]
        if isinstance(last, nn.Conv2d) and last.bias is not None:
            nn.init.constant_(last.bias, -2.19)  # prior 0.1: keeps the focal loss stable at the start

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x4 = self.stage4(images)
        x8 = self.stage8(x4)
        x16 = self.stage16(x8)
        y8 = self.up8(torch.cat([F.interpolate(x16, size=x8.shape[-2:], mode="nearest"), x8], dim=1))
        y4 = self.up4(torch.cat([F.interpolate(y8, size=x4.shape[-2:], mode="nearest"), x4], dim=1))
        return self.heatmap(y4), self.box(y4)


class BoxClassifier(nn.Module):
    """The detector's second stage: a box's RGB crop (3 x 32 x 32 in [0, 1]) and geometry -> logits over the
    classes and, last, background (a box on no object)."""

    def __init__(self, num_classes: int, width: int = 24) -> None:
        super().__init__()
        self.arch: dict[str, Any] = {"num_classes": num_classes, "width": width}
        w = width
        self.body = nn.Sequential(_conv(3, w), _conv(w, 2 * w, 2), _conv(2 * w, 2 * w), _conv(2 * w, 4 * w, 2),
                                  _conv(4 * w, 4 * w), _conv(4 * w, 8 * w, 2), _conv(8 * w, 8 * w),
                                  nn.AdaptiveAvgPool2d(1), nn.Flatten())
        self.geometry = nn.Sequential(nn.Linear(BOX_FEATURES, 32), nn.ReLU(inplace=True))
        self.head = nn.Sequential(nn.Linear(8 * w + 32, 128), nn.ReLU(inplace=True), nn.Dropout(0.2),
                                  nn.Linear(128, num_classes + 1))

    def forward(self, crops: torch.Tensor, geometry: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.body(crops), self.geometry(geometry)], dim=1))  # type: ignore[no-any-return]


MODELS: dict[str, type[nn.Module]] = {"open": OpenClassifier, "on": RelationMLP, "detector": CenterNetDetector,
                                      "classifier": BoxClassifier}
# each model's tensors indexed by class (the box classifier's last row, after the classes, is background)
CLASS_ROWS: dict[str, tuple[str, ...]] = {"open": ("cls.weight",), "on": ("item.weight", "receptacle.weight"),
                                          "detector": ("heatmap.1.weight", "heatmap.1.bias"),
                                          "classifier": ("head.3.weight", "head.3.bias")}


def build(kind: str, arch: dict[str, Any]) -> nn.Module:
    return MODELS[kind](**arch)


class ConvReLU(nn.Module):
    """A ``_conv`` block made ready for inference: its convolution with the batch norm folded in, then the ReLU,
    as two torch calls, without the Python dispatch of the block's three modules (31 blocks a frame in the
    detector's two stages, about 0.4 ms); the same operations, so the same outputs."""

    def __init__(self, conv: nn.Conv2d) -> None:
        super().__init__()
        self.weight, self.bias = conv.weight, conv.bias
        self.stride, self.padding = conv.stride, conv.padding

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu_(torch.conv2d(x, self.weight, self.bias, self.stride, self.padding))


def for_inference(model: nn.Module) -> nn.Module:
    """A copy of ``model`` to run, not to train: each ``_conv`` block's batch norm folded into its convolution
    (``ConvReLU``) and the weights in channels-last order, about twice as fast on one CPU thread; the outputs
    equal the model's up to float rounding (feed it ``channels_last`` inputs)."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    ready = copy.deepcopy(model).eval()
    for parent in list(ready.modules()):
        for name, block in list(parent.named_children()):
            if not (isinstance(block, nn.Sequential) and len(block) == 3):
                continue
            conv, norm, relu = block
            if (isinstance(conv, nn.Conv2d) and isinstance(norm, nn.BatchNorm2d) and isinstance(relu, nn.ReLU)
                    and conv.groups == 1 and conv.dilation == (1, 1) and conv.padding_mode == "zeros"
                    and not isinstance(conv.padding, str)):  # what ConvReLU's call assumes: _conv's
                setattr(parent, name, ConvReLU(fuse_conv_bn_eval(conv, norm)))
    return ready.to(memory_format=torch.channels_last)  # type: ignore[call-overload,no-any-return]


def widened(kind: str, model: nn.Module, known: tuple[str, ...], classes: tuple[str, ...]) -> nn.Module:
    """``model`` (trained for the classes ``known``) grown to ``classes``: every weight is kept, each known
    class's rows of the class-indexed tensors move to its place in ``classes`` (rows after the classes, the
    box classifier's background, stay last), and a class ``model`` never saw starts from a fresh model's
    rows, so fine-tuning after the catalog grew starts from what the old weights learned."""
    if unknown := sorted(set(known) - set(classes)):
        raise ValueError(f"cannot widen to a class list that drops {unknown}")
    arch = dict(cast("dict[str, Any]", model.arch))
    arch["num_classes"] = len(classes)
    grown = build(kind, arch)
    state = grown.state_dict()
    old = model.state_dict()
    rows = CLASS_ROWS[kind]
    for key, value in old.items():
        if key not in rows:
            state[key] = value.clone()
            continue
        target = state[key].clone()
        for i, name in enumerate(known):
            target[classes.index(name)] = value[i]
        extra = value.shape[0] - len(known)
        if extra:
            target[len(classes):] = value[len(known):]
        state[key] = target
    grown.load_state_dict(state)
    return grown


@torch.no_grad()
def detect_batch(model: nn.Module, images: torch.Tensor, score_threshold: float, max_detections: int,
                 nms_iou: float = DETECTOR_NMS_IOU, half_scale_min_side: int = HALF_SCALE_MIN_SIDE,
                 ) -> list[list[Scored]]:
    """Per image of a N x 3 x 224 x 224 batch in [0, 1], its decoded boxes in input pixels: the frame's, and
    with ``half_scale_min_side`` (> 0) those of the frame at half size that are at least that long, both
    through one same-class suppression (``nms_iou``). Inference and the threshold choice both decode so."""
    heat, box = model(images)
    found = [decode_detections(heat[j], box[j], score_threshold, max_detections, 1.0, 1.0, nms_iou)
             for j in range(len(images))]
    if half_scale_min_side:
        heat, box = model(half_size(images))
        for j in range(len(images)):
            big = [d for d in decode_detections(heat[j], box[j], score_threshold, max_detections, 2.0, 2.0, nms_iou)
                   if max(d[2][2] - d[2][0], d[2][3] - d[2][1]) >= half_scale_min_side]
            found[j] = same_class_suppressed(found[j] + big, nms_iou)[:max_detections]
    return found


def half_size(images: torch.Tensor) -> torch.Tensor:
    """``F.avg_pool2d(images, 2)`` of a N x C x H x W batch, the same sums in the same order then halved twice,
    from four strided views: avg_pool2d's loop over each pixel's channels is slow for 3 channels last."""
    h, w = images.shape[-2] // 2 * 2, images.shape[-1] // 2 * 2
    return (images[..., 0:h:2, 0:w:2] + images[..., 0:h:2, 1:w:2] + images[..., 1:h:2, 0:w:2]
            + images[..., 1:h:2, 1:w:2]) / 4


def same_class_suppressed(boxes: list[Scored], nms_iou: float) -> list[Scored]:
    """By decreasing score (stable), each box unless one of its class kept already overlaps it by IoU > ``nms_iou``
    (``box_iou``'s arithmetic, written out: this runs four times a frame on up to 100 boxes)."""
    kept: list[Scored] = []
    # a box is only compared within its class: per class, the kept boxes with their areas
    kept_of_class: dict[int, list[tuple[float, float, float, float, float]]] = {}
    for cls, score, found in sorted(boxes, key=lambda d: -d[1]):
        x0, y0, x1, y1 = found
        area = max(0, x1 - x0) * max(0, y1 - y0)
        others = kept_of_class.setdefault(cls, [])
        for a0, b0, a1, b1, other_area in others:
            inter = max(0, min(x1, a1) - max(x0, a0)) * max(0, min(y1, b1) - max(y0, b0))
            union = area + other_area - inter
            if not (inter / union if union > 0 else 0.0) <= nms_iou:
                break
        else:
            others.append((x0, y0, x1, y1, area))
            kept.append((cls, score, found))
    return kept


# the candidates' logits lie above the threshold's logit less this (in score), far more than the scores' float
# error: every score at least the threshold is among them, and only theirs are computed
_CANDIDATE_MARGIN = 1e-5
# torch's sigmoid scores the last values of a run that do not fill its vector step (2 x 8 floats with AVX2,
# 2 x 16 with AVX-512) on a scalar path, 1 value in 25 different in the last bit: the candidates are scored in
# a run a multiple of this long, all on the vector path, as every value of the shipped detector's maps is
# (85 x 56 x 56 and 85 x 28 x 28, multiples of the step)
_SIGMOID_RUN = 64


def map_scores(logits: NDArray[np.float32], score_threshold: float) -> tuple[NDArray[np.int64], NDArray[np.float32]]:
    """Of a flat array of heatmap logits, the positions whose score (``torch.sigmoid``'s) may reach
    ``score_threshold`` and those scores, computed for these few hundred instead of the 266 k of a map."""
    low = score_threshold - _CANDIDATE_MARGIN  # the threshold is a share in [0, 1]
    floor = math.log(low / (1.0 - low)) if low > 0.0 else -math.inf
    index = np.flatnonzero(logits >= floor)
    padded = np.zeros(-(-len(index) // _SIGMOID_RUN) * _SIGMOID_RUN, dtype=np.float32)
    padded[:len(index)] = logits[index]
    return index, torch.sigmoid(torch.from_numpy(padded)).numpy()[:len(index)]


def decode_detections(heatmap: torch.Tensor, box: torch.Tensor, score_threshold: float, max_detections: int,
                      scale_x: float, scale_y: float, nms_iou: float = DETECTOR_NMS_IOU) -> list[Scored]:
    """One image's ``(class index, score, (x0, y0, x1, y1))`` in input pixels times ``scale``, by decreasing
    score (equal scores by row, column, then class); heatmap C x H x W. Each 3 x 3 local maximum of a class's
    scores (one object) that is at least ``score_threshold`` is a box, the ``max_detections`` best of them
    decoded. Of same-class boxes overlapping by IoU above ``nms_iou`` only the best stays (1.0: none is dropped)."""
    # H x W x C: the network's channels-last output as it lies in memory, a view
    logits = heatmap.permute(1, 2, 0).detach().numpy()
    h, w, c = logits.shape
    flat = logits.reshape(-1)
    index, value = map_scores(flat, score_threshold)
    # every score not computed lies below the threshold, so below any score kept: -inf compares as it would
    scores = np.full(h * w * c, -np.inf, dtype=np.float32)
    scores[index] = value
    scores = scores.reshape(h, w, c)
    # numpy compares float32 scores with the threshold rounded to float32, which may lie above it: one float32
    # step lower keeps every score the exact test below keeps; only these few are then checked for a peak
    low = np.nextafter(np.float32(score_threshold), np.float32(-np.inf))
    above = value >= low
    index, value = index[above], value[above]
    row, rest = np.divmod(index, w * c)
    col, cls = np.divmod(rest, c)
    peak = np.ones(len(index), dtype=bool)
    # a neighbour off the edge is moved back onto the window: as max_pool2d's padding, never larger
    rows = (np.maximum(row - 1, 0), row, np.minimum(row + 1, h - 1))
    cols = (np.maximum(col - 1, 0), col, np.minimum(col + 1, w - 1))
    for dr, dc in ((0, 0), (0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1), (2, 2)):
        peak &= value >= scores[rows[dr], cols[dc], cls]
    best = np.flatnonzero(peak)[np.argsort(-value[peak], kind="stable")[:max_detections]]
    best = best[value[best].astype(np.float64) >= score_threshold]  # the exact test, in float64
    log_w, log_h, dx, dy = box.permute(1, 2, 0).detach().numpy()[row[best], col[best]].astype(np.float64).T
    # the python floats' arithmetic in float64, and math.exp's exponential (numpy's may differ in the last bit)
    cx, cy = (col[best] + dx) * DETECTOR_STRIDE, (row[best] + dy) * DETECTOR_STRIDE
    half_w = np.asarray([_exp(v) for v in log_w.tolist()]) * DETECTOR_STRIDE / 2
    half_h = np.asarray([_exp(v) for v in log_h.tolist()]) * DETECTOR_STRIDE / 2
    corners = np.stack([(cx - half_w) * scale_x, (cy - half_h) * scale_y, (cx + half_w) * scale_x,
                        (cy + half_h) * scale_y], axis=1).tolist()
    out: list[Scored] = [(k, v, (x0, y0, x1, y1)) for k, v, (x0, y0, x1, y1)
                         in zip(cls[best].tolist(), value[best].tolist(), corners, strict=True)]
    return same_class_suppressed(out, nms_iou)


def pixel_box(box: tuple[float, float, float, float], width: int, height: int) -> tuple[int, int, int, int]:
    """A decoded box rounded to whole pixels inside a ``width`` x ``height`` frame, at least one pixel wide."""
    x0, y0, x1, y1 = box
    bx0, by0 = min(max(0, round(x0)), width - 1), min(max(0, round(y0)), height - 1)
    return bx0, by0, max(min(width, round(x1)), bx0 + 1), max(min(height, round(y1)), by0 + 1)


def second_stage(scores: torch.Tensor, probabilities: torch.Tensor, alpha: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The boxes' classes and scores after the box classifier: each box takes the class the classifier finds
    most likely (background aside) and the score ``detector score ** alpha * that probability ** (1 - alpha)``,
    so a box the classifier puts on no object, or on another class with doubt, loses score."""
    objects = probabilities[:, :-1]
    best, classes = objects.max(dim=1)
    return classes, scores.pow(alpha) * best.pow(1.0 - alpha)


def _exp(v: float) -> float:
    return math.exp(min(v, 6.0))
