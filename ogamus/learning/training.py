"""Training of the ``open``, ``on`` (relation), ``detector`` and ``classifier`` models from extracted datasets.

``train(kind, data, out, config)`` reads ``data/train`` and ``data/val`` (folders built by ``ogamus
dataset extract``), trains on one CPU thread, deterministically for a seed (``torch.manual_seed``,
``torch.use_deterministic_algorithms(True)``, a seeded shuffling generator), stops early when the
validation loss has not improved for ``patience`` epochs, and saves the best epoch's weights with a
JSON sidecar (``ogamus.learning.checkpoints``).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.nn import functional as F

from ogamus.core.classes import CLASSES, OPENABLE
from ogamus.core.errors import ConfigError
from ogamus.learning.checkpoints import file_digest, load_checkpoint, save_checkpoint
from ogamus.learning.datasets import DatasetError, load_arrays, read_card
from ogamus.learning.features import box_crop
from ogamus.learning.models import (
    DETECTOR_INPUT,
    DETECTOR_NMS_IOU,
    DETECTOR_STRIDE,
    HALF_SCALE_MIN_SIDE,
    BoxClassifier,
    CenterNetDetector,
    OpenClassifier,
    RelationMLP,
    Scored,
    detect_batch,
    same_class_suppressed,
    second_stage,
    widened,
)
from ogamus.learning.plugins import default_weights
from ogamus.perception.metrics import RankedHits

KINDS = ("detector", "open", "on", "classifier")


@dataclass(frozen=True)
class TrainConfig:
    epochs: int = 30
    seed: int = 0
    batch_size: int = 64
    lr: float = 2e-3
    weight_decay: float = 1e-4
    patience: int = 5
    threads: int = 1
    progress: bool = True
    width: int = 16  # conv width of the open classifier and the detector; hidden/8 of the relation MLP
    augment: bool = True  # detector: zoom windows and colour jitter besides the flips
    save_every_best: bool = False  # detector: rewrite ``out`` whenever validation mAP improves (long runs)
    init: str | None = None  # start from this checkpoint's weights (same kind; its architecture wins over width)
    # detector, classifier: the default threshold is the one of best recall at this validation precision
    operating_precision: float | None = None
    # detector: repeat-factor sampling (Gupta et al., LVIS, 2019): a frame holding a class seen in fewer than
    # this share of the training frames is drawn sqrt(share threshold / class share) times an epoch;
    # classifier: the same per box, over the shares of the object boxes (``box_repeat_factors``)
    repeat_threshold: float | None = None

    def __post_init__(self) -> None:
        for name in ("batch_size", "patience", "threads", "width"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.epochs < (0 if self.init is not None else 1):
            raise ConfigError(f"epochs must be >= 1 (0 only with init: keep its weights, re-select the detector's "
                              f"or open classifier's threshold), got {self.epochs}")
        if not self.lr > 0:
            raise ConfigError(f"lr must be > 0, got {self.lr}")
        if self.operating_precision is not None and not 0.0 < self.operating_precision < 1.0:
            raise ConfigError(f"operating_precision must be in (0, 1), got {self.operating_precision}")
        if self.repeat_threshold is not None and not 0.0 < self.repeat_threshold < 1.0:
            raise ConfigError(f"repeat_threshold must be in (0, 1), got {self.repeat_threshold}")

    def to_dict(self) -> dict[str, Any]:
        return {"epochs": self.epochs, "seed": self.seed, "batch_size": self.batch_size, "lr": self.lr,
                "weight_decay": self.weight_decay, "patience": self.patience, "width": self.width,
                "augment": self.augment, "init": self.init, "operating_precision": self.operating_precision,
                "repeat_threshold": self.repeat_threshold}


Batch = tuple[torch.Tensor, ...]
LossFn = Callable[[nn.Module, Batch], torch.Tensor]


def _seed_everything(config: TrainConfig) -> torch.Generator:
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    torch.use_deterministic_algorithms(True)
    return torch.Generator().manual_seed(config.seed)


def _initial_model(kind: str, config: TrainConfig, fresh: Callable[[], nn.Module]) -> tuple[nn.Module, bool]:
    """A new model, or the one stored at ``config.init`` (fine-tuning); the flag says which."""
    if config.init is None:
        return fresh(), False
    model, meta = load_checkpoint(config.init, kind)
    known = tuple(meta["classes"])
    if known != CLASSES:  # weights from before the catalog grew: grow them, keep what they learned
        model = widened(kind, model, known, CLASSES)
    return model, True


def _batches(tensors: Batch, size: int, generator: torch.Generator | None) -> list[Batch]:
    n = len(tensors[0])
    order = torch.randperm(n, generator=generator) if generator is not None else torch.arange(n)
    return [tuple(t[order[i:i + size]] for t in tensors) for i in range(0, n, size)]


def _fit(model: nn.Module, train: Batch, val: Batch, loss_fn: LossFn, config: TrainConfig,
         generator: torch.Generator, desc: str,
         augment: Callable[[Batch, torch.Generator], Batch] | None = None) -> dict[str, Any]:
    from tqdm import tqdm

    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    best_loss, best_state, best_epoch, stale = math.inf, None, -1, 0
    history: list[dict[str, float]] = []
    started = time.perf_counter()
    steps_per_epoch = math.ceil(len(train[0]) / config.batch_size)
    total_steps, step = config.epochs * steps_per_epoch, 0
    with tqdm(total=total_steps, disable=not config.progress, desc=desc, unit="batch") as bar:
        for epoch in range(config.epochs):
            model.train()
            total, count = 0.0, 0
            for batch in _batches(train, config.batch_size, generator):
                if augment is not None:
                    batch = augment(batch, generator)
                _set_learning_rate(optimiser, _learning_rate(config, step, total_steps, warmup=steps_per_epoch))
                step += 1
                loss = loss_fn(model, batch)
                optimiser.zero_grad()
                loss.backward()  # type: ignore[no-untyped-call]
                optimiser.step()
                total += loss.item() * len(batch[0])
                count += len(batch[0])
                bar.update(1)
                bar.set_postfix(epoch=epoch, loss=f"{total / count:.4f}", best=f"{best_loss:.4f}")
            val_loss = evaluate_loss(model, val, loss_fn, config.batch_size)
            history.append({"epoch": epoch, "train_loss": total / max(1, count), "val_loss": val_loss})
            if val_loss < best_loss - 1e-6:
                best_loss, best_epoch, stale = val_loss, epoch, 0
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
            else:
                stale += 1
                if stale >= config.patience:
                    bar.write(f"{desc}: early stop after epoch {epoch} (best {best_epoch}, val loss {best_loss:.4f})",
                              file=sys.stderr)
                    break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    return {"best_epoch": best_epoch, "val_loss": best_loss, "epochs_run": len(history), "history": history,
            "train_seconds": round(time.perf_counter() - started, 2)}


@torch.no_grad()
def evaluate_loss(model: nn.Module, data: Batch, loss_fn: LossFn, batch_size: int) -> float:
    model.eval()
    total, count = 0.0, 0
    for batch in _batches(data, batch_size, None):
        total += float(loss_fn(model, batch)) * len(batch[0])
        count += len(batch[0])
    return total / max(1, count)


def _f1(metrics: dict[str, float]) -> float:
    p, r = metrics["precision"], metrics["recall"]
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


def _precision_recall(predicted: NDArray[np.bool_], truth: NDArray[np.bool_]) -> dict[str, float]:
    tp = int((predicted & truth).sum())
    p, t = int(predicted.sum()), int(truth.sum())
    return {"precision": tp / p if p else 1.0, "recall": tp / t if t else 1.0, "positives": t, "predicted": p}


# --------------------------------------------------------------------------- open


def _open_tensors(folder: Path, split: str) -> Batch:
    a = load_arrays(folder, "open", split)
    if len(a["labels"]) == 0:
        raise DatasetError(f"{folder}: no open samples (no openable object was visible)")
    return (torch.from_numpy(a["crops"].astype(np.float32)), torch.from_numpy(a["geometry"].astype(np.float32)),
            torch.from_numpy(a["classes"].astype(np.int64)), torch.from_numpy(a["labels"].astype(np.float32)))


def _augment_crops(batch: Batch, generator: torch.Generator) -> Batch:
    """Mirror half the crops and scale each crop's colour by 0.7-1.3 per channel (scenes differ in colour)."""
    crops, *rest = batch
    flip = torch.rand(len(crops), generator=generator) < 0.5
    crops = torch.where(flip[:, None, None, None], crops.flip(-1), crops)
    gain = 0.7 + 0.6 * torch.rand(len(crops), 3, 1, 1, generator=generator)
    crops = torch.cat([(crops[:, :3] * gain).clamp(0.0, 1.0), crops[:, 3:]], dim=1)
    return (crops, *rest)


