"""The action compiler: an abstract action of the plan (or an inspection while exploring) becomes a
``Routine``: where to stand, what to face, which manipulation to do there and where to aim it."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ogamus.agent.config import ExecutiveConfig
from ogamus.agent.ledger import FailureLedger, Point
from ogamus.agent.routines import Routine, RoutineKind, primitive_of
from ogamus.belief.spatial import distance_to_bounds, inside_bounds
from ogamus.belief.vocabulary import SUPPORT
from ogamus.core.classes import OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.types import Action, ActionKind, Atom, Belief, ObjectBelief, Vec3
from ogamus.mapping import NavigationGoal, OccupancyMap, reachable_mask
from ogamus.planning import PlanStep

DEFAULTS = ExecutiveConfig()
# standing points round an object, metres from its centre: within close_to's 1.5 m of it
VIEWPOINT_DISTANCES = (0.75, 1.0, 1.25)


class ActionCompiler:
    def __init__(self, config: ExecutiveConfig, approach_distance: float, grid: OccupancyMap,
                 ledger: FailureLedger) -> None:
        self.config = config
        self.approach_distance = approach_distance
        self.grid = grid
        self.ledger = ledger

    def compile(self, step: PlanStep, belief: Belief, *, standing_at: Point, camera_height: float,
                approach_ended: tuple[str, int] | None, exploring: bool = False) -> Routine:
        """Abstract action -> low-level routine. The last argument names the object acted on; ``exploring``:
        furniture looked at (or into) for a missing goal object, not a step of the plan;
        ``approach_ended``: (object, step) where the plan's last approach ended."""
        label = str(step)
        if step.name == "stop":
            return Routine(label, step, RoutineKind.STOP)
        target_id = step.args[-1] if step.args else None
        try:
            target = belief.object(target_id) if target_id else None
        except KeyError:
            target = None
        if target is None:
            return Routine(label, step, RoutineKind.PRIMITIVE)  # nothing to do in the world: effects are symbolic
        # a small thing is approached nearer, to be detected; once that failed (no path into the small disk
        # round a phone in a counter's corner), from as far as close_to allows. Inspections too: a bowl, a cup
        # seen in the middle of a dining table are already detected, and no stand lies within the small disk
        radius = approach_radius(target, camera_height, self.approach_distance, exploring, self.config,
                                 small=not exploring and target.id not in self.ledger.failed_from)
        goal = NavigationGoal(target.position[0], target.position[1], radius, face=target.position)
        # after a failure or an arrival without the object in view, try from another side: what hid the object
        # or kept it out of reach may not be there
        viewpoint = self.other_viewpoint(target, standing_at) if target.id in self.ledger.avoid_from else None
        if viewpoint is not None:
            goal = NavigationGoal(viewpoint[0], viewpoint[1], self.config.viewpoint_radius, face=target.position)
        primitive = primitive_of(step.name)
        if primitive is not None:
            # to Open or Close where the plan's approach to the object has just ended, with close_to and
            # viewing, is near enough: a fresh approach to the estimate of a moment later, into a disk 0.5 m
            # round a box on the floor, found no path and gave the box up. Only then: acting at once on a
            # thing just seen from afar (two sightings, close_to already) closed "already closed" drawers
            # taken for cabinets, and opening at once in the exploration's inspections measured worse for `on`.
            # PickUp and Put keep their approach: a Put from where the last one left the agent, beside a
            # burner, found "no free space" there
            near = {Atom("close_to", (target.id,)), Atom("viewing", (target.id,))}
            there = (primitive in (ActionKind.OPEN, ActionKind.CLOSE) and viewpoint is None
                     and approach_ended == (target.id, belief.step) and near <= belief.state)
            return Routine(label, step, RoutineKind.PRIMITIVE, goal=goal, target_id=target.id,
                           primitive=Action(primitive, target.position, target.id),  # aimed when used
                           viewpoint=viewpoint is not None, faced=there)
        return Routine(label, step, RoutineKind.NAVIGATE, goal=goal, target_id=target.id,
                       viewpoint=viewpoint is not None)

    def other_viewpoint(self, target: ObjectBelief, standing_at: Point) -> Point | None:
        """A free, mapped standing point near ``target`` that the agent can reach on the map, seen from a
        bearing at least 60 degrees away from the one of ``ledger.avoid_from``, the nearest such point to the
        agent; failing that (a shelf against a wall has one open side), a point on the same side at least
        0.25 m farther from the target, the farthest first: a bowl on a shelf's lowest board was hidden by the
        board above from 0.5 m and in view from 1.25 m. None when the map has neither. (A point in a pocket
        between a sofa and two side tables, free but cut off by the agent's inflation, was chosen again and
        again, and found no path each time: hence reachable ones only.)"""
        tx, ty = target.position[0], target.position[1]
        fx, fy = self.ledger.avoid_from[target.id]
        failed_bearing = math.atan2(fy - ty, fx - tx)
        failed_distance = math.hypot(fx - tx, fy - ty)
        free = self.grid.free_mask() & self.grid.traversable(unknown_is_free=False)
        here = self.grid.world_to_cell(*standing_at)
        if self.grid.contains(here):
            free &= reachable_mask(self.grid.traversable(free_around=standing_at), here)
        best: tuple[tuple[int, float], Point] | None = None
        for k in range(12):
            bearing = k * math.pi / 6.0
            other_side = abs((bearing - failed_bearing + math.pi) % (2.0 * math.pi) - math.pi) >= math.radians(60.0)
            for distance in VIEWPOINT_DISTANCES:
                if not other_side and distance < failed_distance + 0.25:
                    continue
                point = (tx + distance * math.cos(bearing), ty + distance * math.sin(bearing))
                cell = self.grid.world_to_cell(*point)
                if not self.grid.contains(cell) or not free[cell]:
                    continue
                cost = (0, math.dist(point, standing_at)) if other_side else (1, -distance)
                if best is None or cost < best[0]:
                    best = (cost, point)
        return best[1] if best is not None else None

    def aim(self, routine: Routine, obj: ObjectBelief, belief: Belief) -> None:
        """Re-aim the routine's manipulation at the latest estimate of ``obj`` (retries and earlier Puts
        that landed elsewhere aim more conservatively)."""
        if routine.primitive is None:
            return
        kind = routine.primitive.kind
        attempt = routine.failures + self.ledger.put_misses[obj.id]
        routine.primitive = Action(kind, aim(kind, obj, belief, attempt, self.config), obj.id)


