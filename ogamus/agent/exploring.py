"""What the agent does while no plan exists: free the hand, go to the explorer's next goal, look at or into
furniture that may hold a missing small goal object, or turn in place."""

from __future__ import annotations

import math
import zlib
from collections import deque
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from ogamus.agent.config import AgentConfig
from ogamus.agent.ledger import FailureLedger
from ogamus.agent.routines import Routine, RoutineKind
from ogamus.core.classes import OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.errors import guarded
from ogamus.core.priors import SemanticPriors, load_priors
from ogamus.core.types import Action, ActionKind, Atom, Belief, ObjectBelief, Observation, Vec3
from ogamus.mapping import (
    EXPLORERS,
    Candidate,
    Explorer,
    GoalDirectedExplorer,
    NavigationGoal,
    OccupancyMap,
    look_around_actions,
)
from ogamus.planning import PlanStep

# a plan step compiled into a routine; the flag says it is an inspection while exploring
Compile = Callable[[PlanStep, Belief, bool], Routine]


class Exploration:
    def __init__(self, config: AgentConfig, episode: str, grid: OccupancyMap, ledger: FailureLedger,
                 compile_step: Compile) -> None:
        self.grid = grid
        self.ledger = ledger
        self.compile_step = compile_step
        self.explorer_name = config.explorer
        self.explorer = self._explorer(config)
        self.rng = np.random.default_rng([config.seed, zlib.crc32(episode.encode())])
        self.inspected: set[str] = set()  # furniture looked at (or into) while exploring
        self.set_down_tried: set[str] = set()
        self.close_views: dict[str, int] = {}  # receptacle -> steps it was in view from near by
        self.rules = config.executive
        self.looked_at: dict[str, list[Vec3]] = {}  # long surfaces: the parts looked at while exploring
        self._priors: SemanticPriors | None = None  # read on the first inspection
        self._likeliest: dict[str, float] = {}  # class -> chance of its likeliest host type
        self.opened: str | None = None  # furniture the last inspection opened, to close once looked into

    def use_explorer(self, config: AgentConfig) -> None:
        """Explore with ``config``'s explorer from now on. It starts fresh: goals an earlier explorer marked
        unreachable are not carried over."""
        self.explorer_name = config.explorer
        self.explorer = self._explorer(config)

    @staticmethod
    def _explorer(config: AgentConfig) -> Explorer:
        explorer = EXPLORERS.create(config.explorer, **dict(config.explorer_args))
        explorer.reset()
        return explorer

    def unreachable(self, goal: NavigationGoal) -> None:
        self.explorer.mark_unreachable(goal)

    def observe(self, belief: Belief, observation: Observation) -> None:
        """Count the receptacles in view from near by this step: a goal-directed explorer expects less on a
        surface it has already looked at closely."""
        if not isinstance(self.explorer, GoalDirectedExplorer):
            return
        pose = observation.pose
        for o in belief.objects:
            if (o.cls in RECEPTACLE and Atom("viewing", (o.id,)) in belief.state
                    and math.dist(o.position[:2], (pose.x, pose.y)) <= self.rules.near_view):
                self.close_views[o.id] = self.close_views.get(o.id, 0) + 1

    def candidates(self, belief: Belief, confirmed: Sequence[ObjectBelief]) -> list[Candidate]:
        """The furniture an inspection may still find a missing small goal object on or in."""
        return [
            Candidate(o.id, o.cls, o.position, closed=self._closed(o, belief),
                      close_views=self.close_views.get(o.id, 0))
            for o in confirmed
            if o.cls in RECEPTACLE and o.id not in self.inspected and not self.ledger.left_out(o.id)
            and not (self._closed(o, belief) and belief.holding is not None)
        ]

    @staticmethod
    def _closed(o: ObjectBelief, belief: Belief) -> bool:
        return o.cls in OPENABLE and Atom("open", (o.id,)) not in belief.state

    def routine(self, belief: Belief, observation: Observation, confirmed: Sequence[ObjectBelief],
                missing: set[str]) -> Routine:
        """The next exploration routine while the goal's classes ``missing`` are not found (or no plan
        reaches the goal with what was found)."""
        explorer = self.explorer
        small = frozenset(missing & PICKUPABLE)
        shut = self._close_after_look(belief, observation, small)
        if shut is not None:
            return shut
        sure = self.certain_host(belief, observation, confirmed, missing)
        if sure is not None:
            return sure
        if isinstance(explorer, GoalDirectedExplorer) and small:
            candidates = self.candidates(belief, confirmed)
            choice = guarded("explorer", self.explorer_name, observation.step,
                             lambda: explorer.choose(self.grid, belief, observation.pose, self.rng, small,
                                                     candidates))
            if isinstance(choice, Candidate):
                return self._inspect(choice.object_id, choice.closed, belief)
            goal = choice
        else:
            goal = guarded("explorer", self.explorer_name, observation.step,
                           lambda: self.explorer.next_goal(self.grid, belief, observation.pose, self.rng))
        if goal is None or goal.label.startswith("random"):
            # the map holds no frontier: small goal objects may still sit unseen on or in furniture
            inspect = self.receptacle_to_inspect(belief, observation, confirmed, missing)
            if inspect is not None:
                return inspect
        if goal is None:
            return Routine("explore: look around", None, RoutineKind.LOOK_AROUND,
                           queue=deque(look_around(observation)))
        return Routine(f"explore: go to ({goal.x:.2f}, {goal.y:.2f})", None, RoutineKind.NAVIGATE, goal=goal)

    def _close_after_look(self, belief: Belief, observation: Observation, small: frozenset[str]) -> Routine | None:
        """Close the drawer or cabinet the last inspection opened, once its inside was seen and the small goal
        objects are still missing. An open drawer juts into the room: in a kitchen it closed the 0.8 m
        passage between the counters and the table, and a counter beyond it was never reached. Asked once,
        right after the opening inspection; standing there, the Close costs one step."""
        opened, self.opened = self.opened, None
        if opened is None or not small or not self.rules.close_after_look:
            return None
        try:
            obj = belief.object(opened)
        except KeyError:
            return None
        pose = observation.pose
        if Atom("open", (opened,)) not in belief.state or math.dist(obj.position[:2], (pose.x, pose.y)) > 2.0:
            return None
        routine = self.compile_step(PlanStep("close", (opened,)), belief, True)
        routine.step = None  # exploration, not part of a plan
        routine.label = f"explore: close {opened} after looking in"
        return routine

    def set_down(self, belief: Belief, observation: Observation, confirmed: Sequence[ObjectBelief]) -> Routine | None:
        """Put a carried object the ledger leaves out onto the nearest free-standing receptacle, freeing the hand."""
        held = belief.holding
        if held is None or not self.ledger.left_out(held):
            return None
        pose = observation.pose
        places = [
            o for o in confirmed
            if o.cls in RECEPTACLE and o.cls not in OPENABLE and o.id != held and o.id not in self.set_down_tried
        ]
        if not places:
            return None
        place = min(places, key=lambda o: math.dist(o.position[:2], (pose.x, pose.y)))
        routine = self.compile_step(PlanStep("put_on", (held, place.id)), belief, False)
        routine.step = None  # not part of a plan
        routine.label = f"set down {held} on {place.id}"
        self.set_down_tried.add(place.id)
        return routine

    def receptacle_to_inspect(self, belief: Belief, observation: Observation, confirmed: Sequence[ObjectBelief],
                              missing: set[str]) -> Routine | None:
        """While a small goal object is missing, look closely at furniture it may rest on, or open what may
        hide it. Only once the map holds no frontier: whatever stands in the open is seen sooner by
        exploring than by opening every cabinet on the way. Furniture of a type that rarely holds a missing
        class in the training scenes waits until the likely hosts are done (``ExecutiveConfig.inspect_likely``);
        a long surface is looked at part by part (``inspect_span``); nearest first."""
        small = missing & PICKUPABLE
        if not small:
            return None  # only small things hide on or in furniture
        pose = observation.pose
        candidates: list[tuple[ObjectBelief, bool, list[Vec3]]] = []  # (furniture, closed, parts not looked at)
        for o in confirmed:
            if o.cls not in RECEPTACLE or o.id in self.inspected or self.ledger.left_out(o.id):
                continue
            shut = self._closed(o, belief)
            parts = [] if shut else self.pending_parts(o)
            if (belief.holding is None) if shut else parts:
                candidates.append((o, shut, parts))
        likely = [c for c in candidates if self.host_likelihood(c[0].cls, small) >= self.rules.inspect_likely]
        options: list[tuple[float, ObjectBelief, bool, Vec3 | None]] = []
        for o, shut, parts in likely or candidates:
            if shut or (len(parts) == 1 and not self.looked_at.get(o.id)):
                options.append((math.dist(o.position[:2], (pose.x, pose.y)), o, shut, None))
            else:  # a long surface, or one whose box grew after it was looked at: the parts not seen near by
                options.extend((math.dist(p[:2], (pose.x, pose.y)), o, False, p) for p in parts)
        if not options:
            return None
        _, nearest, shut, part = min(options, key=lambda option: (option[0], option[1].id))
        if shut:
            return self._inspect(nearest.id, True, belief)
        # an open surface is done when every part was looked at near by (its box may grow later)
        self.looked_at.setdefault(nearest.id, []).append(nearest.position if part is None else part)
        if part is None:
            return self._inspect(nearest.id, False, belief, remember=False)
        return self._inspect_part(nearest, part, belief)

    def certain_host(self, belief: Belief, observation: Observation, confirmed: Sequence[ObjectBelief],
                     missing: set[str]) -> Routine | None:
        """Inspect the nearest known host of a missing goal class that nearly every host of its type holds in the
        training scenes (``ExecutiveConfig.inspect_certain``), before exploring on. A sink's basin lies 0.18 m
        below the sink's rim and shows only from within about 1.5 m: with the sink known from the start, the
        agent followed frontiers for 200 steps and never saw the basin its goal named. None when no such host is
        known (or each was inspected)."""
        if not missing:
            return None
        priors = self.priors()
        pose = observation.pose
        hosts = [
            o for o in confirmed
            if o.cls in RECEPTACLE and o.id not in self.inspected and not self.ledger.left_out(o.id)
            and not (self._closed(o, belief) and belief.holding is not None)
            and any(priors.host_chance(cls, o.cls) >= self.rules.inspect_certain for cls in missing)
        ]
        if not hosts:
            return None
        nearest = min(hosts, key=lambda o: (math.dist(o.position[:2], (pose.x, pose.y)), o.id))
        return self._inspect(nearest.id, self._closed(nearest, belief), belief)

    def priors(self) -> SemanticPriors:
        """The shipped semantic priors, read on first use."""
        if self._priors is None:
            self._priors = load_priors()
        return self._priors

    def host_likelihood(self, host: str, classes: Iterable[str]) -> float:
        """How likely a ``host`` holds one of ``classes``, relative to each class's likeliest host type (1.0:
        the likeliest), from the semantic priors' training-scene counts."""
        priors = self.priors()
        best = 0.0
        for cls in classes:
            if cls not in self._likeliest:
                self._likeliest[cls] = max((priors.host_chance(cls, h) for h in priors.host_types), default=0.0)
            top = self._likeliest[cls]
            if top > 0.0:
                best = max(best, priors.host_chance(cls, host) / top)
        return best

    def pending_parts(self, o: ObjectBelief) -> list[Vec3]:
        """The parts of ``o``'s surface not looked at yet (``inspection_points``)."""
        span = self.rules.inspect_span
        done = self.looked_at.get(o.id, [])
        if span <= 0.0:
            return [] if done else [o.position]
        return [p for p in inspection_points(o, span)
                if not any(math.dist(p[:2], q[:2]) < 0.5 * span for q in done)]

    def _inspect_part(self, o: ObjectBelief, point: Vec3, belief: Belief) -> Routine:
        """Look at one part of a long surface from as near as an inspection of the whole stands."""
        whole = self.compile_step(PlanStep("inspect", (o.id,)), belief, True)
        radius = whole.goal.radius if whole.goal is not None else 1.0
        goal = NavigationGoal(point[0], point[1], radius, face=point, label="inspect")
        return Routine(f"explore: inspect {o.id} at ({point[0]:.2f}, {point[1]:.2f})", None, RoutineKind.NAVIGATE,
                       goal=goal)

    def _inspect(self, object_id: str, closed: bool, belief: Belief, *, remember: bool = True) -> Routine:
        """Look at (or open) ``object_id``; ``remember``: never again this episode (else ``looked_at`` says)."""
        if remember:
            self.inspected.add(object_id)
        if closed:
            self.opened = object_id
        routine = self.compile_step(PlanStep("open" if closed else "inspect", (object_id,)), belief, True)
        routine.step = None  # exploration, not part of a plan
        routine.label = f"explore: inspect {object_id}"
        return routine


