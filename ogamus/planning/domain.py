"""PDDL domains: the shipped ones (package data) and a user's own, parsed enough to check goals and plans.

``load_domain("on")`` reads ``ogamus/planning/domains/on.pddl`` with ``importlib.resources``;
``load_domain("path/to/mine.pddl")`` reads a user's file. The parser knows the name, requirements, types,
constants, predicates with arities and actions with their parameters; it keeps the text verbatim, which is
what the planner gets. Actions whose precondition and effect are conjunctions of literals (STRIPS with
negative preconditions, as in the shipped domains) are also understood, so the agent can check a plan step
against its belief (``applicable``) and apply a succeeded step's effects (``apply``). A user's domain with
``forall``/``or``/``when`` still loads: those actions just cannot be simulated here.

Class types (``tomato``) come from the belief, not the domain: ``with_types`` adds the ones a problem needs
as subtypes of ``object``.
"""

from __future__ import annotations

import importlib.resources
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from ogamus.core.errors import DomainError
from ogamus.core.types import Atom
from ogamus.planning.result import PlanStep
from ogamus.planning.sexpr import SExprError, SList, Symbol, is_name, is_variable, read_one, typed_list

SHIPPED_DOMAINS: tuple[str, ...] = ("objnav", "on", "open_close")
_SECTIONS = (":requirements", ":types", ":constants", ":predicates", ":functions", ":action", ":derived")
_NOT_ATOMS = frozenset({"and", "or", "not", "imply", "exists", "forall", "when", "=", "increase", "decrease",
                        "assign", "scale-up", "scale-down"})


@dataclass(frozen=True)
class Literal:
    """``(on ?o ?r)`` or, with ``positive=False``, ``(not (on ?o ?r))``; terms are variables or constants."""

    predicate: str
    terms: tuple[str, ...]
    positive: bool = True

    def ground(self, binding: Mapping[str, str]) -> Atom:
        return Atom(self.predicate, tuple(binding.get(t, t) for t in self.terms))

    def __str__(self) -> str:
        atom = "(" + " ".join((self.predicate, *self.terms)) + ")"
        return atom if self.positive else f"(not {atom})"


@dataclass(frozen=True)
class ActionSchema:
    """A lifted action, understood when its precondition and effect have the shipped domains' forms.

    ``precondition`` is in conjunctive normal form: every clause (a tuple of literals, more than one for
    an ``(or ...)`` of literals) must hold. ``effect`` is a conjunction of literals; ``clears`` holds the
    deletes under ``(forall (?x - object) (not ...))``, whose variables that are not parameters match any
    object (``(not (viewing ?x))`` deletes every viewing atom). Either is None for anything richer
    (``when``, nested quantifiers, ...).
    """

    name: str
    parameters: tuple[tuple[str, str], ...]  # (variable, type)
    precondition: tuple[tuple[Literal, ...], ...] | None
    effect: tuple[Literal, ...] | None
    clears: tuple[Literal, ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)

    @property
    def strips(self) -> bool:
        return self.precondition is not None and self.effect is not None


@dataclass(frozen=True)
class _Spans:
    """Where sections sit in the text, so ``with_types`` can insert without re-serialising the domain."""

    header_end: int  # after "(domain NAME)"
    requirements: tuple[int, int] | None  # (offset of "(", offset of ")")
    types: tuple[int, int] | None


