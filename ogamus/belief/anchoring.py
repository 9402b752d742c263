"""Anchoring: detections placed in the map frame become belief objects (symbols such as ``apple_0``).

Rules, in order, for one frame:

1. **Duplicates** in the frame (same class, positions within ``duplicate_distance``, 5 cm) are one
   sighting: the best-scoring one is kept, so a detector's double box does not create two symbols.
   The radius is well below ``merge_distance`` so that two apples side by side stay two.
2. **The held object** moves with the agent, so it is not anchored by position. When the agent holds
   ``held``, detections of its class within ``held_radius`` of the camera are that object: the
   nearest updates it (its position is *replaced*, not averaged), the others are dropped.
   **The just-placed object** (``placed``: put down by the action this frame answers) may have come to
   rest beside or below the point it was aimed at: it takes the nearest detection of its class within
   ``placed_reach`` of that point that no other symbol of its class is within ``merge_distance`` of (its
   position and box *replaced*, one sighting more). A bowl aimed at a dresser's edge fell onto the bed by
   it, 0.3 m lower; a new symbol there left the old one believed on the dresser, and the agent stopped.
3. **Truncated detections** (box touching the image border; needs ``camera`` and ``intrinsics``) show
   only part of their object, so the mean point of the box centre is biased toward the visible part
   and would drag positions, split objects and merge neighbours (stacked drawers, cabinets in a
   row). They neither move nor create objects; they only *refresh*
   an existing object of their class (``seen_now``, ``bbox``, ``last_seen``, score), so that a fridge
   filling the view while the agent opens it is still ``viewing``: the object whose projected box
   covers at least ``truncated_coverage`` of the detection box and whose position is within
   ``truncated_reach`` (large objects) or ``merge_distance * 2.5`` (pickupables) of the detection
   point, nearest first. A refresh at a later step confirms a once-seen object (two sightings) when
   it is the only symbol of its class, and counts no further. So an object gets its symbol only once
   it is seen whole: creating objects from truncated boxes (tried) multiplied the symbols of large
   furniture several times over. The one exception: a large class with no symbol yet gets one from a
   truncated box (a bed seen from beside it never fits the view), so at most one extra per class.
4. **Merging** (the paper's rule): a detection merges into an existing object of its class whose
   position is within ``merge_distance`` (0.20 m). Large objects (every class that is not
   pickupable: fridges, countertops, tables, cabinets ...) seen from different viewpoints yield
   mean points much farther apart than that, because the point lies on the visible surface; for
   them a detection also merges when its point lies inside the object's estimated box (grown by
   ``extent_margin`` horizontally, only ``extent_margin_z`` vertically, so stacked drawers stay
   apart), or the object's position lies inside the detection's box. Pickupables keep
   the strict 0.20 m rule, so two apples side by side stay two symbols. Each existing object takes at
   most one detection per frame: candidate pairs are assigned greedily by increasing distance.
5. A merge updates the running mean position, ``sightings + 1``, the best score, ``last_seen``,
   ``bbox`` and ``seen_now``. The box of a pickupable is the running mean of its sightings' boxes
   (background around a small object inflates single estimates). The footprint (x, y) of a large
   object is the union of its sightings', which grows as the agent sees more of it; its height
   range is the running mean, because one view sees the whole height and a single noisy box would
   otherwise lift its top surface for good.
6. **New objects** get ``f"{cls}_{n}"`` with ``n`` one more than the highest index in use for the
   class (0 for the first), in detection order, so ids are deterministic and never reused.

Objects are kept whether or not they are confirmed; ``confirmed`` selects those seen at least
``min_sightings`` times (2, as in the reference) for goal-relevant use. Symbols are never merged
with each other or deleted here: a large object first seen from two very different viewpoints can
keep two symbols.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ogamus.belief.spatial import (
    Bounds,
    bounds_of,
    centred_bounds,
    coverage,
    grow,
    inside_bounds,
    projected_box,
    size_of,
    translate,
)
from ogamus.core.classes import PICKUPABLE
from ogamus.core.errors import ConfigError
from ogamus.core.types import Box, Detection, Intrinsics, ObjectBelief, Pose, Vec3


@dataclass(frozen=True)
class AnchoringConfig:
    merge_distance: float = 0.20  # metres; the paper's same-object threshold
    duplicate_distance: float = 0.05  # metres; same-class detections of one frame this close are one
    min_sightings: int = 2  # sightings before an object counts for the goal (``confirmed``)
    extent_merge: bool = True  # large (non-pickupable) objects also merge by their estimated box
    extent_margin: float = 0.10  # metres added around a large object's box (horizontally) for that test
    extent_margin_z: float = 0.02  # ...and vertically: each view sees the whole height, and drawers stack
    truncated_coverage: float = 0.5  # share of a truncated box an object's projection must cover
    truncated_reach: float = 1.5  # metres: how far a truncated detection's point may be from a large object
    held_radius: float = 1.0  # metres from the camera within which the held object's class is the held object
    hold_offset: float = 0.5  # metres in front of the camera where an unseen held object is assumed
    placed_reach: float = 0.6  # metres from a Put's target point within which its object is looked for

    def __post_init__(self) -> None:
        if not self.merge_distance > 0.0:
            raise ConfigError(f"merge_distance must be > 0, got {self.merge_distance}")
        if self.min_sightings < 1:
            raise ConfigError(f"min_sightings must be >= 1, got {self.min_sightings}")
        if not 0.0 <= self.truncated_coverage <= 1.0:
            raise ConfigError(f"truncated_coverage must be in [0, 1], got {self.truncated_coverage}")
        lengths = {"duplicate_distance": self.duplicate_distance, "extent_margin": self.extent_margin,
                   "extent_margin_z": self.extent_margin_z,
                   "truncated_reach": self.truncated_reach, "held_radius": self.held_radius,
                   "hold_offset": self.hold_offset, "placed_reach": self.placed_reach}
        negative = {k: v for k, v in lengths.items() if v < 0.0}
        if negative:
            raise ConfigError(f"distances must be >= 0, got {negative}")


def confirmed(objects: Sequence[ObjectBelief], min_sightings: int = 2) -> tuple[ObjectBelief, ...]:
    """The objects seen at least ``min_sightings`` times (the ones a goal may use)."""
    return tuple(o for o in objects if o.sightings >= min_sightings)


def is_large(cls: str) -> bool:
    """Classes anchored by extent as well as by distance: everything that cannot be picked up."""
    return cls not in PICKUPABLE


def next_object_id(cls: str, objects: Sequence[ObjectBelief]) -> str:
    return f"{cls}_{_next_index(cls, objects)}"


def _next_index(cls: str, objects: Sequence[ObjectBelief]) -> int:
    pattern = re.compile(re.escape(cls) + r"_(\d+)")
    used = [int(m.group(1)) for o in objects if (m := pattern.fullmatch(o.id))]
    return max(used) + 1 if used else 0


def touches_border(box: Box, intrinsics: Intrinsics) -> bool:
    x0, y0, x1, y1 = box
    return x0 <= 0 or y0 <= 0 or x1 >= intrinsics.width or y1 >= intrinsics.height


def anchor(
    detections: Sequence[Detection],
    positions: Sequence[Vec3 | None],
    sizes: Sequence[Vec3 | None],
    objects: Sequence[ObjectBelief],
    step: int,
    *,
    bounds: Sequence[Bounds | None] | None = None,
    config: AnchoringConfig | None = None,
    held: str | None = None,
    camera: Pose | None = None,
    intrinsics: Intrinsics | None = None,
    placed: str | None = None,
) -> tuple[ObjectBelief, ...]:
    """The belief objects after one frame; see the module doc for the rules.

    ``positions[i]``/``sizes[i]`` (and optional ``bounds[i]``) belong to ``detections[i]``; a detection
    with no position (no valid depth) is not anchored. ``camera`` (the observation's pose) enables the
    held-object rule, ``camera`` with ``intrinsics`` the truncated-box rule, ``placed`` (the object a Put
    just set down, already moved to its target point) the just-placed rule. Existing objects keep
    their order, new ones follow. Every object comes back with ``seen_now``/``bbox`` for this frame.
    """
    cfg = config or AnchoringConfig()
    if not len(detections) == len(positions) == len(sizes) or (bounds is not None and len(bounds) != len(detections)):
        raise ValueError(
            f"one position, size (and bounds) per detection expected: {len(detections)} detections, "
            f"{len(positions)} positions, {len(sizes)} sizes, {None if bounds is None else len(bounds)} bounds"
        )
    result = [replace(o, seen_now=False, bbox=None) if (o.seen_now or o.bbox is not None) else o for o in objects]
    index = {o.id: k for k, o in enumerate(result)}

    candidates: list[_Candidate] = []
    for i, (det, pos) in enumerate(zip(detections, positions, strict=True)):
        if pos is None:
            continue
        box = bounds[i] if bounds is not None else None
        if box is None:
            box = centred_bounds(pos, sizes[i] or (0.0, 0.0, 0.0))
        candidates.append(_Candidate(i, det, pos, box))
    candidates = _suppress_duplicates(candidates, cfg.duplicate_distance)

    if held is not None and held in index and camera is not None:
        candidates = _update_held(result, index[held], candidates, camera, cfg, step)
    if placed is not None and placed in index and placed != held:
        candidates = _update_placed(result, index[placed], candidates, cfg, step)

    view = (camera, intrinsics) if camera is not None and intrinsics is not None else None
    truncated = {c.index for c in candidates if view is not None and touches_border(c.detection.bbox, view[1])}
    pairs: list[tuple[float, int, int]] = []
    for c_idx, cand in enumerate(candidates):
        for o_idx, obj in enumerate(result):
            if obj.cls != cand.detection.cls or obj.id == held:
                continue
            distance = math.dist(obj.position, cand.position)
            box = bounds_of(obj)
            if cand.index in truncated:
                assert view is not None  # truncation is only detected with a view
                reach = cfg.truncated_reach if is_large(obj.cls) else 2.5 * cfg.merge_distance
                # grown a little: a box estimated from one thin view can be flat, and project to a line
                shown = coverage(cand.detection.bbox, projected_box(grow(box, 0.05), *view))
                eligible = distance <= reach and shown >= cfg.truncated_coverage
            else:
                eligible = distance <= cfg.merge_distance or (
                    cfg.extent_merge and is_large(obj.cls) and (
                        inside_bounds(cand.position, box, cfg.extent_margin, cfg.extent_margin_z)
                        or inside_bounds(obj.position, cand.bounds, cfg.extent_margin, cfg.extent_margin_z)
                    )
                )
            if eligible:
                pairs.append((distance, c_idx, o_idx))
    pairs.sort()
    taken_candidates: set[int] = set()
    taken_objects: set[int] = set()
    for _, c_idx, o_idx in pairs:
        if c_idx in taken_candidates or o_idx in taken_objects:
            continue
        taken_candidates.add(c_idx)
        taken_objects.add(o_idx)
        cand = candidates[c_idx]
        if cand.index in truncated:
            # the only symbol of its class: a partial view again confirms it (a bed never seen whole);
            # among several, a partial view may be any of them, and confirming would keep false ones
            alone = sum(o.cls == result[o_idx].cls for o in result) == 1
            result[o_idx] = _refresh(result[o_idx], cand, step, confirm=alone)
        else:
            result[o_idx] = _merge(result[o_idx], cand, step)

    for c_idx, cand in enumerate(candidates):
        if c_idx in taken_candidates:
            continue
        det = cand.detection
        if cand.index in truncated and (not is_large(det.cls) or any(o.cls == det.cls for o in result)):
            continue  # a class never seen whole still gets one symbol (a bed seen from beside it fills the view)
        result.append(ObjectBelief(
            id=next_object_id(det.cls, result), cls=det.cls, position=cand.position, size=size_of(cand.bounds),
            sightings=1, score=det.score, first_seen=step, last_seen=step, bbox=det.bbox, seen_now=True,
            bounds=cand.bounds,
        ))
    return tuple(result)


def follow_manipulation(
    objects: Sequence[ObjectBelief],
    *,
    holding: str | None,
    placed: tuple[str, Vec3] | None,
    camera: Pose,
    config: AnchoringConfig | None = None,
) -> tuple[ObjectBelief, ...]:
    """Move manipulated objects before anchoring: the held one to ``hold_offset`` in front of the camera,
    a just-placed one onto its target point (resting on it: its box's bottom at the point's height).

    The running mean of a placed object then starts from the target point, which is where the
    simulator put it; earlier sightings at its old place no longer pull it back.
    """
    cfg = config or AnchoringConfig()
    moved: list[ObjectBelief] = []
    for obj in objects:
        if obj.id == holding:
            forward = camera.forward()
            target = (camera.x + cfg.hold_offset * float(forward[0]), camera.y + cfg.hold_offset * float(forward[1]),
                      camera.z + cfg.hold_offset * float(forward[2]))
            moved.append(_move_to(obj, target, resting=False))
        elif placed is not None and obj.id == placed[0]:
            moved.append(_move_to(obj, placed[1], resting=True))
        else:
            moved.append(obj)
    return tuple(moved)


@dataclass(frozen=True)
class _Candidate:
    index: int  # into the frame's detections
    detection: Detection
    position: Vec3
    bounds: Bounds


def _suppress_duplicates(candidates: list[_Candidate], radius: float) -> list[_Candidate]:
    kept: list[_Candidate] = []
    for cand in sorted(candidates, key=lambda c: (-c.detection.score, c.index)):
        if not any(k.detection.cls == cand.detection.cls and math.dist(k.position, cand.position) <= radius
                   for k in kept):
            kept.append(cand)
    return sorted(kept, key=lambda c: c.index)


def _update_held(
    result: list[ObjectBelief], held_idx: int, candidates: list[_Candidate], camera: Pose, cfg: AnchoringConfig,
    step: int,
) -> list[_Candidate]:
    held_obj = result[held_idx]
    near = [c for c in candidates
            if c.detection.cls == held_obj.cls and math.dist(c.position, camera.position) <= cfg.held_radius]
    if not near:
        return candidates
    best = min(near, key=lambda c: (math.dist(c.position, camera.position), c.index))
    result[held_idx] = _moved_to(held_obj, best, step, held_obj.sightings)
    dropped = {c.index for c in near}
    return [c for c in candidates if c.index not in dropped]


def _update_placed(result: list[ObjectBelief], placed_idx: int, candidates: list[_Candidate], cfg: AnchoringConfig,
                   step: int) -> list[_Candidate]:
    placed = result[placed_idx]
    others = [o for k, o in enumerate(result) if k != placed_idx and o.cls == placed.cls]
    near = [c for c in candidates
            if c.detection.cls == placed.cls and math.dist(c.position, placed.position) <= cfg.placed_reach
            and not any(math.dist(c.position, o.position) <= cfg.merge_distance for o in others)]
    if not near:
        return candidates
    best = min(near, key=lambda c: (math.dist(c.position, placed.position), c.index))
    result[placed_idx] = _moved_to(placed, best, step, placed.sightings + 1)
    return [c for c in candidates if c.index != best.index]


def _moved_to(obj: ObjectBelief, cand: _Candidate, step: int, sightings: int) -> ObjectBelief:
    """``obj`` where ``cand`` saw it: position and box replaced, not averaged (it was moved)."""
    return replace(obj, position=cand.position, bounds=cand.bounds, size=size_of(cand.bounds), sightings=sightings,
                   last_seen=step, bbox=cand.detection.bbox, seen_now=True,
                   score=max(obj.score, cand.detection.score))


def _refresh(obj: ObjectBelief, cand: _Candidate, step: int, confirm: bool) -> ObjectBelief:
    # seen again at a later step, if only in part: enough to confirm it (when asked), not to move it
    sightings = max(obj.sightings, 2) if confirm and step > obj.last_seen else obj.sightings
    return replace(obj, score=max(obj.score, cand.detection.score), last_seen=step, bbox=cand.detection.bbox,
                   seen_now=True, sightings=sightings)


def _merge(obj: ObjectBelief, cand: _Candidate, step: int) -> ObjectBelief:
    n = obj.sightings
    position = _mean(obj.position, cand.position, n)
    old = bounds_of(obj)
    if is_large(obj.cls):  # footprint: union; height: mean, since one view sees the whole height anyway
        lo, hi = cand.bounds
        box: Bounds = (
            (min(old[0][0], lo[0]), min(old[0][1], lo[1]), (old[0][2] * n + lo[2]) / (n + 1)),
            (max(old[1][0], hi[0]), max(old[1][1], hi[1]), (old[1][2] * n + hi[2]) / (n + 1)),
        )
    else:
        box = (_mean(old[0], cand.bounds[0], n), _mean(old[1], cand.bounds[1], n))
    return replace(
        obj, position=position, bounds=box, size=size_of(box), sightings=n + 1,
        score=max(obj.score, cand.detection.score), last_seen=step, bbox=cand.detection.bbox, seen_now=True,
    )


def _mean(old: Vec3, new: Vec3, n: int) -> Vec3:
    return ((old[0] * n + new[0]) / (n + 1), (old[1] * n + new[1]) / (n + 1), (old[2] * n + new[2]) / (n + 1))


def _move_to(obj: ObjectBelief, point: Vec3, *, resting: bool) -> ObjectBelief:
    box = bounds_of(obj)
    if resting:  # the point is on the supporting surface: the object's bottom goes there
        centre = ((box[0][0] + box[1][0]) / 2.0, (box[0][1] + box[1][1]) / 2.0)
        offset = (point[0] - centre[0], point[1] - centre[1], point[2] - box[0][2])
        new_box = translate(box, offset)
        position = (point[0], point[1], (new_box[0][2] + new_box[1][2]) / 2.0)
    else:
        offset = (point[0] - obj.position[0], point[1] - obj.position[1], point[2] - obj.position[2])
        new_box = translate(box, offset)
        position = point
    return replace(obj, position=position, bounds=new_box)