def approach_radius(target: ObjectBelief, camera_height: float, limit: float, exploring: bool = False,
                    config: ExecutiveConfig = DEFAULTS, small: bool = True) -> float:
    """How near (horizontally, at most ``limit``) the agent must stand to ``target`` for ``close_to``.

    close_to is measured from the camera to the object's position (on its seen surface, below its top): a
    low thing needs a nearer stand than a thing at eye level. An openable the plan acts on is reckoned from
    its position: from its box top, an open box on the floor (top 0.28 m, position 0.11 m) was approached
    to 1.55 m, "arrived at" and never close_to, until it was given up.
    Other things, and furniture inspected while exploring, keep the box top: the position rule for them
    too measured worse on `on` and, for the inspections, on objnav.
    Never nearer than 0.5 m (the agent would stand in the furniture), except for a small thing,
    which a metre away covers too few pixels to be detected (``small``: False once that nearer approach
    failed, since reaching it at all comes first)."""
    reference = target.position[2]
    if (exploring or target.cls not in OPENABLE) and target.bounds is not None:
        reference = target.bounds[1][2]
    below = max(0.0, camera_height - reference)
    radius = min(limit, max(0.5, math.sqrt(max(0.0, config.close_enough**2 - below**2))))
    if (small and target.bounds is not None
            and max(np.subtract(target.bounds[1][:2], target.bounds[0][:2])) < config.small_object):
        radius = min(radius, config.small_approach)
    return radius


def pickup_doubt(target_id: str, belief: Belief, config: ExecutiveConfig = DEFAULTS, put_on: str | None = None) -> str:
    """Why a PickUp of ``target_id`` now might take another thing ('' when there is no doubt).

    PickUp takes whatever pickupable object lies at the aimed point, and a held object is out of view
    for good: a cup picked up for a cell phone is carried to the goal's receptacle and the agent stops
    there. With the learned detector that was most of the wrong stops of the on test, nearly always a
    symbol of few sightings at the very place of a symbol of another class seen far more often: the class
    the detector gave that object once or twice. A target merely not detected in the current frame is no
    reason (a small thing looked down at from close by often is not)."""
    target = belief.object(target_id)
    other = outnumbered_by(target, belief, config, put_on)
    if other is None:
        return ""
    return f"{target_id} is also seen as {other.id} ({other.sightings} sightings to {target.sightings})"


