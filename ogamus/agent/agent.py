"""The OGAMUS agent loop (Lamanna et al., KR 2022, Algorithm 1).

plan -> (no plan) explore -> compile the first abstract action into low-level actions -> execute ->
perceive -> update belief and map -> check the goal -> STOP.

The agent knows the world only through the ``Env`` protocol and reports every step to its observers.
The planner is called only when the plan could have changed: at the start, after an abstract action
ended (done or failed), and while exploring when the goal-relevant part of the belief changed.
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np

from ogamus.belief.anchoring import AnchoringConfig
from ogamus.belief.state import StateConfig
from ogamus.belief.vocabulary import is_memory
from ogamus.core.classes import OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.config import config_from_dict, config_to_dict
from ogamus.core.errors import ConfigError, PluginError, guarded
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    Env,
    EpisodeInfo,
    EpisodeSpec,
    ObjectBelief,
    Observation,
    Observer,
    PlanRecord,
    StepRecord,
    Vec3,
)
from ogamus.core.version import code_version
from ogamus.mapping import EXPLORERS, MapConfig, NavigationGoal, Navigator, OccupancyMap, look_around_actions
from ogamus.perception.pipeline import PerceptionPipeline, PipelineConfig
from ogamus.planning import (
    PLANNERS,
    Goal,
    PlanCache,
    PlanResult,
    PlanStatus,
    PlanStep,
    build_problem,
    load_domain,
    plan_still_valid,
)

# predicates that change with every move of the agent: they do not make a new plan necessary
VOLATILE_PREDICATES: frozenset[str] = frozenset({"close_to", "viewing"})
# arrivals at an object with the object not in view, in a row, before the object is given up once
UNSEEN_ARRIVALS_TO_GIVE_UP = 5
# new views (a tilt each) taken while a PickUp's target is in doubt, before giving up on it
SECOND_LOOKS_BEFORE_PICKUP = 2
PICKUP_SAME_PLACE = 0.1  # metres between two symbols' positions taken for one thing
PICKUP_OUTNUMBERED = 1.5  # another class's symbol there with more than this times the target's sightings
VIEWPOINT_RADIUS = 0.3  # metres round a chosen standing point
CLOSE_ENOUGH = 1.4  # metres from the camera to an approached object (close_to holds within 1.5 of its position)
SMALL_OBJECT = 0.2  # metres: estimated footprint below which an object is approached to SMALL_APPROACH
SMALL_APPROACH = 0.7
PUT_CLEARANCE = 0.1  # metres between a Put's target point and the things already standing there
PUT_SHIFT = 0.35  # metres: how far a Put's target point may move away from above the object's seen face


PIPELINE_KEY = "pipeline"  # in AgentConfig.to_dict(): the pipeline config derived from the fields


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

    def __post_init__(self) -> None:
        if not 0.0 < self.epsilon < 1.0:
            raise ConfigError(f"epsilon must be in (0, 1), got {self.epsilon}")
        if self.min_sightings < 1:
            raise ConfigError(f"min_sightings must be >= 1, got {self.min_sightings}")
        if self.planner_timeout <= 0:
            raise ConfigError(f"planner_timeout must be positive, got {self.planner_timeout}")
        if not 0.3 <= self.approach_distance <= 1.5:
            raise ConfigError(f"approach_distance must be in [0.3, 1.5] m, got {self.approach_distance}")

    def pipeline_config(self) -> PipelineConfig:
        return PipelineConfig(
            anchoring=AnchoringConfig(min_sightings=self.min_sightings), state=StateConfig(epsilon=self.epsilon)
        )

    def to_dict(self) -> dict[str, Any]:
        """Every field (the map's too) and, for readers of the pipeline alone, the pipeline it builds."""
        return {**config_to_dict(self), PIPELINE_KEY: self.pipeline_config().to_dict()}

    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "agent config") -> AgentConfig:
        """Inverse of ``to_dict`` (also of the dicts of recordings made before it held ``map``)."""
        return config_from_dict(AgentConfig, d, where, ignore=(PIPELINE_KEY,))


@dataclass(frozen=True)
class BranchPoint:
    """From step ``at`` on, perception and exploration use ``config``'s plug-ins (detector, predictor,
    explorer); the steps before run with the agent's own. The belief, map, plan and every other piece of
    executive state at ``at`` are therefore those the original run had (a what-if branch of an episode)."""

    at: int
    config: AgentConfig

    def __post_init__(self) -> None:
        if self.at < 0:
            raise ConfigError(f"a branch point is a step index >= 0, got {self.at}")


@dataclass(frozen=True)
class AgentOutcome:
    """What the agent itself knows at the end of an episode (metrics need ground truth: see eval)."""

    steps: int
    stopped: bool  # the agent executed Stop (believing the goal reached)
    reason: str
    planner_calls: int
    final_observation: Observation
    final_belief: Belief
    stage_seconds: Mapping[str, float] = field(default_factory=dict)  # wall time per stage, for benchmarks