def train_open(data: Path, out: Path, config: TrainConfig) -> dict[str, Any]:
    generator = _seed_everything(config)
    train, val = _open_tensors(data / "train", "train"), _open_tensors(data / "val", "val")
    model, _ = _initial_model("open", config, lambda: OpenClassifier(len(CLASSES), width=config.width))
    positives = float(train[3].sum())
    pos_weight = torch.tensor(math.sqrt(max(1.0, len(train[3]) - positives) / max(1.0, positives)))

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        crops, geometry, classes, labels = batch
        return F.binary_cross_entropy_with_logits(m(crops, geometry, classes), labels, pos_weight=pos_weight)

    fit = _fit(model, train, val, loss_fn, config, generator, "train open", augment=_augment_crops)
    if not fit["history"]:  # 0 epochs: the given weights, only their decision threshold chosen anew
        fit["val_loss"] = evaluate_loss(model, val, loss_fn, config.batch_size)
    truth = val[3].numpy() > 0.5
    with torch.no_grad():
        p = torch.cat([torch.sigmoid(model(c, g, k)) for c, g, k, _ in _batches(val, 256, None)]).numpy()
    threshold = open_decision_threshold(p, truth)
    _shift_decision(model, threshold)
    metrics = {**_precision_recall(p >= threshold, truth), "decision_threshold": threshold,
               "at_0.5_before": _precision_recall(p >= 0.5, truth)}
    return _finish(out, "open", model, data, config, fit, {"open": metrics}, len(train[0]), len(val[0]),
                   {"openable": both_states(train[2], train[3])})


def both_states(classes: torch.Tensor, labels: torch.Tensor) -> list[str]:
    """The openable classes the training crops show both open and closed: the only ones the classifier is
    asked about (of one it saw only closed, its "closed" would be a guess the belief takes for a view)."""
    seen = {(int(c), bool(label > 0.5)) for c, label in zip(classes.tolist(), labels.tolist(), strict=True)}
    return sorted(name for i, name in enumerate(CLASSES)
                  if name in OPENABLE and (i, True) in seen and (i, False) in seen)


OPEN_THRESHOLDS: tuple[float, ...] = tuple(round(0.01 * k, 2) for k in range(5, 96))  # 0.05 ... 0.95


