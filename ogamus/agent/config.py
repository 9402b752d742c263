"""The agent's configuration: plug-ins, belief settings, map, and the executive's tunables.

One frozen dataclass tree with one serialisation (``ogamus.core.config``): every field reaches the
episode's recording and the fingerprint of a stored result, so two runs that differ in any setting
never pass for one another.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from ogamus.belief.anchoring import AnchoringConfig
from ogamus.belief.state import StateConfig
from ogamus.core.config import config_from_dict, config_to_dict
from ogamus.core.errors import ConfigError
from ogamus.mapping import MapConfig
from ogamus.perception.pipeline import PipelineConfig

PIPELINE_KEY = "pipeline"  # in AgentConfig.to_dict(): the pipeline config derived from the fields


@dataclass(frozen=True)
class ExecutiveConfig:
    """The executive's rules of thumb, each one measured (docs/experiments.md tells how)."""

    # arrivals at an object with the object not in view, in a row, before the object is blamed once
    unseen_arrivals_to_give_up: int = 5
    # new views (a tilt each) taken while a PickUp's target, or what a Put would land on, is in doubt, before
    # giving up on it
    second_looks_before_pickup: int = 2
    pickup_same_place: float = 0.1  # metres between two symbols' positions taken for one thing
    pickup_outnumbered: float = 1.5  # another class's symbol there with more than this times the target's sightings
    # failures on an object before plans, inspections and set-downs leave it out
    failures_to_leave_out: int = 2
    # steps after which an object left out is taken back, once (0: never)
    forgive_after: int = 40
    # blocked MoveAheads of one routine, as a multiple of AgentConfig.max_action_failures, before it is given up
    blocked_moves_factor: int = 4
    viewpoint_radius: float = 0.3  # metres round a chosen standing point
    close_enough: float = 1.4  # metres from the camera to an approached object (close_to holds within 1.5)
    small_object: float = 0.2  # metres: estimated footprint below which an object is approached to small_approach
    small_approach: float = 0.7
    put_clearance: float = 0.1  # metres between a Put's target point and the things already standing there
    put_shift: float = 0.35  # metres: how far a Put's target point may move away from above the object's seen face
    # metres between a PickUp's target point and the boxes of the other pickupable things there (0: aim at the
    # seen face whatever stands by it)
    pick_clearance: float = 0.1
    pick_shift: float = 0.12  # metres: how far a PickUp's target point may move away from the seen face
    routines_per_step: int = 8  # routines that may finish at once in one step before the agent turns instead
    # metres inside a task's success distance the agent must believe itself (its estimate of an object's
    # position lies on the seen face, the judge measures to the centre)
    success_margin: float = 0.15
    # metres: a receptacle in view this near counts as looked at closely (a goal-directed explorer expects
    # less on it); close_to holds within 1.5 m
    near_view: float = 1.5
    # low-level actions an approach may take without its path getting 0.25 m shorter before it is given up
    # (its object blamed, an exploration goal marked unreachable) and the agent turns to another instance or
    # to exploring: a place the agent circles round, out of reach on the current map, may not cost the
    # episode its budget. Inspections and frontiers too: one bowl's inspection took 75 steps of circling a
    # table. (A flat cap of 45 actions per approach gave up a tomato that a long detour reached.)
    steps_without_progress: int = 30
    # inspections while a small goal object is missing, once no frontier is left: only furniture whose type
    # holds a missing class with at least this fraction of the chance of the class's likeliest host type
    # (the semantic priors counted in the training scenes; 0: every receptacle), nearest first
    inspect_likely: float = 0.1
    # a known, not yet inspected host of a missing goal class is inspected before exploring on when the training
    # scenes show that class on or in at least this fraction of the host type's instances (the semantic priors:
    # a sink's basin, a bathtub's); 1.0: only hosts that held the class every time
    inspect_certain: float = 0.9
    # metres: a surface longer than this is looked at from the middle of each of its equal parts no longer
    # than it (a credit card at the far end of a sofa looked at from its middle was never seen); 0: once
    inspect_span: float = 1.2
    # leave out of plans and inspections a goal-class symbol that another class's symbol outnumbers at the same
    # place (``outnumbered_by``), until its own sightings catch up (a book seen twice as a mug drew 72 approach
    # steps); the PickUp check above looks again instead
    plan_outnumbered: bool = True
    # close what an inspection opened once its inside was seen and the small goal objects are still missing
    close_after_look: bool = True

    def __post_init__(self) -> None:
        counts = ("unseen_arrivals_to_give_up", "failures_to_leave_out", "blocked_moves_factor", "routines_per_step",
                  "steps_without_progress")
        for name in counts:
            if getattr(self, name) < 1:
                raise ConfigError(f"executive.{name} must be >= 1, got {getattr(self, name)}")
        if self.second_looks_before_pickup < 0:
            raise ConfigError(f"executive.second_looks_before_pickup must be >= 0, got "
                              f"{self.second_looks_before_pickup}")
        for name in ("pickup_same_place", "pickup_outnumbered", "viewpoint_radius", "close_enough", "small_object",
                     "small_approach", "put_clearance", "put_shift", "pick_shift", "success_margin", "near_view"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"executive.{name} must be positive, got {getattr(self, name)}")
        if not 0.0 < self.inspect_certain <= 1.0:
            raise ConfigError(f"executive.inspect_certain must be in (0, 1], got {self.inspect_certain}")
        if not 0.0 <= self.inspect_likely <= 1.0:
            raise ConfigError(f"executive.inspect_likely must be in [0, 1], got {self.inspect_likely}")
        if self.forgive_after < 0:
            raise ConfigError(f"executive.forgive_after must be >= 0 (0: never), got {self.forgive_after}")
        if self.pick_clearance < 0.0:
            raise ConfigError(f"executive.pick_clearance must be >= 0 (0: aim at the seen face), got "
                              f"{self.pick_clearance}")
        if self.inspect_span < 0.0:
            raise ConfigError(f"executive.inspect_span must be >= 0 (0: look once), got {self.inspect_span}")