@dataclass(frozen=True, eq=False)
class Domain:
    """A parsed domain. Equal (and hashed) by its text: the text is what the planner sees."""

    name: str
    requirements: frozenset[str]
    types: Mapping[str, str | None]  # type -> parent; "object" -> None
    constants: Mapping[str, str]  # constant -> type
    predicates: Mapping[str, int]  # predicate -> arity
    actions: Mapping[str, ActionSchema]
    text: str = field(repr=False)
    source: str = "<string>"  # file path or package resource, for messages
    _spans: _Spans = field(default=_Spans(0, None, None), repr=False)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Domain) and other.text == self.text

    def __hash__(self) -> int:
        return hash(self.text)

    # ----------------------------------------------------------------- types

    def is_subtype(self, child: str, ancestor: str) -> bool:
        """``child`` is ``ancestor`` or below it. Unknown types sit directly below ``object``."""
        current: str | None = child
        while current is not None:  # the parser rejected cycles
            if current == ancestor or ancestor == "object":
                return True
            current = self.types.get(current, "object" if current != "object" else None)
        return False

    def with_types(self, types: Iterable[str]) -> Domain:
        """This domain with every type in ``types`` it lacks added as a subtype of ``object``.

        Works on any domain, shipped or a user's: the text gains the names inside its ``(:types ...)``
        section (or a new section), and ``:typing`` among the requirements if missing.
        """
        missing = sorted(set(types) - set(self.types))
        if not missing:
            return self
        bad = [t for t in missing if not is_name(t) or t in ("either", "number")]
        if bad:
            raise DomainError(f"cannot add types {bad} to domain {self.name!r}: a type is a PDDL name "
                              f"(a letter, then letters, digits, '_' or '-'), and not 'either' or 'number'")
        lines = [" ".join(missing[i:i + 8]) for i in range(0, len(missing), 8)]
        declared = "\n    ".join(lines) + " - object"
        spans = self._spans
        edits: list[tuple[int, str]] = []
        needs_typing = not ({":typing", ":adl"} & self.requirements)
        header_insert = ""
        if needs_typing:
            if spans.requirements is not None:
                edits.append((spans.requirements[1], " :typing"))
            else:
                header_insert += "\n  (:requirements :typing)"
        if spans.types is not None:
            edits.append((spans.types[1], f"\n    {declared}\n  "))
        elif spans.requirements is not None:
            edits.append((spans.requirements[1] + 1, f"\n  (:types\n    {declared})"))
        else:
            header_insert += f"\n  (:types\n    {declared})"
        if header_insert:
            edits.append((spans.header_end, header_insert))
        text = self.text
        for offset, insert in sorted(edits, key=lambda e: e[0], reverse=True):
            text = text[:offset] + insert + text[offset:]
        return parse_domain(text, self.source)

    # ----------------------------------------------------------------- simulating plan steps

    def applicable(self, step: PlanStep, state: Iterable[Atom]) -> bool:
        """Closed-world check of ``step``'s precondition in ``state`` (include the static facts: see
        ``planning_state``). Parameter types are not checked: the planner already respected them."""
        schema, binding = self._ground(step)
        facts = state if isinstance(state, frozenset | set) else frozenset(state)
        assert schema.precondition is not None  # _ground checked
        return all(any((lit.ground(binding) in facts) == lit.positive for lit in clause)
                   for clause in schema.precondition)

    def apply(self, step: PlanStep, state: Iterable[Atom]) -> frozenset[Atom]:
        """The state after ``step``'s effects (adds win over deletes, as in PDDL). The precondition is not
        checked: the agent applies the effects of an action that succeeded in the world."""
        schema, binding = self._ground(step)
        assert schema.effect is not None  # _ground checked
        adds = {lit.ground(binding) for lit in schema.effect if lit.positive}
        deletes = {lit.ground(binding) for lit in schema.effect if not lit.positive}
        patterns = [lit.ground(binding) for lit in schema.clears]
        kept = {a for a in state if a not in deletes and not any(_matches(p, a) for p in patterns)}
        return frozenset(kept | adds)

    def first_inapplicable(self, plan: Sequence[PlanStep], state: Iterable[Atom]) -> int | None:
        """Index of the first step whose precondition fails when ``plan`` runs from ``state``; None if all hold."""
        current = frozenset(state)
        for index, step in enumerate(plan):
            if not self.applicable(step, current):
                return index
            current = self.apply(step, current)
        return None

    def _ground(self, step: PlanStep) -> tuple[ActionSchema, dict[str, str]]:
        schema = self.actions.get(step.name)
        if schema is None:
            raise DomainError(f"domain {self.name!r} has no action {step.name!r}; actions: {sorted(self.actions)}")
        if len(step.args) != schema.arity:
            raise DomainError(f"action {step.name!r} of domain {self.name!r} takes {schema.arity} argument(s), "
                              f"got {len(step.args)} in {step}")
        if not schema.strips:
            raise DomainError(f"action {step.name!r} of domain {self.name!r} ({self.source}) is not a conjunction "
                              f"of literals (it uses when, nested quantifiers, ...), so it cannot be simulated here")
        return schema, {var: arg for (var, _), arg in zip(schema.parameters, step.args, strict=True)}

    def __repr__(self) -> str:
        return (f"Domain({self.name!r}, source={self.source!r}, {len(self.predicates)} predicates, "
                f"actions={sorted(self.actions)})")