def put_doubt(target_id: str, aimed: Vec3, belief: Belief,
              part_of: Callable[[str, str], bool] = lambda part, host: False) -> str:
    """Why a Put on ``target_id`` now might land on another thing ('' when there is no doubt).

    A Put lands on whatever lies under the point aimed at. With the learned detector most wrong stops on the
    validation `on` episodes were Puts on a symbol that the frame of the Put did not show, while other
    furniture was seen at that point: a burner taken for a counter, a stretch of counter by the stove for a
    sink, a sofa for a coffee table; the Put landed on what was there and its effect said the goal held.
    Another symbol of the target's class seen there is no doubt (one thing seen apart), nor is a part of it
    (``part_of(cls, target's cls)``: a bathtub's basin, which from close by is what shows), nor is a frame that
    shows no receptacle at the point."""
    target = belief.object(target_id)
    if target.seen_now:
        return ""
    there = [o for o in belief.objects if o.seen_now and o.id != belief.holding and o.cls in RECEPTACLE
             and o.bounds is not None and inside_bounds(aimed, o.bounds, 0.05, math.inf)  # over its footprint
             and not part_of(o.cls, target.cls)]
    if not there or any(o.cls == target.cls for o in there):
        return ""
    return f"{target_id} is not in view, and at the point aimed at are {', '.join(sorted(o.id for o in there))}"


def outnumbered_by(target: ObjectBelief, belief: Belief, config: ExecutiveConfig = DEFAULTS,
                   put_on: str | None = None) -> ObjectBelief | None:
    """A symbol of another class, of the same kind (pickupable or not), at the very place of ``target``
    and seen more than ``pickup_outnumbered`` times as often: the class the detector mostly gives the thing
    there (None when there is none). A chair seen as a shelf now and then, a coffee machine as a pot, a
    cloth as a CD: each drew plans, approaches and Puts as the goal's object. One believed to rest on or in
    the other is another thing, not the same one seen twice: a fork on a plate, an egg in a bowl (their
    boxes overlap more than a coffee machine's and the pot it was taken for did, so the boxes cannot tell).
    So is ``put_on``, the receptacle the agent last put ``target`` on: until seen again, a put thing's symbol
    waits at the point aimed at, over that receptacle's middle, and a fork put at a cup that fell beside it,
    out of view, was taken for the cup and never looked for."""
    pickupable = target.cls in PICKUPABLE
    for other in belief.objects:
        if (other.id != target.id and other.id != put_on and other.cls != target.cls
                and (other.cls in PICKUPABLE) == pickupable
                and other.sightings > config.pickup_outnumbered * target.sightings
                and math.dist(other.position, target.position) <= config.pickup_same_place
                and not _stacked(target.id, other.id, belief)):
            return other
    return None


def _stacked(a: str, b: str, belief: Belief) -> bool:
    """Whether the belief holds one of ``a`` and ``b`` on or in the other."""
    return any(Atom(p, pair) in belief.state for p in SUPPORT for pair in ((a, b), (b, a)))