def inspection_points(o: ObjectBelief, span: float) -> list[Vec3]:
    """Where to look at ``o`` from: its position, or, for a surface whose estimated box is longer than ``span``,
    the middles of the equal parts (each no longer than ``span``) along its long side."""
    if o.bounds is None or span <= 0.0:
        return [o.position]
    lo, hi = o.bounds
    dx, dy = hi[0] - lo[0], hi[1] - lo[1]
    n = math.ceil(max(dx, dy) / span - 1e-9)
    if n <= 1:
        return [o.position]
    if dx >= dy:
        return [(lo[0] + (k + 0.5) / n * dx, o.position[1], o.position[2]) for k in range(n)]
    return [(o.position[0], lo[1] + (k + 0.5) / n * dy, o.position[2]) for k in range(n)]


def look_around(observation: Observation) -> list[Action]:
    """A full turn at horizon 0, where tall furniture fits in the view, then back to the horizon we had."""
    tilt = round(observation.pose.horizon / 30.0)
    up = [Action(ActionKind.LOOK_UP if tilt > 0 else ActionKind.LOOK_DOWN) for _ in range(abs(tilt))]
    back = [Action(ActionKind.LOOK_DOWN if tilt > 0 else ActionKind.LOOK_UP) for _ in range(abs(tilt))]
    return [*up, *look_around_actions(observation.intrinsics), *back]
