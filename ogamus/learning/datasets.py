"""Training data from episode recordings with ``/ground_truth/*``: detector, ``open`` and relation samples.

Layout of one dataset folder (one split, never mixed)::

    DIR/card.json                 counts per class/label, split, seed range, source recordings, shards
    DIR/detector-NNNNN.npz        images (F,H,W,3) uint8; boxes (M,4) int32; labels (M,) int32; frame (M,) int32
    DIR/open-NNNNN.npz            crops (K,4,64,64) float16; geometry (K,G) float32; labels (K,) uint8 (1 open);
                                  classes (K,) int32
    DIR/relation-NNNNN.npz        features (P,D) float32; item, receptacle (P,) int32 (class index);
                                  labels (P,) uint8 (0 none, 1 on, 2 inside)
    DIR/boxes-NNNNN.npz           the box classifier's: boxes (B,4) int32; frame (B,) int32 (image of the
                                  detector shard); labels (B,) int32 (class index, len(CLASSES) background,
                                  -1 a detected box half on an object); classes (B,) int32 and scores (B,)
                                  float32 (the detector's; GT boxes: their class and 1); detected (B,) bool;
                                  features (B,F) float32 (``box_features``); frames () int32 (images)

One shard per source recording. Class indices are positions in ``ogamus.core.classes.CLASSES``.
The split of a recording comes from its scene seed (``SPLIT_SEEDS``, the ranges of the task sets):
a dataset holds one split, and extraction refuses recordings of another one.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ogamus.core.classes import CLASSES, CONTAINER, OPENABLE, RECEPTACLE
from ogamus.core.errors import ConfigError
from ogamus.core.types import Box, Detection, GroundTruth, Observation
from ogamus.learning.features import (
    BOX_FEATURES,
    CROP_CHANNELS,
    CROP_SIZE,
    MIN_PIXELS,
    OPEN_FEATURES,
    RELATION_FEATURES,
    RELATION_ITEMS,
    FrameBoxes,
    box_features_many,
    input_spec,
    open_crop,
    open_features,
    relation_features,
)

if TYPE_CHECKING:
    from ogamus.perception.detectors import Detector

# = ogamus.sim.tasks.SPLIT_SEEDS (a test checks); copied so that learning does not import the simulator
SPLIT_SEEDS: dict[str, tuple[int, int]] = {"train": (0, 999), "val": (1000, 1999), "test": (2000, 2999)}
CARD_NAME = "card.json"
CARD_FORMAT = 1
KINDS: tuple[str, ...] = ("detector", "open", "relation", "boxes")
RELATION_LABELS: tuple[str, ...] = ("none", "on", "inside")
MATCH_IOU = 0.5
BACKGROUND_IOU = 0.3  # a detected box overlapping every object less than this is background
CLASS_INDEX: dict[str, int] = {c: i for i, c in enumerate(CLASSES)}


class DatasetError(ConfigError):
    """A dataset that cannot be built or used: mixed splits, a missing card, a format mismatch."""


def split_of_seed(seed: int) -> str:
    for split, (lo, hi) in SPLIT_SEEDS.items():
        if lo <= seed <= hi:
            return split
    ranges = ", ".join(f"{s} {lo}-{hi}" for s, (lo, hi) in SPLIT_SEEDS.items())
    raise DatasetError(f"scene seed {seed} lies in no split ({ranges})")


# --------------------------------------------------------------------------- samples of one frame


@dataclass
class FrameSamples:
    boxes: list[Box] = field(default_factory=list)
    labels: list[int] = field(default_factory=list)
    crops: list[NDArray[np.float32]] = field(default_factory=list)
    open_labels: list[int] = field(default_factory=list)
    open_classes: list[int] = field(default_factory=list)
    open_geometry: list[NDArray[np.float32]] = field(default_factory=list)
    features: list[NDArray[np.float32]] = field(default_factory=list)
    items: list[int] = field(default_factory=list)
    receptacles: list[int] = field(default_factory=list)
    relation_labels: list[int] = field(default_factory=list)
    box_boxes: list[Box] = field(default_factory=list)
    box_labels: list[int] = field(default_factory=list)
    box_classes: list[int] = field(default_factory=list)
    box_scores: list[float] = field(default_factory=list)
    box_detected: list[bool] = field(default_factory=list)
    box_features: list[NDArray[np.float32]] = field(default_factory=list)


def frame_samples(observation: Observation, min_pixels: int = MIN_PIXELS,
                  detections: Sequence[Detection] | None = None, match_iou: float = MATCH_IOU) -> FrameSamples:
    """Every sample one frame gives: GT boxes (objects >= ``min_pixels``), openable crops, object pairs,
    box classifier samples (the GT boxes, and each detected box labelled by ``detected_box_labels``).

    With ``detections`` the crops and pairs are also built a second time from the detected boxes that
    match a visible object of their class (IoU >= ``match_iou``), labelled with that object's truth: the
    agent's predictors read detector boxes, so they learn from them too."""
    gt = observation.ground_truth
    if gt is None:
        raise DatasetError(f"step {observation.step} has no ground truth; record with /ground_truth topics")
    out = FrameSamples()
    visible = [(o, box) for o, box in _visible(gt, min_pixels) if o.type in CLASS_INDEX]
    out.boxes.extend(box for _, box in visible)
    out.labels.extend(CLASS_INDEX[o.type] for o, _ in visible)
    _add_predicate_samples(out, observation, gt, visible)
    truth_labels = [CLASS_INDEX[o.type] for o, _ in visible]
    _add_box_samples(out, observation, [box for _, box in visible], truth_labels, truth_labels,
                     [1.0] * len(visible), False)
    if detections is not None:
        _add_predicate_samples(out, observation, gt, match_to_objects(detections, visible, match_iou))
        labels = detected_box_labels([d.bbox for d in detections], [box for _, box in visible], truth_labels)
        _add_box_samples(out, observation, [d.bbox for d in detections], labels,
                         [CLASS_INDEX[d.cls] for d in detections], [d.score for d in detections], True)
    return out


