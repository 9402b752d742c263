"""Fixtures: two short real-simulator recordings (one train, one val scene) and the datasets extracted from them."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ogamus.learning.datasets import extract
from ogamus.sim.tasks import load_tasks

TASKS = Path(__file__).resolve().parents[2] / "datasets" / "tasks"


def _record(split: str, out: Path) -> Path:
    from ogamus.agent.agent import AgentConfig
    from ogamus.eval.episodes import run_episodes

    spec = dataclasses.replace(load_tasks(TASKS / f"{split}_close.json")[0], max_steps=12)  # openables start open
    run_episodes([spec], AgentConfig(), record=out, progress=False)
    return out


@pytest.fixture(scope="session")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("recordings")
    return {split: _record(split, root / split) for split in ("train", "val")}


@pytest.fixture(scope="session")
def dataset(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("dataset")
    for split, folder in recordings.items():
        extract([folder], root / split, split=split, progress=False)
    return root


@pytest.fixture(scope="session")
def weights(dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Tiny models of every kind, 1 epoch, trained on the fixture dataset."""
    from ogamus.learning.training import TrainConfig, train

    root = tmp_path_factory.mktemp("weights")
    config = TrainConfig(epochs=1, seed=0, batch_size=16, width=4, progress=False)
    files = {kind: _train(train, kind, dataset, root, config) for kind in ("open", "on", "detector")}
    _ask_about_every_openable(files["open"])
    return files


def _ask_about_every_openable(path: Path) -> None:
    """The fixture's short episodes show few openables both open and closed, so training names few as the
    classifier's; the predictor's tests ask it about every openable (the fridge of the contract beliefs)."""
    import json

    import torch

    from ogamus.core.classes import OPENABLE

    blob = torch.load(path, map_location="cpu", weights_only=True)
    blob["meta"]["openable"] = sorted(OPENABLE)
    torch.save(blob, path)
    path.with_suffix(".json").write_text(json.dumps(blob["meta"], indent=1, sort_keys=True) + "\n")


def _train(train: object, kind: str, dataset: Path, root: Path, config: object) -> Path:
    out = root / f"{kind}.pt"
    train(kind, dataset, out, config)  # type: ignore[operator]
    return out


@pytest.fixture(scope="session")
def box_dataset(recordings: dict[str, Path], weights: dict[str, Path],
                tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The fixture recordings extracted with the tiny detector's first stage down to score 0 (every peak it
    decodes), as the box classifier's training needs."""
    root = tmp_path_factory.mktemp("box_dataset")
    first_stage = {"weights": str(weights["detector"]), "score_threshold": 0.0, "classifier": "none"}
    for split, folder in recordings.items():
        extract([folder], root / split, split=split, progress=False, detector="learned", detector_args=first_stage)
    return root


@pytest.fixture(scope="session")
def classifier(box_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny box classifier (1 epoch) trained on the tiny detector's boxes."""
    from ogamus.learning.training import TrainConfig, train

    out = tmp_path_factory.mktemp("classifier") / "classifier.pt"
    train("classifier", box_dataset, out, TrainConfig(epochs=1, seed=0, batch_size=32, width=4, progress=False))
    return out
