"""PDDL goal formulas: parsing with exact error positions, closed-world evaluation, printing.

Supported: ``and``, ``or``, ``not``, ``exists`` with typed variables ``(?o1 - tomato ?o2 - pan)`` (untyped
means ``object``), atoms over variables and constants, and equality ``(= ?a ?b)``. The reference's four
goal forms parse unchanged, e.g. ``(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))``. Names are
case-insensitive (lower-cased); error positions refer to the text as given.

``Goal.holds(objects, state)`` evaluates the goal under the closed-world assumption: an atom is true iff it
is in ``state``; ``exists`` ranges over ``objects`` (id -> class) whose class is the variable's type. The
agent uses it on its belief, evaluation on the ground truth.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ogamus.core.errors import GoalParseError
from ogamus.core.types import Atom
from ogamus.planning.sexpr import SExprError, SList, Symbol, is_name, is_variable, read_one, typed_list

if TYPE_CHECKING:
    from ogamus.planning.domain import Domain

_CONNECTIVES = "a connective (and, or, not, exists) or a predicate name"
_UNSUPPORTED = frozenset({"forall", "imply", "when", "preference", "either"})


@dataclass(frozen=True)
class GoalAtom:
    predicate: str
    terms: tuple[str, ...] = ()  # variables ("?o1") or constants ("tomato_1")
    pos: int = field(default=-1, compare=False)  # offset of the predicate name in Goal.text


@dataclass(frozen=True)
class Not:
    operand: Formula


@dataclass(frozen=True)
class And:
    operands: tuple[Formula, ...] = ()  # the empty conjunction is true


@dataclass(frozen=True)
class Or:
    operands: tuple[Formula, ...] = ()  # the empty disjunction is false


@dataclass(frozen=True)
class Exists:
    variables: tuple[tuple[str, str], ...]  # (variable, type)
    body: Formula


Formula = GoalAtom | Not | And | Or | Exists


def parse_goal(text: str) -> Goal:
    """Parse a goal formula. Errors are ``GoalParseError`` with the 0-based position and the token expected."""
    try:
        node = read_one(text, "goal")
        formula = _formula(node, frozenset())
    except SExprError as exc:
        raise GoalParseError(exc.message, text, exc.position, exc.expected) from None
    return Goal(formula, text)


@dataclass(frozen=True)
class Goal:
    """A parsed goal. Equal when the formulas are equal (the original text is kept for error messages)."""

    formula: Formula
    text: str = field(default="", compare=False)

    parse = staticmethod(parse_goal)

    def __str__(self) -> str:
        return self.to_pddl()

    def to_pddl(self) -> str:
        """The goal as PDDL text; ``parse_goal(goal.to_pddl()) == goal``."""
        return _to_pddl(self.formula)

    # ----------------------------------------------------------------- what the goal mentions

    def types(self) -> frozenset[str]:
        """Classes the existential variables range over (``object`` is not a class and is left out)."""
        return frozenset(t for t in self.variable_types() if t != "object")

    def variable_types(self) -> tuple[str, ...]:
        """Types of the existential variables in order of appearance: ``("tomato", "pan")``."""
        return tuple(t for node in _walk(self.formula) if isinstance(node, Exists) for _, t in node.variables)

    def predicates(self) -> frozenset[str]:
        """Names of the predicates in the goal's atoms (equality excluded)."""
        return frozenset(a.predicate for a in self._atoms() if a.predicate != "=")

    def constants(self) -> frozenset[str]:
        """Object names used directly in the goal (the reference's goals have none)."""
        return frozenset(t for a in self._atoms() for t in a.terms if not is_variable(t))

    def _atoms(self) -> Iterator[GoalAtom]:
        return (node for node in _walk(self.formula) if isinstance(node, GoalAtom))

    # ----------------------------------------------------------------- checking and evaluating

    def check(self, domain: Domain) -> None:
        """Raise ``GoalParseError`` if an atom uses a predicate ``domain`` lacks or the wrong number of arguments."""
        text = self.text or self.to_pddl()
        declared = ", ".join(f"{name}/{arity}" for name, arity in sorted(domain.predicates.items()))
        for atom in self._atoms():
            position = max(atom.pos, 0) if self.text else 0
            if atom.predicate == "=":
                continue  # equality is built in; the parser checked its two arguments
            arity = domain.predicates.get(atom.predicate)
            if arity is None:
                raise GoalParseError(f"predicate {atom.predicate!r} is not declared in domain {domain.name!r}",
                                     text, position, f"one of the domain's predicates ({declared})")
            if arity != len(atom.terms):
                raise GoalParseError(
                    f"predicate {atom.predicate!r} takes {arity} argument(s) in domain {domain.name!r}, "
                    f"got {len(atom.terms)}", text, position, f"{arity} argument(s)")

    def holds(
        self,
        objects: Mapping[str, str],
        state: AbstractSet[Atom] | Iterable[Atom],
        *,
        domain: Domain | None = None,
    ) -> bool:
        """Closed-world truth in ``state``; ``exists`` ranges over ``objects`` (id -> class).

        A variable of type ``t`` ranges over objects of class ``t`` (every object for ``object``); with
        ``domain``, also over classes the domain declares below ``t``.
        """
        facts = state if isinstance(state, AbstractSet) else frozenset(state)
        return _Evaluator(objects, facts, domain).eval(self.formula, {})

    def ignoring(self, predicates: Iterable[str]) -> Goal:
        """This goal with every literal over ``predicates`` taken as satisfied, e.g. to judge success on ground
        truth that has no ``inspected``/``manipulated`` atoms. The text becomes the new formula's PDDL."""
        return parse_goal(_to_pddl(_ignore(self.formula, frozenset(predicates))))  # positions match the text