def open_decision_threshold(probabilities: NDArray[np.floating[Any]], truth: NDArray[np.bool_]) -> float:
    """The probability of best F1 on validation (ties: the one nearest 0.5). The loss weights the rare
    open crops up, which moves the classifier's 0.5 towards recall; the weighting is kept for learning and
    the operating point chosen here, as the detector's score threshold is."""
    return max(OPEN_THRESHOLDS, key=lambda t: (_f1(_precision_recall(probabilities >= t, truth)), -abs(t - 0.5)))


def _shift_decision(model: nn.Module, threshold: float) -> None:
    """Fold ``threshold`` into the classifier's last bias: its probability then reaches 0.5 exactly where
    it reached ``threshold``, so every user (predictor, belief, evaluation) keeps reading 0.5 as the line."""
    head = model.get_submodule("head")
    last = head[-1] if isinstance(head, nn.Sequential) else None
    if not isinstance(last, nn.Linear) or last.bias is None:
        raise ConfigError(f"the open classifier's head must end in a biased nn.Linear, got {last!r}")
    with torch.no_grad():
        last.bias.sub_(math.log(threshold / (1.0 - threshold)))


# --------------------------------------------------------------------------- on / inside


def _relation_tensors(folder: Path, split: str) -> Batch:
    a = load_arrays(folder, "relation", split)
    if len(a["labels"]) == 0:
        raise DatasetError(f"{folder}: no relation samples (no item and receptacle were visible together)")
    return (torch.from_numpy(a["features"].astype(np.float32)), torch.from_numpy(a["item"].astype(np.int64)),
            torch.from_numpy(a["receptacle"].astype(np.int64)), torch.from_numpy(a["labels"].astype(np.int64)))


def relation_probabilities(model: nn.Module, features: torch.Tensor, item: torch.Tensor,
                           receptacle: torch.Tensor) -> torch.Tensor:
    return torch.softmax(model(features, item, receptacle), dim=1)


def normalise_features(model: nn.Module, features: torch.Tensor) -> None:
    """Set the relation MLP's input normalisation to the mean and spread of ``features`` (N x F)."""
    model.mean.copy_(features.mean(0))  # type: ignore[operator]
    model.std.copy_(features.std(0).clamp_min(1e-3))  # type: ignore[operator]


def train_relation(data: Path, out: Path, config: TrainConfig) -> dict[str, Any]:
    generator = _seed_everything(config)
    train, val = _relation_tensors(data / "train", "train"), _relation_tensors(data / "val", "val")
    model, resumed = _initial_model("on", config, lambda: RelationMLP(len(CLASSES), hidden=8 * config.width))
    if not resumed:  # a fine-tuned model keeps the feature normalisation its weights were learned under
        normalise_features(model, train[0])
    counts = torch.bincount(train[3], minlength=3).float().clamp_min(1.0)
    weight = (counts.sum() / counts).sqrt()
    weight = weight / weight.mean()

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        f, i, r, y = batch
        return F.cross_entropy(m(f, i, r), y, weight=weight)

    fit = _fit(model, train, val, loss_fn, config, generator, "train on")
    with torch.no_grad():
        probs = relation_probabilities(model, *val[:3]).numpy()
    labels = val[3].numpy()
    metrics = {name: _precision_recall(probs[:, k] >= 0.5, labels == k) for k, name in ((1, "on"), (2, "inside"))}
    return _finish(out, "on", model, data, config, fit, metrics, len(train[0]), len(val[0]))


# --------------------------------------------------------------------------- detector


def _detector_arrays(folder: Path, split: str) -> dict[str, NDArray[Any]]:
    a = load_arrays(folder, "detector", split)
    if a["images"].shape[1:] != (DETECTOR_INPUT, DETECTOR_INPUT, 3):
        raise DatasetError(f"{folder}: detector images are {a['images'].shape[1:]}, the model reads "
                           f"{DETECTOR_INPUT}x{DETECTOR_INPUT}x3")
    return a


def detector_targets(boxes: NDArray[np.int32], labels: NDArray[np.int32], num_classes: int,
                     flip: bool = False) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Heatmap (C,H,W) with an elliptic Gaussian per object, box targets (4,H,W) and their mask (H,W)."""
    size = DETECTOR_INPUT // DETECTOR_STRIDE
    heat = np.zeros((num_classes, size, size), dtype=np.float32)
    box = np.zeros((4, size, size), dtype=np.float32)
    mask = np.zeros((size, size), dtype=np.float32)
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float32)
    for (x0, y0, x1, y1), cls in zip(boxes.tolist(), labels.tolist(), strict=True):
        if flip:
            x0, x1 = DETECTOR_INPUT - x1, DETECTOR_INPUT - x0
        w, h = (x1 - x0) / DETECTOR_STRIDE, (y1 - y0) / DETECTOR_STRIDE
        cx, cy = (x0 + x1) / 2 / DETECTOR_STRIDE, (y0 + y1) / 2 / DETECTOR_STRIDE
        col, row = min(int(cx), size - 1), min(int(cy), size - 1)
        sx, sy = max(w / 6.0, 0.5), max(h / 6.0, 0.5)
        g = np.exp(-((xs - col) ** 2) / (2 * sx * sx) - ((ys - row) ** 2) / (2 * sy * sy))
        np.maximum(heat[cls], g, out=heat[cls])
        box[:, row, col] = (math.log(max(w, 0.25)), math.log(max(h, 0.25)), cx - col, cy - row)
        mask[row, col] = 1.0
    return heat, box, mask


def focal_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """CenterNet's penalty-reduced focal loss, normalised by the number of objects."""
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    positive = target.eq(1.0).float()
    pos = -torch.log(p) * (1 - p) ** 2 * positive
    neg = -torch.log(1 - p) * p ** 2 * (1 - target) ** 4 * (1 - positive)
    return (pos.sum() + neg.sum()) / positive.sum().clamp_min(1.0)


