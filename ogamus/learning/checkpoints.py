"""Weights plus a JSON sidecar (class list, input spec, architecture, validation metrics); checked on load.

``FILE.pt`` holds ``{"state_dict": ..., "meta": ...}``; ``FILE.json`` holds the same ``meta`` for people
and tools. Loading refuses a checkpoint of another kind or input spec, or one trained for a class the code
does not know, with a ``ConfigError`` that names both sides, so a model never runs on inputs it was not
trained for.

A model's class indices are positions in *its* ``meta["classes"]``, not in today's ``CLASSES``: weights
trained before the catalog grew still load, and the plug-ins map their outputs by name (``ModelClasses``),
so a class the weights do not know is never detected by them nor asked about. Fine-tuning (``exact``)
needs the very class list the training uses.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from torch import nn

from ogamus.core.classes import CLASSES, OPENABLE
from ogamus.core.errors import ConfigError
from ogamus.learning.features import BOX_CROP_SIZE, BOX_FEATURES, CROP_MARGIN, input_spec
from ogamus.learning.models import DETECTOR_INPUT, DETECTOR_STRIDE, build

CHECKPOINT_FORMAT = 1
# the classes the open classifiers trained before ``meta["openable"]`` was written had open labels for
LEGACY_OPENABLE: tuple[str, ...] = ("box", "cabinet", "drawer", "fridge", "laptop", "microwave")


def expected_input(kind: str) -> dict[str, Any]:
    """What a model of ``kind`` reads: must equal the checkpoint's ``input`` entry."""
    spec = input_spec()
    if kind == "open":
        return {"crop_size": spec["crop_size"], "crop_channels": spec["crop_channels"],
                "open_features": spec["open_features"],
                "feature_version": spec["feature_version"]}
    if kind == "on":
        return {"relation_features": spec["relation_features"], "feature_version": spec["feature_version"],
                "labels": ["none", "on", "inside"]}
    if kind == "detector":
        return {"size": DETECTOR_INPUT, "stride": DETECTOR_STRIDE, "channels": "rgb/255"}
    if kind == "classifier":
        return {"crop_size": BOX_CROP_SIZE, "crop_margin": CROP_MARGIN, "channels": "rgb/255",
                "box_features": BOX_FEATURES, "labels": "classes, then background"}
    raise ConfigError(f"model kind must be one of detector, open, on, classifier; got {kind!r}")


def file_digest(path: Path | str) -> str:
    """SHA-256 of a file (a box classifier names the detector weights whose boxes it learned)."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sidecar_path(path: Path) -> Path:
    return path.with_suffix(".json")


def save_checkpoint(path: Path, kind: str, model: nn.Module, extra: dict[str, Any]) -> dict[str, Any]:
    arch: dict[str, Any] = dict(model.arch)  # type: ignore[arg-type]
    meta = {"format": CHECKPOINT_FORMAT, "kind": kind, "classes": list(CLASSES), "input": expected_input(kind),
            "arch": arch, **extra}
    if kind == "open":
        meta.setdefault("openable", sorted(OPENABLE))  # the trainer names those its crops showed in both states
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": model.state_dict(), "meta": meta}, path)
    sidecar_path(path).write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")
    return meta


def load_checkpoint(
    path: Path | str, kind: str, classes: tuple[str, ...] = CLASSES, exact: bool = False
) -> tuple[nn.Module, dict[str, Any]]:
    """The model of ``kind`` stored at ``path``, in eval mode, after checking class list and input spec.

    The checkpoint's classes must all be among ``classes`` (it may know fewer: see the module doc); with
    ``exact`` they must be ``classes``, in that order."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no {kind} weights at {path}; train them with 'ogamus train {kind} --out {path}'")
    side = sidecar_path(path)
    if not side.is_file():
        raise ConfigError(f"{path}: no sidecar {side.name} (class list and input spec); re-save with 'ogamus train'")
    meta = json.loads(side.read_text())
    _check(meta, path, kind, classes, exact)
    blob = torch.load(path, map_location="cpu", weights_only=True)
    if blob.get("meta") != meta:
        raise ConfigError(f"{path}: the sidecar {side.name} does not describe these weights (meta differs)")
    model = build(kind, dict(meta["arch"]))
    try:
        model.load_state_dict(blob["state_dict"])
    except RuntimeError as exc:
        raise ConfigError(f"{path}: weights do not fit the architecture {meta['arch']}: {exc}") from exc
    model.eval()
    return model, meta


def _check(meta: dict[str, Any], path: Path, kind: str, classes: tuple[str, ...], exact: bool) -> None:
    if meta.get("format") != CHECKPOINT_FORMAT:
        raise ConfigError(f"{path}: checkpoint format {meta.get('format')!r}, this code reads {CHECKPOINT_FORMAT}")
    if meta.get("kind") != kind:
        raise ConfigError(f"{path}: a {meta.get('kind')!r} checkpoint, expected {kind!r}")
    stored = tuple(meta.get("classes", ()))
    unknown = sorted(set(stored) - set(classes))
    if len(set(stored)) != len(stored) or not stored:
        raise ConfigError(f"{path}: its class list is empty or names a class twice ({len(stored)} entries)")
    if unknown or (exact and stored != tuple(classes)):
        missing = sorted(set(classes) - set(stored))
        order = "" if missing or unknown else ", same names in another order"
        raise ConfigError(
            f"{path}: trained for a different class list ({len(stored)} classes, expected {len(classes)}; "
            f"missing {missing[:8]}, unknown {unknown[:8]}{order})"
        )
    if meta.get("arch", {}).get("num_classes", len(stored)) != len(stored):
        raise ConfigError(f"{path}: its architecture has {meta['arch']['num_classes']} classes, its class list "
                          f"{len(stored)}")
    want = expected_input(kind)
    if meta.get("input") != want:
        raise ConfigError(f"{path}: input spec {meta.get('input')} differs from this code's {want}")


class ModelClasses:
    """A model's own class list (``meta["classes"]``): its output index of a class name, and back.

    ``index`` is None for a class the model was not trained on; ``openable`` (open classifiers) are the
    classes it had open labels for."""

    def __init__(self, meta: dict[str, Any]) -> None:
        self.names: tuple[str, ...] = tuple(meta.get("classes", CLASSES))
        self._index = {c: i for i, c in enumerate(self.names)}
        self.openable: frozenset[str] = frozenset(meta.get("openable", LEGACY_OPENABLE)) & OPENABLE

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def index(self, name: str) -> int:
        return self._index[name]

    def name(self, index: int) -> str:
        return self.names[index]

    @staticmethod
    def current() -> ModelClasses:
        """Today's catalog: what a model trained now knows."""
        return ModelClasses({"classes": list(CLASSES), "openable": sorted(OPENABLE)})
