import numpy as np
import pytest

from ogamus.core import ConfigError, GroundTruth, GTObject, Intrinsics, Observation, PluginError, Pose
from ogamus.core.types import Detection
from ogamus.perception import DETECTORS, NoisyGTDetector, detector_counts, measure_detector
from ogamus.perception.boxes import box_iou
from ogamus.perception.detectors import filter_detections, ground_truth_boxes, instance_boxes
from ogamus.perception.metrics import match_detections
from ogamus.perception.testing import (
    DetectorContract,
    calibration_observations,
    synthetic_observation,
    three_object_room,
)


@pytest.fixture(scope="module")
def frames() -> list[Observation]:
    return calibration_observations(400, seed=0)


def _gt_observation(mask: np.ndarray, objects: tuple[GTObject, ...], step: int = 0) -> Observation:
    h, w = mask.shape
    return Observation(step, 0.0, np.zeros((h, w, 3), np.uint8), np.ones((h, w), np.float32),
                       Intrinsics.from_fov(w, h, 90.0), Pose(0, 0, 1.5, 0, 0),
                       ground_truth=GroundTruth(mask.astype(np.int32), objects, frozenset()))


def _gt_object(mask_id: int, cls: str) -> GTObject:
    return GTObject(f"{cls}_{mask_id}", cls, mask_id, (0, 0, 0), (0, 0, 0), (0, 0, 0))


class TestEveryRegisteredDetector(DetectorContract):
    @pytest.fixture(autouse=True, params=DETECTORS.names())
    def _detector_name(self, request: pytest.FixtureRequest) -> None:
        self.name = request.param

    def make_detector(self):  # type: ignore[no-untyped-def]
        return DETECTORS.create(self.name)


def test_gt_boxes_are_tight_and_small_objects_are_dropped() -> None:
    mask = np.full((40, 50), -1, np.int32)
    mask[5:15, 10:30] = 3  # 200 px
    mask[20, 40] = 3  # a stray pixel of the same object widens its box
    mask[30:33, 0:4] = 7  # 12 px: below min_pixels
    obs = _gt_observation(mask, (_gt_object(3, "apple"), _gt_object(7, "mug")))
    found = DETECTORS.create("gt").detect(obs)
    assert found == [Detection("apple", 1.0, (10, 5, 41, 21), 3)]
    assert DETECTORS.create("gt", min_pixels=10).detect(obs)[1] == Detection("mug", 1.0, (0, 30, 4, 33), 7)
    assert instance_boxes(np.full((3, 3), -1, np.int32)) == {}


def test_unknown_mask_ids_are_an_error() -> None:
    mask = np.full((10, 10), 5, np.int32)
    with pytest.raises(PluginError, match=r"mask ids \[5\]"):
        ground_truth_boxes(GroundTruth(mask, (), frozenset()))


def test_gt_detector_finds_the_visible_objects_of_the_room() -> None:
    obs = synthetic_observation(three_object_room(), Pose(0.6, 0.0, 1.5, 0.0, 30.0))
    found = DETECTORS.create("gt").detect(obs)
    assert sorted(d.cls for d in found) == ["apple", "diningtable", "fridge"]
    assert all(d.mask_id is not None for d in found)


def test_noisy_gt_is_calibrated_to_the_papers_detector(frames: list[Observation]) -> None:
    precision, recall = measure_detector(DETECTORS.create("noisy-gt"), frames)
    assert precision == pytest.approx(0.51, abs=0.05)
    assert recall == pytest.approx(0.65, abs=0.05)
    assert measure_detector(DETECTORS.create("gt"), frames) == (1.0, 1.0)


def test_noisy_gt_follows_its_configuration(frames: list[Observation]) -> None:
    precision, recall = measure_detector(NoisyGTDetector(precision=0.8, recall=0.4, confusion=0.05), frames)
    assert precision == pytest.approx(0.8, abs=0.05)
    assert recall == pytest.approx(0.4, abs=0.05)


