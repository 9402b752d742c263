import json
import subprocess
import sys

import pytest

from ogamus.core import Atom, Belief, ConfigError, Detection, Observation, PluginError, Pose, RegistryError
from ogamus.perception import PerceptionPipeline, PipelineConfig
from ogamus.perception.testing import synthetic_observation, three_object_room, without_ground_truth

VIEWS = [Pose(0.6, 0.0, 1.5, 0.0, 30.0), Pose(0.8, 0.3, 1.5, 40.0, 30.0), Pose(0.6, 0.0, 1.5, 180.0, 0.0),
         Pose(0.7, 0.1, 1.5, 10.0, 30.0)]


def _walk(pipeline: PerceptionPipeline) -> list[Belief]:
    beliefs, belief = [], Belief()
    for step, pose in enumerate(VIEWS):
        belief = pipeline.step(synthetic_observation(three_object_room(), pose, step=step), belief)
        beliefs.append(belief)
    return beliefs


@pytest.mark.parametrize("detector,predictor", [("gt", "gt"), ("noisy-gt", "geometric"), ("gt", "geometric")])
def test_perceive_is_pure(detector: str, predictor: str) -> None:
    first = _walk(PerceptionPipeline.from_names(detector, predictor))
    second = _walk(PerceptionPipeline.from_names(detector, predictor))
    assert first == second
    assert [b.to_dict() for b in first] == [b.to_dict() for b in second]
    # a step replayed alone, from the logged previous belief, gives the logged belief
    pipeline = PerceptionPipeline.from_names(detector, predictor)
    obs = synthetic_observation(three_object_room(), VIEWS[2], step=2)
    assert pipeline.step(obs, first[1]) == first[2]
    assert pipeline.step(obs, first[1]) == first[2]  # and again: no state kept between calls


def test_belief_carries_step_pose_and_json_round_trips() -> None:
    beliefs = _walk(PerceptionPipeline.from_names())
    last = beliefs[-1]
    assert last.step == len(VIEWS) - 1 and last.agent_pose == VIEWS[-1]
    assert Belief.from_dict(json.loads(json.dumps(last.to_dict()))) == last
    assert {o.cls for o in last.objects} == {"apple", "diningtable", "fridge"}
    assert Atom("on", ("apple_0", "diningtable_0")) in last.state


def test_perception_returns_the_detections_and_their_map_points() -> None:
    obs = synthetic_observation(three_object_room(), VIEWS[0])
    perception = PerceptionPipeline.from_names().perceive(obs, Belief())
    assert len(perception.positions) == len(perception.detections) == 3
    apple = next(p for d, p in zip(perception.detections, perception.positions, strict=True) if d.cls == "apple")
    assert apple is not None and apple == pytest.approx((1.75, 0.0, 0.8), abs=0.06)


def test_missing_ground_truth_is_a_clear_error_known_up_front() -> None:
    obs = without_ground_truth(synthetic_observation(three_object_room(), VIEWS[0]))
    gt = PerceptionPipeline.from_names("gt", "geometric")
    assert gt.requires_ground_truth
    with pytest.raises(PluginError, match=r"detector 'gt' need observation\.ground_truth"):
        gt.perceive(obs, Belief())
    assert not PerceptionPipeline(_NoDetector(), gt.predictor).requires_ground_truth
    belief = PerceptionPipeline(_NoDetector(), gt.predictor).step(obs, Belief())
    assert belief.objects == () and Atom("hand_free") in belief.state


def test_from_names_records_names_and_args() -> None:
    pipeline = PerceptionPipeline.from_names("noisy-gt", "geometric", detector_args={"seed": 7},
                                             predictor_args={"close_distance": 1.0},
                                             config=PipelineConfig.with_epsilon(0.2))
    assert pipeline.config.state.epsilon == 0.2
    record = pipeline.config.to_dict()
    assert record["detector"] == "noisy-gt" and record["detector_args"] == {"seed": 7}
    assert record["predictor_args"] == {"close_distance": 1.0}
    assert PipelineConfig.from_dict(json.loads(json.dumps(record))) == pipeline.config  # JSON round trip
    with pytest.raises(ConfigError, match="unknown key"):
        PipelineConfig.from_dict({"anchoring": {"merge_radius": 0.3}})
    assert pipeline.predictor.close_distance == 1.0  # type: ignore[attr-defined]
    with pytest.raises(RegistryError, match="unknown detector 'yolo'"):
        PerceptionPipeline.from_names("yolo")
    own = PerceptionPipeline.from_names(f"{__name__}:_NoDetector", "gt")
    assert isinstance(own.detector, _NoDetector)


class _NoDetector:
    requires_ground_truth = False

    def detect(self, observation: Observation) -> list[Detection]:
        return []


class _BadDetector(_NoDetector):
    def detect(self, observation: Observation) -> list[Detection]:
        return [Detection("apple", 0.5, (0, 0, 500, 10))]


class _BadPredictor:
    requires_ground_truth = False

    def __init__(self, answer: dict[Atom, float]) -> None:
        self.answer = answer

    def predict(self, observation: Observation, belief: Belief, objects: object) -> dict[Atom, float]:
        return self.answer


def test_plugins_breaking_their_protocol_are_reported() -> None:
    obs = synthetic_observation(three_object_room(), VIEWS[0])
    gt = PerceptionPipeline.from_names()
    with pytest.raises(PluginError, match="outside the 96x96 image"):
        PerceptionPipeline(_BadDetector(), gt.predictor).perceive(obs, Belief())
    with pytest.raises(PluginError, match="unknown object"):
        PerceptionPipeline(gt.detector, _BadPredictor({Atom("open", ("ghost_0",)): 1.0})).perceive(obs, Belief())
    with pytest.raises(PluginError, match="outside"):
        PerceptionPipeline(gt.detector, _BadPredictor({Atom("hand_free"): 1.5})).perceive(obs, Belief())


def test_core_modules_stay_light_at_import() -> None:
    code = (
        "import sys, ogamus.perception, ogamus.belief, ogamus.perception.testing\n"
        "heavy = [m for m in ('torch', 'pybullet', 'rerun', 'mcap', 'open3d', 'cv2') if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
