import pytest

from ogamus.belief import ActionEffect, StateConfig, resolve_action_effect, update_state
from ogamus.core import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    Belief,
    ConfigError,
    ObjectBelief,
    Observation,
    Pose,
    Vec3,
)
from ogamus.perception import PerceptionPipeline
from ogamus.perception.detectors import DETECTORS
from ogamus.perception.testing import SyntheticObject, synthetic_observation, three_object_room

ON = Atom("on", ("apple_0", "diningtable_0"))
OPEN = Atom("open", ("fridge_0",))
NOTHING = ActionEffect(holding=None)


def _obj(oid: str, cls: str, lo: Vec3, hi: Vec3, seen: bool = True, sightings: int = 2) -> ObjectBelief:
    centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
    size = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
    return ObjectBelief(oid, cls, centre, size, sightings, 0.9, 0, 0, (0, 0, 5, 5) if seen else None, seen, (lo, hi))


APPLE = _obj("apple_0", "apple", (1.75, -0.05, 0.75), (1.85, 0.05, 0.85))
TABLE = _obj("diningtable_0", "diningtable", (1.5, -0.4, 0.0), (2.3, 0.4, 0.75))
FRIDGE = _obj("fridge_0", "fridge", (2.0, 1.0, 0.0), (2.7, 1.7, 1.8), sightings=1)
OBJECTS = (APPLE, TABLE, FRIDGE)


def _state(predictions: dict[Atom, float], previous: Belief | None = None, effect: ActionEffect = NOTHING,
           epsilon: float = 0.1, objects: tuple[ObjectBelief, ...] = OBJECTS) -> frozenset[Atom]:
    return update_state(previous or Belief(), objects, predictions, effect, StateConfig(epsilon=epsilon))[1]


def test_atoms_enter_the_state_at_one_minus_epsilon() -> None:
    assert ON in _state({ON: 0.95})
    assert ON in _state({ON: 0.9})
    assert ON not in _state({ON: 0.85})
    assert ON in _state({ON: 0.85}, epsilon=0.2)
    probabilities, _ = update_state(Belief(), OBJECTS, {ON: 0.85}, NOTHING)
    assert dict(probabilities)[ON] == 0.85  # recorded even when not believed


def test_believed_atoms_leave_only_on_confident_contrary_evidence() -> None:
    believed = Belief(probabilities=((ON, 0.95),), state=frozenset({ON}))
    assert ON in _state({ON: 0.5}, believed)  # uncertain: keep what we believed
    assert ON not in _state({ON: 0.1}, believed)
    assert ON not in _state({ON: 0.02}, believed)


def test_unreported_atoms_are_remembered_but_close_to_and_viewing_are_not() -> None:
    close = Atom("close_to", ("fridge_0",))
    viewing = Atom("viewing", ("fridge_0",))
    previous = Belief(probabilities=((ON, 0.97), (close, 1.0), (viewing, 1.0)), state=frozenset({ON, close, viewing}))
    probabilities, state = update_state(previous, OBJECTS, {}, NOTHING)
    assert ON in state and dict(probabilities)[ON] == 0.97
    assert close not in state and viewing not in state


def test_tracked_and_derived_atoms() -> None:
    close, viewing = Atom("close_to", ("apple_0",)), Atom("viewing", ("apple_0",))
    state = _state({close: 1.0, viewing: 1.0, Atom("hand_free"): 0.0})
    assert Atom("hand_free") in state  # tracked from actions, not from the predictor
    assert {a for a in state if a.predicate == "discovered"} == {Atom("discovered", ("apple_0",)),
                                                                  Atom("discovered", ("diningtable_0",))}
    assert Atom("inspected", ("apple_0",)) in state
    later = _state({}, Belief(state=state))
    assert Atom("inspected", ("apple_0",)) in later and close not in later  # inspected stays
    holding = _state({}, effect=ActionEffect(holding="apple_0"))
    assert Atom("holding", ("apple_0",)) in holding and Atom("hand_free") not in holding


