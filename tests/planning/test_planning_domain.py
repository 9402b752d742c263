from pathlib import Path

import pytest

from ogamus.core import Atom, DomainError
from ogamus.core.classes import affordances
from ogamus.planning import SHIPPED_DOMAINS, PlanStep, load_domain, parse_domain

VOCABULARY = {
    "on": 2, "inside": 2, "open": 1, "close_to": 1, "viewing": 1, "inspected": 1, "manipulated": 1,
    "holding": 1, "hand_free": 0, "discovered": 1,
    "openable": 1, "pickupable": 1, "receptacle": 1, "container": 1,
}


def test_shipped_domains_declare_the_reference_vocabulary_and_their_actions() -> None:
    actions = {
        "on": {"get_close_and_look_at": 1, "inspect": 1, "pickup": 1, "put_on": 2, "put_into": 2, "open": 1,
               "close": 1},
        "open_close": {"get_close_and_look_at": 1, "inspect": 1, "open": 1, "close": 1},
        "objnav": {"get_close_and_look_at": 1},
    }
    assert set(SHIPPED_DOMAINS) == set(actions)
    for name in SHIPPED_DOMAINS:
        domain = load_domain(name)
        assert domain.name == name
        assert dict(domain.predicates) == VOCABULARY
        assert {a: s.arity for a, s in domain.actions.items()} == actions[name]
        assert all(schema.strips for schema in domain.actions.values())
        assert {":typing", ":negative-preconditions", ":existential-preconditions"} <= domain.requirements
        assert dict(domain.types) == {"object": None}  # classes come from the belief


def test_static_affordance_predicates_cover_the_core_classes() -> None:
    domain = load_domain("on")
    for cls in ("fridge", "tomato", "pan", "garbagecan", "television"):
        assert all(domain.predicates.get(fact) == 1 for fact in affordances(cls))


def test_unknown_domain_names_the_shipped_ones(tmp_path: Path) -> None:
    with pytest.raises(DomainError, match=r"no shipped domain 'kitchen' .*objnav, on, open_close"):
        load_domain("kitchen")
    with pytest.raises(DomainError, match="no file at"):
        load_domain(tmp_path / "missing.pddl")


@pytest.mark.parametrize(
    ("text", "line", "column", "what"),
    [
        ("(define (domain d)\n  (:predicates (p ?x))", 2, 23, "never closed"),
        ("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters (?x) :effect (q ?x)))", 3, 39,
         "undeclared predicate 'q'"),
        ("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters (?x) :effect (p ?x ?x)))", 3, 39,
         "takes 1 argument"),
        ("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters (?x) :effect (p ?y)))", 3, 42,
         "uses \\?y without declaring it"),
        ("(define (domain d)\n  (:predicate (p ?x)))", 2, 3, "unknown domain section"),
        ("(define (problem d))", 1, 9, "named right after 'define'"),
        ("(define (domain d) (:types a - b b - a))", 1, 20, "cycle"),
        ("(define (domain d) (:predicates (p ?x) (p ?y)))", 1, 40, "declared twice"),
    ],
)
def test_malformed_domains_name_the_file_position_and_problem(
    tmp_path: Path, text: str, line: int, column: int, what: str
) -> None:
    path = tmp_path / "mine.pddl"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DomainError, match=what) as caught:
        load_domain(path)
    assert str(caught.value).startswith(f"{path}:{line}:{column}: ")
    assert "expected" in str(caught.value)


def test_with_types_adds_missing_classes_below_object() -> None:
    domain = load_domain("on")
    typed = domain.with_types(["tomato", "pan", "object"])
    assert typed.types["tomato"] == "object" and typed.types["pan"] == "object"
    assert typed.name == domain.name and dict(typed.predicates) == dict(domain.predicates)
    assert "(:types\n    pan tomato - object)" in typed.text
    assert typed.with_types(["pan"]) is typed  # nothing missing: the same domain
    again = typed.with_types(["fridge", "tomato"])
    assert set(again.types) == {"object", "pan", "tomato", "fridge"}
    assert again.text.count("(:types") == 1


def test_with_types_works_on_a_users_domain_with_its_own_hierarchy() -> None:
    user = parse_domain(
        "(define (domain mine) (:requirements :strips :typing)\n"
        "  (:types tomato - food food) (:predicates (eaten ?f - food)))"
    )
    typed = user.with_types(["tomato", "pan"])
    assert dict(typed.types) == {"object": None, "food": "object", "tomato": "food", "pan": "object"}
    assert typed.is_subtype("tomato", "food") and not typed.is_subtype("pan", "food")