class RoutineKind(StrEnum):
    """What a routine does in the world."""

    NAVIGATE = "navigate"  # go to a goal region (an object's, a frontier's)
    PRIMITIVE = "primitive"  # a manipulation, after navigating and facing the object
    LOOK_AROUND = "look_around"  # turn in place to see more
    STOP = "stop"


class ExecutiveStatus(StrEnum):
    """The executive's plan status as recorded in ``/plan``: the planner's answer, or why there is none."""

    NONE = "none"  # not planned yet
    EXPLORING = "exploring"  # goal objects missing (or something to set down first): no planner call
    SOLVED = PlanStatus.SOLVED.value
    UNSOLVABLE = PlanStatus.UNSOLVABLE.value
    TIMEOUT = PlanStatus.TIMEOUT.value
    ERROR = PlanStatus.ERROR.value


@dataclass
class _Routine:
    """Low-level work for one abstract action (or an exploration goal)."""

    label: str
    step: PlanStep | None  # None for exploration
    kind: RoutineKind
    goal: NavigationGoal | None = None
    target_id: str | None = None
    queue: deque[Action] = field(default_factory=deque)
    primitive: Action | None = None  # the manipulation this routine exists for, done after navigating
    done: bool = False  # the primitive succeeded
    faced: bool = False
    failures: int = 0
    viewpoint: bool = False  # goal is a chosen standing point, not a disk round the target
    second_looks: int = 0  # new views taken before a PickUp because the target was in doubt


class Agent:
    """One agent, reusable across episodes; all per-episode state lives in ``run``."""

    def __init__(self, config: AgentConfig) -> None:
        self.config = config
        self.pipeline = _pipeline(config)
        self.planner = PLANNERS.create(config.planner)

    def run(
        self,
        env: Env,
        spec: EpisodeSpec,
        *,
        observers: Sequence[Observer] = (),
        info: EpisodeInfo | None = None,
        on_progress: Callable[[int], None] | None = None,
        branch: BranchPoint | None = None,
    ) -> AgentOutcome:
        # built before the episode starts, so a plug-in that cannot be built fails before any step
        branch_pipeline = None if branch is None else _pipeline(branch.config)

        domain = load_domain(spec.domain)
        goal = Goal.parse(spec.goal)
        goal.check(domain)
        episode = _Episode(self, domain, goal, spec)
        observation = env.reset(spec)
        simulator = str(getattr(env, "description", f"{type(env).__module__}.{type(env).__name__}"))
        if info is None:  # a branch's recording names the plug-ins its outcome is due to
            info = EpisodeInfo(spec, domain.text, (self.config if branch is None else branch.config).to_dict(),
                               code_version(), simulator)
        for observer in observers:
            observer.on_episode_start(info)
        belief = Belief()
        stopped, reason = False, "budget"
        steps = 0
        clock = _StageClock()
        pipeline = self.pipeline
        for t in range(spec.max_steps):
            if branch is not None and branch_pipeline is not None and t == branch.at:
                pipeline = branch_pipeline
                if (branch.config.explorer, branch.config.explorer_args) != (self.config.explorer,
                                                                             self.config.explorer_args):
                    episode.use_explorer(branch.config)
            with clock("perception"):
                perception = pipeline.perceive(observation, belief)
            belief = perception.belief
            with clock("mapping"):
                grid_changed = episode.update_map(observation)
            with clock("planning"):
                action, plan = episode.decide(observation, belief)
            with clock("environment"):
                next_observation, result = env.step(action)
            episode.after(action, result, observation)
            record = StepRecord(
                step=observation.step, time=observation.time, observation=observation,
                detections=perception.detections, belief=belief,
                grid=episode.grid.snapshot() if grid_changed else None, plan=plan, action=action, result=result,
            )
            for observer in observers:
                observer.on_step(record)
            steps = t + 1
            if on_progress is not None:
                on_progress(steps)
            observation = next_observation
            if action.kind is ActionKind.STOP:
                stopped, reason = True, "stop"
                break
        return AgentOutcome(steps, stopped, reason, episode.planner_calls, observation, belief,
                            dict(clock.seconds))