def _observation(action: Action, success: bool = True) -> Observation:
    result = ActionResult.ok() if success else ActionResult.failed("too far")
    return synthetic_observation(three_object_room(), Pose(0.6, 0.0, 1.5, 0.0, 30.0), step=5,
                                 last_action=action, last_result=result)


def test_pickup_put_open_close_effects_are_resolved() -> None:
    previous = Belief(objects=OBJECTS, state=frozenset({ON}))
    pick = resolve_action_effect(_observation(Action(ActionKind.PICK_UP, (1.8, 0.0, 0.8))), previous)
    assert pick == ActionEffect(holding="apple_0", released="apple_0")
    failed = resolve_action_effect(_observation(Action(ActionKind.PICK_UP, (1.8, 0.0, 0.8)), False), previous)
    assert failed == ActionEffect(holding=None)
    holding = Belief(objects=OBJECTS, holding="apple_0")
    put = resolve_action_effect(_observation(Action(ActionKind.PUT, (2.0, 0.2, 0.75))), holding)
    assert put.holding is None and put.added == {Atom("on", ("apple_0", "diningtable_0"))}
    assert put.placed == ("apple_0", (2.0, 0.2, 0.75))
    into = resolve_action_effect(_observation(Action(ActionKind.PUT, (2.3, 1.3, 0.9))), holding)
    assert into.added == {Atom("inside", ("apple_0", "fridge_0"))}
    opened = resolve_action_effect(_observation(Action(ActionKind.OPEN, (2.0, 1.2, 1.0), "fridge_0")), previous)
    assert opened.added == {OPEN} and opened.manipulated == "fridge_0"
    closed = resolve_action_effect(_observation(Action(ActionKind.CLOSE, (2.0, 1.2, 1.0))), previous)
    assert closed.deleted == {OPEN} and closed.manipulated == "fridge_0"
    nowhere = resolve_action_effect(_observation(Action(ActionKind.OPEN, (9.0, 9.0, 1.0))), previous)
    assert nowhere == ActionEffect(holding=None)  # no openable within effect_radius


def test_action_effects_win_at_their_step_and_then_persist_until_contradicted() -> None:
    open_effect = ActionEffect(holding=None, added=frozenset({OPEN}), manipulated="fridge_0")
    now = _state({OPEN: 0.0}, effect=open_effect)  # the predictor disagrees: the effect wins
    assert OPEN in now and Atom("manipulated", ("fridge_0",)) in now
    believed = Belief(state=now)
    assert OPEN in _state({}, believed)  # out of view
    assert OPEN in _state({OPEN: 0.6}, believed)  # uncertain
    assert OPEN not in _state({OPEN: 0.05}, believed)  # confidently closed
    assert Atom("manipulated", ("fridge_0",)) in _state({OPEN: 0.05}, believed)
    pick = ActionEffect(holding="apple_0", released="apple_0")
    assert ON not in _state({ON: 1.0}, Belief(state=frozenset({ON})), pick)  # picked up: on nothing


PLATE = _obj("plate_0", "plate", (1.7, -0.15, 0.75), (1.95, 0.15, 0.78))
ON_PLATE = Atom("on", ("apple_0", "plate_0"))


def test_a_put_object_seen_resting_on_something_else_rests_there() -> None:
    holding = Belief(objects=(*OBJECTS, PLATE), holding="apple_0")
    put = ActionEffect(holding=None, added=frozenset({ON}), released="apple_0", placed=("apple_0", (1.8, 0.0, 0.8)))
    with_plate = (*OBJECTS, PLATE)
    # seen on the plate the Put did not name: the plate, not the meant table
    seen = _state({ON_PLATE: 0.97, ON: 0.03}, holding, put, objects=with_plate)
    assert ON_PLATE in seen and ON not in seen
    assert ON_PLATE in _state({ON_PLATE: 0.97}, holding, put, objects=with_plate)  # the table not judged at all
    # not seen (or not confidently) elsewhere: the effect wins, as at any effect's step
    assert _state({}, holding, put, objects=with_plate) >= {ON}
    unsure = _state({ON_PLATE: 0.8, ON: 0.1}, holding, put, objects=with_plate)
    assert ON in unsure and ON_PLATE not in unsure
    # seen confidently on what the Put named, too: the effect stands
    assert ON in _state({ON: 0.95, ON_PLATE: 0.92}, holding, put, objects=with_plate)
    # the old support of a just-picked object goes, whatever the predictor says
    pick = ActionEffect(holding="apple_0", released="apple_0")
    assert ON_PLATE not in _state({ON_PLATE: 1.0}, Belief(state=frozenset({ON_PLATE})), pick, objects=with_plate)