def _zoom_boxes(boxes: NDArray[np.int32], labels: NDArray[np.int32], window: tuple[int, int, int],
                min_keep: float = 0.5) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Boxes seen through the square ``window`` (x0, y0, side) scaled up to the full input; boxes left with
    less than ``min_keep`` of their area inside the window are dropped."""
    x0, y0, side = window
    scale = DETECTOR_INPUT / side
    b = boxes.astype(np.float64)
    clipped = np.stack([np.clip(b[:, 0], x0, x0 + side), np.clip(b[:, 1], y0, y0 + side),
                        np.clip(b[:, 2], x0, x0 + side), np.clip(b[:, 3], y0, y0 + side)], axis=1)
    area = np.maximum(1.0, (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]))
    inside = (clipped[:, 2] - clipped[:, 0]) * (clipped[:, 3] - clipped[:, 1])
    keep = (inside >= min_keep * area) & (clipped[:, 2] > clipped[:, 0]) & (clipped[:, 3] > clipped[:, 1])
    moved = (clipped[keep] - np.array([x0, y0, x0, y0])) * scale
    return np.round(moved).astype(np.int32).reshape(-1, 4), labels[keep]


def _detector_batch(a: dict[str, NDArray[Any]], frames: NDArray[np.int64], flips: NDArray[np.bool_],
                    windows: list[tuple[int, int, int] | None] | None = None) -> Batch:
    """Images and targets of ``frames``; ``flips`` mirrors, ``windows`` (x0, y0, side or None) zooms in."""
    images = a["images"][frames]
    heats, boxes, masks = [], [], []
    out_images = []
    for k, (f, flip) in enumerate(zip(frames.tolist(), flips.tolist(), strict=True)):
        sel = a["frame"] == f
        frame_boxes, frame_labels, image = a["boxes"][sel], a["labels"][sel], images[k]
        window = windows[k] if windows is not None else None
        if window is not None:
            x0, y0, side = window
            index = np.clip(((np.arange(DETECTOR_INPUT) + 0.5) * side / DETECTOR_INPUT).astype(np.int64),
                            0, side - 1)
            image = image[y0 + index[:, None], x0 + index[None, :]]
            frame_boxes, frame_labels = _zoom_boxes(frame_boxes, frame_labels, window)
        h, b, m = detector_targets(frame_boxes, frame_labels, len(CLASSES), flip)
        heats.append(h)
        boxes.append(b)
        masks.append(m)
        out_images.append(image[:, ::-1] if flip else image)
    x = torch.from_numpy(np.ascontiguousarray(np.stack(out_images).transpose(0, 3, 1, 2))).float() / 255.0
    return (x, torch.from_numpy(np.stack(heats)), torch.from_numpy(np.stack(boxes)), torch.from_numpy(np.stack(masks)))


def repeat_factors(frame: NDArray[np.integer[Any]], labels: NDArray[np.integer[Any]], frames: int,
                   threshold: float) -> NDArray[np.float64]:
    """Per frame, LVIS's repeat factor: the largest ``max(1, sqrt(threshold / f(c)))`` over the classes ``c``
    of its boxes, ``f(c)`` the share of the frames that hold ``c`` (1 for a frame without boxes).

    The small things are rare in the training frames (28 fork boxes in 61,050): drawn as often as the
    rest, three epochs left their heatmap rows near the prior."""
    pairs = np.unique(np.stack([np.asarray(frame, np.int64), np.asarray(labels, np.int64)], axis=1), axis=0)
    if len(pairs) == 0:
        return np.ones(frames)
    share = np.bincount(pairs[:, 1]) / frames
    factor = np.maximum(1.0, np.sqrt(threshold / np.maximum(share[pairs[:, 1]], 1e-12)))
    out = np.ones(frames)
    np.maximum.at(out, pairs[:, 0], factor)
    return out


def epoch_order(factors: NDArray[np.float64], generator: torch.Generator) -> NDArray[np.int64]:
    """One epoch's frames in random order, frame ``i`` ``floor(r_i)`` times and once more with chance
    ``r_i - floor(r_i)`` (all ones: a plain permutation)."""
    n = len(factors)
    whole = np.floor(factors)
    extra = torch.rand(n, generator=generator, dtype=torch.float64).numpy() < factors - whole
    frames: NDArray[np.int64] = np.repeat(np.arange(n, dtype=np.int64), (whole + extra).astype(np.int64))
    shuffled: NDArray[np.int64] = frames[torch.randperm(len(frames), generator=generator).numpy()]
    return shuffled


def _zoom_windows(n: int, generator: torch.Generator, chance: float = 0.5,
                  smallest: float = 0.6) -> list[tuple[int, int, int] | None]:
    """For each of ``n`` frames, with probability ``chance``, a random square window of 60-100 % side."""
    draws = torch.rand(n, 4, generator=generator).tolist()
    windows: list[tuple[int, int, int] | None] = []
    for use, size, fx, fy in draws:
        if use >= chance:
            windows.append(None)
            continue
        side = max(8, round(DETECTOR_INPUT * (smallest + (1.0 - smallest) * size)))
        windows.append((round(fx * (DETECTOR_INPUT - side)), round(fy * (DETECTOR_INPUT - side)), side))
    return windows


def _jitter_colours(images: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """Per image: a gain of 0.75-1.25 per channel and a brightness shift of +-0.08 (scenes differ in light)."""
    gain = 0.75 + 0.5 * torch.rand(len(images), 3, 1, 1, generator=generator)
    shift = 0.16 * (torch.rand(len(images), 1, 1, 1, generator=generator) - 0.5)
    return (images * gain + shift).clamp(0.0, 1.0)


def _detector_loss(model: nn.Module, batch: Batch) -> torch.Tensor:
    images, heat, box, mask = batch
    heat_logits, box_out = model(images)
    weight = mask[:, None]
    box_loss = (F.l1_loss(box_out, box, reduction="none") * weight).sum() / weight.sum().clamp_min(1.0)
    return focal_loss(heat_logits, heat) + box_loss


def _learning_rate(config: TrainConfig, step: int, total: int, warmup: int) -> float:
    """Linear warm-up over ``warmup`` steps, then a cosine decay to 2 % of ``lr`` at ``total``."""
    if step < warmup:
        return config.lr * (step + 1) / warmup
    t = (step - warmup) / max(1, total - warmup)
    return config.lr * (0.02 + 0.98 * 0.5 * (1.0 + math.cos(math.pi * min(1.0, t))))


def _set_learning_rate(optimiser: torch.optim.Optimizer, lr: float) -> None:
    for group in optimiser.param_groups:
        group["lr"] = lr


def train_detector(data: Path, out: Path, config: TrainConfig) -> dict[str, Any]:
    """Trains with flips, zoom windows and colour jitter, a warm-up + cosine learning rate, and keeps
    the epoch of best validation mAP@0.5; the default score threshold is chosen on validation by
    ``operating_threshold`` (best F1, or best recall at ``config.operating_precision``)."""
    from tqdm import tqdm

    generator = _seed_everything(config)
    train, val = _detector_arrays(data / "train", "train"), _detector_arrays(data / "val", "val")
    model, _ = _initial_model("detector", config, lambda: CenterNetDetector(len(CLASSES), width=config.width))
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    n_train, n_val = len(train["images"]), len(val["images"])
    no_flip = np.zeros(n_val, dtype=bool)
    val_batches = [_detector_batch(val, np.arange(i, min(i + config.batch_size, n_val)),
                                   no_flip[i:i + config.batch_size]) for i in range(0, n_val, config.batch_size)]
    best_map, best_state, best_epoch, stale = -1.0, None, -1, 0
    best_scores: dict[str, Any] | None = None
    history: list[dict[str, float]] = []
    started = time.perf_counter()
    factors = (repeat_factors(train["frame"], train["labels"], n_train, config.repeat_threshold)
               if config.repeat_threshold is not None else None)
    per_epoch = n_train if factors is None else round(float(factors.sum()))
    steps = math.ceil(per_epoch / config.batch_size)
    total_steps, step = config.epochs * steps, 0
    with tqdm(total=total_steps, disable=not config.progress, desc="train detector", unit="batch") as bar:
        for epoch in range(config.epochs):
            model.train()
            order = (torch.randperm(n_train, generator=generator).numpy() if factors is None
                     else epoch_order(factors, generator))
            drawn = len(order)
            flips = (torch.rand(drawn, generator=generator) < 0.5).numpy()
            windows = _zoom_windows(drawn, generator) if config.augment else None
            total = 0.0
            for i in range(0, drawn, config.batch_size):
                batch = _detector_batch(train, order[i:i + config.batch_size], flips[i:i + config.batch_size],
                                        windows[i:i + config.batch_size] if windows is not None else None)
                if config.augment:
                    batch = (_jitter_colours(batch[0], generator), *batch[1:])
                _set_learning_rate(optimiser, _learning_rate(config, step, total_steps, warmup=steps))
                loss = _detector_loss(model, batch)
                optimiser.zero_grad()
                loss.backward()  # type: ignore[no-untyped-call]
                optimiser.step()
                step += 1
                total += loss.item() * len(batch[0])
                bar.update(1)
                bar.set_postfix(epoch=epoch, loss=f"{total / min(drawn, i + config.batch_size):.3f}")
            model.eval()
            with torch.no_grad():
                val_loss = sum(float(_detector_loss(model, b)) * len(b[0]) for b in val_batches) / n_val
            scores = detector_scores(model, val)
            history.append({"epoch": epoch, "train_loss": total / drawn, "val_loss": val_loss,
                            "val_map50": scores["map50"], "seconds": round(time.perf_counter() - started, 1)})
            bar.write(f"epoch {epoch}: train loss {total / drawn:.3f}, val loss {val_loss:.3f}, "
                      f"val mAP@0.5 {scores['map50']:.3f}", file=sys.stderr)
            if scores["map50"] > best_map + 1e-6:
                best_map, best_epoch, best_scores, stale = scores["map50"], epoch, scores, 0
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
                if config.save_every_best:
                    _save_detector(out, model, data, config, history, best_epoch, best_map, started, val,
                                   n_train, n_val, scores)
            else:
                stale += 1
                if stale >= config.patience:
                    break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    return _save_detector(out, model, data, config, history, best_epoch, best_map, started, val, n_train, n_val,
                          best_scores)


def _save_detector(out: Path, model: nn.Module, data: Path, config: TrainConfig, history: list[dict[str, float]],
                   best_epoch: int, best_map: float, started: float, val: dict[str, NDArray[Any]], n_train: int,
                   n_val: int, scores: dict[str, Any] | None = None) -> dict[str, Any]:
    """``scores``: the model's ``detector_scores`` on ``val`` when the caller has them already."""
    if scores is None:
        scores = detector_scores(model, val)
    fit = {"best_epoch": best_epoch, "val_map50": best_map if history else scores["map50"],
           "epochs_run": len(history), "history": history, "train_seconds": round(time.perf_counter() - started, 2)}
    threshold = operating_threshold(scores, config.operating_precision)
    metrics = {"detector": {**scores["at"][threshold], "score_threshold": threshold, "map50": scores["map50"]}}
    extra = {"score_threshold": threshold, "nms_iou": DETECTOR_NMS_IOU, "half_scale_min_side": HALF_SCALE_MIN_SIDE,
             "val_curve": {str(t): v for t, v in scores["at"].items()}}
    return _finish(out, "detector", model, data, config, fit, metrics, n_train, n_val, extra)


