"""Shared fixtures of the simulator tests: one built scene per module, reset between uses."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

# tests/envtest.py (the Env conformance mixin) lives one level up and tests/ is not a package
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ogamus.core import SceneSpec
from ogamus.sim.env import HouseholdEnv
from ogamus.sim.tasks import random_start

KITCHEN = SceneSpec("kitchen", 0)


@pytest.fixture(scope="module")
def kitchen_env() -> Iterator[HouseholdEnv]:
    """A kitchen built once per test module; each test calls ``reset_scene`` itself (the build is reused)."""
    env = HouseholdEnv()
    position, yaw = random_start(KITCHEN, 0)
    env.reset_scene(KITCHEN, position, yaw)
    yield env
    env.close()
