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
    return {kind: _train(train, kind, dataset, root, config) for kind in ("open", "on", "detector")}


def _train(train: object, kind: str, dataset: Path, root: Path, config: object) -> Path:
    out = root / f"{kind}.pt"
    train(kind, dataset, out, config)  # type: ignore[operator]
    return out
