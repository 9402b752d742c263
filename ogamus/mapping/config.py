"""Configuration of the occupancy map: a frozen dataclass checked once when built."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ogamus.core.config import config_to_dict
from ogamus.core.errors import ConfigError

MIN_RESOLUTION = 0.05
MAX_RESOLUTION = 0.25
MAX_CELLS_PER_SIDE = 2001  # 100 m at 5 cm; beyond that the dense arrays stop being cheap


@dataclass(frozen=True)
class MapConfig:
    """How depth becomes an occupancy grid.

    Heights are in the map frame (floor at ``z = 0``). A back-projected point below ``floor_height``
    is floor (free); one between ``floor_height`` and ``obstacle_height`` is an obstacle the agent's
    body would hit; one above is ignored (ceiling, a lamp over the agent's head) and carves nothing,
    since the space under it is not seen.
    """

    resolution: float = 0.1  # metres per cell
    agent_radius: float = 0.2  # obstacles are inflated by this much for planning
    # when no path exists at agent_radius, the navigator plans once more with obstacles inflated by this much:
    # on 0.1 m cells the full inflation closes gaps up to 0.2 m wider than the agent (a mug on a shelf behind
    # a 0.55 m gap between a bed and a dresser had "no path" for the rest of the episode); a collision on
    # the squeezed path marks the map there. Equal to agent_radius: never squeeze
    squeeze_radius: float = 0.15
    floor_height: float = 0.1
    obstacle_height: float = 1.7
    max_range: float = 5.0  # horizontal range beyond which depth is not trusted for hits
    extent: float = 30.0  # side of the square grid, centred on the episode start
    pixel_stride: int = 2  # use every n-th pixel in both directions
    hit_log_odds: float = 0.85  # evidence added by an obstacle point in a cell (once per frame)
    miss_log_odds: float = -0.4  # evidence added by a ray passing through a cell (once per frame)
    min_log_odds: float = -2.0
    max_log_odds: float = 3.5
    # the line the agent's centre travelled stays traversable for planning, unless a collision was found on it:
    # an obstacle seen later beside it (an opened drawer, a chair leg) inflated over a passage the agent
    # has physically used walled it into a pocket where every goal had "no path"
    trust_travelled: bool = True

    def __post_init__(self) -> None:
        problems: list[str] = []

        def finite(name: str) -> float:
            value = getattr(self, name)
            if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
                problems.append(f"{name} must be a finite number, got {value!r}")
                return math.nan
            return float(value)

        res = finite("resolution")
        if not MIN_RESOLUTION <= res <= MAX_RESOLUTION:
            problems.append(f"resolution must be in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] m, got {self.resolution!r}")
        radius = finite("agent_radius")
        if not 0.0 <= radius <= 1.0:
            problems.append(f"agent_radius must be in [0, 1] m, got {self.agent_radius!r}")
        squeeze = finite("squeeze_radius")
        if not 0.0 <= squeeze <= radius:
            problems.append(f"squeeze_radius must be in [0, agent_radius = {self.agent_radius!r}] m, "
                            f"got {self.squeeze_radius!r}")
        floor, top = finite("floor_height"), finite("obstacle_height")
        if not 0.0 < floor < top:
            problems.append(
                f"need 0 < floor_height < obstacle_height, got floor_height={self.floor_height!r}, "
                f"obstacle_height={self.obstacle_height!r}"
            )
        max_range, extent = finite("max_range"), finite("extent")
        if not max_range > 0.0:
            problems.append(f"max_range must be > 0 m, got {self.max_range!r}")
        if not extent >= 2.0:
            problems.append(f"extent must be >= 2 m, got {self.extent!r}")
        elif res > 0.0 and extent / res > MAX_CELLS_PER_SIDE:
            problems.append(
                f"extent / resolution must be <= {MAX_CELLS_PER_SIDE} cells, got {self.extent!r} / "
                f"{self.resolution!r} = {extent / res:.0f}"
            )
        if not isinstance(self.pixel_stride, int) or isinstance(self.pixel_stride, bool) or not (
            1 <= self.pixel_stride <= 8
        ):
            problems.append(f"pixel_stride must be an integer in [1, 8], got {self.pixel_stride!r}")
        hit, miss = finite("hit_log_odds"), finite("miss_log_odds")
        low, high = finite("min_log_odds"), finite("max_log_odds")
        if not hit > 0.0:
            problems.append(f"hit_log_odds must be > 0, got {self.hit_log_odds!r}")
        if not miss < 0.0:
            problems.append(f"miss_log_odds must be < 0, got {self.miss_log_odds!r}")
        if not low < 0.0 < high:
            problems.append(
                f"need min_log_odds < 0 < max_log_odds, got {self.min_log_odds!r}, {self.max_log_odds!r}"
            )
        if hit == hit and miss == miss and hit + miss <= 0.0:
            problems.append(
                "one free ray must not erase one hit: need hit_log_odds + miss_log_odds > 0, got "
                f"{self.hit_log_odds!r} + {self.miss_log_odds!r}"
            )
        if problems:
            raise ConfigError("invalid MapConfig: " + "; ".join(problems))

    @property
    def inflation_cells(self) -> float:
        """Agent radius in cells: obstacle cells closer than this (centre to centre) block planning."""
        return self.agent_radius / self.resolution

    @property
    def squeeze_cells(self) -> float:
        """``squeeze_radius`` in cells: the inflation of the navigator's second try."""
        return self.squeeze_radius / self.resolution

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)