# --------------------------------------------------------------------------- parsing


def _formula(node: SList | Symbol, bound: frozenset[str]) -> Formula:
    if isinstance(node, Symbol):
        raise SExprError(f"a formula is parenthesised, got {node.value!r}", node.pos, "'('")
    if not node.items:
        raise SExprError("empty formula '()'", node.close, _CONNECTIVES)
    head = node.items[0]
    if isinstance(head, SList):
        raise SExprError("a formula starts with a name", head.pos, _CONNECTIVES)
    rest = node.items[1:]
    name = head.value
    if name in ("and", "or"):
        operands = tuple(_formula(item, bound) for item in rest)
        return And(operands) if name == "and" else Or(operands)
    if name == "not":
        if not rest:
            raise SExprError("'not' needs a formula", node.close, "a formula")
        if len(rest) > 1:
            raise SExprError("'not' takes exactly one formula", rest[1].pos, "')'")
        return Not(_formula(rest[0], bound))
    if name == "exists":
        return _exists(node, bound)
    if name in _UNSUPPORTED:
        raise SExprError(f"{name!r} is not supported in goals", head.pos, _CONNECTIVES)
    return _atom(node, head, bound)


def _exists(node: SList, bound: frozenset[str]) -> Exists:
    rest = node.items[1:]
    if not rest or not isinstance(rest[0], SList):
        raise SExprError("'exists' needs a variable list", rest[0].pos if rest else node.close,
                         "'(' starting the variable list")
    var_list = rest[0]
    typed = typed_list(var_list.items, var_list.close, variables=True)
    if not typed:
        raise SExprError("'exists' binds no variables", var_list.close, "a variable (?name)")
    seen: set[str] = set()
    for var, _, pos in typed:
        if var in seen:
            raise SExprError(f"variable {var} is bound twice", pos, "a new variable name")
        seen.add(var)
    if len(rest) < 2:
        raise SExprError("'exists' needs a formula after its variables", node.close, "a formula")
    if len(rest) > 2:
        raise SExprError("'exists' takes one formula after its variables", rest[2].pos, "')'")
    body = _formula(rest[1], bound | seen)
    return Exists(tuple((var, t) for var, t, _ in typed), body)


