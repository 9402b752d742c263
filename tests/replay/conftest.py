"""Fixtures: tiny recordings made by running the real pipeline over synthetic frames (see replay.testing)."""

from __future__ import annotations

from pathlib import Path

import pytest
from replay_fixtures import NOISY_ARGS, STEPS

from ogamus.core import StepRecord
from replay.testing import record_live


@pytest.fixture(scope="session")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("recordings")


@pytest.fixture(scope="session")
def gt_live(recordings: Path) -> tuple[Path, list[StepRecord]]:
    path = recordings / "gt-gt.mcap"
    return path, record_live(path, "gt", "gt", steps=STEPS, seed=1)


@pytest.fixture(scope="session")
def noisy_live(recordings: Path) -> tuple[Path, list[StepRecord]]:
    path = recordings / "noisy-geometric.mcap"
    return path, record_live(path, "noisy-gt", "geometric", steps=STEPS, seed=2, detector_args=NOISY_ARGS)


@pytest.fixture(scope="session")
def gt_recording(gt_live: tuple[Path, list[StepRecord]]) -> Path:
    return gt_live[0]


@pytest.fixture(scope="session")
def no_truth_recording(recordings: Path) -> Path:
    """Recorded by a GT-perception agent, but written without the /ground_truth topics."""
    path = recordings / "no-truth.mcap"
    record_live(path, "gt", "geometric", steps=4, seed=1, ground_truth=False)
    return path