def detected_box_labels(boxes: Sequence[Box], truth: Sequence[Box], labels: Sequence[int],
                        background: int = len(CLASSES)) -> list[int]:
    """Per box: the class of the object it overlaps best by IoU >= ``MATCH_IOU``, ``background`` when it
    overlaps every object less than ``BACKGROUND_IOU``, else -1 (a half-hit: neither)."""
    from ogamus.perception.boxes import box_iou

    out = []
    for box in boxes:
        overlap, best = max(((box_iou(box, t), k) for k, t in enumerate(truth)), default=(0.0, -1))
        out.append(labels[best] if overlap >= MATCH_IOU else background if overlap < BACKGROUND_IOU else -1)
    return out


def _add_box_samples(out: FrameSamples, observation: Observation, boxes: Sequence[Box], labels: Sequence[int],
                     classes: Sequence[int], scores: Sequence[float], detected: bool) -> None:
    features = box_features_many(observation.depth, list(boxes), observation.intrinsics, observation.pose)
    for box, label, cls, score, row in zip(boxes, labels, classes, scores, features, strict=True):
        out.box_boxes.append(box)
        out.box_labels.append(label)
        out.box_classes.append(cls)
        out.box_scores.append(score)
        out.box_detected.append(detected)
        out.box_features.append(row)


def match_to_objects(detections: Sequence[Detection], visible: Sequence[tuple[Any, Box]],
                     match_iou: float = MATCH_IOU) -> list[tuple[Any, Box]]:
    """``(object, detected box)`` for each detection overlapping a visible object of its class by >= ``match_iou``
    (the best such object; several detections may match one object, as the agent may see them)."""
    from ogamus.perception.boxes import box_iou

    matched = []
    for d in detections:
        best = max(((box_iou(d.bbox, box), i) for i, (o, box) in enumerate(visible) if o.type == d.cls),
                   default=(0.0, -1))
        if best[0] >= match_iou and best[0] > 0:
            matched.append((visible[best[1]][0], d.bbox))
    return matched


