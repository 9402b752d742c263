import math
from dataclasses import replace
from typing import Any

import pytest

from ogamus.core import ConfigError, PluginError
from ogamus.mapping import EXPLORERS, FrontierExplorerConfig, MapConfig, NavigatorConfig, RandomExplorerConfig


@pytest.mark.parametrize("resolution", [0.01, 0.049, 0.26, 1.0, 0.0, -0.1, math.nan, math.inf])
def test_resolution_outside_the_allowed_range_is_refused(resolution: float) -> None:
    with pytest.raises(ConfigError, match="resolution"):
        MapConfig(resolution=resolution)


@pytest.mark.parametrize("resolution", [0.05, 0.1, 0.25])
def test_resolution_inside_the_range_is_accepted(resolution: float) -> None:
    assert MapConfig(resolution=resolution).resolution == resolution


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("floor_height", 2.0, "floor_height"),
        ("agent_radius", -0.1, "agent_radius"),
        ("squeeze_radius", 0.3, "squeeze_radius must be in"),  # never more than the agent radius
        ("pixel_stride", 0, "pixel_stride"),
        ("max_range", 0.0, "max_range"),
        ("miss_log_odds", -1.0, "one free ray must not erase one hit"),
        ("extent", 500.0, "cells"),
    ],
)
def test_inconsistent_map_config_names_the_field(field: str, value: float, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        overrides: dict[str, Any] = {field: value}
        replace(MapConfig(), **overrides)


def test_configs_are_frozen_and_serialisable() -> None:
    config = MapConfig()
    with pytest.raises(AttributeError):
        config.resolution = 0.2  # type: ignore[misc]
    assert MapConfig(**config.to_dict()) == config
    assert NavigatorConfig(**NavigatorConfig().to_dict()) == NavigatorConfig()


def test_navigator_rotation_step_must_divide_the_circle() -> None:
    with pytest.raises(ConfigError, match="divide 360"):
        NavigatorConfig(rotation_step=35.0)
    assert NavigatorConfig(rotation_step=45.0).headings == 8


def test_explorer_configs_check_their_values() -> None:
    with pytest.raises(ConfigError, match="goal_radius"):
        RandomExplorerConfig(goal_radius=0.0)
    with pytest.raises(ConfigError, match="min_cluster_cells"):
        FrontierExplorerConfig(min_cluster_cells=0)


def test_explorer_registry_passes_config_and_refuses_unknown_keys() -> None:
    explorer = EXPLORERS.create("random", min_distance=2.5)
    assert explorer.config.min_distance == 2.5  # type: ignore[attr-defined]
    with pytest.raises(PluginError, match="does not accept config"):
        EXPLORERS.create("frontier", no_such_option=1)