@dataclass(frozen=True)
class AgentConfig:
    CONFIG_FORMAT: ClassVar[str] = "ogamus.agent/1"

    detector: str = "gt"
    detector_args: Mapping[str, Any] = field(default_factory=dict)
    predictor: str = "gt"
    predictor_args: Mapping[str, Any] = field(default_factory=dict)
    explorer: str = "frontier"
    explorer_args: Mapping[str, Any] = field(default_factory=dict)
    planner: str = "fast-downward"
    planner_timeout: float = 10.0
    epsilon: float = 0.1
    min_sightings: int = 2
    approach_distance: float = 1.0  # navigate to within this horizontal distance of an object
    max_action_failures: int = 3  # failed attempts of one abstract action before giving up on it
    seed: int = 0
    map: MapConfig = field(default_factory=MapConfig)
    executive: ExecutiveConfig = field(default_factory=ExecutiveConfig)

    def __post_init__(self) -> None:
        if not 0.0 < self.epsilon < 1.0:
            raise ConfigError(f"epsilon must be in (0, 1), got {self.epsilon}")
        if self.min_sightings < 1:
            raise ConfigError(f"min_sightings must be >= 1, got {self.min_sightings}")
        if self.planner_timeout <= 0:
            raise ConfigError(f"planner_timeout must be positive, got {self.planner_timeout}")
        if not 0.3 <= self.approach_distance <= 1.5:
            raise ConfigError(f"approach_distance must be in [0.3, 1.5] m, got {self.approach_distance}")
        if self.max_action_failures < 1:
            raise ConfigError(f"max_action_failures must be >= 1, got {self.max_action_failures}")

    def pipeline_config(self) -> PipelineConfig:
        return PipelineConfig(
            anchoring=AnchoringConfig(min_sightings=self.min_sightings), state=StateConfig(epsilon=self.epsilon)
        )

    def to_dict(self) -> dict[str, Any]:
        """Every field (the map's and the executive's too) and, for readers of the pipeline alone, the
        pipeline it builds."""
        return {**config_to_dict(self), PIPELINE_KEY: self.pipeline_config().to_dict()}

    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "agent config") -> AgentConfig:
        """Inverse of ``to_dict`` (also of the dicts of recordings made before it held ``map`` or
        ``executive``: those take the defaults, which are the values those runs had)."""
        return config_from_dict(AgentConfig, d, where, ignore=(PIPELINE_KEY,))
