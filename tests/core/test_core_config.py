"""One serialisation for the frozen configs: every field out, the same config back, unknown keys refused."""

from __future__ import annotations

import json

import pytest

from ogamus.agent.agent import AgentConfig
from ogamus.core.config import config_from_dict, config_to_dict
from ogamus.core.errors import ConfigError
from ogamus.mapping import MapConfig
from ogamus.perception.pipeline import PipelineConfig
from ogamus.sim import SimConfig


@pytest.mark.parametrize("config", [
    AgentConfig(detector="noisy-gt", detector_args={"recall": 0.5}, seed=3, map=MapConfig(resolution=0.05)),
    PipelineConfig(detector="noisy-gt", detector_args={"seed": 2}),
    MapConfig(pixel_stride=3),
    SimConfig(rgb_jpeg_quality=None, fov=60.0),
])
def test_a_config_survives_json(config: object) -> None:
    text = json.dumps(config_to_dict(config))
    assert config_from_dict(type(config), json.loads(text)) == config


def test_the_agent_config_records_its_map_and_format() -> None:
    d = AgentConfig(map=MapConfig(extent=20.0)).to_dict()
    assert d["map"]["extent"] == 20.0 and d["format"] == AgentConfig.CONFIG_FORMAT
    assert d["pipeline"] == AgentConfig().pipeline_config().to_dict()  # derived, for readers of the pipeline
    assert AgentConfig.from_dict(d) == AgentConfig(map=MapConfig(extent=20.0))


def test_a_recording_made_before_the_map_was_recorded_still_reads() -> None:
    old = {k: v for k, v in AgentConfig(seed=4).to_dict().items() if k not in ("map", "format")}
    assert AgentConfig.from_dict(old) == AgentConfig(seed=4)


def test_unknown_keys_and_other_formats_are_refused_with_what_is_known() -> None:
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['detecter'\]; AgentConfig has .*'detector'"):
        AgentConfig.from_dict({"detecter": "gt"})
    with pytest.raises(ConfigError, match=r"of format 'ogamus\.agent/9'"):
        AgentConfig.from_dict({"format": "ogamus.agent/9"})
    with pytest.raises(ConfigError, match=r"map: unknown key\(s\) \['size'\]"):
        AgentConfig.from_dict({"map": {"size": 3}})
    with pytest.raises(ConfigError, match="epsilon must be in"):  # the class's own checks still run
        AgentConfig.from_dict({"epsilon": 2.0})
