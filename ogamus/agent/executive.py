"""The executive of one episode: from the belief and the map to the next low-level action.

It plans (``PlanBook``, by the replanning rule), compiles the plan's first abstract action into a
``Routine`` (``ActionCompiler``), runs the routine through the navigator, judges the goal with the
``GoalTrust`` policy, blames failures in the ``FailureLedger``, and explores when no plan exists:
frontiers first, then furniture that may hold a missing small goal object, then a look around.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from ogamus.agent.compiler import ActionCompiler, outnumbered_by, pickup_doubt, put_doubt
from ogamus.agent.config import AgentConfig
from ogamus.agent.exploring import Exploration, look_around
from ogamus.agent.ledger import FailureLedger
from ogamus.agent.replanning import PlanBook, signature
from ogamus.agent.routines import Routine, RoutineKind
from ogamus.agent.trust import GoalTrust
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    EpisodeSpec,
    NavigationRecord,
    ObjectBelief,
    Observation,
    PlanRecord,
)
from ogamus.mapping import NavigationGoal, Navigator, OccupancyMap
from ogamus.planning import Goal, Planner, PlanStep


class Executive:
    def __init__(self, config: AgentConfig, planner: Planner, domain: Any, goal: Goal, spec: EpisodeSpec) -> None:
        self.config = config
        self.rules = config.executive
        self.first_type = next(iter(goal.variable_types()), None)
        self.success_distance = spec.success_distance  # the task's: stop only this near a goal object in view
        self.grid = OccupancyMap(config.map)
        self.navigator = Navigator()
        self.plans = PlanBook(domain, goal, planner, config.planner, config.planner_timeout)
        self.trust = GoalTrust(goal, config.epsilon)
        self.goal_types = self.trust.goal_types
        self.ledger = FailureLedger(self.rules)
        self.compiler = ActionCompiler(self.rules, config.approach_distance, self.grid, self.ledger)
        self.exploration = Exploration(config, spec.episode, self.grid, self.ledger, self._compile)
        self.routine: Routine | None = None
        self.approach_ended: tuple[str, int] | None = None  # (object, step) a plan's approach ended in view
        self.put_to_check: tuple[str, str] | None = None  # (item, receptacle) of the plan's last Put
        self.put_on: dict[str, str] = {}  # item -> the receptacle a plan's Put last put it on
        self.pose: tuple[float, float] = (0.0, 0.0)
        self.camera_height = 1.5
        self.navigation: NavigationRecord | None = None  # what the navigator thought this step
        self.step_kind = ""  # what this step's action is for (ogamus.agent.loop.STEP_KINDS)

    @property
    def planner_calls(self) -> int:
        return self.plans.planner_calls

    # ----------------------------------------------------------------- what happened

    def update_map(self, observation: Observation) -> bool:
        """Fuse the frame into the map; a blocked MoveAhead marks the cell ahead. True when the map changed."""
        changed = self.grid.update(observation.depth, observation.intrinsics, observation.pose)
        self.navigation = None
        if (
            observation.last_action is not None
            and observation.last_action.kind is ActionKind.MOVE_AHEAD
            and observation.last_result is not None
            and not observation.last_result.success
        ):
            blocked = self.navigator.on_move_failed(self.grid, observation.pose)
            self.navigation = NavigationRecord(blocked=(blocked,))
            changed = True
        return bool(changed)

    def after(self, action: Action, result: ActionResult) -> None:
        """Count the action's result against the routine it served."""
        routine = self.routine
        if routine is None:
            return
        limit = self.config.max_action_failures
        if routine.primitive is not None and action.kind is routine.primitive.kind:
            if result.success:
                routine.done = True
                if action.kind is ActionKind.PUT and routine.step is not None:
                    self.put_to_check = (routine.step.args[0], routine.step.args[-1])
                    self.put_on[routine.step.args[0]] = routine.step.args[-1]
                return
            routine.failures += 1
            routine.queue.clear()
            routine.faced = False  # approach and face the object again, then retry
            if routine.failures >= limit:
                self.give_up(routine, f"{action} failed: {result.reason}")
        elif not result.success and action.kind is not ActionKind.MOVE_AHEAD:
            routine.failures += 1
            routine.queue.clear()
            if routine.failures >= limit:
                self.give_up(routine, f"{action} failed: {result.reason}")
        elif not result.success:
            routine.failures += 1
            if routine.failures >= self.rules.blocked_moves_factor * limit:
                self.give_up(routine, f"blocked while moving: {result.reason}")

    def give_up(self, routine: Routine, why: str) -> None:
        if routine.primitive is not None and routine.primitive.kind is ActionKind.PUT and routine.step is not None:
            # it may not fit there: blame the carried object first (set it down, try another instance),
            # the receptacle only if that happens again
            self.ledger.blame_carried(routine.step.args[0])
        if routine.target_id is not None:
            self.ledger.blame(routine.target_id, self.pose)
        elif routine.step is None and routine.goal is not None:
            self.exploration.unreachable(routine.goal)
        self._drop(routine, why)

    def _drop(self, routine: Routine, why: str) -> None:
        """End ``routine`` and the plan it served (the reason in the words ``ogamus diagnose`` reads)."""
        self.routine = None
        self.plans.drop(f"gave up on {routine.label}: {why}")

    def _check_put(self, item: str, receptacle: str, belief: Belief) -> None:
        """After a Put, perception says where the object is. Not on the receptacle we aimed at (it landed
        on a plate there, or on the counter beside the sink): aim elsewhere next time, and after
        repeated misses try another receptacle."""
        if any(Atom(p, (item, receptacle)) in belief.state for p in ("on", "inside")):
            return
        self.ledger.put_missed(receptacle, self.pose)
        self.routine = None
        self.plans.drop(f"{item} did not land on {receptacle}")

    # ----------------------------------------------------------------- what the agent knows

    def confirmed(self, belief: Belief) -> list[ObjectBelief]:
        return [o for o in belief.objects if o.sightings >= self.config.min_sightings]

    def relevant(self, belief: Belief) -> list[ObjectBelief]:
        """Confirmed objects of the classes the goal mentions, minus ones the ledger leaves out (and, with
        ``plan_outnumbered``, ones another class outnumbers where they stand)."""
        return [o for o in self.confirmed(belief) if o.cls in self.goal_types and not self.ledger.left_out(o.id)
                and not self._outnumbered(o, belief)]

    def _outnumbered(self, o: ObjectBelief, belief: Belief) -> bool:
        if not self.rules.plan_outnumbered or o.id == belief.holding or Atom("manipulated", (o.id,)) in belief.state:
            return False
        return outnumbered_by(o, belief, self.rules, self.put_on.get(o.id)) is not None

    def goal_reached(self, belief: Belief) -> bool:
        return self._goal_believed(belief) and (self.success_distance is None or self._near_in_view(belief))

    def _goal_believed(self, belief: Belief) -> bool:
        return self.trust.reached(belief, {o.id: o.cls for o in self.confirmed(belief)})

    def _near_in_view(self, belief: Belief) -> bool:
        """A goal-type object in view and, by the belief, within the task's success distance."""
        assert self.success_distance is not None
        limit = self.success_distance - self.rules.success_margin
        return any(o.cls == self.first_type and Atom("viewing", (o.id,)) in belief.state
                   and math.dist(o.position[:2], self.pose) <= limit for o in self.confirmed(belief))

    def _approach_nearer(self, belief: Belief) -> Routine | None:
        """The goal holds but the task wants the agent nearer (the RoboTHOR rule): walk to the nearest
        goal-type object until it is within the success distance, facing it."""
        if self.success_distance is None or not self._goal_believed(belief) or self._near_in_view(belief):
            return None
        targets = [o for o in self.relevant(belief) if o.cls == self.first_type]
        if not targets:
            return None
        target = min(targets, key=lambda o: math.dist(o.position[:2], self.pose))
        radius = max(0.3, self.success_distance - 2.0 * self.rules.success_margin)
        goal = NavigationGoal(target.position[0], target.position[1], radius, face=target.position)
        return Routine(f"approach {target.id} to within {self.success_distance:g} m", None, RoutineKind.NAVIGATE,
                       goal=goal, target_id=target.id)

    def planning_view(self, belief: Belief) -> tuple[dict[str, str], set[Atom]]:
        """The goal-relevant objects and the state over them that the planner reasons with."""
        objects = {o.id: o.cls for o in self.relevant(belief)}
        return objects, self.trust.state(belief, objects)

    # ----------------------------------------------------------------- deciding

    def decide(self, observation: Observation, belief: Belief) -> tuple[Action, PlanRecord]:
        replanned = False
        plans = self.plans
        self.pose = (observation.pose.x, observation.pose.y)
        self.camera_height = observation.pose.z
        self.ledger.tick(belief.step)
        just_put = observation.last_action is not None and observation.last_action.kind is ActionKind.PUT
        self.trust.note(observation.last_action)
        self.exploration.observe(belief, observation)
        if not just_put and self.put_to_check is not None:
            item, receptacle = self.put_to_check
            self.put_to_check = None
            self._check_put(item, receptacle, belief)
        if self.goal_reached(belief):
            if just_put and self.put_to_check is not None:
                # the Put's effect is what we meant, not yet what we saw: look once more before stopping
                tilt = ActionKind.LOOK_DOWN if observation.pose.horizon < 60.0 - 1e-6 else ActionKind.LOOK_UP
                self.step_kind = "act"
                return Action(tilt), plans.record("looking where the put object landed", replanned)
            self.step_kind = "act"
            return Action(ActionKind.STOP), plans.record("goal reached", replanned)
        current = signature(self.relevant(belief), belief)
        exploring = self.routine is not None and self.routine.step is None
        if plans.due(idle=self.routine is None, exploring=exploring, current=current):
            replanned = self.replan(belief)
            plans.last_signature = current
            if replanned and plans.steps and exploring:
                self.routine = None  # a plan beats exploring
        explored = False  # an exploration routine ended in this loop
        for _ in range(self.rules.routines_per_step):  # a routine may finish at once: try the next, never forever
            if self.routine is None:
                if explored and plans.need_plan:
                    # the plan was dropped: between two exploration goals is when the agent is idle. Checked only
                    # before the loop, it waited for an idle step that a chain of exploration goals never gives:
                    # a mug whose approach once found no path was not planned for again in 127 steps
                    replanned = self.replan(belief) or replanned
                    plans.last_signature = current
                self.routine = self.next_routine(belief, observation)
            routine = self.routine
            action = self.routine_action(routine, belief, observation)
            if action is not None and self._circling(routine):
                self.give_up(routine, f"{routine.stalled} steps without getting nearer")
                continue
            if action is not None:
                routine.steps += 1
                self.step_kind = step_kind(routine, action)
                return action, plans.record(routine.label, replanned)
            if self.routine is None:  # given up inside: the plan is gone, replan next time round
                continue
            self.routine = None
            explored = routine.step is None
            if routine.kind is RoutineKind.NAVIGATE and routine.target_id is not None and routine.step is not None:
                if self.ledger.arrived(routine.target_id, belief, self.pose):
                    plans.message = f"gave up on {routine.target_id}: not in view on arrival"
                self.approach_ended = (routine.target_id, belief.step)
            if routine.step is not None:
                plans.finished(routine.step)
                if not plans.steps and self.goal_reached(belief):
                    self.step_kind = "act"
                    return Action(ActionKind.STOP), plans.record("goal reached", replanned)
                if not plans.holds(*self.planning_view(belief)):  # the belief changed what the rest relied on
                    replanned = self.replan(belief) or replanned
                    plans.last_signature = current
        self.step_kind = "recover"
        return Action(ActionKind.ROTATE_LEFT), plans.record("idle: turning to look around", replanned)

    def _circling(self, routine: Routine) -> bool:
        """Whether ``routine`` navigates (a plan step's approach, an inspection, a frontier) and has
        ``_stalled``: to be given up, its target blamed or its exploration goal marked unreachable."""
        return routine.goal is not None and self._stalled(routine)

    def _stalled(self, routine: Routine) -> bool:
        """Whether ``routine``'s approach has gone ``steps_without_progress`` actions without shortening the
        navigator's path to its goal by 0.25 m (the path, not the straight line: a detour round a table first
        leads away). Steps without a path this step (facing, acting) do not count."""
        nav = self.navigation
        if nav is None or not nav.path or nav.target_id != routine.target_id:
            return False
        remaining = sum(math.dist(a, b) for a, b in zip(nav.path, nav.path[1:], strict=False))
        if remaining < routine.nearest - 0.25:
            routine.nearest, routine.stalled = remaining, 0
        else:
            routine.stalled += 1
        return routine.stalled >= self.rules.steps_without_progress

    def replan(self, belief: Belief) -> bool:
        """Plan now; False when there was nothing to plan for (the plan book says why)."""
        objects, state = self.planning_view(belief)
        self.plans.need_plan = False
        if belief.holding is not None and self.ledger.left_out(belief.holding):
            self.plans.explore(f"setting down {belief.holding} first")
            return False
        if not objects or not self.goal_types <= set(objects.values()):
            self.plans.explore("goal objects not found yet")
            return False
        self.plans.solve(objects, state, belief.step)
        return True

    # ----------------------------------------------------------------- routines

    def next_routine(self, belief: Belief, observation: Observation) -> Routine:
        confirmed = self.confirmed(belief)
        drop = self.exploration.set_down(belief, observation, confirmed)
        if drop is not None:
            return drop
        if self.plans.steps:
            return self._compile(self.plans.steps[0], belief)
        nearer = self._approach_nearer(belief)
        if nearer is not None:
            return nearer
        missing = set(self.goal_types - {o.cls for o in self.relevant(belief)})
        return self.exploration.routine(belief, observation, confirmed, missing)

    def _compile(self, step: PlanStep, belief: Belief, exploring: bool = False) -> Routine:
        return self.compiler.compile(step, belief, standing_at=self.pose, camera_height=self.camera_height,
                                     approach_ended=self.approach_ended, exploring=exploring)

    def _note_navigation(self, routine: Routine, path: tuple[tuple[float, float], ...],
                         waypoint: tuple[float, float] | None) -> None:
        goal = routine.goal
        assert goal is not None
        purpose = "frontier" if routine.target_id is None else "viewpoint" if routine.viewpoint else "object"
        blocked = () if self.navigation is None else self.navigation.blocked
        self.navigation = NavigationRecord(path, (goal.x, goal.y, goal.radius), purpose, routine.target_id,
                                           waypoint, blocked)

    def routine_action(self, routine: Routine, belief: Belief, observation: Observation) -> Action | None:
        """The routine's next low-level action; None when it has nothing more to do (or was given up:
        then ``self.routine`` is None)."""
        pose = observation.pose
        if routine.kind is RoutineKind.STOP:
            return Action(ActionKind.STOP)
        if routine.kind is RoutineKind.LOOK_AROUND:
            return routine.queue.popleft() if routine.queue else None
        if routine.target_id is not None:
            try:  # follow the latest estimate of the object
                obj = belief.object(routine.target_id)
            except KeyError:
                return None
            if routine.goal is not None and routine.viewpoint:
                routine.goal = replace(routine.goal, face=obj.position)
            elif routine.goal is not None:
                routine.goal = replace(routine.goal, x=obj.position[0], y=obj.position[1], face=obj.position)
            self.compiler.aim(routine, obj, belief)
        if routine.goal is not None and not routine.faced:
            step = self.navigator.decide(self.grid, pose, routine.goal)
            self._note_navigation(routine, step.path, step.waypoint)
            if step.action is not None:
                return step.action
            if not step.reached:
                self.give_up(routine, step.reason or "no path")
                return None
            routine.faced = True  # the navigator turns to face goal.face before it reports reached
            if routine.goal.look_around:
                routine.queue.extendleft(reversed(look_around(observation)))
        if routine.queue:
            return routine.queue.popleft()
        if routine.primitive is not None and not routine.done:
            doubt = self._doubt(routine, belief)
            if doubt:
                if routine.second_looks >= self.rules.second_looks_before_pickup:
                    if routine.primitive.kind is ActionKind.PUT:
                        # what the Put would land on is not the receptacle the plan meant: leave that symbol out,
                        # keep the carried thing for another one
                        assert routine.target_id is not None  # a doubt is only raised about a target
                        self.ledger.leave_out(routine.target_id)
                        self._drop(routine, doubt)
                    else:
                        self.give_up(routine, doubt)
                    return None
                routine.second_looks += 1
                return Action(ActionKind.LOOK_DOWN if pose.horizon < 30.0 - 1e-6 else ActionKind.LOOK_UP)
            return routine.primitive
        return None

    def _part_of(self, part: str, host: str) -> bool:
        """Whether nearly every ``host`` in the training scenes holds a ``part`` (a sink its basin)."""
        return self.exploration.priors().host_chance(part, host) >= self.rules.inspect_certain

    def _doubt(self, routine: Routine, belief: Belief) -> str:
        """Why the routine's PickUp or (a plan's) Put might act on another thing than its target ('' if none)."""
        primitive, target = routine.primitive, routine.target_id
        if primitive is None or target is None:
            return ""
        if primitive.kind is ActionKind.PICK_UP:
            return pickup_doubt(target, belief, self.rules, self.put_on.get(target))
        if primitive.kind is ActionKind.PUT and routine.step is not None and primitive.target is not None:
            return put_doubt(target, primitive.target, belief, self._part_of)
        return ""


def step_kind(routine: Routine, action: Action) -> str:
    """What ``action``, the next of ``routine``, is for (``ogamus.agent.loop.STEP_KINDS``)."""
    if action.kind is ActionKind.STOP:
        return "act"
    if routine.step is None:  # not the plan's: exploring, walking nearer (a success distance), setting down
        if routine.label.startswith("explore"):
            return "explore"
        return "approach" if routine.label.startswith("approach") else "recover"
    if routine.primitive is not None and action.kind is routine.primitive.kind:
        return "act"
    if routine.failures > 0 or routine.second_looks > 0:  # after a failed action, or a doubt before a PickUp
        return "recover"
    return "approach"
