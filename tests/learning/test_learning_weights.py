"""Shipped weights (if any) are small, described by a sidecar, and load with the current code."""

from __future__ import annotations

from pathlib import Path

import pytest

WEIGHTS = Path(__file__).resolve().parents[2] / "datasets" / "weights"
SHIPPED = sorted(WEIGHTS.glob("*.pt"))


def test_weights_folder_documents_how_to_rebuild() -> None:
    text = (WEIGHTS / "README.md").read_text()
    for kind in ("open", "on", "detector"):
        assert f"ogamus train {kind}" in text


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_weights_are_small_and_load(path: Path) -> None:
    from ogamus.learning.checkpoints import load_checkpoint

    assert path.stat().st_size < 5_000_000, f"{path.name} is {path.stat().st_size} bytes; keep weights < 5 MB"
    assert path.with_suffix(".json").is_file()
    model, meta = load_checkpoint(path, path.stem)
    assert meta["kind"] == path.stem and not model.training