SCORE_THRESHOLDS: tuple[float, ...] = tuple(round(0.025 * k, 3) for k in range(2, 38))  # 0.05 ... 0.925


@torch.no_grad()
def detector_scores(model: nn.Module, a: dict[str, NDArray[Any]], floor: float = 0.05,
                    max_detections: int = 100) -> dict[str, Any]:
    """mAP@0.5 over the classes present, and precision/recall at each of ``SCORE_THRESHOLDS``, on an array set."""
    return _ranked_scores(_decoded_frames(model, a, floor, max_detections), a)


def _rows_by_frame(frame: NDArray[np.integer[Any]], frames: int) -> list[NDArray[np.int64]]:
    """For each of ``frames`` images, the positions in ``frame`` (one image index per sample) that are its, in order."""
    order = np.argsort(frame, kind="stable")
    starts = np.searchsorted(frame[order], np.arange(frames + 1))
    return [order[starts[f]:starts[f + 1]] for f in range(frames)]


def _ranked_scores(frames: Iterable[list[Scored]], a: dict[str, NDArray[Any]]) -> dict[str, Any]:
    """mAP@0.5 and precision/recall at ``SCORE_THRESHOLDS`` of per-frame boxes against an array set's GT boxes."""
    ranked = RankedHits()
    all_scores: list[float] = []
    all_hits: list[bool] = []
    for boxes, rows in zip(frames, _rows_by_frame(a["frame"], len(a["images"])), strict=True):
        truth = [(CLASSES[c], tuple(b)) for c, b in zip(a["labels"][rows].tolist(), a["boxes"][rows].tolist(),
                                                          strict=True)]
        found = [(CLASSES[c], s, tuple(round(v) for v in xyxy)) for c, s, xyxy in boxes]
        all_hits += ranked.add(found, truth)  # type: ignore[arg-type]
        all_scores += [score for _, score, _ in found]
    ground_truth = sum(ranked.truth.values())
    scores_arr, hits_arr = np.asarray(all_scores), np.asarray(all_hits, dtype=bool)
    at: dict[float, dict[str, float]] = {}
    for t in SCORE_THRESHOLDS:
        keep = scores_arr >= t
        detections, tp = int(keep.sum()), int((hits_arr & keep).sum())
        at[t] = {"precision": tp / detections if detections else 1.0, "recall": tp / ground_truth if ground_truth
                 else 1.0, "detections": detections, "ground_truth": ground_truth}
    return {"map50": ranked.mean_average_precision(), "at": at}


