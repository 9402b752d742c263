import pytest

from ogamus.core import Atom, GoalParseError
from ogamus.planning import And, Exists, Goal, GoalAtom, Not, load_domain, parse_domain, parse_goal

# the four goal forms of the reference's task files (on, open, close, objnav)
REFERENCE_GOALS = {
    "on": "(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))",
    "open": "(exists (?o1 - cabinet) (and (inspected ?o1) (open ?o1) (manipulated ?o1)))",
    "close": "(exists (?o1 - drawer) (and (inspected ?o1) (not (open ?o1)) (manipulated ?o1)))",
    "objnav": "(exists (?o1 - alarmclock) (and (viewing ?o1) (close_to ?o1)))",
}


def test_reference_goal_forms_parse_into_the_expected_formulas() -> None:
    on = parse_goal(REFERENCE_GOALS["on"])
    assert on.formula == Exists((("?o1", "tomato"), ("?o2", "pan")), GoalAtom("on", ("?o1", "?o2")))
    close = parse_goal(REFERENCE_GOALS["close"])
    assert close.formula == Exists(
        (("?o1", "drawer"),),
        And((GoalAtom("inspected", ("?o1",)), Not(GoalAtom("open", ("?o1",))), GoalAtom("manipulated", ("?o1",)))),
    )
    assert on.types() == {"tomato", "pan"}
    assert on.variable_types() == ("tomato", "pan")
    assert close.predicates() == {"inspected", "open", "manipulated"}
    assert parse_goal(REFERENCE_GOALS["objnav"]).types() == {"alarmclock"}


@pytest.mark.parametrize("task", sorted(REFERENCE_GOALS))
def test_printing_round_trips(task: str) -> None:
    goal = parse_goal(REFERENCE_GOALS[task])
    assert goal.to_pddl() == REFERENCE_GOALS[task]
    assert parse_goal(goal.to_pddl()) == goal
    assert Goal.parse(str(goal)) == goal


def test_names_are_case_insensitive_and_untyped_variables_are_objects() -> None:
    goal = parse_goal("(EXISTS (?A ?B - Tomato ?c) (Or (On ?a ?B) (= ?A ?C)))  ; a comment")
    assert goal.to_pddl() == "(exists (?a - tomato ?b - tomato ?c - object) (or (on ?a ?b) (= ?a ?c)))"
    assert goal.types() == {"tomato"}  # object is not a class
    assert goal.predicates() == {"on"}


def test_constants_are_allowed_and_reported() -> None:
    goal = parse_goal("(and (open fridge_1) (not (holding apple_2)))")
    assert goal.constants() == {"fridge_1", "apple_2"}
    assert goal.types() == frozenset()


def _at(text: str, marker: str, occurrence: int = 0) -> int:
    index = -1
    for _ in range(occurrence + 1):
        index = text.index(marker, index + 1)
    return index


BAD_GOALS = [
    # (text, expected position, expected token)
    ("", 0, "'('"),
    ("   ", 3, "'('"),
    ("on ?o1", 0, "'('"),
    ("(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2)", len("(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2)"), "')'"),
    ("(exists (?o1 tomato) (on ?o1 ?o1))", _at("(exists (?o1 tomato)", "tomato"), "a variable (?name) or '-'"),
    ("(exists (?o1 - ) (on ?o1 ?o1))", _at("(exists (?o1 - )", ")"), "a type name"),
    ("(exists (?o1 - (either a b)) (p ?o1))", _at("(exists (?o1 - (either", "(either"), "a type name"),
    ("(exists () (p))", _at("(exists ()", ")"), "a variable (?name)"),
    ("(exists (?a - t ?a - u) (p ?a))", _at("(exists (?a - t ?a", "?a", 1), "a new variable name"),
    ("(exists (?a - t))", _at("(exists (?a - t))", ")", 1), "a formula"),
    ("(exists (?a - t) (p ?a) (q ?a))", _at("(exists (?a - t) (p ?a) (q", "(q"), "')'"),
    ("(exists ?a (p ?a))", _at("(exists ?a", "?a"), "'(' starting the variable list"),
    ("(on ?x pan_1)", 4, "a variable bound by 'exists' or a constant"),
    ("(exists (?a - t) (on ?a ?b))", _at("(exists (?a - t) (on ?a ?b", "?b"),
     "a variable bound by 'exists' or a constant"),
    ("(and (on a b)) (p)", 15, "end of the goal"),
    ("(and (on a b)))", 14, "end of the goal"),
    ("()", 1, "a connective (and, or, not, exists) or a predicate name"),
    ("((on a b))", 1, "a connective (and, or, not, exists) or a predicate name"),
    ("(not)", 4, "a formula"),
    ("(not (a) (b))", 9, "')'"),
    ("(forall (?x) (p ?x))", 1, "a connective (and, or, not, exists) or a predicate name"),
    ("(exist (?o - tomato) (on ?o ?o))", 7, "a variable or a constant"),
    ("(on a pan#1)", 6, "a variable or a constant"),
    ("(= a)", 4, "two arguments"),
    ("(and (on a b) p)", 14, "'('"),
]


