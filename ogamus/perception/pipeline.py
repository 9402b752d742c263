"""One perception step: detect, place, anchor, predict, threshold. The same code runs live and in replay.

``PerceptionPipeline.perceive(observation, belief)`` is a pure function of its arguments (and of the
pipeline's configuration): no state is kept between calls, and ``noisy-gt`` seeds its noise with the
step index, so a step replayed alone gives the same belief.

Order within a step:

1. ``detections = detector.detect(observation)`` (checked: boxes inside the image, scores in [0, 1]),
   then filtered as the reference agent does: scores below ``min_score`` (0.3) dropped, and of two
   boxes overlapping with IoU above ``nms_iou`` (0.8), whatever their classes, the lower-scoring one;
2. each detection placed in the map frame from its box and the depth (``geometry.localize``);
3. the effect of the last action resolved against the previous belief (``state.resolve_action_effect``),
   so the held object is known; the held object and a just-placed one are moved (``follow_manipulation``);
4. ``anchor`` the placed detections to the belief objects;
5. ``predictor.predict(observation, belief, objects)`` (checked: known ids, probabilities in [0, 1]), with
   the previous belief holding what the agent holds after the action: an object just put down is judged
   where it landed, in the very frame whose effect says where it was meant to go;
6. ``update_state``: thresholding with epsilon, memory, action effects, derived atoms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from ogamus.belief.anchoring import AnchoringConfig, anchor, follow_manipulation
from ogamus.belief.predictors import PREDICTORS, PredicatePredictor
from ogamus.belief.state import StateConfig, resolve_action_effect, update_state
from ogamus.core.config import config_from_dict, config_to_dict
from ogamus.core.errors import ConfigError, PluginError, guarded
from ogamus.core.types import Atom, Belief, Detection, ObjectBelief, Observation, Vec3
from ogamus.perception.boxes import box_inside_image
from ogamus.perception.detectors import DETECTORS, Detector, filter_detections
from ogamus.perception.geometry import GeometryConfig, localize_detections


@dataclass(frozen=True)
class PipelineConfig:
    """Everything that shapes a perception step; ``to_dict`` goes into the episode metadata."""

    detector: str = "gt"
    predictor: str = "gt"
    detector_args: Mapping[str, Any] = field(default_factory=dict)
    predictor_args: Mapping[str, Any] = field(default_factory=dict)
    min_score: float = 0.3  # detections scoring lower are not used (the reference's OBJ_SCORE_THRSH)
    nms_iou: float = 0.8  # of two boxes overlapping more, of any classes, the lower-scoring goes (IOU_THRSH)
    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    anchoring: AnchoringConfig = field(default_factory=AnchoringConfig)
    state: StateConfig = field(default_factory=StateConfig)

    def __post_init__(self) -> None:
        for name, value in (("detector", self.detector), ("predictor", self.predictor)):
            if not isinstance(value, str) or not value:
                raise ConfigError(f"{name} must be a registered name or 'module:attr', got {value!r}")
        if not (0.0 <= self.min_score <= 1.0 and 0.0 <= self.nms_iou <= 1.0):
            raise ConfigError(f"min_score and nms_iou must be in [0, 1], got {self.min_score} and {self.nms_iou}")
        # private copies, so a caller mutating its dict cannot change a built pipeline
        object.__setattr__(self, "detector_args", dict(self.detector_args))
        object.__setattr__(self, "predictor_args", dict(self.predictor_args))

    @staticmethod
    def with_epsilon(epsilon: float) -> PipelineConfig:
        return PipelineConfig(state=StateConfig(epsilon=epsilon))

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> PipelineConfig:
        """Inverse of ``to_dict``; missing keys take their defaults, unknown keys raise ``ConfigError``."""
        return config_from_dict(PipelineConfig, d, "pipeline config")

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)


@dataclass(frozen=True)
class Perception:
    """What one step of perception produced."""

    detections: tuple[Detection, ...]  # the detector's output after min_score / nms_iou filtering
    belief: Belief
    positions: tuple[Vec3 | None, ...] = ()  # map-frame point of each detection (None: no valid depth)


class PerceptionPipeline:
    def __init__(self, detector: Detector, predictor: PredicatePredictor, config: PipelineConfig | None = None) -> None:
        self.detector = detector
        self.predictor = predictor
        self.config = config or PipelineConfig()

    @staticmethod
    def from_names(
        detector: str = "gt",
        predictor: str = "gt",
        detector_args: Mapping[str, Any] | None = None,
        predictor_args: Mapping[str, Any] | None = None,
        config: PipelineConfig | None = None,
    ) -> PerceptionPipeline:
        """Build from registry names (or ``module:attr``); names and args override those in ``config``."""
        cfg = replace(
            config or PipelineConfig(), detector=detector, predictor=predictor,
            detector_args=dict(detector_args or {}), predictor_args=dict(predictor_args or {}),
        )
        return PerceptionPipeline.from_config(cfg)

    @staticmethod
    def from_config(config: PipelineConfig) -> PerceptionPipeline:
        return PerceptionPipeline(
            DETECTORS.create(config.detector, **config.detector_args),
            PREDICTORS.create(config.predictor, **config.predictor_args),
            config,
        )

    @property
    def requires_ground_truth(self) -> bool:
        return bool(self.detector.requires_ground_truth or self.predictor.requires_ground_truth)

    def step(self, observation: Observation, belief: Belief) -> Belief:
        return self.perceive(observation, belief).belief

    def perceive(self, observation: Observation, belief: Belief) -> Perception:
        cfg = self.config
        if observation.ground_truth is None and self.requires_ground_truth:
            needs = [f"{kind} {name!r}" for kind, name, plugin in (
                ("detector", cfg.detector, self.detector), ("predictor", cfg.predictor, self.predictor))
                if plugin.requires_ground_truth]
            raise PluginError(
                f"{' and '.join(needs)} need observation.ground_truth, but step {observation.step} has none "
                f"(a recording without /ground_truth, or a real robot); choose plug-ins that do not"
            )
        detections = self._detect(observation)
        places = localize_detections(observation, detections, cfg.geometry)
        effect = resolve_action_effect(observation, belief, cfg.state)
        moved = follow_manipulation(belief.objects, holding=effect.holding, placed=effect.placed,
                                    camera=observation.pose, config=cfg.anchoring)
        objects = anchor(
            detections, [p.position if p else None for p in places], [p.size if p else None for p in places],
            moved, observation.step, bounds=[p.bounds if p else None for p in places], config=cfg.anchoring,
            held=effect.holding, camera=observation.pose, intrinsics=observation.intrinsics,
            placed=None if effect.placed is None else effect.placed[0],
        )
        # the predictor judges the frame after the action: a just-put object rests on something again
        predictions = self._predict(observation, replace(belief, holding=effect.holding), objects)
        probabilities, state = update_state(belief, objects, predictions, effect, cfg.state,
                                            cfg.anchoring.min_sightings)
        holding = effect.holding if any(o.id == effect.holding for o in objects) else None
        new_belief = Belief(step=observation.step, objects=objects, probabilities=probabilities, state=state,
                            holding=holding, agent_pose=observation.pose)
        return Perception(detections, new_belief, tuple(p.position if p else None for p in places))

    def _detect(self, observation: Observation) -> tuple[Detection, ...]:
        found = guarded("detector", self.config.detector, observation.step, lambda: self.detector.detect(observation))
        width, height = observation.intrinsics.width, observation.intrinsics.height
        for d in found:
            if not isinstance(d, Detection):
                raise PluginError(f"detector {self.config.detector!r} returned {type(d).__name__}, expected Detection")
            if not box_inside_image(d.bbox, width, height):
                raise PluginError(
                    f"detector {self.config.detector!r} returned box {d.bbox} for {d.cls!r}, outside the "
                    f"{width}x{height} image or empty"
                )
            if not (math.isfinite(d.score) and 0.0 <= d.score <= 1.0):
                raise PluginError(f"detector {self.config.detector!r} returned score {d.score} outside [0, 1]")
        return tuple(filter_detections(found, self.config.min_score, self.config.nms_iou))

    def _predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        predictions = guarded("predictor", self.config.predictor, observation.step,
                              lambda: self.predictor.predict(observation, belief, objects))
        ids = {o.id for o in objects}
        for atom, p in predictions.items():
            if not isinstance(atom, Atom):
                raise PluginError(f"predictor {self.config.predictor!r} returned key {atom!r}, expected an Atom")
            unknown = [a for a in atom.args if a not in ids]
            if unknown:
                raise PluginError(
                    f"predictor {self.config.predictor!r} returned {atom} over unknown object(s) {unknown}; "
                    f"atoms must use the ids of the anchored objects"
                )
            if not (isinstance(p, int | float) and math.isfinite(p) and 0.0 <= p <= 1.0):
                raise PluginError(f"predictor {self.config.predictor!r} returned p={p!r} for {atom}, outside [0, 1]")
        return {atom: float(p) for atom, p in predictions.items()}