@torch.no_grad()
def _decoded_frames(model: nn.Module, a: dict[str, NDArray[Any]], floor: float,
                    max_detections: int) -> Iterator[list[Scored]]:
    """Per frame of an array set: the model's decoded detections (class index, score, box)."""
    model.eval()
    for start in range(0, len(a["images"]), 32):
        images = a["images"][start:start + 32]
        x = torch.from_numpy(np.ascontiguousarray(images.transpose(0, 3, 1, 2))).float() / 255.0
        yield from detect_batch(model, x, floor, max_detections)  # as the detector plug-in decodes


def best_f1_threshold(scores: dict[str, Any]) -> float:
    return max(SCORE_THRESHOLDS, key=lambda t: (_f1(scores["at"][t]), t))


def operating_threshold(scores: dict[str, Any], precision: float | None) -> float:
    """The default score threshold: of best F1, or, given ``precision``, the one of highest recall among
    those whose validation precision reaches it (best F1 when none finds anything at that precision)."""
    if precision is None:
        return best_f1_threshold(scores)
    reaching = [t for t in SCORE_THRESHOLDS
                if scores["at"][t]["precision"] >= precision and scores["at"][t]["recall"] > 0]
    if not reaching:
        return best_f1_threshold(scores)
    return max(reaching, key=lambda t: (scores["at"][t]["recall"], t))


# --------------------------------------------------------------------------- box classifier (second stage)

CLASSIFIER_FLOOR = 0.1  # the detector boxes the second stage sees: those scoring at least this
# per training frame, the share of its detected boxes (~38 at the floor) and of its GT boxes drawn as samples:
# ~130k crops from 16k frames, what 2 cores train in ~2 minutes an epoch
DETECTED_SHARE = 0.18
TRUTH_SHARE = 0.3
ALPHAS: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75)  # the detector score's weights tried in ``second_stage``


def _box_arrays(folder: Path, split: str) -> tuple[dict[str, NDArray[Any]], dict[str, NDArray[Any]], dict[str, Any]]:
    """The detector shards (images, GT boxes) and the box classifier's of one dataset folder, and the card's
    entry for the detector whose boxes they hold."""
    card = read_card(folder)
    found = card.detector
    floor = None if found is None else found.get("args", {}).get("score_threshold")
    if found is None or floor is None or float(floor) > CLASSIFIER_FLOOR or found["args"].get("classifier") != "none":
        raise DatasetError(
            f"{folder}: the box classifier learns the first stage's boxes down to {CLASSIFIER_FLOOR}; extract with "
            f"'--detector learned --detector-arg score_threshold={CLASSIFIER_FLOOR} --detector-arg classifier=none' "
            f"(this dataset's detector: {found})")
    return _detector_arrays(folder, split), load_arrays(folder, "boxes", split), found