class _StageClock:
    """Accumulates wall time per named stage (``with clock("mapping"): ...``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._stage = ""
        self._start = 0.0

    def __call__(self, stage: str) -> _StageClock:
        self._stage = stage
        return self

    def __enter__(self) -> None:
        self._start = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        elapsed = time.perf_counter() - self._start
        self.seconds[self._stage] = self.seconds.get(self._stage, 0.0) + elapsed


class _Episode:
    """Per-episode executive: plan bookkeeping, routines, map and exploration state."""

    def __init__(self, agent: Agent, domain: Any, goal: Goal, spec: EpisodeSpec) -> None:
        self.agent = agent
        self.config = agent.config
        self.domain = domain
        self.goal = goal
        self.goal_types = goal.types()
        self.asserted_only, self.negated_only = _goal_polarity(goal)
        self.spec = spec
        self.grid = OccupancyMap(self.config.map)
        self.navigator = Navigator()
        self.use_explorer(self.config)
        self.rng = np.random.default_rng([self.config.seed, _stable_hash(spec.episode)])
        self.cache = PlanCache()
        self.plan: list[PlanStep] = []
        self.plan_status = ExecutiveStatus.NONE
        self.plan_message = ""
        self.planner_calls = 0
        self.routine: _Routine | None = None
        self.need_plan = True
        self.last_signature: tuple[Any, ...] | None = None
        self.inspected: set[str] = set()
        self.acted_on: set[str] = set()  # objects a manipulation was aimed at, whatever came of it
        self.failed_objects: Counter[str] = Counter()
        self.set_down_tried: set[str] = set()
        self.unseen_arrivals: Counter[str] = Counter()
        self.last_unseen_arrival: tuple[str, int] | None = None  # (object, step)
        self.approach_ended: tuple[str, int] | None = None  # (object, step) a plan's approach ended in view
        self.put_to_check: tuple[str, str] | None = None  # (item, receptacle) of the plan's last Put
        self.put_misses: Counter[str] = Counter()  # Puts on a receptacle that landed on something else
        self.failed_from: dict[str, tuple[float, float]] = {}  # where the agent stood when it gave up on an object
        self.pose: tuple[float, float] = (0.0, 0.0)
        self.camera_height = 1.5

    def use_explorer(self, config: AgentConfig) -> None:
        """Explore with ``config``'s explorer from now on. It starts fresh: goals an earlier explorer marked
        unreachable are not carried over."""
        self.explorer = EXPLORERS.create(config.explorer, **dict(config.explorer_args))
        self.explorer.reset()

    # ----------------------------------------------------------------- perception side

    def update_map(self, observation: Observation) -> bool:
        changed = self.grid.update(observation.depth, observation.intrinsics, observation.pose)
        if (
            observation.last_action is not None
            and observation.last_action.kind is ActionKind.MOVE_AHEAD
            and observation.last_result is not None
            and not observation.last_result.success
        ):
            self.navigator.on_move_failed(self.grid, observation.pose)
            changed = True
        return bool(changed)

    def after(self, action: Action, result: ActionResult, observation: Observation) -> None:
        routine = self.routine
        if routine is None:
            return
        if routine.primitive is not None and action.kind is routine.primitive.kind:
            if result.success:
                routine.done = True
                if action.kind is ActionKind.PUT and routine.step is not None:
                    self.put_to_check = (routine.step.args[0], routine.step.args[-1])
                return
            routine.failures += 1
            routine.queue.clear()
            routine.faced = False  # approach and face the object again, then retry
            if routine.failures >= self.config.max_action_failures:
                self._give_up(routine, f"{action} failed: {result.reason}")
        elif not result.success and action.kind is not ActionKind.MOVE_AHEAD:
            routine.failures += 1
            routine.queue.clear()
            if routine.failures >= self.config.max_action_failures:
                self._give_up(routine, f"{action} failed: {result.reason}")
        elif not result.success:
            routine.failures += 1
            if routine.failures >= 4 * self.config.max_action_failures:
                self._give_up(routine, f"blocked while moving: {result.reason}")

    def _arrived(self, target_id: str, belief: Belief) -> None:
        """An approach ended. Arriving again and again without the object in view and close means it is
        not where we think (or hidden from there): the plan would send us back for ever. A detector that misses it
        now and then (noisy, learned) is not given up on: the count restarts whenever the object is seen.

        Arrivals count once a step: the re-planned approach begins inside its goal region and ends at once,
        so one step's retries would otherwise use up all five arrivals (twice over, the object given up
        after two steps without the agent having moved or looked again)."""
        if {Atom("viewing", (target_id,)), Atom("close_to", (target_id,))} <= belief.state:
            self.unseen_arrivals[target_id] = 0
            return
        if self.last_unseen_arrival == (target_id, belief.step):
            return
        self.last_unseen_arrival = (target_id, belief.step)
        self.unseen_arrivals[target_id] += 1
        if self.unseen_arrivals[target_id] >= UNSEEN_ARRIVALS_TO_GIVE_UP:
            self.unseen_arrivals[target_id] = 0
            self._blame(target_id)
            self.plan_message = f"gave up on {target_id}: not in view on arrival"

    def _check_put(self, item: str, receptacle: str, belief: Belief) -> None:
        """After a Put, perception says where the object is. Not on the receptacle we aimed at (it landed
        on a plate there, or on the counter beside the sink): aim elsewhere next time, and after
        repeated misses try another receptacle."""
        if any(Atom(p, (item, receptacle)) in belief.state for p in ("on", "inside")):
            return
        self.put_misses[receptacle] += 1
        self._blame(receptacle)
        self.plan_message = f"{item} did not land on {receptacle}"
        self.plan, self.routine, self.need_plan = [], None, True

    def _blame(self, object_id: str) -> None:
        """One failure on an object (two and it is left out of plans); the next approach comes from
        another side of it than where the agent stands now."""
        self.failed_objects[object_id] += 1
        self.failed_from[object_id] = self.pose

    def _give_up(self, routine: _Routine, why: str) -> None:
        if routine.primitive is not None and routine.primitive.kind is ActionKind.PUT and routine.step is not None:
            # it may not fit there: blame the carried object first (set it down, try another instance),
            # the receptacle only if that happens again
            self.failed_objects[routine.step.args[0]] += 2
        if routine.target_id is not None:
            self._blame(routine.target_id)
        elif routine.step is None and routine.goal is not None:
            self.explorer.mark_unreachable(routine.goal)
        self.plan_message = f"gave up on {routine.label}: {why}"
        self.routine = None
        self.plan = []
        self.need_plan = True

    # ----------------------------------------------------------------- deciding

    def confirmed(self, belief: Belief) -> list[ObjectBelief]:
        return [o for o in belief.objects if o.sightings >= self.config.min_sightings]

    def relevant(self, belief: Belief) -> list[ObjectBelief]:
        """Confirmed objects of the classes the goal mentions, minus ones we repeatedly failed on."""
        return [
            o for o in self.confirmed(belief)
            if o.cls in self.goal_types and self.failed_objects[o.id] < 2
        ]

    def signature(self, belief: Belief) -> tuple[Any, ...]:
        ids = {o.id for o in self.relevant(belief)}
        atoms = sorted(
            str(a) for a in belief.state
            if a.predicate not in VOLATILE_PREDICATES and all(x in ids for x in a.args)
        )
        return (tuple(sorted(ids)), tuple(atoms), belief.holding)

    def goal_reached(self, belief: Belief) -> bool:
        objects = {o.id: o.cls for o in self.confirmed(belief)}
        return self.goal.holds(objects, self._goal_state(belief, objects))

    def _goal_state(self, belief: Belief, objects: Mapping[str, str]) -> set[Atom]:
        """The state the goal is judged and planned on: the belief's, without the asserted atoms that are
        only seen from afar (``_unverified``), with the negated ones not yet proven (``_unproven``)."""
        state = {a for a in belief.state if all(x in objects for x in a.args)}
        return (state - self._unverified(belief, state, objects)) | self._unproven(belief, objects)

    def _checked(self, belief: Belief, oid: str) -> bool:
        """Whether perception's word on ``oid``'s state is final: the agent changed the state itself
        (``manipulated``), or it stood close to the object, saw it (``inspected``) and tried to act on it.

        The learned ``open`` classifier is wrong about one atom in ten, from afar and up close alike,
        a false detection (a side table taken for a laptop) is 'seen' open or closed too, and the
        learned ``on`` relation on learned boxes sees an apple on a plate that stands behind it; each
        such belief made the agent stop at once on a goal it had not reached. Trying the action is
        cheap and settles it: it succeeds (its effect makes the atom what the goal wants: opened,
        closed, put there) or fails on an object already in that state (perception was right) or on
        no such object."""
        if Atom("manipulated", (oid,)) in belief.state:
            return True
        return Atom("inspected", (oid,)) in belief.state and oid in self.acted_on

    def _unverified(self, belief: Belief, state: set[Atom], objects: Mapping[str, str]) -> set[Atom]:
        """The atoms of ``state`` (over ``objects`` only) the goal wants true (memory predicates it only
        asserts: ``open o``, ``on o r``) whose first object is not yet ``_checked``: left out, so the
        planner plans to make them true (open it; pick it up and put it there), and the plan's approach
        and action check them."""
        return {a for a in state if a.predicate in self.asserted_only and a.args
                and objects[a.args[0]] in self.goal_types and not self._checked(belief, a.args[0])}

    def _unproven(self, belief: Belief, objects: Mapping[str, str]) -> set[Atom]:
        """Atoms the goal wants false (predicates it only negates), assumed true until proven false.

        Closed-world reasoning would take ``(not (open laptop_3))`` as proven for a laptop whose state
        nobody ever saw (a false detection, say); the agent then stops at once. So an atom not in the
        belief counts against the goal unless a predictor reported it false (p <= eps) about a
        ``_checked`` object, or the agent's own successful action made it false (``manipulated``).
        """
        known_false = {a for a, p in belief.probabilities if p <= self.config.epsilon}
        unproven = set()
        for predicate in self.negated_only:
            for oid, cls in objects.items():
                atom = Atom(predicate, (oid,))
                if cls not in self.goal_types or atom in belief.state:
                    continue
                if Atom("manipulated", (oid,)) in belief.state or (atom in known_false and self._checked(belief, oid)):
                    continue
                unproven.add(atom)
        return unproven

    def decide(self, observation: Observation, belief: Belief) -> tuple[Action, PlanRecord]:
        replanned = False
        self.pose = (observation.pose.x, observation.pose.y)
        self.camera_height = observation.pose.z
        just_put = observation.last_action is not None and observation.last_action.kind is ActionKind.PUT
        if observation.last_action is not None and observation.last_action.object_id is not None:
            self.acted_on.add(observation.last_action.object_id)
        if not just_put and self.put_to_check is not None:
            item, receptacle = self.put_to_check
            self.put_to_check = None
            self._check_put(item, receptacle, belief)
        if self.goal_reached(belief):
            if just_put and self.put_to_check is not None:
                # the Put's effect is what we meant, not yet what we saw: look once more before stopping
                tilt = ActionKind.LOOK_DOWN if observation.pose.horizon < 60.0 - 1e-6 else ActionKind.LOOK_UP
                return Action(tilt), self._record("looking where the put object landed", replanned)
            return Action(ActionKind.STOP), self._record("goal reached", replanned)
        signature = self.signature(belief)
        exploring = self.routine is not None and self.routine.step is None
        if (self.routine is None and self.need_plan) or (
            (self.routine is None or exploring) and signature != self.last_signature
        ):
            replanned = self._replan(belief)
            self.last_signature = signature
            if replanned and self.plan and exploring:
                self.routine = None  # a plan beats exploring
        for _ in range(8):  # a routine may finish at once; try the next one, never loop forever
            if self.routine is None:
                self.routine = self._next_routine(belief, observation)
            current = self.routine
            action = self._routine_action(current, belief, observation)
            if action is not None:
                return action, self._record(current.label, replanned)
            if self.routine is None:  # given up inside: the plan is gone, replan next time round
                continue
            finished, self.routine = current, None
            if finished.kind is RoutineKind.NAVIGATE and finished.target_id is not None and finished.step is not None:
                self._arrived(finished.target_id, belief)
                self.approach_ended = (finished.target_id, belief.step)
            if finished.step is not None:
                if self.plan and self.plan[0] == finished.step:
                    self.plan.pop(0)
                if not self.plan and self.goal_reached(belief):
                    return Action(ActionKind.STOP), self._record("goal reached", replanned)
                if not self._plan_holds(belief):  # the belief changed what the rest of the plan relied on
                    replanned = self._replan(belief) or replanned
                    self.last_signature = signature
        return Action(ActionKind.ROTATE_LEFT), self._record("idle: turning to look around", replanned)

    def _record(self, subgoal: str, replanned: bool) -> PlanRecord:
        return PlanRecord(str(self.plan_status), tuple(str(s) for s in self.plan), self.planner_calls, replanned,
                          self.plan_message, subgoal)

    def _planning_view(self, belief: Belief) -> tuple[dict[str, str], set[Atom]]:
        """The goal-relevant objects and the state over them that the planner reasons with."""
        objects = {o.id: o.cls for o in self.relevant(belief)}
        return objects, self._goal_state(belief, objects)

    def _replan(self, belief: Belief) -> bool:
        objects, state = self._planning_view(belief)
        self.need_plan = False
        if belief.holding is not None and self.failed_objects[belief.holding] >= 2:
            self.plan, self.plan_status = [], ExecutiveStatus.EXPLORING
            self.plan_message = f"setting down {belief.holding} first"
            return False
        if not objects or not self._types_present(objects):
            self.plan, self.plan_status = [], ExecutiveStatus.EXPLORING
            self.plan_message = "goal objects not found yet"
            return False
        problem = build_problem(self.domain, objects, state, self.goal)
        before = self.cache.misses
        result = guarded("planner", self.config.planner, belief.step,
                          lambda: self.cache.solve(self.agent.planner, problem, self.config.planner_timeout))
        if not isinstance(result, PlanResult):
            raise PluginError(f"planner {self.config.planner!r} returned {type(result).__name__} at step "
                              f"{belief.step}, expected a PlanResult")
        if self.cache.misses != before:
            self.planner_calls += 1
        self.plan_status = ExecutiveStatus(result.status.value)
        self.plan_message = result.message
        solved = result.status is PlanStatus.SOLVED
        self.plan = [s for s in result.plan if s.name != "stop"] if solved else []
        return True

    def _plan_holds(self, belief: Belief) -> bool:
        if not self.plan:
            return False
        objects, state = self._planning_view(belief)
        if not all(x in objects for step in self.plan for x in step.args):
            return False
        return plan_still_valid(self.domain, self.plan, objects, state, self.goal)

    def _types_present(self, objects: Mapping[str, str]) -> bool:
        return self.goal_types <= set(objects.values())

    def _next_routine(self, belief: Belief, observation: Observation) -> _Routine:
        drop = self._set_down(belief, observation)
        if drop is not None:
            return drop
        if self.plan:
            return self._compile(self.plan[0], belief)
        goal = guarded("explorer", self.config.explorer, observation.step,
                        lambda: self.explorer.next_goal(self.grid, belief, observation.pose, self.rng))
        if goal is None or goal.label.startswith("random"):
            # the map holds no frontier: small goal objects may still sit unseen on or in furniture
            inspect = self._receptacle_to_inspect(belief, observation)
            if inspect is not None:
                return inspect
        if goal is None:
            return _Routine("explore: look around", None, RoutineKind.LOOK_AROUND,
                            queue=deque(self._look_around(observation)))
        label = f"explore: go to ({goal.x:.2f}, {goal.y:.2f})"
        return _Routine(label, None, RoutineKind.NAVIGATE, goal=goal)

    def _set_down(self, belief: Belief, observation: Observation) -> _Routine | None:
        """Put a carried object we gave up on onto the nearest free-standing receptacle, freeing the hand."""
        held = belief.holding
        if held is None or self.failed_objects[held] < 2:
            return None
        pose = observation.pose
        places = [
            o for o in self.confirmed(belief)
            if o.cls in RECEPTACLE and o.cls not in OPENABLE and o.id != held and o.id not in self.set_down_tried
        ]
        if not places:
            return None
        place = min(places, key=lambda o: math.dist(o.position[:2], (pose.x, pose.y)))
        routine = self._compile(PlanStep("put_on", (held, place.id)), belief)
        routine.step = None  # not part of a plan
        routine.label = f"set down {held} on {place.id}"
        self.set_down_tried.add(place.id)
        return routine

    def _look_around(self, observation: Observation) -> list[Action]:
        """A full turn at horizon 0, where tall furniture fits in the view, then back to the horizon we had."""
        tilt = round(observation.pose.horizon / 30.0)
        up = [Action(ActionKind.LOOK_UP if tilt > 0 else ActionKind.LOOK_DOWN) for _ in range(abs(tilt))]
        back = [Action(ActionKind.LOOK_DOWN if tilt > 0 else ActionKind.LOOK_UP) for _ in range(abs(tilt))]
        return [*up, *look_around_actions(observation.intrinsics), *back]

    def _receptacle_to_inspect(self, belief: Belief, observation: Observation) -> _Routine | None:
        """While a small goal object is missing, look closely at furniture it may rest on, or open what may hide it.

        Only once the map holds no frontier: whatever stands in the open is seen sooner by exploring
        than by opening every cabinet on the way."""
        missing = self.goal_types - {o.cls for o in self.relevant(belief)}
        if not missing & PICKUPABLE:
            return None  # only small things hide on or in furniture
        pose = observation.pose

        def closed(o: ObjectBelief) -> bool:
            return o.cls in OPENABLE and Atom("open", (o.id,)) not in belief.state

        candidates = [
            o for o in self.confirmed(belief)
            if o.cls in RECEPTACLE and o.id not in self.inspected and self.failed_objects[o.id] < 2
            and not (closed(o) and belief.holding is not None)
        ]
        if not candidates:
            return None
        nearest = min(candidates, key=lambda o: math.dist(o.position[:2], (pose.x, pose.y)))
        self.inspected.add(nearest.id)
        routine = self._compile(PlanStep("open" if closed(nearest) else "inspect", (nearest.id,)), belief,
                                exploring=True)
        routine.step = None  # exploration, not part of a plan
        routine.label = f"explore: inspect {nearest.id}"
        return routine

    def _compile(self, step: PlanStep, belief: Belief, exploring: bool = False) -> _Routine:
        """Abstract action -> low-level routine. The last argument names the object acted on; ``exploring``:
        furniture looked at (or into) for a missing goal object, not a step of the plan."""
        name = step.name
        label = str(step)
        if name == "stop":
            return _Routine(label, step, RoutineKind.STOP)
        target_id = step.args[-1] if step.args else None
        try:
            target = belief.object(target_id) if target_id else None
        except KeyError:
            target = None
        if target is None:
            return _Routine(label, step, RoutineKind.PRIMITIVE)  # nothing to do in the world: effects are symbolic
        radius = _approach_radius(target, self.camera_height, self.config.approach_distance, exploring)
        goal = NavigationGoal(target.position[0], target.position[1], radius, face=target.position)
        # after a failure, try from another side: what hid the object or kept it out of reach may not there
        viewpoint = self._other_viewpoint(target) if target.id in self.failed_from else None
        if viewpoint is not None:
            goal = NavigationGoal(viewpoint[0], viewpoint[1], VIEWPOINT_RADIUS, face=target.position)
        primitive = _PRIMITIVES.get(_base_name(name))
        if primitive is not None:
            # to Open or Close where the plan's approach to the object has just ended, with close_to and
            # viewing, is near enough: a fresh approach to the estimate of a moment later, into a disk 0.5 m
            # round a box on the floor, found no path and gave the box up. Only then: acting at once on a
            # thing just seen from afar (two sightings, close_to already) closed "already closed" drawers
            # taken for cabinets, and opening at once in the exploration's inspections measured worse for
            # `on` (54 against 56 of 120).
            # PickUp and Put keep their approach: a Put from where the last one left the agent, beside a
            # burner, found "no free space" there
            near = {Atom("close_to", (target.id,)), Atom("viewing", (target.id,))}
            there = (primitive in (ActionKind.OPEN, ActionKind.CLOSE) and viewpoint is None
                     and self.approach_ended == (target.id, belief.step) and near <= belief.state)
            return _Routine(label, step, RoutineKind.PRIMITIVE, goal=goal, target_id=target.id,
                            primitive=Action(primitive, target.position, target.id),  # aimed when used
                            viewpoint=viewpoint is not None, faced=there)
        return _Routine(label, step, RoutineKind.NAVIGATE, goal=goal, target_id=target.id,
                        viewpoint=viewpoint is not None)

    def _other_viewpoint(self, target: ObjectBelief) -> tuple[float, float] | None:
        """A free, mapped standing point near ``target``, seen from a bearing at least 60 degrees away from
        the one we failed from; the nearest such point to the agent. None when the map has none."""
        tx, ty = target.position[0], target.position[1]
        fx, fy = self.failed_from[target.id]
        failed_bearing = math.atan2(fy - ty, fx - tx)
        free = self.grid.free_mask() & self.grid.traversable(unknown_is_free=False)
        best: tuple[float, tuple[float, float]] | None = None
        for k in range(12):
            bearing = k * math.pi / 6.0
            if abs((bearing - failed_bearing + math.pi) % (2.0 * math.pi) - math.pi) < math.radians(60.0):
                continue
            for distance in (0.75, 1.0, 1.25):
                point = (tx + distance * math.cos(bearing), ty + distance * math.sin(bearing))
                cell = self.grid.world_to_cell(*point)
                if not self.grid.contains(cell) or not free[cell]:
                    continue
                cost = math.dist(point, self.pose)
                if best is None or cost < best[0]:
                    best = (cost, point)
        return best[1] if best is not None else None

    def _routine_action(self, routine: _Routine, belief: Belief, observation: Observation) -> Action | None:
        pose = observation.pose
        if routine.kind is RoutineKind.STOP:
            return Action(ActionKind.STOP)
        if routine.kind is RoutineKind.LOOK_AROUND:
            return routine.queue.popleft() if routine.queue else None
        if routine.target_id is not None:
            try:  # follow the latest estimate of the object
                obj = belief.object(routine.target_id)
                if routine.goal is not None and routine.viewpoint:
                    routine.goal = replace(routine.goal, face=obj.position)
                elif routine.goal is not None:
                    routine.goal = replace(routine.goal, x=obj.position[0], y=obj.position[1], face=obj.position)
                if routine.primitive is not None:
                    kind = routine.primitive.kind
                    attempt = routine.failures + self.put_misses[obj.id]
                    routine.primitive = Action(kind, _aim(kind, obj, belief, attempt), obj.id)
            except KeyError:
                return None
        if routine.goal is not None and not routine.faced:
            step = self.navigator.decide(self.grid, pose, routine.goal)
            if step.action is not None:
                return step.action
            if not step.reached:
                self._give_up(routine, step.reason or "no path")
                return None
            routine.faced = True  # the navigator turns to face goal.face before it reports reached
            if routine.goal.look_around:
                routine.queue.extendleft(reversed(self._look_around(observation)))
        if routine.queue:
            return routine.queue.popleft()
        if routine.primitive is not None and not routine.done:
            if routine.primitive.kind is ActionKind.PICK_UP and routine.target_id is not None:
                doubt = _pickup_doubt(routine.target_id, belief)
                if doubt:
                    if routine.second_looks >= SECOND_LOOKS_BEFORE_PICKUP:
                        self._give_up(routine, doubt)
                        return None
                    routine.second_looks += 1
                    return Action(ActionKind.LOOK_DOWN if pose.horizon < 30.0 - 1e-6 else ActionKind.LOOK_UP)
            return routine.primitive
        return None


_PRIMITIVES: dict[str, ActionKind] = {
    "pickup": ActionKind.PICK_UP,
    "put": ActionKind.PUT,
    "put_on": ActionKind.PUT,
    "put_into": ActionKind.PUT,
    "open": ActionKind.OPEN,
    "close": ActionKind.CLOSE,
}


def _pipeline(config: AgentConfig) -> PerceptionPipeline:
    return PerceptionPipeline.from_names(
        detector=config.detector, predictor=config.predictor,
        detector_args=dict(config.detector_args), predictor_args=dict(config.predictor_args),
        config=config.pipeline_config(),
    )


def _approach_radius(target: ObjectBelief, camera_height: float, limit: float, exploring: bool = False) -> float:
    """How near (horizontally, at most ``limit``) the agent must stand to ``target`` for ``close_to``.

    close_to is measured from the camera to the object's position (on its seen surface, below its top): a
    low thing needs a nearer stand than a thing at eye level. An openable the plan acts on is reckoned from
    its position: from its box top, an open box on the floor (top 0.28 m, position 0.11 m) was approached
    to 1.55 m, "arrived at" and never close_to, until it was given up (14 of the 26 close failures of
    session 8).
    Other things, and furniture inspected while exploring, keep the box top: the position rule for them
    too cost `on` 4-6 of 120 episodes (sessions 7 and 8) and, for the inspections, objnav 4 (session 9).
    Never nearer than 0.5 m (the agent would stand in the furniture), except for a small thing,
    which a metre away covers too few pixels to be detected."""
    reference = target.position[2]
    if (exploring or target.cls not in OPENABLE) and target.bounds is not None:
        reference = target.bounds[1][2]
    below = max(0.0, camera_height - reference)
    radius = min(limit, max(0.5, math.sqrt(max(0.0, CLOSE_ENOUGH**2 - below**2))))
    if target.bounds is not None and max(np.subtract(target.bounds[1][:2], target.bounds[0][:2])) < SMALL_OBJECT:
        radius = min(radius, SMALL_APPROACH)
    return radius


def _pickup_doubt(target_id: str, belief: Belief) -> str:
    """Why a PickUp of ``target_id`` now might take another thing ('' when there is no doubt).

    PickUp takes whatever pickupable object lies at the aimed point, and a held object is out of view
    for good: a cup picked up for a cell phone is carried to the goal's receptacle and the agent stops
    there. With the learned detector that was 17 of the 21 wrong stops of the on test (session 6),
    nearly always a symbol of few sightings at the very place of a symbol of another class seen far more
    often: the class the detector gave that object once or twice. A target merely not detected in the
    current frame is no reason (a small thing looked down at from close by often is not)."""
    target = belief.object(target_id)
    for other in belief.objects:
        if (other.id != target_id and other.cls != target.cls and other.cls in PICKUPABLE
                and other.sightings > PICKUP_OUTNUMBERED * target.sightings
                and math.dist(other.position, target.position) <= PICKUP_SAME_PLACE):
            return f"{target_id} is also seen as {other.id} ({other.sightings} sightings to {target.sightings})"
    return ""


def _aim(kind: ActionKind, obj: ObjectBelief, belief: Belief, attempt: int = 0) -> tuple[float, float, float]:
    """Where to point a manipulation. ``position`` lies on the visible face of an object; a Put there
    would hit the drawer under a sink or the lower shelf of a table, so a Put aims at the top of the
    estimated box above that face (at most 0.6 m up: a noisy box may take in the wall behind), and
    first away from the things known to stand on it (a Put at a plate on the table lands on the plate),
    but no farther than ``PUT_SHIFT`` from above the seen face. A retry aims straight above the face,
    a second retry at the face itself: the box may be wrong."""
    if kind is not ActionKind.PUT or obj.bounds is None or attempt >= 2:
        return obj.position
    x, y, z = obj.position
    (x0, y0, _), (x1, y1, top) = obj.bounds
    height = min(max(top - 0.01, z), z + 0.6)
    if attempt == 1:
        return (x, y, height)
    others = [
        o.bounds for o in belief.objects
        if o.id != obj.id and o.id != belief.holding and o.bounds is not None
        and o.bounds[1][2] >= height - 0.05 and o.bounds[0][2] <= height + 0.3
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
            if clearance < PUT_CLEARANCE or math.dist((px, py), (x, y)) > PUT_SHIFT:
                continue
            key = (math.dist((px, py), (x, y)), float(px), float(py))
            best = key if best is None or key < best else best
    return (x, y, height) if best is None else (best[1], best[2], height)


def _outside(x: float, y: float, bounds: tuple[Vec3, Vec3]) -> float:
    """Horizontal distance from (x, y) to a box's footprint (0 inside)."""
    (x0, y0, _), (x1, y1, _) = bounds
    return math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1))


def _goal_polarity(goal: Goal) -> tuple[frozenset[str], frozenset[str]]:
    """Memory predicates (kept from perception: ``open``, ``on``) that the goal only asserts, and unary
    predicates that occur in the goal only under a ``not``."""
    from ogamus.planning.goal import And, Exists, GoalAtom, Not, Or

    positive: set[str] = set()
    negative: set[str] = set()
    unary: set[str] = set()

    def walk(formula: object, negated: bool) -> None:
        if isinstance(formula, GoalAtom):
            (negative if negated else positive).add(formula.predicate)
            if len(formula.terms) == 1:
                unary.add(formula.predicate)
        elif isinstance(formula, Not):
            walk(formula.operand, not negated)
        elif isinstance(formula, And | Or):
            for operand in formula.operands:
                walk(operand, negated)
        elif isinstance(formula, Exists):
            walk(formula.body, negated)

    walk(goal.formula, False)
    return frozenset(p for p in positive - negative if is_memory(p)), frozenset((negative - positive) & unary)


def _base_name(name: str) -> str:
    return name.lower().replace("-", "_")


def _stable_hash(text: str) -> int:
    import zlib

    return zlib.crc32(text.encode())