def test_noisy_gt_is_a_pure_function_of_the_observation_and_seed(frames: list[Observation]) -> None:
    detector = DETECTORS.create("noisy-gt", seed=3)
    sequence = [detector.detect(obs) for obs in frames[:30]]
    replayed_alone = DETECTORS.create("noisy-gt", seed=3).detect(frames[17])
    assert replayed_alone == sequence[17]
    other_seed = [DETECTORS.create("noisy-gt", seed=4).detect(obs) for obs in frames[:30]]
    assert other_seed != sequence


def test_noisy_gt_scores_are_informative(frames: list[Observation]) -> None:
    detector = DETECTORS.create("noisy-gt")
    hits: list[float] = []
    misses: list[float] = []
    for obs in frames[:200]:
        assert obs.ground_truth is not None
        truth = [(b.object.type, b.bbox) for b in ground_truth_boxes(obs.ground_truth)]
        for det in detector.detect(obs):
            correct = any(c == det.cls and box_iou(det.bbox, b) >= 0.5 for c, b in truth)
            (hits if correct else misses).append(det.score)
    assert np.mean(hits) > np.mean(misses) + 0.2


def test_noisy_gt_rejects_impossible_rates() -> None:
    with pytest.raises(ConfigError, match="confusion"):
        NoisyGTDetector(precision=0.51, recall=0.65, confusion=0.6)
    with pytest.raises(ConfigError, match="precision"):
        NoisyGTDetector(precision=0.0)
    with pytest.raises(ConfigError, match="seed"):
        NoisyGTDetector(seed=-1)
    with pytest.raises(PluginError, match="does not accept"):
        DETECTORS.create("noisy-gt", sharpness=2)


def test_matching_is_one_to_one_by_class_and_iou() -> None:
    truth = [("apple", (0, 0, 10, 10)), ("apple", (20, 0, 30, 10))]
    dets = [Detection("apple", 0.9, (0, 0, 10, 10)), Detection("apple", 0.8, (1, 0, 10, 10)),
            Detection("mug", 0.7, (20, 0, 30, 10)), Detection("apple", 0.6, (20, 0, 26, 10))]
    counts = match_detections(dets, truth)
    # the duplicate of the first apple finds it taken; the 6-px-wide box has IoU 0.6 with the second
    assert (counts.true_positives, counts.detections, counts.ground_truth) == (2, 4, 2)
    assert counts.precision == 0.5 and counts.recall == 1.0


def test_counts_need_ground_truth() -> None:
    obs = synthetic_observation(three_object_room(), Pose(0.6, 0.0, 1.5, 0.0, 30.0), with_ground_truth=False)
    with pytest.raises(PluginError, match="ground truth"):
        detector_counts(DETECTORS.create("gt"), [obs])


def test_filtering_drops_low_scores_and_overlaps_across_classes() -> None:
    apple = Detection("apple", 0.9, (0, 0, 10, 10))
    tomato = Detection("tomato", 0.5, (0, 0, 10, 9))  # IoU 0.9 with the apple: the weaker goes
    faint = Detection("mug", 0.2, (30, 30, 40, 40))
    beside = Detection("mug", 0.6, (5, 0, 15, 10))  # IoU 1/3: kept
    assert filter_detections([tomato, faint, apple, beside], 0.3, 0.8) == [apple, beside]
    assert filter_detections([tomato, faint, apple], 0.0, 1.0) == [tomato, faint, apple]


def test_instance_boxes_are_each_ids_tight_box_and_pixel_count() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        h, w = (int(v) for v in rng.integers(1, 40, size=2))
        mask = rng.integers(-1, int(rng.integers(1, 25)), size=(h, w)).astype(np.int32)
        want = {}
        for i in sorted(set(mask[mask >= 0].tolist())):
            ys, xs = np.nonzero(mask == i)
            want[i] = ((int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1), len(ys))
        got = instance_boxes(mask)
        assert got == want and list(got) == sorted(want)