def _matches(pattern: Atom, atom: Atom) -> bool:
    """``pattern`` with variables left in it (``(viewing ?x)``) matches ``atom``."""
    return pattern.predicate == atom.predicate and len(pattern.args) == len(atom.args) and all(
        p.startswith("?") or p == a for p, a in zip(pattern.args, atom.args, strict=True))


def load_domain(name_or_path: str | os.PathLike[str]) -> Domain:
    """A shipped domain by name (``"on"``, ``"open_close"``, ``"objnav"``) or a user's ``.pddl`` file."""
    spec = os.fspath(name_or_path)
    if spec in SHIPPED_DOMAINS:
        resource = importlib.resources.files("ogamus.planning.domains").joinpath(f"{spec}.pddl")
        return parse_domain(resource.read_text(encoding="utf-8"), f"ogamus/planning/domains/{spec}.pddl")
    path = Path(spec)
    if not path.is_file():
        raise DomainError(f"no shipped domain {spec!r} (shipped: {', '.join(SHIPPED_DOMAINS)}) "
                          f"and no file at {str(path)!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DomainError(f"cannot read domain file {str(path)!r}: {exc}") from exc
    return parse_domain(text, str(path))


def parse_domain(text: str, source: str = "<string>") -> Domain:
    """Parse domain ``text``; errors are ``DomainError`` naming ``source``, line, column and what was expected."""
    return _DomainParser(text, source).parse()


class _DomainParser:
    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source

    def error(self, position: int, message: str, expected: str) -> DomainError:
        line = self.text.count("\n", 0, position) + 1
        column = position - (self.text.rfind("\n", 0, position) + 1) + 1
        return DomainError(f"{self.source}:{line}:{column}: {message}; expected {expected}", position=position,
                           expected=expected)

    def parse(self) -> Domain:
        try:
            root = read_one(self.text, "domain")
        except SExprError as exc:
            raise self.error(exc.position, exc.message, exc.expected) from None
        try:
            return self._domain(root)
        except SExprError as exc:
            raise self.error(exc.position, exc.message, exc.expected) from None

    def _domain(self, root: SList) -> Domain:
        items = root.items
        if root.head() != "define":
            raise SExprError("a domain starts with '(define'", items[0].pos if items else root.close, "'define'")
        header = items[1] if len(items) > 1 else None
        if not (isinstance(header, SList) and header.head() == "domain" and len(header.items) == 2
                and isinstance(header.items[1], Symbol) and is_name(header.items[1].value)):
            where = header.pos if header is not None else root.close
            raise SExprError("the domain must be named right after 'define'", where, "'(domain NAME)'")
        assert isinstance(header.items[1], Symbol)
        name = header.items[1].value
        requirements: set[str] = set()
        types: dict[str, str | None] = {"object": None}
        constants: dict[str, str] = {}
        predicates: dict[str, int] = {}
        actions: dict[str, ActionSchema] = {}
        action_nodes: list[SList] = []
        seen: set[str] = set()
        spans_req: tuple[int, int] | None = None
        spans_types: tuple[int, int] | None = None
        for section in items[2:]:
            head = section.head() if isinstance(section, SList) else None
            if head not in _SECTIONS:
                raise SExprError("unknown domain section", section.pos, f"one of {', '.join(_SECTIONS)}")
            assert isinstance(section, SList)
            if head in seen and head not in (":action", ":derived"):
                raise SExprError(f"a second {head} section", section.pos, "each section at most once")
            seen.add(head)
            body = section.items[1:]
            if head == ":requirements":
                spans_req = (section.pos, section.close)
                for req in body:
                    if not (isinstance(req, Symbol) and req.value.startswith(":")):
                        raise SExprError("a requirement is a keyword", req.pos, "a requirement such as ':typing'")
                    requirements.add(req.value)
            elif head == ":types":
                spans_types = (section.pos, section.close)
                for type_name, parent, pos in typed_list(body, section.close, variables=False):
                    if type_name in ("either", "number") or (type_name == "object" and parent != "object"):
                        raise SExprError(f"type {type_name!r} is reserved", pos, "a new type name")
                    if type_name != "object":
                        types[type_name] = parent
            elif head == ":constants":
                for const, const_type, _ in typed_list(body, section.close, variables=False):
                    constants[const] = const_type
            elif head == ":predicates":
                for pred in body:
                    if not isinstance(pred, SList) or pred.head() is None or not is_name(pred.head() or ""):
                        raise SExprError("a predicate declaration looks like (name ?x - type ...)", pred.pos,
                                         "'(' and a predicate name")
                    pred_name = pred.head() or ""
                    if pred_name in predicates:
                        raise SExprError(f"predicate {pred_name!r} declared twice", pred.pos, "a new predicate")
                    predicates[pred_name] = len(typed_list(pred.items[1:], pred.close, variables=True))
            elif head == ":action":
                action_nodes.append(section)
        for parent in {p for p in types.values() if p is not None} - set(types):
            types[parent] = "object"  # used as a parent only: like FD, treat it as declared below object
        self._check_type_cycles(types, spans_types[0] if spans_types else root.pos)
        for node in action_nodes:
            schema = self._action(node, predicates, constants)
            if schema.name in actions:
                raise SExprError(f"action {schema.name!r} defined twice", node.pos, "a new action name")
            actions[schema.name] = schema
        return Domain(
            name=name, requirements=frozenset(requirements), types=MappingProxyType(types),
            constants=MappingProxyType(constants), predicates=MappingProxyType(predicates),
            actions=MappingProxyType(actions), text=self.text, source=self.source,
            _spans=_Spans(header.end, spans_req, spans_types),
        )

    @staticmethod
    def _check_type_cycles(types: Mapping[str, str | None], position: int) -> None:
        for start in types:
            seen: list[str] = []
            current: str | None = start
            while current is not None:
                if current in seen:
                    raise SExprError(f"the type hierarchy has a cycle: {' - '.join([*seen, current])}", position,
                                     "a hierarchy below object")
                seen.append(current)
                current = types.get(current)

    def _action(self, node: SList, predicates: Mapping[str, int], constants: Mapping[str, str]) -> ActionSchema:
        items = node.items
        if len(items) < 2 or not isinstance(items[1], Symbol) or not is_name(items[1].value):
            raise SExprError("an action needs a name", items[1].pos if len(items) > 1 else node.close,
                             "an action name")
        name = items[1].value
        fields: dict[str, SList | Symbol] = {}
        i = 2
        while i < len(items):
            key = items[i]
            if not (isinstance(key, Symbol) and key.value in (":parameters", ":precondition", ":effect")):
                raise SExprError(f"unexpected item in action {name!r}", key.pos,
                                 "':parameters', ':precondition' or ':effect'")
            if key.value in fields:
                raise SExprError(f"{key.value} given twice in action {name!r}", key.pos, "each key once")
            if i + 1 >= len(items):
                raise SExprError(f"{key.value} without a value in action {name!r}", node.close, "'('")
            fields[key.value] = items[i + 1]
            i += 2
        params_node = fields.get(":parameters")
        parameters: list[tuple[str, str]] = []
        if params_node is not None:
            if not isinstance(params_node, SList):
                raise SExprError(f"parameters of action {name!r} are a list", params_node.pos, "'('")
            parameters = [(v, t) for v, t, _ in typed_list(params_node.items, params_node.close, variables=True)]
        variables = {v for v, _ in parameters}
        context = (name, variables, predicates, constants)
        precondition = self._clauses(fields.get(":precondition"), context)
        clears: list[Literal] = []
        effect = self._conjunction(fields.get(":effect"), context, clears)
        return ActionSchema(name, tuple(parameters), precondition, effect, tuple(clears) if effect is not None else ())

    def _conjunction(
        self,
        node: SList | Symbol | None,
        context: tuple[str, set[str], Mapping[str, int], Mapping[str, str]],
        clears: list[Literal] | None = None,
    ) -> tuple[Literal, ...] | None:
        """The literals of a conjunction (checked against the declarations), or None for anything richer.

        With ``clears`` (effects), ``(forall (?x - object) <negative literals>)`` parts go there."""
        if node is None:
            return ()
        if isinstance(node, Symbol):
            raise SExprError("a condition or effect is a parenthesised formula", node.pos, "'('")
        if not node.items:
            return ()
        parts = node.items[1:] if node.head() == "and" else (node,)
        literals: list[Literal] = []
        for part in parts:
            if clears is not None and isinstance(part, SList) and part.head() == "forall":
                deletes = self._forall_deletes(part, context)
                if deletes is None:
                    return None
                clears.extend(deletes)
                continue
            literal = self._literal(part, context)
            if literal is None:
                return None
            literals.append(literal)
        return tuple(literals)

    def _clauses(
        self, node: SList | Symbol | None, context: tuple[str, set[str], Mapping[str, int], Mapping[str, str]]
    ) -> tuple[tuple[Literal, ...], ...] | None:
        """A precondition as clauses: a conjunction of literals and ``(or <literals>)``, else None."""
        if node is None or (isinstance(node, SList) and not node.items):
            return ()
        if isinstance(node, Symbol):
            raise SExprError("a condition is a parenthesised formula", node.pos, "'('")
        parts = node.items[1:] if node.head() == "and" else (node,)
        clauses: list[tuple[Literal, ...]] = []
        for part in parts:
            if isinstance(part, SList) and part.head() == "or":
                literals = [self._literal(item, context) for item in part.items[1:]]
                if not literals or any(lit is None for lit in literals):
                    return None
                clauses.append(tuple(lit for lit in literals if lit is not None))
                continue
            literal = self._literal(part, context)
            if literal is None:
                return None
            clauses.append((literal,))
        return tuple(clauses)

    def _forall_deletes(
        self, node: SList, context: tuple[str, set[str], Mapping[str, int], Mapping[str, str]]
    ) -> tuple[Literal, ...] | None:
        """``(forall (?x - object) (not (p ?x)))`` (or a conjunction of such deletes), else None."""
        if len(node.items) != 3 or not isinstance(node.items[1], SList):
            return None
        bound = typed_list(node.items[1].items, node.items[1].close, variables=True)
        if not bound or any(t != "object" for _, t, _ in bound):
            return None  # a typed forall would need the objects' classes to simulate
        action, variables, predicates, constants = context
        inner = (action, variables | {v for v, _, _ in bound}, predicates, constants)
        literals = self._conjunction(node.items[2], inner)
        if literals is None or any(lit.positive for lit in literals):
            return None
        return literals

    def _literal(
        self, node: SList | Symbol, context: tuple[str, set[str], Mapping[str, int], Mapping[str, str]]
    ) -> Literal | None:
        if not isinstance(node, SList):
            raise SExprError("a literal is a parenthesised atom", node.pos, "'('")
        positive = True
        if node.head() == "not" and len(node.items) == 2 and isinstance(node.items[1], SList):
            positive, node = False, node.items[1]
        head = node.head()
        if head is None or head in _NOT_ATOMS or not all(isinstance(t, Symbol) for t in node.items[1:]):
            return None
        action, variables, predicates, constants = context
        arity = predicates.get(head)
        if arity is None:
            raise SExprError(f"action {action!r} uses undeclared predicate {head!r}", node.pos,
                             f"a declared predicate ({', '.join(sorted(predicates))})")
        terms = tuple(t.value for t in node.items[1:] if isinstance(t, Symbol))
        if len(terms) != arity:
            raise SExprError(f"action {action!r}: predicate {head!r} takes {arity} argument(s), got {len(terms)}",
                             node.pos, f"{arity} argument(s)")
        for term, term_node in zip(terms, node.items[1:], strict=True):
            if is_variable(term) and term not in variables:
                raise SExprError(f"action {action!r} uses {term} without declaring it", term_node.pos,
                                 "a parameter of the action")
            if not is_variable(term) and term not in constants:
                raise SExprError(f"action {action!r} uses unknown constant {term!r}", term_node.pos,
                                 "a parameter or a declared constant")
        return Literal(head, terms, positive)