def box_repeat_factors(labels: NDArray[np.integer[Any]], background: int, threshold: float) -> NDArray[np.float64]:
    """Per box, LVIS's repeat factor at the level of boxes: ``max(1, sqrt(threshold / f(c)))`` for a box of
    object class ``c``, ``f(c)`` the share of the object boxes (GT and detected, background left out) of
    class ``c``; 1 for background and half-hits.

    Each box is kept with a chance (``TRUTH_SHARE``, ``DETECTED_SHARE``), so a rare class kept its few
    boxes at the same 30 %: a fork's GT box was called background at 0.57-0.86 by the classifier trained so."""
    labels = np.asarray(labels, np.int64)
    objects = (labels >= 0) & (labels != background)
    counts = np.bincount(labels[objects], minlength=background)
    share = counts / max(1, int(objects.sum()))
    out = np.ones(len(labels))
    out[objects] = np.maximum(1.0, np.sqrt(threshold / np.maximum(share[labels[objects]], 1e-12)))
    return out


def box_rows(labelled: NDArray[np.bool_], expected: NDArray[np.float64],
             draws: NDArray[np.float64]) -> NDArray[np.int64]:
    """The training rows of one draw: box ``i`` (if labelled) ``floor(e_i)`` times and once more when
    ``draws[i] < e_i - floor(e_i)``, ``e_i = expected[i]``. With every ``e_i < 1`` that is the plain
    "kept with chance ``e_i``"."""
    whole = np.floor(expected)
    copies = np.where(labelled, whole + (draws < expected - whole), 0).astype(np.int64)
    return np.repeat(np.arange(len(labelled), dtype=np.int64), copies)


def _box_tensors(images: NDArray[np.uint8], b: dict[str, NDArray[Any]], rows: NDArray[np.int64]) -> Batch:
    frames, boxes = b["frame"][rows].tolist(), b["boxes"][rows].tolist()
    crops = np.stack([box_crop(images[f], (x0, y0, x1, y1)) for f, (x0, y0, x1, y1) in zip(frames, boxes, strict=True)])
    return (torch.from_numpy(crops), torch.from_numpy(b["features"][rows].astype(np.float32)),
            torch.from_numpy(b["labels"][rows].astype(np.int64)))


def _augment_boxes(batch: Batch, generator: torch.Generator) -> Batch:
    """Mirror half the crops (their boxes' x in the features with them) and scale each crop's colour by 0.7-1.3."""
    crops, features, labels = batch
    x = crops.float() / 255.0
    flip = torch.rand(len(x), generator=generator) < 0.5
    x = torch.where(flip[:, None, None, None], x.flip(-1), x)
    mirrored = features.clone()
    mirrored[:, 0], mirrored[:, 2] = 1.0 - features[:, 2], 1.0 - features[:, 0]
    features = torch.where(flip[:, None], mirrored, features)
    x = (x * (0.7 + 0.6 * torch.rand(len(x), 3, 1, 1, generator=generator))).clamp(0.0, 1.0)
    return (x, features, labels)


def _as_input(crops: torch.Tensor) -> torch.Tensor:
    return crops.float() / 255.0 if crops.dtype == torch.uint8 else crops


