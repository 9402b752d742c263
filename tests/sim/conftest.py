"""Shared fixtures of the simulator tests: one built scene per module, reset between uses."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from ogamus.core import SceneSpec
from ogamus.sim.env import HouseholdEnv
from ogamus.sim.starts import random_start

KITCHEN = SceneSpec("kitchen", 0)


@pytest.fixture(scope="module")
def kitchen_env() -> Iterator[HouseholdEnv]:
    """A kitchen built once per test module; each test calls ``reset_scene`` itself (the build is reused)."""
    env = HouseholdEnv()
    position, yaw = random_start(KITCHEN, 0)
    env.reset_scene(KITCHEN, position, yaw)
    yield env
    env.close()
