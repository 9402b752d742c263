"""Weights plus a JSON sidecar (class list, input spec, architecture, validation metrics); checked on load.

``FILE.pt`` holds ``{"state_dict": ..., "meta": ...}``; ``FILE.json`` holds the same ``meta`` for people
and tools. Loading refuses a checkpoint of another kind, class list or input spec with a ``ConfigError``
that names both sides, so a model never runs on inputs it was not trained for.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from torch import nn

from ogamus.core.classes import CLASSES
from ogamus.core.errors import ConfigError
from ogamus.learning.features import BOX_CROP_SIZE, BOX_FEATURES, CROP_MARGIN, input_spec
from ogamus.learning.models import DETECTOR_INPUT, DETECTOR_STRIDE, build

CHECKPOINT_FORMAT = 1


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
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": model.state_dict(), "meta": meta}, path)
    sidecar_path(path).write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")
    return meta


def load_checkpoint(
    path: Path | str, kind: str, classes: tuple[str, ...] = CLASSES
) -> tuple[nn.Module, dict[str, Any]]:
    """The model of ``kind`` stored at ``path``, in eval mode, after checking class list and input spec."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no {kind} weights at {path}; train them with 'ogamus train {kind} --out {path}'")
    side = sidecar_path(path)
    if not side.is_file():
        raise ConfigError(f"{path}: no sidecar {side.name} (class list and input spec); re-save with 'ogamus train'")
    meta = json.loads(side.read_text())
    _check(meta, path, kind, classes)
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


def _check(meta: dict[str, Any], path: Path, kind: str, classes: tuple[str, ...]) -> None:
    if meta.get("format") != CHECKPOINT_FORMAT:
        raise ConfigError(f"{path}: checkpoint format {meta.get('format')!r}, this code reads {CHECKPOINT_FORMAT}")
    if meta.get("kind") != kind:
        raise ConfigError(f"{path}: a {meta.get('kind')!r} checkpoint, expected {kind!r}")
    stored = tuple(meta.get("classes", ()))
    if stored != tuple(classes):
        missing = sorted(set(classes) - set(stored))
        extra = sorted(set(stored) - set(classes))
        order = "" if missing or extra else ", same names in another order"
        raise ConfigError(
            f"{path}: trained for a different class list ({len(stored)} classes, expected {len(classes)}; "
            f"missing {missing[:8]}, unknown {extra[:8]}{order})"
        )
    want = expected_input(kind)
    if meta.get("input") != want:
        raise ConfigError(f"{path}: input spec {meta.get('input')} differs from this code's {want}")
