"""The household simulator: procedural scenes on pybullet behind the ``ogamus.core.Env`` protocol.

Light at import: ``HouseholdEnv`` (and pybullet with it) loads on first use, so the CLI can import
``ogamus.sim.cli`` cheaply. Scene descriptions (``generate_scene``) need no pybullet at all.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ogamus.sim.config import SimConfig
    from ogamus.sim.env import HouseholdEnv
    from ogamus.sim.scene import LAYOUTS, SceneDescription, generate_scene
    from ogamus.sim.tasks import load_tasks

__all__ = ["LAYOUTS", "HouseholdEnv", "SceneDescription", "SimConfig", "generate_scene", "load_tasks"]

_HOMES = {
    "HouseholdEnv": "ogamus.sim.env",
    "SimConfig": "ogamus.sim.config",
    "LAYOUTS": "ogamus.sim.scene",
    "SceneDescription": "ogamus.sim.scene",
    "generate_scene": "ogamus.sim.scene",
    "load_tasks": "ogamus.sim.tasks",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'ogamus.sim' has no attribute {name!r}")
    return getattr(importlib.import_module(home), name)
