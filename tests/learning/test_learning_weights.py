"""Shipped weights (if any) are small, described by a sidecar, and load with the current code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

WEIGHTS = Path(__file__).resolve().parents[2] / "datasets" / "weights"
SHIPPED = sorted(WEIGHTS.glob("*.pt"))


def test_weights_folder_documents_how_to_rebuild() -> None:
    text = (WEIGHTS / "README.md").read_text()
    for kind in ("open", "on", "detector", "classifier"):
        assert f"ogamus train {kind}" in text


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_weights_are_small_and_load(path: Path) -> None:
    from ogamus.learning.checkpoints import load_checkpoint

    assert path.stat().st_size < 5_000_000, f"{path.name} is {path.stat().st_size} bytes; keep weights < 5 MB"
    assert path.with_suffix(".json").is_file()
    model, meta = load_checkpoint(path, path.stem)
    assert meta["kind"] == path.stem and not model.training


@pytest.mark.skipif(not (WEIGHTS / "classifier.pt").is_file(), reason="no shipped box classifier")
def test_the_shipped_classifier_belongs_to_the_shipped_detector() -> None:
    import ogamus.learning  # noqa: F401  (registers 'learned')
    from ogamus.learning.checkpoints import file_digest
    from ogamus.perception.detectors import DETECTORS

    meta = json.loads((WEIGHTS / "classifier.json").read_text())
    assert meta["detector"]["sha256"] == file_digest(WEIGHTS / "detector.pt")
    detector = DETECTORS.create("learned")
    assert detector.second is not None and detector.score_threshold == meta["score_threshold"]
    named = DETECTORS.create("learned", weights=str(WEIGHTS / "detector.pt"))  # the shipped file, named
    assert named.second is not None
    assert DETECTORS.create("learned", classifier="none").second is None