def aim(kind: ActionKind, obj: ObjectBelief, belief: Belief, attempt: int = 0,
        config: ExecutiveConfig = DEFAULTS) -> Vec3:
    """Where to point a manipulation. ``position`` lies on the visible face of an object; a Put there
    would hit the drawer under a sink or the lower shelf of a table, so a Put aims at the top of the
    estimated box above that face (at most 0.6 m up: a noisy box may take in the wall behind), and
    first away from the things known to stand on it (a Put at a plate on the table lands on the plate),
    but no farther than ``put_shift`` from above the seen face (above the box's centre for a portable
    receptacle, whose box is the mean of its sightings'). A retry aims straight above the face,
    a second retry at the face itself: the box may be wrong. A PickUp aims off the other things there
    (``pick_point``)."""
    if kind is ActionKind.PICK_UP and obj.bounds is not None:
        return pick_point(obj, belief, config)
    if kind is not ActionKind.PUT or obj.bounds is None or attempt >= 2:
        return obj.position
    x, y, z = obj.position
    (x0, y0, _), (x1, y1, top) = obj.bounds
    height = min(max(top - 0.01, z), z + 0.6)
    if obj.cls in PICKUPABLE and attempt == 0:
        # a cup, a bowl, a plate: the seen face is its near rim, and a fork put above a cup's missed it by 8 cm
        # and lay on the counter; its box, the mean of its sightings', is centred on it
        x, y = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    if attempt == 1:
        return (x, y, height)
    # what stands on the surface: its box's bottom near the surface's height. The chairs round a dining table
    # reach under and over it (their boxes, unions of views, spanned half the table each) and left no point
    # clear: the egg went down at the seen face, onto the plate there
    others = [
        o.bounds for o in belief.objects
        if o.id != obj.id and o.id != belief.holding and o.bounds is not None
        and o.bounds[1][2] >= height - 0.05 and height - 0.1 <= o.bounds[0][2] <= height + 0.3
        and o.bounds[0][0] <= x1 and o.bounds[1][0] >= x0 and o.bounds[0][1] <= y1 and o.bounds[1][1] >= y0
    ]
    if not others:
        return (x, y, height)
    xs = np.linspace(x0 + 0.2 * (x1 - x0), x1 - 0.2 * (x1 - x0), 7)
    ys = np.linspace(y0 + 0.2 * (y1 - y0), y1 - 0.2 * (y1 - y0), 7)
    best: tuple[float, float, float] | None = None
    for px in xs:
        for py in ys:
            clearance = min(_outside(float(px), float(py), b) for b in others)
            if clearance < config.put_clearance or math.dist((px, py), (x, y)) > config.put_shift:
                continue
            key = (math.dist((px, py), (x, y)), float(px), float(py))
            best = key if best is None or key < best else best
    return (x, y, height) if best is None else (best[1], best[2], height)


def pick_point(obj: ObjectBelief, belief: Belief, config: ExecutiveConfig = DEFAULTS) -> Vec3:
    """Where a PickUp of ``obj`` aims: its seen face, unless another pickupable thing's box lies within
    ``pick_clearance`` of it; then the point of ``obj``'s box (its inner 80 %, at the face's height, at most
    ``pick_shift`` from the face) nearest the face that keeps that clearance, else the one with the most
    room if it has clearly more than the face.

    PickUp takes the thing whose box holds the point, the one resting on the others first: aimed at the
    seen face of a plate under an apple, it took the apple; at a pot behind a vase, the vase. The agent then
    carried the wrong thing to the goal's receptacle and stopped there. The shift is bounded because the
    estimated box may take in the neighbour: an apple's box that held the egg beside it sent the aim to the
    box's far edge, and the egg was taken."""
    assert obj.bounds is not None
    x, y, z = obj.position
    others = [o.bounds for o in belief.objects
              if o.id != obj.id and o.id != belief.holding and o.cls in PICKUPABLE and o.bounds is not None]
    clearance = config.pick_clearance

    def room(point: Vec3) -> float:
        return min(distance_to_bounds(point, b) for b in others)

    here = room(obj.position) if others else math.inf
    if clearance <= 0.0 or here >= clearance:
        return obj.position
    (x0, y0, z0), (x1, y1, z1) = obj.bounds
    pz = min(max(z, z0), z1)
    points = [(float(px), float(py), pz) for px in np.linspace(x0 + 0.1 * (x1 - x0), x1 - 0.1 * (x1 - x0), 9)
              for py in np.linspace(y0 + 0.1 * (y1 - y0), y1 - 0.1 * (y1 - y0), 9)
              if math.dist((float(px), float(py)), (x, y)) <= config.pick_shift]
    if not points:
        return obj.position
    rooms = [room(p) for p in points]
    clear = [p for p, r in zip(points, rooms, strict=True) if r >= clearance]
    if clear:
        return min(clear, key=lambda p: (math.dist(p[:2], (x, y)), p))
    most = max(rooms)
    if most <= here + 0.01:
        return obj.position
    return min((p for p, r in zip(points, rooms, strict=True) if r >= most - 1e-9),
               key=lambda p: (math.dist(p[:2], (x, y)), p))


def _outside(x: float, y: float, bounds: tuple[Vec3, Vec3]) -> float:
    """Horizontal distance from (x, y) to a box's footprint (0 inside)."""
    (x0, y0, _), (x1, y1, _) = bounds
    return math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1))