def _atom(node: SList, head: Symbol, bound: frozenset[str]) -> GoalAtom:
    name = head.value
    if name != "=" and not is_name(name):
        raise SExprError(f"{name!r} is not a predicate name", head.pos, _CONNECTIVES)
    terms: list[str] = []
    for item in node.items[1:]:
        if isinstance(item, SList):
            raise SExprError(f"{name!r} is not a connective: an atom's arguments are variables or constants",
                             item.pos, "a variable or a constant")
        if is_variable(item.value):
            if item.value not in bound:
                raise SExprError(f"variable {item.value} is not bound by an enclosing 'exists'", item.pos,
                                 "a variable bound by 'exists' or a constant")
        elif not is_name(item.value):
            raise SExprError(f"{item.value!r} is neither a variable nor a constant name", item.pos,
                             "a variable or a constant")
        terms.append(item.value)
    if name == "=" and len(terms) != 2:
        raise SExprError("equality takes two arguments", node.close if len(terms) < 2 else node.items[3].pos,
                         "two arguments")
    return GoalAtom(name, tuple(terms), head.pos)


# --------------------------------------------------------------------------- walking, printing, evaluating


def _walk(formula: Formula) -> Iterator[Formula]:
    yield formula
    if isinstance(formula, Not):
        yield from _walk(formula.operand)
    elif isinstance(formula, And | Or):
        for operand in formula.operands:
            yield from _walk(operand)
    elif isinstance(formula, Exists):
        yield from _walk(formula.body)


def _to_pddl(formula: Formula) -> str:
    if isinstance(formula, GoalAtom):
        return "(" + " ".join((formula.predicate, *formula.terms)) + ")"
    if isinstance(formula, Not):
        return f"(not {_to_pddl(formula.operand)})"
    if isinstance(formula, And | Or):
        word = "and" if isinstance(formula, And) else "or"
        return "(" + " ".join((word, *(_to_pddl(op) for op in formula.operands))) + ")"
    variables = " ".join(f"{var} - {t}" for var, t in formula.variables)
    return f"(exists ({variables}) {_to_pddl(formula.body)})"


def _ignore(formula: Formula, dropped: frozenset[str]) -> Formula:
    if isinstance(formula, GoalAtom):
        return And() if formula.predicate in dropped else formula
    if isinstance(formula, Not):
        if isinstance(formula.operand, GoalAtom) and formula.operand.predicate in dropped:
            return And()
        return Not(_ignore(formula.operand, dropped))
    if isinstance(formula, And):
        return And(tuple(_ignore(op, dropped) for op in formula.operands))
    if isinstance(formula, Or):
        return Or(tuple(_ignore(op, dropped) for op in formula.operands))
    return Exists(formula.variables, _ignore(formula.body, dropped))


class _Evaluator:
    def __init__(self, objects: Mapping[str, str], facts: AbstractSet[Atom], domain: Domain | None) -> None:
        self.objects = objects
        self.facts = facts
        self.domain = domain
        self._candidates: dict[str, tuple[str, ...]] = {}

    def candidates(self, type_name: str) -> tuple[str, ...]:
        found = self._candidates.get(type_name)
        if found is None:
            found = tuple(sorted(i for i, cls in self.objects.items() if self._is_a(cls, type_name)))
            self._candidates[type_name] = found
        return found

    def _is_a(self, cls: str, type_name: str) -> bool:
        if type_name in ("object", cls):
            return True
        return self.domain is not None and self.domain.is_subtype(cls, type_name)

    def eval(self, formula: Formula, env: dict[str, str]) -> bool:
        if isinstance(formula, GoalAtom):
            args = tuple(env.get(t, t) for t in formula.terms)
            if formula.predicate == "=":
                return args[0] == args[1]
            return Atom(formula.predicate, args) in self.facts
        if isinstance(formula, Not):
            return not self.eval(formula.operand, env)
        if isinstance(formula, And):
            return all(self.eval(op, env) for op in formula.operands)
        if isinstance(formula, Or):
            return any(self.eval(op, env) for op in formula.operands)
        names = [var for var, _ in formula.variables]
        pools = [self.candidates(t) for _, t in formula.variables]
        return any(
            self.eval(formula.body, {**env, **dict(zip(names, choice, strict=True))})
            for choice in itertools.product(*pools)
        )