@pytest.mark.parametrize(("text", "position", "expected"), BAD_GOALS)
def test_bad_goals_report_where_and_what_was_expected(text: str, position: int, expected: str) -> None:
    with pytest.raises(GoalParseError) as caught:
        parse_goal(text)
    assert (caught.value.position, caught.value.expected) == (position, expected)
    assert caught.value.text == text
    assert f"at position {position}" in str(caught.value)


def test_check_against_a_domain_names_the_predicate_and_its_position() -> None:
    domain = load_domain("on")
    for text in REFERENCE_GOALS.values():
        parse_goal(text).check(domain)
    text = "(exists (?o1 - tomato) (and (close_to ?o1) (near ?o1)))"
    with pytest.raises(GoalParseError, match="'near' is not declared in domain 'on'") as caught:
        parse_goal(text).check(domain)
    assert caught.value.position == text.index("near")
    assert "close_to/1" in caught.value.expected
    text = "(exists (?o1 - tomato) (on ?o1))"
    with pytest.raises(GoalParseError, match="'on' takes 2 argument") as caught:
        parse_goal(text).check(domain)
    assert (caught.value.position, caught.value.expected) == (text.index("on ?o1"), "2 argument(s)")


def test_check_rejects_goals_outside_a_smaller_domain() -> None:
    minimal = parse_domain("(define (domain nav) (:predicates (close_to ?o) (viewing ?o)))")
    parse_goal(REFERENCE_GOALS["objnav"]).check(minimal)
    with pytest.raises(GoalParseError, match="'on' is not declared in domain 'nav'"):
        parse_goal(REFERENCE_GOALS["on"]).check(minimal)


OBJECTS = {"tomato_1": "tomato", "tomato_2": "tomato", "pan_1": "pan", "drawer_1": "drawer"}


def test_holds_exists_needs_a_witness_of_the_right_classes() -> None:
    goal = parse_goal(REFERENCE_GOALS["on"])
    assert not goal.holds(OBJECTS, frozenset())
    assert goal.holds(OBJECTS, {Atom("on", ("tomato_2", "pan_1"))})
    # the atom holds but its objects have the wrong classes
    assert not goal.holds(OBJECTS, {Atom("on", ("pan_1", "tomato_2"))})
    # unknown objects are not in the range of the variables
    assert not goal.holds({}, {Atom("on", ("tomato_2", "pan_1"))})


def test_holds_not_and_is_closed_world() -> None:
    goal = parse_goal(REFERENCE_GOALS["close"])
    inspected = Atom("inspected", ("drawer_1",))
    manipulated = Atom("manipulated", ("drawer_1",))
    assert goal.holds(OBJECTS, [inspected, manipulated])  # (open drawer_1) absent: closed
    assert not goal.holds(OBJECTS, [inspected, manipulated, Atom("open", ("drawer_1",))])
    assert not goal.holds(OBJECTS, [inspected])


def test_holds_or_equality_and_nested_exists() -> None:
    goal = parse_goal("(exists (?a - tomato) (exists (?b - tomato) (and (not (= ?a ?b)) (or (on ?a ?b) (on ?b ?a)))))")
    assert not goal.holds(OBJECTS, {Atom("on", ("tomato_1", "tomato_1"))})
    assert goal.holds(OBJECTS, {Atom("on", ("tomato_2", "tomato_1"))})


def test_holds_uses_the_domain_type_hierarchy_when_given() -> None:
    domain = parse_domain("(define (domain d) (:types tomato - food food) (:predicates (near ?o)))")
    goal = parse_goal("(exists (?f - food) (near ?f))")
    state = {Atom("near", ("tomato_1",))}
    assert not goal.holds(OBJECTS, state)
    assert goal.holds(OBJECTS, state, domain=domain)


def test_ignoring_treats_literals_over_the_predicates_as_satisfied() -> None:
    goal = parse_goal(REFERENCE_GOALS["close"]).ignoring({"inspected", "manipulated"})
    assert goal.to_pddl() == "(exists (?o1 - drawer) (and (and) (not (open ?o1)) (and)))"
    assert goal.holds(OBJECTS, frozenset())
    assert not goal.holds(OBJECTS, {Atom("open", ("drawer_1",))})
    with pytest.raises(GoalParseError) as caught:
        parse_goal("(and (inspected a) (near a))").ignoring({"inspected"}).check(load_domain("on"))
    assert caught.value.text[caught.value.position:].startswith("near")