def _add_predicate_samples(out: FrameSamples, observation: Observation, gt: GroundTruth,
                           visible: Sequence[tuple[Any, Box]]) -> None:
    true_open = {a.args[0] for a in gt.atoms if a.predicate == "open" and len(a.args) == 1}
    relations = {(a.args[0], a.args[1]): a.predicate for a in gt.atoms
                 if a.predicate in ("on", "inside") and len(a.args) == 2}
    for obj, box in visible:
        if obj.type in OPENABLE:
            out.crops.append(open_crop(observation.rgb, observation.depth, box))
            out.open_labels.append(1 if obj.id in true_open else 0)
            out.open_classes.append(CLASS_INDEX[obj.type])
            out.open_geometry.append(open_features(observation.depth, box, observation.intrinsics, observation.pose))
    frame = FrameBoxes(observation.depth, observation.intrinsics, observation.pose)
    for item, item_box in visible:
        if item.type not in RELATION_ITEMS or item.held:
            continue
        for rec, rec_box in visible:
            if rec.id == item.id or rec.type not in RECEPTACLE:
                continue
            relation = relations.get((item.id, rec.id))
            label = RELATION_LABELS.index(relation) if relation is not None else 0
            if label == 2 and rec.type not in CONTAINER:
                label = 1
            out.features.append(relation_features(observation.depth, item_box, rec_box, observation.intrinsics,
                                                  observation.pose, frame))
            out.items.append(CLASS_INDEX[item.type])
            out.receptacles.append(CLASS_INDEX[rec.type])
            out.relation_labels.append(label)


def _visible(gt: GroundTruth, min_pixels: int) -> list[tuple[Any, Box]]:
    from ogamus.perception.detectors import ground_truth_boxes

    return [(b.object, b.bbox) for b in ground_truth_boxes(gt, min_pixels)]


# --------------------------------------------------------------------------- extraction


@dataclass(frozen=True)
class DatasetCard:
    split: str
    seed_range: tuple[int, int]
    sources: tuple[dict[str, Any], ...]  # {file, episode, layout, seed, frames}
    shards: dict[str, tuple[str, ...]]  # kind -> shard file names
    counts: dict[str, Any]
    input_spec: dict[str, Any]
    classes: tuple[str, ...] = CLASSES
    format: int = CARD_FORMAT
    # the detector whose matched boxes gave extra open/relation samples: {name, args, data_digest, match_iou}
    detector: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"format": self.format, "split": self.split, "seed_range": list(self.seed_range),
                "classes": list(self.classes), "input_spec": self.input_spec, "counts": self.counts,
                "shards": {k: list(v) for k, v in self.shards.items()}, "sources": list(self.sources),
                "detector": self.detector}

    @staticmethod
    def from_dict(d: dict[str, Any], where: str = "<card>") -> DatasetCard:
        if d.get("format") != CARD_FORMAT:
            raise DatasetError(f"{where}: dataset format {d.get('format')!r}, this code reads {CARD_FORMAT}")
        lo, hi = d["seed_range"]
        return DatasetCard(split=str(d["split"]), seed_range=(int(lo), int(hi)), sources=tuple(d["sources"]),
                           shards={k: tuple(v) for k, v in d["shards"].items()}, counts=dict(d["counts"]),
                           input_spec=dict(d["input_spec"]), classes=tuple(d["classes"]), format=int(d["format"]),
                           detector=d.get("detector"))


def recording_files(paths: Iterable[Path]) -> list[Path]:
    """``.mcap`` files given directly or found (sorted) in the given folders."""
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            files.extend(sorted(p.glob("*.mcap")))
        elif p.is_file():
            files.append(p)
        else:
            raise DatasetError(f"no recording or folder at {p}")
    if not files:
        raise DatasetError(f"no .mcap recordings in {[str(p) for p in paths]}")
    return files


