"""Predicate predictors: ``predict(observation, belief, objects) -> {atom: probability}``, in ``PREDICTORS``.

Contract (what the state update does with the answer, see ``ogamus.belief.state``):

* ``belief`` is the previous belief, but for ``belief.holding``: what the agent holds after this frame's
  action (an object just put down is held no more); ``objects`` are the objects anchored in this frame.
  Atoms use the ids of ``objects``; probabilities are in [0, 1].
* Return a probability for every atom **you have evidence about at this step**. An atom you leave
  out keeps its previous value (the memory of objects out of view). To retract a believed atom,
  return it with a low probability.
* ``close_to`` and ``viewing`` are the exception: they are recomputed every step, and an absent one
  is false.
* ``holding``/``hand_free`` may be reported (the record keeps them), but the state tracks them from
  the effects of successful actions.

Implementations: ``gt`` (the simulator's ground truth translated to belief ids) and ``geometric``
(3-D relations of the estimated object boxes; ``open`` from ground truth until a learned predictor
exists). Predicates are produced only for plausible classes (``ogamus.core.classes``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from ogamus.belief.anchoring import is_large
from ogamus.belief.spatial import Bounds, bounds_of, depth_points, distance_to_bounds, share_inside
from ogamus.belief.vocabulary import (
    CLOSE_TO,
    HAND_FREE,
    INSIDE,
    ON,
    OPEN,
    RECOMPUTED,
    TRACKED,
    VIEWING,
    is_memory,
)
from ogamus.core.classes import CONTAINER, OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.config import with_overrides
from ogamus.core.errors import ConfigError, PluginError
from ogamus.core.registry import Registry
from ogamus.core.types import Atom, Belief, GroundTruth, GTObject, ObjectBelief, Observation


@runtime_checkable
class PredicatePredictor(Protocol):
    """Predicts atom probabilities over belief objects; see the module doc for the contract."""

    @property
    def requires_ground_truth(self) -> bool: ...

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        ...


PREDICTORS: Registry[PredicatePredictor] = Registry(
    "predictor", check=lambda obj: isinstance(obj, PredicatePredictor)
)


def match_ground_truth(
    objects: Sequence[ObjectBelief], ground_truth: GroundTruth, max_distance: float = 0.5
) -> dict[str, str]:
    """Belief id -> GT id: one-to-one, same class, greedy by increasing distance, at most ``max_distance``.

    The distance is from the belief position to the GT object's box (0 inside it): a belief position
    is a mean *surface* point, so for a fridge or a countertop it can be far from the box centre
    while lying on the object. Ties go to the nearer box centre, then to ids.
    """
    by_type: dict[str, list[GTObject]] = {}
    for gt in ground_truth.objects:
        by_type.setdefault(gt.type, []).append(gt)
    pairs: list[tuple[float, float, str, str]] = []
    for obj in objects:
        for gt in by_type.get(obj.cls, ()):
            d = distance_to_bounds(obj.position, (gt.aabb_min, gt.aabb_max))
            if d <= max_distance:
                pairs.append((d, math.dist(obj.position, gt.position), obj.id, gt.id))
    pairs.sort()
    matched: dict[str, str] = {}
    used: set[str] = set()
    for _, _, oid, gid in pairs:
        if oid not in matched and gid not in used:
            matched[oid] = gid
            used.add(gid)
    return matched


def believed_atoms(belief: Belief) -> set[Atom]:
    """Atoms the previous belief holds an opinion on (probabilities and state)."""
    return {a for a, _ in belief.probabilities} | set(belief.state)


def _require_ground_truth(observation: Observation, who: str) -> GroundTruth:
    if observation.ground_truth is None:
        raise PluginError(
            f"predictor {who!r} needs observation.ground_truth (the simulator's privileged channel); "
            f"step {observation.step} has none"
        )
    return observation.ground_truth


def _ground_truth_open(
    ground_truth: GroundTruth, objects: Sequence[ObjectBelief], matched: Mapping[str, str]
) -> dict[Atom, float]:
    """``open`` for the seen, matched openable objects: 1 or 0 from the GT."""
    true_open = {a.args[0] for a in ground_truth.atoms if a.predicate == OPEN and len(a.args) == 1}
    by_id = ground_truth.by_id()
    out: dict[Atom, float] = {}
    for obj in objects:
        gid = matched.get(obj.id)
        if obj.seen_now and gid is not None and obj.cls in OPENABLE and _openable(by_id[gid]):
            out[Atom(OPEN, (obj.id,))] = 1.0 if gid in true_open else 0.0
    return out


def _openable(gt: GTObject) -> bool:
    return gt.openable or gt.type in OPENABLE


@dataclass(frozen=True)
class GroundTruthPredictorConfig:
    """Settings of the ``gt`` predictor: a belief object stands for a GT object within ``match_distance`` (m)."""

    match_distance: float = 0.5

    def __post_init__(self) -> None:
        if not self.match_distance > 0.0:
            raise ConfigError(f"match_distance must be > 0, got {self.match_distance}")


@PREDICTORS.register("gt", config=GroundTruthPredictorConfig)
class GroundTruthPredictor:
    """Oracle: the simulator's atoms over GT ids, translated to the matched belief ids with p = 1.

    Belief objects are matched to GT objects by ``match_ground_truth`` (within ``match_distance``).
    An atom is reported when one of its objects is seen now (``close_to``, ``viewing``, ``holding``
    and ``hand_free`` always), so objects out of view keep what was last seen of them, as they would
    with a real predictor. Atoms the previous belief held over seen, matched objects that the ground
    truth no longer has are reported with p = 0, and so is ``open`` of a seen closed openable.
    """

    requires_ground_truth = True

    def __init__(self, config: GroundTruthPredictorConfig | None = None, **overrides: Any) -> None:
        self.config = with_overrides(GroundTruthPredictorConfig, config, overrides, "predictor 'gt'")
        self.match_distance = self.config.match_distance

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        gt = _require_ground_truth(observation, "gt")
        matched = match_ground_truth(objects, gt, self.match_distance)
        to_belief = {gid: oid for oid, gid in matched.items()}
        seen = {o.id for o in objects if o.seen_now}
        out: dict[Atom, float] = {}
        for atom in sorted(gt.atoms, key=Atom.order):
            if atom.predicate == HAND_FREE and not atom.args:
                out[atom] = 1.0
                continue
            if not all(arg in to_belief for arg in atom.args):
                continue
            translated = Atom(atom.predicate, tuple(to_belief[arg] for arg in atom.args))
            if atom.predicate in RECOMPUTED or atom.predicate in TRACKED or any(a in seen for a in translated.args):
                out[translated] = 1.0
        out.update({a: p for a, p in _ground_truth_open(gt, objects, matched).items() if a not in out})
        for atom in believed_atoms(belief):
            if (atom not in out and is_memory(atom.predicate) and atom.args
                    and all(arg in matched for arg in atom.args) and any(arg in seen for arg in atom.args)):
                out[atom] = 0.0
        return out


DEPTH_VIEW_STRIDE = 2  # every other row and column: a quarter of the pixels decide a share as well
DEPTH_VIEW_MARGIN = 0.05  # metres round an estimated box for its depth points
FLOOR_BAND = 0.05  # metres: depth points lower than this are floor


@dataclass(frozen=True)
class GeometricPredictorConfig:
    """Settings of the ``geometric`` predictor (metres, shares in [0, 1]); ``GeometricPredictor`` says what they do."""

    close_distance: float = 1.5
    support_tolerance: float = 0.06
    support_sink: float = 0.12
    footprint_tolerance: float = 0.05
    report_floor: float = 0.05
    match_distance: float = 0.5
    depth_view_share: float = 0.1
    depth_view_sightings: int = 3

    def __post_init__(self) -> None:
        if not self.close_distance > 0.0:
            raise ConfigError(f"close_distance must be > 0, got {self.close_distance}")
        if not (self.support_tolerance > 0.0 and self.footprint_tolerance > 0.0):
            raise ConfigError(
                f"tolerances must be > 0, got support {self.support_tolerance}, footprint {self.footprint_tolerance}"
            )
        if self.support_sink < 0.0:
            raise ConfigError(f"support_sink must be >= 0, got {self.support_sink}")
        if not 0.0 <= self.report_floor <= 1.0:
            raise ConfigError(f"report_floor must be in [0, 1], got {self.report_floor}")
        if not 0.0 <= self.depth_view_share <= 1.0:
            raise ConfigError(f"depth_view_share must be in [0, 1], got {self.depth_view_share}")
        if self.depth_view_sightings < 1:
            raise ConfigError(f"depth_view_sightings must be >= 1, got {self.depth_view_sightings}")


@PREDICTORS.register("geometric", config=GeometricPredictorConfig)
class GeometricPredictor:
    """Predicates from geometry alone (no learning, no privileged data except for ``open``).

    * ``close_to o``: 1 when the camera (``observation.pose``) is within ``close_distance`` (1.5 m) of
      the object's estimated position, else absent (false).
    * ``viewing o``: 1 when the object is detected in this frame (``seen_now``), or, for a large (not
      pickupable) object seen at least ``depth_view_sightings`` times and close_to, when at least
      ``depth_view_share`` of the frame's depth points (floor left out) lie in its estimated box: a
      detector misses furniture that fills the view at arm's length (a desk covering a fifth of the
      frame, undetected for 30 steps while the agent stood at it with the laptop to put there). 0: off.
    * ``on a r`` (``a`` pickupable, ``r`` a receptacle): the bottom of ``a``'s box at the top of
      ``r``'s, times ``a``'s x, y inside ``r``'s footprint (Gaussian in the distance outside it,
      ``footprint_tolerance``). The height term is 1 when ``a``'s bottom lies from ``support_sink``
      below ``r``'s top up to the top (an estimated furniture box often reaches above its surface,
      having taken in what stands on it), and falls off as a Gaussian (``support_tolerance``) beyond.
    * ``inside a r`` (``r`` a container): ``a``'s position inside ``r``'s box, soft in the distance
      outside it (``footprint_tolerance``), and ``a``'s top not above ``r``'s top.
    * One support per object: the candidates for ``a`` are ranked (by probability, then by the
      closest contact between ``a``'s bottom and the support's top) and each is scaled by the chance
      that none ranked above it holds (``p_i * prod_{j<i} (1 - p_j)``), so an apple on a plate on a
      table is on the plate, not on both.
    * ``open o``: **from the ground truth only** (matched as in ``gt``) until the learned predictor
      exists; nothing at all for ``open`` when the observation has no ground truth.

    Support atoms are evaluated for pairs with at least one object seen now; they are reported when
    ``p >= report_floor`` or when the previous belief had an opinion on them (so stale ones are
    retracted). The held object (``belief.holding``) is on nothing.
    """

    requires_ground_truth = False

    def __init__(self, config: GeometricPredictorConfig | None = None, **overrides: Any) -> None:
        self.config = cfg = with_overrides(GeometricPredictorConfig, config, overrides, "predictor 'geometric'")
        self.depth_view_share = cfg.depth_view_share
        self.depth_view_sightings = cfg.depth_view_sightings
        self.close_distance = cfg.close_distance
        self.support_tolerance = cfg.support_tolerance
        self.support_sink = cfg.support_sink
        self.footprint_tolerance = cfg.footprint_tolerance
        self.report_floor = cfg.report_floor
        self.match_distance = cfg.match_distance

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        out: dict[Atom, float] = {}
        camera = observation.pose.position
        for obj in objects:
            if math.dist(camera, obj.position) <= self.close_distance:
                out[Atom(CLOSE_TO, (obj.id,))] = 1.0
            if obj.seen_now:
                out[Atom(VIEWING, (obj.id,))] = 1.0
        out.update(self._viewing_by_depth(observation, objects, out))

        previous = believed_atoms(belief)
        receptacles = [r for r in objects if r.cls in RECEPTACLE]
        for item in objects:
            if item.cls not in PICKUPABLE or item.id == belief.holding:
                continue
            ranked: list[tuple[float, float, str, Atom]] = []  # (p, closeness of contact, receptacle, atom)
            for r in receptacles:
                if r.id == item.id or not (item.seen_now or r.seen_now):
                    continue
                gap = abs(bounds_of(item)[0][2] - bounds_of(r)[1][2])
                ranked.append((self._on(item, r), gap, r.id, Atom(ON, (item.id, r.id))))
                if r.cls in CONTAINER:
                    ranked.append((self._inside(item, r), 0.0, r.id, Atom(INSIDE, (item.id, r.id))))
            ranked.sort(key=lambda t: (-t[0], t[1], t[2], t[3]))
            none_above = 1.0
            for p_raw, _, _, atom in ranked:
                p = p_raw * none_above
                none_above *= 1.0 - p_raw
                if p >= self.report_floor or atom in previous:
                    out[atom] = p

        if observation.ground_truth is not None:
            matched = match_ground_truth(objects, observation.ground_truth, self.match_distance)
            out.update(_ground_truth_open(observation.ground_truth, objects, matched))
        return out

    def _viewing_by_depth(self, observation: Observation, objects: Sequence[ObjectBelief],
                          atoms: Mapping[Atom, float]) -> dict[Atom, float]:
        if self.depth_view_share <= 0.0:
            return {}
        candidates = [o for o in objects if is_large(o.cls) and not o.seen_now and o.bounds is not None
                      and o.sightings >= self.depth_view_sightings and Atom(CLOSE_TO, (o.id,)) in atoms]
        if not candidates:
            return {}
        points = depth_points(observation.depth, observation.intrinsics, observation.pose, DEPTH_VIEW_STRIDE)
        total = len(points)
        points = points[points[:, 2] > FLOOR_BAND]  # a box standing on the floor would take in the floor before it
        return {Atom(VIEWING, (o.id,)): 1.0 for o in candidates
                if share_inside(points, bounds_of(o), DEPTH_VIEW_MARGIN, total) >= self.depth_view_share}

    def _on(self, item: ObjectBelief, receptacle: ObjectBelief) -> float:
        item_box, support = bounds_of(item), bounds_of(receptacle)
        gap = item_box[0][2] - support[1][2]
        if -self.support_sink <= gap <= 0.0:
            p_height = 1.0
        else:
            p_height = _gauss(gap + self.support_sink if gap < 0.0 else gap, self.support_tolerance)
        return p_height * _gauss(_outside_xy(item.position, support), self.footprint_tolerance)

    def _inside(self, item: ObjectBelief, container: ObjectBelief) -> float:
        item_box, box = bounds_of(item), bounds_of(container)
        if item_box[1][2] > box[1][2] + self.support_tolerance:
            return 0.0
        return _gauss(distance_to_bounds(item.position, box), self.footprint_tolerance)


def _gauss(x: float, sigma: float) -> float:
    return math.exp(-0.5 * (x / sigma) ** 2)


def _outside_xy(point: tuple[float, float, float], box: Bounds) -> float:
    lo, hi = box
    dx = max(lo[0] - point[0], 0.0, point[0] - hi[0])
    dy = max(lo[1] - point[1], 0.0, point[1] - hi[1])
    return math.hypot(dx, dy)
