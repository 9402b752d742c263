"""The executive's parts through their public seams: the replanning rule, the failure ledger, the goal-trust
policy's reading of a goal, the recorded tunables, and the one episode loop every agent runs in."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from ogamus.agent.agent import Agent
from ogamus.agent.config import AgentConfig, ExecutiveConfig
from ogamus.agent.ledger import FailureLedger
from ogamus.agent.loop import Decision, StageClock, run_loop, simulator_name
from ogamus.agent.replanning import PlanBook, signature
from ogamus.agent.testing import StepCollector
from ogamus.agent.trust import GoalTrust, goal_polarity
from ogamus.core.errors import ConfigError
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    EpisodeInfo,
    EpisodeSpec,
    ObjectBelief,
    Observation,
    SceneSpec,
)
from ogamus.core.version import code_version
from ogamus.eval.baselines import RandomAgent, RandomAgentConfig
from ogamus.planning import PLANNERS, Goal, load_domain
from ogamus.sim import HouseholdEnv, SimConfig

APPLE = ObjectBelief("apple_0", "apple", (1.0, 0.0, 0.9), (0.1, 0.1, 0.1), 3, 1.0, 0, 3)
PLATE = ObjectBelief("plate_0", "plate", (1.0, 0.2, 0.85), (0.3, 0.3, 0.05), 3, 1.0, 0, 3)


def book() -> PlanBook:
    goal = Goal.parse("(exists (?o1 - apple ?o2 - plate) (on ?o1 ?o2))")
    return PlanBook(load_domain("on"), goal, PLANNERS.create("fast-downward"), "fast-downward", 10.0)


def test_the_signature_ignores_what_changes_with_every_move() -> None:
    still = Belief(step=1, objects=(APPLE, PLATE), state=frozenset({Atom("discovered", ("apple_0",))}))
    moved = Belief(step=2, objects=(APPLE, PLATE), state=still.state | {Atom("close_to", ("apple_0",)),
                                                                        Atom("viewing", ("plate_0",))})
    assert signature([APPLE, PLATE], still) == signature([APPLE, PLATE], moved)
    on = Belief(step=3, objects=(APPLE, PLATE), state=still.state | {Atom("on", ("apple_0", "plate_0"))})
    assert signature([APPLE, PLATE], on) != signature([APPLE, PLATE], still)
    assert signature([APPLE], on) == signature([APPLE], still)  # atoms over objects that do not matter


def test_the_replanning_rule_plans_when_idle_and_dropped_or_when_what_the_plan_rests_on_changed() -> None:
    plans = book()
    first = signature([APPLE], Belief())
    assert plans.due(idle=True, exploring=False, current=first)  # nothing planned yet
    plans.need_plan, plans.last_signature = False, first
    assert not plans.due(idle=True, exploring=False, current=first)
    assert not plans.due(idle=False, exploring=False, current=("changed",))  # busy with a plan step: keep it
    assert plans.due(idle=False, exploring=True, current=("changed",))  # exploring: a new object may give a plan
    plans.drop("the put failed")
    assert plans.need_plan and plans.steps == [] and plans.due(idle=True, exploring=False, current=first)
    assert plans.record("x", replanned=False).message == "the put failed"


def test_the_plan_book_solves_and_counts_only_real_planner_calls() -> None:
    plans = book()
    objects = {"apple_0": "apple", "plate_0": "plate"}
    plans.solve(objects, set(), step=0)
    assert plans.status == "solved" and [s.name for s in plans.steps][-1].startswith("put")
    assert plans.holds(objects, set())
    plans.solve(objects, set(), step=1)  # same problem: the cache answers
    assert plans.planner_calls == 1
    assert not plans.holds({"apple_0": "apple"}, set())  # the plan names an object no longer relevant


def test_the_ledger_leaves_an_object_out_after_the_configured_failures() -> None:
    ledger = FailureLedger(ExecutiveConfig(failures_to_leave_out=3))
    for _ in range(2):
        ledger.blame("plate_0", (1.0, 2.0))
    assert not ledger.left_out("plate_0") and ledger.failed_from["plate_0"] == (1.0, 2.0)
    ledger.blame("plate_0", (0.0, 0.0))
    assert ledger.left_out("plate_0")
    ledger.blame_carried("apple_0")  # a carried thing that would not go down is left out at once
    assert ledger.left_out("apple_0")
    ledger.put_missed("sinkbasin_0", (0.5, 0.5))
    assert ledger.put_misses["sinkbasin_0"] == 1 and ledger.failures["sinkbasin_0"] == 1


def test_an_object_left_out_is_taken_back_once_after_the_configured_steps() -> None:
    ledger = FailureLedger(ExecutiveConfig(forgive_after=40))
    ledger.tick(10)
    ledger.blame("remotecontrol_0", (1.0, 2.0))
    ledger.tick(12)
    ledger.blame("remotecontrol_0", (1.0, 2.0))
    assert ledger.left_out("remotecontrol_0")
    ledger.tick(51)
    assert ledger.left_out("remotecontrol_0")
    ledger.tick(52)  # 40 steps after it was left out
    assert not ledger.left_out("remotecontrol_0")
    assert ledger.failed_from["remotecontrol_0"] == (1.0, 2.0)  # the next approach still comes from elsewhere
    ledger.blame("remotecontrol_0", (0.0, 0.0))
    ledger.blame("remotecontrol_0", (0.0, 0.0))
    ledger.tick(500)
    assert ledger.left_out("remotecontrol_0")  # once only
    never = FailureLedger(ExecutiveConfig(forgive_after=0))
    never.blame_carried("apple_0")
    never.tick(1000)
    assert never.left_out("apple_0")
    with pytest.raises(ConfigError, match="forgive_after"):
        ExecutiveConfig(forgive_after=-1)


@pytest.mark.parametrize(("goal", "asserted", "negated"), [
    ("(exists (?o - drawer) (open ?o))", {"open"}, set()),
    ("(exists (?o - drawer) (not (open ?o)))", set(), {"open"}),
    ("(exists (?o1 - apple ?o2 - plate) (on ?o1 ?o2))", {"on"}, set()),
    ("(exists (?o - garbagecan) (and (viewing ?o) (close_to ?o)))", set(), set()),  # recomputed each step
])
def test_the_trust_policy_reads_which_goal_atoms_need_checking(goal: str, asserted: set[str],
                                                              negated: set[str]) -> None:
    assert goal_polarity(Goal.parse(goal)) == (frozenset(asserted), frozenset(negated))


def test_an_action_aimed_at_an_object_counts_as_tried_whatever_its_result() -> None:
    trust = GoalTrust(Goal.parse("(exists (?o - drawer) (open ?o))"), epsilon=0.1)
    seen = Belief(state=frozenset({Atom("inspected", ("drawer_0",))}))
    assert not trust.checked(seen, "drawer_0")
    trust.note(Action(ActionKind.OPEN, (1.0, 0.0, 0.5), "drawer_0"))
    trust.note(Action(ActionKind.ROTATE_LEFT))
    assert trust.checked(seen, "drawer_0") and trust.acted_on == {"drawer_0"}


def test_the_executive_tunables_are_recorded_and_read_back() -> None:
    config = AgentConfig(executive=ExecutiveConfig(unseen_arrivals_to_give_up=7))
    data = config.to_dict()
    assert data["executive"]["unseen_arrivals_to_give_up"] == 7
    assert AgentConfig.from_dict(data) == config
    older = {k: v for k, v in AgentConfig().to_dict().items() if k not in ("executive", "map")}
    assert AgentConfig.from_dict(older) == AgentConfig()  # recordings made before hold the defaults' values
    with pytest.raises(ConfigError, match="routines_per_step"):
        ExecutiveConfig(routines_per_step=0)
    with pytest.raises(ConfigError, match="unknown key"):
        AgentConfig.from_dict({**data, "executive": {"no_such_rule": 1}})


SPEC = EpisodeSpec("loop-test", "objnav", SceneSpec("living_room", 2000),
                   "(exists (?o - sofa) (and (viewing ?o) (close_to ?o)))", "objnav", (3.375, 2.525, 0.0), 90.0,
                   max_steps=6)


@pytest.fixture(scope="module")
def env() -> Iterator[HouseholdEnv]:
    with HouseholdEnv(SimConfig()) as e:
        yield e


class Scripted:
    """Turns, then stops at step ``stop_at``; keeps what the loop told it."""

    planner_calls = 3

    def __init__(self, stop_at: int) -> None:
        self.stop_at = stop_at
        self.results: list[ActionResult] = []

    def decide(self, t: int, observation: Observation, clock: StageClock) -> Decision:
        with clock("thinking"):
            kind = ActionKind.STOP if t == self.stop_at else ActionKind.ROTATE_LEFT
        return Decision(Action(kind), Belief(step=observation.step))

    def after(self, action: Action, result: ActionResult) -> None:
        self.results.append(result)


def info(env: HouseholdEnv) -> EpisodeInfo:
    return EpisodeInfo(SPEC, "", {}, code_version(), simulator_name(env))


def test_the_loop_stops_on_stop_reports_every_step_and_times_its_stages(env: HouseholdEnv) -> None:
    steps, progress = StepCollector(), []
    policy = Scripted(stop_at=2)
    outcome = run_loop(env, SPEC, policy, info, observers=[steps], on_progress=progress.append)
    assert (outcome.steps, outcome.stopped, outcome.reason, outcome.planner_calls) == (3, True, "stop", 3)
    assert [r.step for r in steps.records] == [0, 1, 2] and progress == [1, 2, 3]
    assert [r.action.kind for r in steps.records if r.action] == [ActionKind.ROTATE_LEFT] * 2 + [ActionKind.STOP]
    assert len(policy.results) == 3 and {"thinking", "environment"} <= set(outcome.stage_seconds)
    budget = run_loop(env, SPEC, Scripted(stop_at=99), info)
    assert (budget.steps, budget.stopped, budget.reason) == (6, False, "budget")


def test_the_agent_and_the_random_baseline_run_in_the_same_loop(env: HouseholdEnv) -> None:
    """Both record the same kind of episode start (the simulator named the same way) and time the
    environment the same way."""
    starts: list[EpisodeInfo] = []

    class Starts(StepCollector):
        def on_episode_start(self, episode: EpisodeInfo) -> None:
            starts.append(episode)

    for agent in (Agent(AgentConfig()), RandomAgent(RandomAgentConfig(actions=("RotateLeft", "RotateRight")))):
        steps = StepCollector()
        outcome = agent.run(env, SPEC, observers=[steps, Starts()])
        assert outcome.steps == len(steps.records) and "environment" in outcome.stage_seconds
    assert starts[0].simulator == starts[1].simulator == simulator_name(env)


def test_the_agents_steps_say_what_the_navigator_thought(env: HouseholdEnv) -> None:
    steps = StepCollector()
    to_the_box = EpisodeSpec("nav-test", "open", SceneSpec("living_room", 2000), "(exists (?o - box) (open ?o))",
                             "open_close", (3.375, 2.525, 0.0), 90.0, max_steps=30)
    Agent(AgentConfig()).run(env, to_the_box, observers=[steps])
    navigated = [r.navigation for r in steps.records if r.navigation is not None and r.navigation.path]
    assert navigated, "no step of the episode followed a path"
    first = navigated[0]
    assert first.purpose in ("frontier", "object", "viewpoint") and first.path[0] is not None
    assert first.goal is not None and first.goal[2] > 0.0
    from ogamus.core.types import NavigationRecord

    assert NavigationRecord.from_dict(first.to_dict()) == first


def test_every_step_of_the_agent_says_what_it_was_for(env: HouseholdEnv) -> None:
    """The split of an episode's steps into exploring, approaching, acting and recovering covers every step;
    the random baseline does not say."""
    from ogamus.agent.loop import STEP_KINDS

    apple_on_pot = EpisodeSpec("kinds-test", "on", SceneSpec("kitchen", 0), "(exists (?o1 - apple ?o2 - pot) "
                               "(on ?o1 ?o2))", "on", (3.525, 3.975, 0.0), 180.0, max_steps=25)  # train_on's first
    for explorer in ("frontier", "semantic"):
        outcome = Agent(AgentConfig(explorer=explorer)).run(env, apple_on_pot)
        assert set(outcome.step_kinds) <= set(STEP_KINDS)
        assert sum(outcome.step_kinds.values()) == outcome.steps
        assert outcome.step_kinds.get("explore", 0) > 0  # the goal objects are not in view at the start
    random = RandomAgent(RandomAgentConfig(actions=("RotateLeft",))).run(env, SPEC)
    assert random.step_kinds == {}


def test_the_step_kind_of_a_routine_action() -> None:
    from ogamus.agent.executive import step_kind
    from ogamus.agent.routines import Routine, RoutineKind
    from ogamus.planning import PlanStep

    pick = Action(ActionKind.PICK_UP, (1.0, 0.0, 0.9), "apple_0")
    step = PlanStep("pickup", ("apple_0",))
    routine = Routine("(pickup apple_0)", step, RoutineKind.PRIMITIVE, primitive=pick)
    assert step_kind(routine, Action(ActionKind.MOVE_AHEAD)) == "approach"
    assert step_kind(routine, pick) == "act"
    routine.failures = 1
    assert step_kind(routine, Action(ActionKind.MOVE_AHEAD)) == "recover"
    assert step_kind(Routine("explore: inspect fridge_0", None, RoutineKind.NAVIGATE),
                     Action(ActionKind.OPEN, (0.0, 0.0, 1.0), "fridge_0")) == "explore"
    assert step_kind(Routine("set down apple_0 on table_0", None, RoutineKind.PRIMITIVE),
                     Action(ActionKind.ROTATE_LEFT)) == "recover"
    assert step_kind(routine, Action(ActionKind.STOP)) == "act"


def test_an_approach_whose_path_stops_getting_shorter_is_given_up_after_the_configured_steps() -> None:
    from ogamus.agent.executive import Executive
    from ogamus.agent.routines import Routine, RoutineKind
    from ogamus.core.types import NavigationRecord
    from ogamus.planning import PlanStep

    goal = Goal.parse("(exists (?o1 - apple ?o2 - plate) (on ?o1 ?o2))")
    spec = EpisodeSpec("stall-test", "on", SceneSpec("kitchen", 0), str(goal), "on", (0.0, 0.0, 0.0), 0.0)
    config = AgentConfig(executive=ExecutiveConfig(steps_without_progress=3))
    executive = Executive(config, PLANNERS.create("fast-downward"), load_domain("on"), goal, spec)
    routine = Routine("(pickup apple_0)", PlanStep("pickup", ("apple_0",)), RoutineKind.NAVIGATE,
                      target_id="apple_0")

    def path(length: float) -> NavigationRecord:
        return NavigationRecord(path=((0.0, 0.0), (length, 0.0)), target_id="apple_0")

    executive.navigation = path(4.0)
    assert not executive._stalled(routine)  # the first path sets the mark
    executive.navigation = path(3.9)  # 0.1 m shorter is no progress yet
    assert not executive._stalled(routine) and not executive._stalled(routine)
    executive.navigation = path(3.5)  # 0.5 m shorter: progress, the count starts again
    assert not executive._stalled(routine) and routine.stalled == 0
    executive.navigation = path(5.0)  # a detour found: longer
    assert [executive._stalled(routine) for _ in range(3)] == [False, False, True]
    executive.navigation = None  # facing or acting: no path, nothing counted
    assert not executive._stalled(routine)


def test_inspections_and_frontiers_that_circle_are_given_up_as_approaches_are() -> None:
    """An exploration routine has no plan step; circling a table to inspect a bowl took 75 steps before the
    rule counted exploration too."""
    from ogamus.agent.executive import Executive
    from ogamus.agent.routines import Routine, RoutineKind
    from ogamus.core.types import NavigationRecord
    from ogamus.mapping import NavigationGoal

    goal = Goal.parse("(exists (?o1 - tomato ?o2 - pot) (on ?o1 ?o2))")
    spec = EpisodeSpec("stall-test", "on", SceneSpec("kitchen", 0), str(goal), "on", (0.0, 0.0, 0.0), 0.0)
    executive = Executive(AgentConfig(executive=ExecutiveConfig(steps_without_progress=3)),
                          PLANNERS.create("fast-downward"), load_domain("on"), goal, spec)
    inspect = Routine("explore: inspect bowl_1", None, RoutineKind.NAVIGATE, goal=NavigationGoal(1.0, 0.0, 0.7),
                      target_id="bowl_1")
    frontier = Routine("explore: go to (3.00, 0.00)", None, RoutineKind.NAVIGATE, goal=NavigationGoal(3.0, 0.0))
    looking = Routine("explore: look around", None, RoutineKind.LOOK_AROUND)
    for routine, target in ((inspect, "bowl_1"), (frontier, None)):
        executive.navigation = NavigationRecord(path=((0.0, 0.0), (2.0, 0.0)), target_id=target)
        assert [executive._circling(routine) for _ in range(4)] == [False, False, False, True]
    assert not any(executive._circling(looking) for _ in range(5))  # nothing to get nearer to


def test_a_small_thing_whose_near_approach_failed_is_approached_from_farther() -> None:
    from ogamus.agent.compiler import approach_radius

    phone = ObjectBelief("cellphone_0", "cellphone", (1.0, 0.0, 0.9), (0.1, 0.1, 0.02), 3, 1.0, 0, 3,
                         bounds=((0.95, -0.05, 0.89), (1.05, 0.05, 0.91)))
    near = approach_radius(phone, 1.5, 1.0)
    far = approach_radius(phone, 1.5, 1.0, small=False)
    assert near == ExecutiveConfig().small_approach and far == 1.0


def test_another_viewpoint_is_one_the_agent_can_reach_on_the_map() -> None:
    """A free pocket beyond the target, cut off from where the agent stands, is no viewpoint: a point there
    was chosen again and again and found no path each time."""
    import numpy as np

    from ogamus.agent.compiler import ActionCompiler
    from ogamus.core.types import GridSnapshot
    from ogamus.mapping import OccupancyMap

    cells = np.full((60, 60), 100, np.int8)  # 0.1 m cells, origin (0, 0): row = y, col = x
    cells[25:36, 5:21] = 0  # the corridor the agent stands in, west of the target
    cells[26:35, 36:45] = 0  # the pocket east of it, walled off
    grid = OccupancyMap.from_snapshot(GridSnapshot(0.0, 0.0, 0.1, cells))
    ledger = FailureLedger(ExecutiveConfig())
    target = ObjectBelief("mug_0", "mug", (3.0, 3.0, 0.8), (0.1, 0.1, 0.1), 5, 1.0, 0, 5)
    ledger.blame("mug_0", (1.75, 3.0))  # from the corridor's farthest standing point: none farther on that side
    compiler = ActionCompiler(ExecutiveConfig(), 1.0, grid, ledger)
    assert compiler.other_viewpoint(target, (1.25, 3.0)) is None
    cells[28:33, 20:37] = 0  # a passage into the pocket: now it is a viewpoint
    grid = OccupancyMap.from_snapshot(GridSnapshot(0.0, 0.0, 0.1, cells))
    point = ActionCompiler(ExecutiveConfig(), 1.0, grid, ledger).other_viewpoint(target, (1.25, 3.0))
    assert point is not None and point[0] > 3.0


def test_with_one_open_side_the_other_viewpoint_is_farther_on_that_side() -> None:
    """A bowl on a shelf's lowest board against a wall: the board above hid it from 0.5 m, and the only other
    views are from farther in front (from 1.25 m it was in view)."""
    import math

    import numpy as np

    from ogamus.agent.compiler import VIEWPOINT_DISTANCES, ActionCompiler
    from ogamus.core.types import GridSnapshot
    from ogamus.mapping import OccupancyMap

    cells = np.full((60, 60), 100, np.int8)  # 0.1 m cells, origin (0, 0): row = y, col = x
    cells[10:28, 27:34] = 0  # a passage in front of (south of) the shelf, which stands at a wall at y = 2.8
    grid = OccupancyMap.from_snapshot(GridSnapshot(0.0, 0.0, 0.1, cells))
    ledger = FailureLedger(ExecutiveConfig())
    bowl = ObjectBelief("bowl_0", "bowl", (3.0, 3.0, 0.15), (0.15, 0.15, 0.07), 3, 1.0, 0, 3)
    assert ledger.arrived("bowl_0", Belief(objects=(bowl,), step=5), (3.0, 2.5)) is False  # not in view
    assert "bowl_0" not in ledger.avoid_from  # once may be a missed detection: look again from there
    ledger.arrived("bowl_0", Belief(objects=(bowl,), step=7), (3.05, 2.5))  # the same view again
    assert ledger.avoid_from["bowl_0"] == (3.05, 2.5) and ledger.failures["bowl_0"] == 0
    point = ActionCompiler(ExecutiveConfig(), 1.0, grid, ledger).other_viewpoint(bowl, (3.05, 2.5))
    assert point is not None and math.isclose(math.dist(point, bowl.position[:2]), max(VIEWPOINT_DISTANCES))
    assert abs(point[0] - 3.0) < 1e-9 and point[1] < 2.5  # straight in front, the farthest first
    in_view = frozenset({Atom("viewing", ("bowl_0",)), Atom("close_to", ("bowl_0",))})
    seen = Belief(objects=(bowl,), step=9, state=in_view)
    ledger.arrived("bowl_0", seen, point)
    assert "bowl_0" not in ledger.avoid_from  # seen from there: the next approach is the usual one