def extract(recordings: Sequence[Path], out: Path, *, split: str | None = None, every: int = 1,
            progress: bool = True, min_pixels: int = MIN_PIXELS, detector: str | None = None,
            detector_args: Mapping[str, Any] | None = None, match_iou: float = MATCH_IOU) -> DatasetCard:
    """Build the dataset folder ``out`` from ``recordings`` (files or folders), all of one split.

    ``detector`` (a registered name or ``module:attr``, built with ``detector_args``): also make open and
    relation samples from its boxes (``frame_samples``), so the predictors learn the boxes the agent sees."""
    from tqdm import tqdm

    from recorder import EpisodeReader

    if every < 1:
        raise DatasetError(f"every must be >= 1, got {every}")
    if not 0.0 < match_iou <= 1.0:
        raise DatasetError(f"match_iou must be in (0, 1], got {match_iou}")
    if split is not None and split not in SPLIT_SEEDS:
        raise DatasetError(f"split must be one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    files = recording_files(recordings)
    readers = [EpisodeReader(f) for f in files]
    splits = {f: split_of_seed(r.info.spec.scene.seed) for f, r in zip(files, readers, strict=True)}
    found = sorted(set(splits.values()))
    wanted = split or found[0]
    strangers = [f"{f.name} ({s}, seed {r.info.spec.scene.seed})"
                 for (f, s), r in zip(splits.items(), readers, strict=True) if s != wanted]
    if strangers:
        raise DatasetError(
            f"a dataset holds one split; {wanted!r} wanted (seeds {SPLIT_SEEDS[wanted][0]}-{SPLIT_SEEDS[wanted][1]}) "
            f"but these recordings belong to another: {', '.join(strangers[:10])}"
        )
    if (out / CARD_NAME).exists():
        raise DatasetError(f"{out} already holds a dataset ({CARD_NAME}); choose a new folder")
    detector_card: dict[str, Any] | None = None
    box_source: Detector | None = None
    if detector is not None:  # after the checks above: building it may load torch and weights
        import ogamus.learning.plugins  # noqa: F401  (registers 'learned')
        from ogamus.perception.detectors import DETECTORS

        config = dict(detector_args or {})
        box_source = DETECTORS.create(detector, **config)
        detector_card = {"name": detector, "args": config, "data_digest": DETECTORS.data_digest(detector, config),
                         "match_iou": match_iou}
    out.mkdir(parents=True, exist_ok=True)
    shards: dict[str, list[str]] = {k: [] for k in KINDS}
    counts: dict[str, Counter[str]] = {k: Counter() for k in KINDS}
    frames_total = 0
    sources: list[dict[str, Any]] = []
    seeds: list[int] = []
    total_steps = sum(len(r) for r in readers)
    with tqdm(total=total_steps, disable=not progress, unit="frame", desc="extract") as bar:
        for n, (path, reader) in enumerate(zip(files, readers, strict=True)):
            acc = _Accumulator()
            frames = 0
            for k, record in enumerate(reader):
                bar.update(1)
                if k % every:
                    continue
                if record.observation.ground_truth is None:
                    raise DatasetError(f"{path}: step {record.step} has no /ground_truth; cannot label it")
                detected = None if box_source is None else box_source.detect(record.observation)
                acc.add(record.observation, frame_samples(record.observation, min_pixels, detected, match_iou))
                frames += 1
            for kind, name in acc.save(out, n).items():
                shards[kind].append(name)
            acc.count(counts)
            frames_total += frames
            spec = reader.info.spec
            sources.append({"file": path.name, "episode": spec.episode, "layout": spec.scene.layout,
                            "seed": spec.scene.seed, "frames": frames})
            seeds.append(spec.scene.seed)
    card = DatasetCard(
        split=wanted, seed_range=(min(seeds), max(seeds)), sources=tuple(sources),
        shards={k: tuple(v) for k, v in shards.items()},
        counts={"frames": frames_total, **{k: dict(sorted(c.items())) for k, c in counts.items()},
                "samples": {k: sum(c.values()) for k, c in counts.items()}},
        input_spec=input_spec(), detector=detector_card,
    )
    (out / CARD_NAME).write_text(json.dumps(card.to_dict(), indent=1) + "\n")
    return card


class _Accumulator:
    def __init__(self) -> None:
        self.images: list[NDArray[np.uint8]] = []
        self.samples: list[FrameSamples] = []

    def add(self, observation: Observation, samples: FrameSamples) -> None:
        self.images.append(np.asarray(observation.rgb, dtype=np.uint8))
        self.samples.append(samples)

    def save(self, out: Path, index: int) -> dict[str, str]:
        names: dict[str, str] = {}
        if not self.samples:
            return names
        s = self.samples
        frame = np.concatenate([np.full(len(x.boxes), i, dtype=np.int32) for i, x in enumerate(s)])
        names["detector"] = _save(out, f"detector-{index:05d}.npz", images=np.stack(self.images),
                                  boxes=np.asarray([b for x in s for b in x.boxes], dtype=np.int32).reshape(-1, 4),
                                  labels=np.asarray([v for x in s for v in x.labels], dtype=np.int32), frame=frame)
        crops = [c for x in s for c in x.crops]
        names["open"] = _save(
            out, f"open-{index:05d}.npz",
            crops=(np.stack(crops) if crops else np.zeros((0, CROP_CHANNELS, CROP_SIZE, CROP_SIZE))).astype(np.float16),
            labels=np.asarray([v for x in s for v in x.open_labels], dtype=np.uint8),
            classes=np.asarray([v for x in s for v in x.open_classes], dtype=np.int32),
            geometry=np.asarray([v for x in s for v in x.open_geometry], dtype=np.float32).reshape(-1, OPEN_FEATURES))
        feats = [f for x in s for f in x.features]
        names["relation"] = _save(
            out, f"relation-{index:05d}.npz",
            features=np.stack(feats) if feats else np.zeros((0, RELATION_FEATURES), dtype=np.float32),
            item=np.asarray([v for x in s for v in x.items], dtype=np.int32),
            receptacle=np.asarray([v for x in s for v in x.receptacles], dtype=np.int32),
            labels=np.asarray([v for x in s for v in x.relation_labels], dtype=np.uint8))
        names["boxes"] = _save(
            out, f"boxes-{index:05d}.npz",
            boxes=np.asarray([b for x in s for b in x.box_boxes], dtype=np.int32).reshape(-1, 4),
            frame=np.concatenate([np.full(len(x.box_boxes), i, dtype=np.int32) for i, x in enumerate(s)]),
            labels=np.asarray([v for x in s for v in x.box_labels], dtype=np.int32),
            classes=np.asarray([v for x in s for v in x.box_classes], dtype=np.int32),
            scores=np.asarray([v for x in s for v in x.box_scores], dtype=np.float32),
            detected=np.asarray([v for x in s for v in x.box_detected], dtype=bool),
            features=np.asarray([v for x in s for v in x.box_features], dtype=np.float32).reshape(-1, BOX_FEATURES),
            frames=np.asarray(len(s), dtype=np.int32))
        return names

    def count(self, counts: dict[str, Counter[str]]) -> None:
        for x in self.samples:
            counts["detector"].update(CLASSES[v] for v in x.labels)
            counts["open"].update(f"{CLASSES[c]}:{'open' if v else 'closed'}"
                                  for c, v in zip(x.open_classes, x.open_labels, strict=True))
            counts["relation"].update(RELATION_LABELS[v] for v in x.relation_labels)
            counts["boxes"].update(("detected:" if d else "truth:") + _box_label_name(v)
                                   for v, d in zip(x.box_labels, x.box_detected, strict=True))


def _box_label_name(label: int) -> str:
    return "half-hit" if label < 0 else "background" if label == len(CLASSES) else CLASSES[label]


def _save(out: Path, name: str, **arrays: NDArray[Any]) -> str:
    np.savez_compressed(out / name, **arrays)  # type: ignore[arg-type]
    return name


def merge(folders: Sequence[Path], out: Path) -> DatasetCard:
    """One dataset ``out`` holding the shards of ``folders`` (same split, input spec and detector), in the
    order given: the same as one extraction of all their recordings in that order, without re-extracting."""
    import shutil

    if len(folders) < 2:
        raise DatasetError(f"merge needs at least two datasets, got {len(folders)}")
    cards = [read_card(f) for f in folders]
    first = cards[0]
    for folder, card in zip(folders[1:], cards[1:], strict=True):
        if card.split != first.split:
            raise DatasetError(f"{folder} holds the {card.split!r} split, {folders[0]} the {first.split!r} one")
        if card.detector != first.detector:
            raise DatasetError(f"{folder} was extracted with detector {card.detector}, {folders[0]} with "
                               f"{first.detector}; merge datasets of one detector")
    twice = sorted(f for f, n in Counter(s["file"] for c in cards for s in c.sources).items() if n > 1)
    if twice:
        raise DatasetError(f"these recordings are in more than one of the datasets: {', '.join(twice[:10])}")
    if (out / CARD_NAME).exists():
        raise DatasetError(f"{out} already holds a dataset ({CARD_NAME}); choose a new folder")
    out.mkdir(parents=True, exist_ok=True)
    shards: dict[str, list[str]] = {k: [] for k in KINDS}
    index = 0
    for folder, card in zip(folders, cards, strict=True):
        by_source = {kind: list(card.shards[kind]) for kind in KINDS}
        for position in range(max(len(v) for v in by_source.values())):
            for kind in KINDS:
                if position < len(by_source[kind]):
                    name = f"{kind}-{index:05d}.npz"
                    shutil.copyfile(folder / by_source[kind][position], out / name)
                    shards[kind].append(name)
            index += 1
    counts: dict[str, Any] = {"frames": sum(c.counts["frames"] for c in cards)}
    for kind in KINDS:
        total: Counter[str] = Counter()
        for c in cards:
            total.update(c.counts[kind])
        counts[kind] = dict(sorted(total.items()))
    counts["samples"] = {k: sum(counts[k].values()) for k in KINDS}
    card = DatasetCard(
        split=first.split, seed_range=(min(c.seed_range[0] for c in cards), max(c.seed_range[1] for c in cards)),
        sources=tuple(s for c in cards for s in c.sources), shards={k: tuple(v) for k, v in shards.items()},
        counts=counts, input_spec=first.input_spec, detector=first.detector,
    )
    (out / CARD_NAME).write_text(json.dumps(card.to_dict(), indent=1) + "\n")
    return card


# --------------------------------------------------------------------------- reading back


def read_card(folder: Path) -> DatasetCard:
    path = folder / CARD_NAME
    if not path.is_file():
        raise DatasetError(f"{folder} is not a dataset: no {CARD_NAME} (build one with 'ogamus dataset extract')")
    card = DatasetCard.from_dict(json.loads(path.read_text()), str(path))
    if card.classes != CLASSES:
        raise DatasetError(f"{path}: built for {len(card.classes)} classes that differ from ours ({len(CLASSES)})")
    if card.input_spec != input_spec():
        raise DatasetError(f"{path}: input spec {card.input_spec} differs from this code's {input_spec()}; re-extract")
    return card


def load_arrays(folder: Path, kind: str, expected_split: str | None = None) -> dict[str, NDArray[Any]]:
    """All shards of ``kind`` concatenated (the ``frame`` index of detector and box classifier samples shifted
    to the concatenated images)."""
    if kind not in KINDS:
        raise DatasetError(f"kind must be one of {KINDS}, got {kind!r}")
    card = read_card(folder)
    if expected_split is not None and card.split != expected_split:
        raise DatasetError(f"{folder} holds the {card.split!r} split, expected {expected_split!r}")
    parts: dict[str, list[NDArray[Any]]] = {}
    offset = 0
    for name in card.shards[kind]:
        with np.load(folder / name) as data:
            arrays = {k: data[k] for k in data.files}
        if kind in ("detector", "boxes"):
            arrays["frame"] = arrays["frame"] + offset
            offset += len(arrays["images"]) if kind == "detector" else int(arrays.pop("frames"))
        for k, v in arrays.items():
            parts.setdefault(k, []).append(v)
    if not parts:
        raise DatasetError(f"{folder} has no {kind} samples")
    return {k: np.concatenate(v) for k, v in parts.items()}


def split_folders(data: Path) -> Iterator[tuple[str, Path]]:
    """``(split, folder)`` for the ``train``/``val``/``test`` sub-datasets of ``data`` that exist."""
    for split in SPLIT_SEEDS:
        if (data / split / CARD_NAME).is_file():
            yield split, data / split
