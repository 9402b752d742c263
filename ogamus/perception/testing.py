"""Test support for perception plug-ins: synthetic RGB-D frames with ground truth, and conformance suites.

* ``render`` ray-casts axis-aligned boxes (and an optional room shell) into a planar depth image and
  an instance mask, exactly, for any pose; ``synthetic_observation`` wraps that into an
  ``Observation`` with a ``GroundTruth`` (on/inside/open/close_to/viewing/hand_free atoms).
* ``three_object_room`` is the small scene most tests use: a dining table, an apple on it, a fridge.
* ``DetectorContract`` / ``PredictorContract`` are mixins in the style of ``dm_env.test_utils``: a test
  class inherits one and defines ``make_detector`` (or ``make_predictor``); every plug-in, ours or a
  user's, must pass them.

Only numpy and ogamus are imported, so the module is cheap; nothing here runs at import.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ogamus.belief.predictors import PredicatePredictor
from ogamus.belief.spatial import pixel_rays
from ogamus.core.classes import CONTAINER, OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.errors import PluginError
from ogamus.core.types import (
    Action,
    ActionResult,
    Atom,
    Belief,
    Detection,
    GroundTruth,
    GTObject,
    Intrinsics,
    Observation,
    Pose,
    Vec3,
    quantize_depth,
)
from ogamus.perception.boxes import box_inside_image
from ogamus.perception.detectors import Detector, detection_sort_key
from ogamus.perception.pipeline import PerceptionPipeline

Room = tuple[Vec3, Vec3]

CAMERA_HEIGHT = 1.5
DEFAULT_ROOM: Room = ((-1.0, -2.0, 0.0), (4.0, 3.0, 2.5))


@dataclass(frozen=True)
class SyntheticObject:
    id: str
    type: str
    aabb_min: Vec3
    aabb_max: Vec3
    parent: str | None = None
    inside: bool = False
    is_open: bool | None = None  # None: not openable

    @property
    def centre(self) -> Vec3:
        lo, hi = self.aabb_min, self.aabb_max
        return ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0)


def three_object_room() -> tuple[SyntheticObject, ...]:
    """A dining table (0.75 m high) with an apple on it, and a closed fridge to its left."""
    return (
        SyntheticObject("diningtable_a", "diningtable", (1.5, -0.4, 0.0), (2.3, 0.4, 0.75)),
        SyntheticObject("apple_a", "apple", (1.75, -0.05, 0.75), (1.85, 0.05, 0.85), parent="diningtable_a"),
        SyntheticObject("fridge_a", "fridge", (2.0, 1.0, 0.0), (2.7, 1.7, 1.8), is_open=False),
    )


def render(
    objects: Sequence[SyntheticObject], pose: Pose, intrinsics: Intrinsics, room: Room | None = DEFAULT_ROOM
) -> tuple[NDArray[np.float32], NDArray[np.int32]]:
    """Planar depth (quantised to mm like the simulator's) and instance mask (index into ``objects``, -1 none).

    The room shell (floor, walls, ceiling) is the inside of ``room``; without one, pixels that hit no
    object have depth 0 (invalid).
    """
    vs, us = np.mgrid[0:intrinsics.height, 0:intrinsics.width]
    rays_cam = pixel_rays(intrinsics, us.ravel(), vs.ravel())  # z = 1: the ray parameter is planar depth
    directions = pose.rotation() @ rays_cam.T  # 3 x P: reductions over the short axis stay fast
    origin = np.asarray(pose.position)[:, None]
    safe = np.where(np.abs(directions) < 1e-12, 1e-12, directions)
    count = directions.shape[1]
    depth: NDArray[np.float64] = np.full(count, np.inf)
    mask = np.full(count, -1, dtype=np.int32)
    if room is not None:
        far = (np.where(safe > 0, np.asarray(room[1])[:, None], np.asarray(room[0])[:, None]) - origin) / safe
        depth = np.asarray(far.min(axis=0), dtype=np.float64)
    for index, obj in enumerate(objects):
        t1 = (np.asarray(obj.aabb_min)[:, None] - origin) / safe
        t2 = (np.asarray(obj.aabb_max)[:, None] - origin) / safe
        near = np.minimum(t1, t2).max(axis=0)
        exit_ = np.maximum(t1, t2).min(axis=0)
        hit = (exit_ >= near) & (near > 0.0) & (near < depth)
        depth = np.where(hit, near, depth)
        mask = np.where(hit, index, mask)
    image = np.where(np.isfinite(depth), depth, 0.0).reshape(intrinsics.height, intrinsics.width)
    return quantize_depth(image), mask.reshape(intrinsics.height, intrinsics.width)


def synthetic_observation(
    objects: Sequence[SyntheticObject],
    pose: Pose,
    *,
    step: int = 0,
    intrinsics: Intrinsics | None = None,
    room: Room | None = DEFAULT_ROOM,
    last_action: Action | None = None,
    last_result: ActionResult | None = None,
    held: str | None = None,
    with_ground_truth: bool = True,
    close_distance: float = 1.5,
) -> Observation:
    """One frame of ``objects`` seen from ``pose``; mask id of object ``k`` is ``k``. ``held`` is not rendered."""
    k = intrinsics or Intrinsics.from_fov(96, 96, 90.0)
    visible_objects = [o for o in objects if o.id != held]
    depth, index_mask = render(visible_objects, pose, k, room)
    mask_ids = {o.id: n for n, o in enumerate(objects)}
    remap = np.array([mask_ids[o.id] for o in visible_objects] + [-1], dtype=np.int32)
    mask = remap[index_mask]  # -1 indexes the trailing -1
    pixels = np.bincount(mask[mask >= 0].ravel(), minlength=len(objects))
    gt_objects = []
    atoms: set[Atom] = set()
    for n, o in enumerate(objects):
        distance = math.hypot(o.centre[0] - pose.x, o.centre[1] - pose.y)
        gt_objects.append(GTObject(
            id=o.id, type=o.type, mask_id=n, position=o.centre, aabb_min=o.aabb_min, aabb_max=o.aabb_max,
            openable=o.is_open is not None, is_open=o.is_open, openness=1.0 if o.is_open else 0.0,
            pickupable=o.type in PICKUPABLE, receptacle=o.type in RECEPTACLE, parent=o.parent, inside=o.inside,
            held=o.id == held, visible_pixels=int(pixels[n]), distance=distance,
        ))
        if o.parent is not None and o.id != held:
            atoms.add(Atom("inside" if o.inside else "on", (o.id, o.parent)))
        if o.is_open:
            atoms.add(Atom("open", (o.id,)))
        if pixels[n] > 0:
            atoms.add(Atom("viewing", (o.id,)))
        if distance <= close_distance:
            atoms.add(Atom("close_to", (o.id,)))
    atoms.add(Atom("holding", (held,)) if held is not None else Atom("hand_free"))
    rgb = _colour(mask)
    gt = GroundTruth(mask, tuple(gt_objects), frozenset(atoms)) if with_ground_truth else None
    return Observation(step=step, time=0.1 * step, rgb=rgb, depth=depth, intrinsics=k, pose=pose,
                       last_action=last_action, last_result=last_result, ground_truth=gt)


def without_ground_truth(observation: Observation) -> Observation:
    return replace(observation, ground_truth=None)


def _colour(mask: NDArray[np.int32]) -> NDArray[np.uint8]:
    palette = ((np.arange(256)[:, None] * np.array([97, 57, 31])) % 200 + 40).astype(np.uint8)
    rgb: NDArray[np.uint8] = palette[np.where(mask >= 0, mask % 256, 255)]
    rgb[mask < 0] = 90
    return rgb


def room_views(count: int, seed: int = 0, room: Room = DEFAULT_ROOM) -> list[Pose]:
    """Deterministic random camera poses inside ``room`` (0.3 m from the walls), at camera height."""
    rng = np.random.default_rng(seed)
    (x0, y0, _), (x1, y1, _) = room
    return [
        Pose(float(rng.uniform(x0 + 0.3, x1 - 0.3)), float(rng.uniform(y0 + 0.3, y1 - 0.3)), CAMERA_HEIGHT,
             float(rng.uniform(-180.0, 180.0)), float(rng.choice([0.0, 30.0, 30.0, 60.0])))
        for _ in range(count)
    ]


def furnished_room() -> tuple[SyntheticObject, ...]:
    """A busier room for detector calibration: ten objects of eight classes along the walls and a table."""
    return (
        *three_object_room(),
        SyntheticObject("countertop_a", "countertop", (-0.9, 2.3, 0.0), (2.0, 2.9, 0.9)),
        SyntheticObject("mug_a", "mug", (0.2, 2.4, 0.9), (0.3, 2.5, 1.0), parent="countertop_a"),
        SyntheticObject("tomato_a", "tomato", (1.0, 2.5, 0.9), (1.08, 2.58, 0.98), parent="countertop_a"),
        SyntheticObject("sofa_a", "sofa", (-0.9, -1.9, 0.0), (1.0, -1.1, 0.8)),
        SyntheticObject("book_a", "book", (0.0, -1.6, 0.8), (0.25, -1.4, 0.84), parent="sofa_a"),
        SyntheticObject("cabinet_a", "cabinet", (3.4, -1.5, 0.0), (3.95, -0.5, 0.9), is_open=False),
        SyntheticObject("apple_b", "apple", (2.1, 0.2, 0.75), (2.2, 0.3, 0.85), parent="diningtable_a"),
    )


def calibration_observations(count: int = 200, seed: int = 0, size: int = 128) -> list[Observation]:
    """``count`` frames of ``furnished_room`` from random views (steps 0..count-1), for detector metrics."""
    k = Intrinsics.from_fov(size, size, 90.0)
    objects = furnished_room()
    views = room_views(count, seed)
    return [synthetic_observation(objects, pose, step=n, intrinsics=k) for n, pose in enumerate(views)]


# --------------------------------------------------------------------------- conformance suites


def contract_observations() -> list[Observation]:
    """A few frames of the three-object room, including an empty view and a frame with no objects at all."""
    objects = three_object_room()
    looking_at_table = Pose(0.6, 0.0, CAMERA_HEIGHT, 0.0, 30.0)
    return [
        synthetic_observation(objects, looking_at_table, step=0),
        synthetic_observation(objects, Pose(0.8, 0.3, CAMERA_HEIGHT, 40.0, 30.0), step=1),
        synthetic_observation(objects, Pose(0.6, 0.0, CAMERA_HEIGHT, 180.0, 0.0), step=2),  # facing away
        synthetic_observation((), looking_at_table, step=3),  # empty scene
    ]


class DetectorContract:
    """Mixin: define ``make_detector(self) -> Detector``; pytest collects the ``test_*`` methods."""

    def make_detector(self) -> Detector:
        raise NotImplementedError("a DetectorContract test class must define make_detector()")

    def test_follows_the_protocol(self) -> None:
        detector = self.make_detector()
        assert isinstance(detector, Detector), f"{type(detector).__name__} lacks detect/requires_ground_truth"
        assert isinstance(detector.requires_ground_truth, bool)

    def test_is_deterministic(self) -> None:
        for obs in contract_observations():
            first, second = self.make_detector().detect(obs), self.make_detector().detect(obs)
            assert first == second, f"step {obs.step}: two calls gave different detections"
            again = self.make_detector().detect(obs)
            assert again == first

    def test_outputs_valid_sorted_detections(self) -> None:
        for obs in contract_observations():
            found = self.make_detector().detect(obs)
            assert isinstance(found, list), f"detect must return a list, got {type(found).__name__}"
            for d in found:
                assert isinstance(d, Detection), f"got {type(d).__name__}, expected Detection"
                assert isinstance(d.cls, str) and d.cls, f"empty class name in {d}"
                assert box_inside_image(d.bbox, obs.intrinsics.width, obs.intrinsics.height), f"bad box {d.bbox}"
                assert all(isinstance(v, int) for v in d.bbox), f"box coordinates must be int, got {d.bbox}"
                assert 0.0 <= d.score <= 1.0 and math.isfinite(d.score), f"score {d.score} outside [0, 1]"
            assert found == sorted(found, key=detection_sort_key), f"step {obs.step}: not in detection_sort_key order"

    def test_works_on_an_empty_scene(self) -> None:
        empty = contract_observations()[-1]
        found = self.make_detector().detect(empty)
        assert isinstance(found, list)

    def test_requires_ground_truth_is_honest(self) -> None:
        detector = self.make_detector()
        obs = without_ground_truth(contract_observations()[0])
        if detector.requires_ground_truth:
            try:
                detector.detect(obs)
            except PluginError:
                return
            raise AssertionError("requires_ground_truth is True but detect() ran without ground truth")
        assert isinstance(detector.detect(obs), list)


def contract_beliefs() -> list[tuple[Observation, Belief, Belief]]:
    """``(observation, previous belief, belief after it)`` triples from a short gt-perceived walk."""
    pipeline = PerceptionPipeline.from_names("gt", "gt")
    triples = []
    belief = Belief()
    for obs in contract_observations():
        new = pipeline.step(obs, belief)
        triples.append((obs, belief, new))
        belief = new
    return triples


class PredictorContract:
    """Mixin: define ``make_predictor(self) -> PredicatePredictor``; pytest collects the ``test_*`` methods."""

    def make_predictor(self) -> PredicatePredictor:
        raise NotImplementedError("a PredictorContract test class must define make_predictor()")

    def test_follows_the_protocol(self) -> None:
        predictor = self.make_predictor()
        name = type(predictor).__name__
        assert isinstance(predictor, PredicatePredictor), f"{name} lacks predict/requires_ground_truth"
        assert isinstance(predictor.requires_ground_truth, bool)

    def test_is_deterministic(self) -> None:
        for obs, previous, new in contract_beliefs():
            first = self.make_predictor().predict(obs, previous, new.objects)
            second = self.make_predictor().predict(obs, previous, new.objects)
            assert first == second, f"step {obs.step}: two calls gave different predictions"

    def test_outputs_probabilities_over_known_objects(self) -> None:
        for obs, previous, new in contract_beliefs():
            out = self.make_predictor().predict(obs, previous, new.objects)
            assert isinstance(out, dict), f"predict must return a dict, got {type(out).__name__}"
            classes = {o.id: o.cls for o in new.objects}
            for atom, p in out.items():
                assert isinstance(atom, Atom), f"key {atom!r} is not an Atom"
                assert all(a in classes for a in atom.args), f"{atom} names an unknown object"
                assert isinstance(p, float) and 0.0 <= p <= 1.0, f"{atom}: p={p!r} outside [0, 1]"
                if atom.predicate == "open":
                    assert classes[atom.args[0]] in OPENABLE, f"{atom}: not an openable class"
                if atom.predicate in ("on", "inside"):
                    assert classes[atom.args[1]] in RECEPTACLE, f"{atom}: the second object is not a receptacle"
                if atom.predicate == "inside":
                    assert classes[atom.args[1]] in CONTAINER, f"{atom}: the second object is not a container"

    def test_works_on_an_empty_scene(self) -> None:
        obs = contract_observations()[-1]
        out = self.make_predictor().predict(obs, Belief(), ())
        assert isinstance(out, dict)
        assert all(not atom.args for atom in out), f"atoms over objects in an empty belief: {sorted(out)}"

    def test_requires_ground_truth_is_honest(self) -> None:
        predictor = self.make_predictor()
        obs, previous, new = contract_beliefs()[0]
        obs = without_ground_truth(obs)
        if predictor.requires_ground_truth:
            try:
                predictor.predict(obs, previous, new.objects)
            except PluginError:
                return
            raise AssertionError("requires_ground_truth is True but predict() ran without ground truth")
        assert isinstance(predictor.predict(obs, previous, new.objects), dict)
