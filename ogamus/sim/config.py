"""Simulator configuration (frozen; passed down from the composition root, never global)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ogamus.core.config import config_to_dict
from ogamus.core.errors import ConfigError


@dataclass(frozen=True)
class SimConfig:
    """Camera, agent and action parameters of ``HouseholdEnv``.

    ``fov`` is the default vertical field of view; an episode's ``agent_fov`` overrides it for that
    episode. ``max_depth`` is the render distance: the far clipping plane, beyond which depth is 0.
    """

    width: int = 224
    height: int = 224
    fov: float = 79.0
    camera_height: float = 1.5
    agent_radius: float = 0.2
    step_period: float = 0.1
    ground_truth: bool = True
    max_depth: float = 15.0
    near: float = 0.05
    move_step: float = 0.25
    rotate_step: float = 30.0
    look_step: float = 30.0
    max_horizon: float = 60.0
    reach: float = 1.5  # manipulation range and the close_to distance, camera to the object's box
    target_tolerance: float = 0.15  # how far from a target point an object may be and still be meant
    viewing_pixels: int = 20  # visible pixels for (viewing o)
    nav_resolution: float = 0.05
    # The camera delivers JPEG at this quality and the agent sees its decode (None: raw frames). A recording
    # then holds exactly what the agent saw, so replay of a detector that reads pixels is exact.
    rgb_jpeg_quality: int | None = 85

    def __post_init__(self) -> None:
        problems = []
        if not (isinstance(self.width, int) and isinstance(self.height, int) and 16 <= self.width <= 2048
                and 16 <= self.height <= 2048):
            problems.append(f"width/height must be integers in [16, 2048], got {self.width}x{self.height}")
        if not 1.0 <= self.fov < 179.0:
            problems.append(f"fov must be in [1, 179) degrees, got {self.fov}")
        if not 0.2 <= self.camera_height <= 2.4:
            problems.append(f"camera_height must be in [0.2, 2.4] m (below the ceiling), got {self.camera_height}")
        if not 0.05 <= self.agent_radius <= 0.5:
            problems.append(f"agent_radius must be in [0.05, 0.5] m, got {self.agent_radius}")
        if not (self.step_period > 0 and math.isfinite(self.step_period)):
            problems.append(f"step_period must be positive, got {self.step_period}")
        if not 0 < self.near < self.max_depth <= 65.0:
            problems.append(f"need 0 < near < max_depth <= 65 m, got near={self.near}, max_depth={self.max_depth}")
        for name in ("move_step", "rotate_step", "look_step", "max_horizon", "reach", "target_tolerance",
                     "nav_resolution"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                problems.append(f"{name} must be positive, got {value}")
        if self.max_horizon > 89.0:
            problems.append(f"max_horizon must be below 90 degrees, got {self.max_horizon}")
        if self.rgb_jpeg_quality is not None and not (
                isinstance(self.rgb_jpeg_quality, int) and 1 <= self.rgb_jpeg_quality <= 100):
            problems.append(f"rgb_jpeg_quality must be None or an integer in [1, 100], got {self.rgb_jpeg_quality!r}")
        if self.viewing_pixels < 1:
            problems.append(f"viewing_pixels must be at least 1, got {self.viewing_pixels}")
        if problems:
            raise ConfigError("invalid SimConfig: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)