def test_the_predictor_judges_a_just_put_object_where_it_landed() -> None:
    """The predictor is asked with the belief's holding after the action: an object held until this frame's
    Put is judged on where it is seen, not left out as the held object."""
    asked: list[str | None] = []

    class Recording:
        requires_ground_truth = False

        def predict(self, observation: Observation, belief: Belief, objects: object) -> dict[Atom, float]:
            asked.append(belief.holding)
            return {}

    pipeline = PerceptionPipeline(DETECTORS.create("gt"), Recording())
    room = three_object_room()
    view = Pose(0.6, 0.0, 1.5, 0.0, 30.0)
    put = synthetic_observation(room, view, step=3, last_action=Action(ActionKind.PUT, (1.8, 0.0, 0.76)),
                                last_result=ActionResult.ok())
    pipeline.step(put, Belief(objects=OBJECTS, holding="apple_0"))
    pick = synthetic_observation(room, view, step=4, held="apple_a",
                                 last_action=Action(ActionKind.PICK_UP, (1.8, 0.0, 0.8), "apple_0"),
                                 last_result=ActionResult.ok())
    pipeline.step(pick, Belief(objects=OBJECTS))
    assert asked == [None, "apple_0"]


def test_state_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="epsilon"):
        StateConfig(epsilon=1.5)


def test_pick_up_and_put_through_the_pipeline() -> None:
    """See the apple on the table, pick it up, put it down farther along the table."""
    pipeline = PerceptionPipeline.from_names("gt", "gt")
    room = three_object_room()
    view = Pose(0.6, 0.0, 1.5, 0.0, 30.0)
    belief = Belief()
    for step in range(2):
        belief = pipeline.step(synthetic_observation(room, view, step=step), belief)
    assert ON in belief.state and Atom("discovered", ("apple_0",)) in belief.state
    picked = synthetic_observation(room, view, step=2, held="apple_a",
                                   last_action=Action(ActionKind.PICK_UP, (1.78, 0.0, 0.8), "apple_0"),
                                   last_result=ActionResult.ok())
    belief = pipeline.step(picked, belief)
    assert belief.holding == "apple_0"
    assert Atom("holding", ("apple_0",)) in belief.state and Atom("hand_free") not in belief.state
    assert not any(a.predicate == "on" for a in belief.state)
    # the fridge is cut by the border; never seen whole, it still gets its one symbol
    assert [o.id for o in belief.objects] == ["apple_0", "diningtable_0", "fridge_0"]
    moved = tuple(SyntheticObject("apple_a", "apple", (2.0, 0.2, 0.75), (2.1, 0.3, 0.85), parent="diningtable_a")
                  if o.id == "apple_a" else o for o in room)
    put = synthetic_observation(moved, view, step=3, last_action=Action(ActionKind.PUT, (2.05, 0.25, 0.75)),
                                last_result=ActionResult.ok())
    belief = pipeline.step(put, belief)
    assert belief.holding is None and Atom("hand_free") in belief.state
    assert ON in belief.state
    apple = belief.object("apple_0")
    assert apple.position[0] == pytest.approx(2.05, abs=0.05) and apple.position[1] == pytest.approx(0.25, abs=0.05)
    assert [o.id for o in belief.objects] == ["apple_0", "diningtable_0", "fridge_0"]  # no duplicate apple
