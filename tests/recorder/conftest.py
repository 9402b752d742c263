"""Fixtures: one synthetic 10-step episode (realistic 224x224 frames) and its recording."""

from __future__ import annotations

from pathlib import Path

import pytest
from recorder_helpers import Episode, record_episode

from recorder.synthetic import synthetic_info, synthetic_result, synthetic_steps


@pytest.fixture(scope="session")
def episode() -> Episode:
    info = synthetic_info(seed=3)
    records = tuple(synthetic_steps(10, seed=3))
    return Episode(info, records, synthetic_result(info, len(records)))


@pytest.fixture(scope="session")
def recording(episode: Episode, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_episode(tmp_path_factory.mktemp("recording"), episode)