def test_with_types_adds_a_types_section_and_typing_when_missing() -> None:
    bare = parse_domain("(define (domain bare) (:predicates (p ?x)) (:action a :parameters (?x) :effect (p ?x)))")
    typed = bare.with_types(["apple"])
    assert typed.types["apple"] == "object"
    assert ":typing" in typed.requirements
    assert typed.text.index("(:requirements :typing)") < typed.text.index("(:types") < typed.text.index("(:pred")
    with_reqs = parse_domain("(define (domain r) (:requirements :strips) (:predicates (p)))").with_types(["cup"])
    assert with_reqs.requirements == {":strips", ":typing"} and with_reqs.types["cup"] == "object"
    with pytest.raises(DomainError, match="cannot add types"):
        bare.with_types(["Tomato Slice"])


def test_strips_simulation_follows_the_shipped_semantics() -> None:
    domain = load_domain("on")
    state = frozenset({
        Atom("discovered", ("tomato_1",)), Atom("discovered", ("pan_1",)), Atom("pickupable", ("tomato_1",)),
        Atom("receptacle", ("pan_1",)), Atom("hand_free"), Atom("viewing", ("pan_1",)),
        Atom("on", ("tomato_1", "countertop_1")),
    })
    pickup = PlanStep("pickup", ("tomato_1",))
    assert not domain.applicable(pickup, state)
    near = domain.apply(PlanStep("get_close_and_look_at", ("tomato_1",)), state)
    # looking at the tomato ends viewing the pan (the forall-delete), close_to of others is left alone
    assert {Atom("close_to", ("tomato_1",)), Atom("viewing", ("tomato_1",))} <= near
    assert Atom("viewing", ("pan_1",)) not in near
    assert domain.applicable(pickup, near)
    held = domain.apply(pickup, near)
    assert Atom("holding", ("tomato_1",)) in held and Atom("hand_free") not in held
    assert Atom("on", ("tomato_1", "countertop_1")) not in held  # lifted off its receptacle
    plan = [PlanStep("put_on", ("tomato_1", "pan_1"))]
    assert domain.first_inapplicable(plan, held) == 0  # the pan is not in view any more
    plan = [PlanStep("get_close_and_look_at", ("pan_1",)), *plan]
    assert domain.first_inapplicable(plan, held) is None
    with pytest.raises(DomainError, match="takes 1 argument"):
        domain.apply(PlanStep("pickup", ()), state)
    with pytest.raises(DomainError, match="no action 'fly'"):
        domain.applicable(PlanStep("fly", ()), state)


def test_put_into_needs_an_open_container_unless_it_cannot_close() -> None:
    domain = load_domain("on")
    holding = {Atom("holding", ("apple_1",)), Atom("discovered", ("fridge_1",)), Atom("discovered", ("bin_1",))}
    for fact in ("close_to", "viewing", "container", "receptacle"):
        holding |= {Atom(fact, ("fridge_1",)), Atom(fact, ("bin_1",))}
    holding.add(Atom("openable", ("fridge_1",)))
    into_fridge, into_bin = PlanStep("put_into", ("apple_1", "fridge_1")), PlanStep("put_into", ("apple_1", "bin_1"))
    assert domain.actions["put_into"].precondition is not None  # the (or ...) clause is understood
    assert not domain.applicable(into_fridge, holding)
    assert domain.applicable(into_fridge, holding | {Atom("open", ("fridge_1",))})
    assert domain.applicable(into_bin, holding)  # a bin has no lid
    assert not domain.applicable(PlanStep("put_on", ("apple_1", "bin_1")), holding)
    assert Atom("inside", ("apple_1", "bin_1")) in domain.apply(into_bin, holding)


def test_a_reference_style_domain_loads_but_its_adl_actions_cannot_be_simulated() -> None:
    text = (
        "(define (domain ithor) (:requirements :typing)\n"
        "(:types apple cabinet receptacle - object)\n"
        "(:predicates (hand_free) (close_to ?o - object) (viewing ?o - object) (inspected ?o - object))\n"
        "(:action get_close_and_look_at_receptacle :parameters (?p - object)\n"
        "  :precondition (and (not (hand_free)) (or (not (close_to ?p)) (not (viewing ?p))))\n"
        "  :effect (and (close_to ?p) (viewing ?p) (forall (?x - receptacle) (not (viewing ?x)))))\n"
        "(:action stop :parameters () :precondition (and) :effect (and)))"
    )
    domain = parse_domain(text, "reference.pddl")
    assert set(domain.types) == {"object", "apple", "cabinet", "receptacle"}
    assert domain.actions["stop"].strips and domain.actions["stop"].arity == 0
    move = domain.actions["get_close_and_look_at_receptacle"]
    assert move.arity == 1 and not move.strips
    with pytest.raises(DomainError, match="cannot be simulated"):
        domain.apply(PlanStep("get_close_and_look_at_receptacle", ("cabinet_1",)), frozenset())


def test_domains_compare_by_text() -> None:
    assert load_domain("on") == load_domain("on")
    assert load_domain("on") != load_domain("objnav")
    assert len({load_domain("on"), load_domain("on")}) == 1