@torch.no_grad()
def box_probabilities(model: nn.Module, crops: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
    model.eval()
    parts = [torch.softmax(model(_as_input(crops[i:i + 1024]), features[i:i + 1024]), dim=1)
             for i in range(0, len(crops), 1024)]
    return torch.cat(parts) if parts else torch.zeros(0, len(CLASSES) + 1)


def two_stage_scores(probabilities: torch.Tensor, a: dict[str, NDArray[Any]], b: dict[str, NDArray[Any]],
                     rows: NDArray[np.int64], alphas: tuple[float, ...] = ALPHAS,
                     nms_iou: float = DETECTOR_NMS_IOU) -> dict[float, dict[str, Any]]:
    """Per ``alpha``: mAP@0.5 and precision/recall at ``SCORE_THRESHOLDS`` of the two stages, from the detected
    boxes ``rows`` of ``b`` (``probabilities``: the classifier's on them) against the GT boxes of ``a``."""
    groups = _rows_by_frame(b["frame"][rows], len(a["images"]))
    scores = torch.from_numpy(b["scores"][rows].astype(np.float32))
    out: dict[float, dict[str, Any]] = {}
    for alpha in alphas:
        classes, combined = second_stage(scores, probabilities, alpha)
        per_frame = []
        for mine in groups:
            boxes: list[Scored] = [(int(classes[k]), float(combined[k]), tuple(b["boxes"][rows[k]].tolist()))
                                   for k in mine.tolist()]
            per_frame.append(same_class_suppressed(boxes, nms_iou))
        out[alpha] = _ranked_scores(per_frame, a)
    return out


def _share(flags: torch.Tensor) -> float | None:
    """The share of true flags; None for none (NaN would not survive the sidecar's JSON)."""
    return float(flags.float().mean()) if len(flags) else None


def train_classifier(data: Path, out: Path, config: TrainConfig) -> dict[str, Any]:
    """Learns to re-classify the first stage's boxes on their crops and box features, from datasets extracted
    with the detector at ``CLASSIFIER_FLOOR`` (GT boxes and a share of the detected ones; half-hits left
    out), then chooses on all validation boxes the detector score's weight ``alpha`` (best mAP@0.5) and the
    default score threshold of the two stages together (``operating_threshold``)."""
    generator = _seed_everything(config)
    rng = np.random.default_rng(config.seed)
    train_a, train_b, _ = _box_arrays(data / "train", "train")
    val_a, val_b, detector_card = _box_arrays(data / "val", "val")
    detector_path = Path(detector_card["args"].get("weights") or default_weights("detector"))
    if not detector_path.is_file():
        raise DatasetError(f"{data}: extracted with detector weights {detector_path}, which are not there")
    labelled = train_b["labels"] >= 0
    share = np.where(train_b["detected"], DETECTED_SHARE, TRUTH_SHARE)
    if config.repeat_threshold is not None:
        share = share * box_repeat_factors(train_b["labels"], len(CLASSES), config.repeat_threshold)
    train_rows = box_rows(labelled, share, rng.random(len(labelled)))
    val_rows = np.flatnonzero(val_b["detected"] & (val_b["scores"] >= CLASSIFIER_FLOOR))
    val_labelled = val_b["labels"][val_rows] >= 0
    if len(train_rows) == 0 or not val_labelled.any():
        raise DatasetError(f"{data}: no box classifier samples "
                           f"(train {len(train_rows)}, val {int(val_labelled.sum())})")
    train = _box_tensors(train_a["images"], train_b, train_rows)
    every = _box_tensors(val_a["images"], val_b, val_rows)  # every validation box, for the choice of alpha
    keep = torch.from_numpy(val_labelled)
    val = tuple(t[keep] for t in every)  # those that teach, for the loss
    model, _ = _initial_model("classifier", config, lambda: BoxClassifier(len(CLASSES), width=config.width))

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        crops, features, labels = batch
        return F.cross_entropy(m(_as_input(crops), features), labels)

    fit = _fit(model, train, val, loss_fn, config, generator, "train classifier", augment=_augment_boxes)
    if not fit["history"]:
        fit["val_loss"] = evaluate_loss(model, val, loss_fn, config.batch_size)
    probabilities = box_probabilities(model, every[0], every[1])
    right = probabilities.argmax(dim=1) == every[2]
    on_objects = (every[2] >= 0) & (every[2] < len(CLASSES))
    detector_right = torch.from_numpy(val_b["classes"][val_rows].astype(np.int64)) == every[2]
    by_alpha = two_stage_scores(probabilities, val_a, val_b, val_rows)
    alpha = max(ALPHAS, key=lambda v: (by_alpha[v]["map50"], -v))
    scores = by_alpha[alpha]
    threshold = operating_threshold(scores, config.operating_precision)
    metrics = {"classifier": {"boxes": len(val_rows), "accuracy_on_objects": _share(right[on_objects]),
                              "detector_accuracy_on_objects": _share(detector_right[on_objects]),
                              "background_recall": _share(right[every[2] == len(CLASSES)])},
               "detector": {**scores["at"][threshold], "score_threshold": threshold, "map50": scores["map50"]},
               "map50_by_alpha": {str(v): by_alpha[v]["map50"] for v in ALPHAS}}
    _, detector_meta = load_checkpoint(detector_path, "detector")
    extra = {"alpha": alpha, "floor": CLASSIFIER_FLOOR, "score_threshold": threshold, "nms_iou": DETECTOR_NMS_IOU,
             "half_scale_min_side": int(detector_meta.get("half_scale_min_side", 0)),
             "detector": {"path": str(detector_path), "sha256": file_digest(detector_path)},
             "val_curve": {str(t): v for t, v in scores["at"].items()}}
    return _finish(out, "classifier", model, data, config, fit, metrics, len(train[0]), len(val[0]), extra)


# --------------------------------------------------------------------------- shared


def _finish(out: Path, kind: str, model: nn.Module, data: Path, config: TrainConfig, fit: dict[str, Any],
            metrics: dict[str, Any], n_train: int, n_val: int, more: dict[str, Any] | None = None) -> dict[str, Any]:
    cards = {split: read_card(data / split) for split in ("train", "val")}
    extra = {"seed": config.seed, "train_config": config.to_dict(), "val_metrics": metrics,
             "fit": {k: v for k, v in fit.items() if k != "history"}, "history": fit["history"],
             "data": {"folder": str(data), "train_samples": n_train, "val_samples": n_val,
                      "seed_ranges": {s: list(c.seed_range) for s, c in cards.items()}},
             "torch": str(torch.__version__), **(more or {})}
    return save_checkpoint(out, kind, model, extra)


TRAINERS: dict[str, Callable[[Path, Path, TrainConfig], dict[str, Any]]] = {
    "open": train_open, "on": train_relation, "detector": train_detector, "classifier": train_classifier,
}


def train(kind: str, data: Path, out: Path, config: TrainConfig) -> dict[str, Any]:
    if kind not in TRAINERS:
        raise ConfigError(f"model kind must be one of {sorted(TRAINERS)}, got {kind!r}")
    if config.epochs == 0 and kind not in ("detector", "open", "classifier"):
        raise ConfigError(f"0 epochs only re-selects a detector's or box classifier's score threshold or an open "
                          f"classifier's decision threshold; a {kind} model needs epochs >= 1")
    for split in ("train", "val"):
        if not (data / split).is_dir():
            raise DatasetError(f"{data} needs a {split}/ dataset (ogamus dataset extract ... --out {data / split})")
    return TRAINERS[kind](data, out, config)
