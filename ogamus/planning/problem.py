"""PDDL problems from a belief: objects, the thresholded state, the goal.

``build_problem(domain, objects, state, goal)`` writes a deterministic problem (objects and facts sorted)
and the domain it goes with (``with_types``: every class of the belief and the goal declared). Facts the
belief does not hold but the problem needs are derived here, each only when the domain declares the
predicate:

* static affordances of each object's class, from ``ogamus.core.classes.affordances`` (``(pickupable
  tomato_1)``, ``(openable fridge_1)``, ...);
* ``(discovered o)`` for every object: an object the agent puts in a problem is one it has found;
* ``(hand_free)`` when the state holds no ``holding`` atom.

State atoms whose predicate the domain does not declare are dropped (a predictor may know more predicates
than a domain uses) and listed in ``Problem.dropped``. An atom with a declared predicate but the wrong
number of arguments, or about an object not in ``objects``, is an error (``ProblemError``): it means the
belief and the problem disagree, and planning on it would hide the bug.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ogamus.core.classes import affordances
from ogamus.core.errors import OgamusError
from ogamus.core.types import Atom
from ogamus.planning.domain import Domain
from ogamus.planning.goal import Goal
from ogamus.planning.result import PlanStep
from ogamus.planning.sexpr import is_name


class ProblemError(OgamusError, ValueError):
    """The objects, state or goal cannot make a PDDL problem for this domain (bad names, unknown objects)."""


@dataclass(frozen=True)
class Problem:
    """A planning problem ready for a planner: ``text`` is the PDDL problem, ``domain_text`` its domain."""

    name: str
    domain: Domain  # with the problem's types added
    objects: tuple[tuple[str, str], ...]  # (id, class), sorted by id
    init: tuple[Atom, ...]  # sorted: the belief's atoms the domain knows, plus the derived facts
    goal: Goal
    text: str
    dropped: tuple[Atom, ...] = ()  # state atoms left out because the domain lacks their predicate

    @property
    def domain_text(self) -> str:
        return self.domain.text

    @property
    def key(self) -> str:
        """Hash of (domain text, problem text): equal keys mean the planner would see the same input."""
        digest = hashlib.sha256()
        digest.update(self.domain.text.encode())
        digest.update(b"\0")
        digest.update(self.text.encode())
        return digest.hexdigest()


def build_problem(
    domain: Domain,
    objects: Mapping[str, str],
    state: Iterable[Atom],
    goal: Goal,
    name: str = "episode",
) -> Problem:
    """The PDDL problem for ``objects`` (id -> class) in ``state`` with ``goal``; see the module docstring."""
    goal.check(domain)
    if not is_name(name):
        raise ProblemError(f"problem name must be a PDDL name, got {name!r}")
    _check_names(domain, objects)
    typed = domain.with_types({*objects.values(), *goal.types()})
    unknown = sorted(c for c in goal.constants() if c not in objects and c not in typed.constants)
    if unknown:
        raise ProblemError(f"goal {goal} names {unknown}, which are neither objects of the problem nor constants "
                           f"of domain {domain.name!r}")
    init, dropped = planning_state(typed, objects, state)
    text = _problem_text(name, typed.name, sorted(objects.items()), init, goal)
    return Problem(name, typed, tuple(sorted(objects.items())), init, goal, text, dropped)


def planning_state(
    domain: Domain, objects: Mapping[str, str], state: Iterable[Atom]
) -> tuple[tuple[Atom, ...], tuple[Atom, ...]]:
    """(facts the planner starts from, atoms dropped): the problem's ``:init`` for this belief, sorted.

    Use it to check plan steps against the belief with ``Domain.applicable`` (the belief alone lacks the
    derived facts such as ``(pickupable tomato_1)``).
    """
    known = set(objects) | set(domain.constants)
    kept: set[Atom] = set()
    dropped: set[Atom] = set()
    for atom in state:
        arity = domain.predicates.get(atom.predicate)
        if arity is None:
            dropped.add(atom)
            continue
        if arity != len(atom.args):
            raise ProblemError(f"state atom {atom} has {len(atom.args)} argument(s); predicate "
                               f"{atom.predicate!r} of domain {domain.name!r} takes {arity}")
        strangers = [a for a in atom.args if a not in known]
        if strangers:
            raise ProblemError(f"state atom {atom} is about {strangers}, which are not objects of the problem")
        kept.add(atom)
    for object_id, cls in objects.items():
        for fact in affordances(cls) | {"discovered"}:
            if domain.predicates.get(fact) == 1:
                kept.add(Atom(fact, (object_id,)))
    if domain.predicates.get("hand_free") == 0 and not any(a.predicate == "holding" for a in kept):
        kept.add(Atom("hand_free"))
    return tuple(sorted(kept)), tuple(sorted(dropped))


def plan_still_valid(
    domain: Domain,
    plan: Sequence[PlanStep],
    objects: Mapping[str, str],
    state: Iterable[Atom],
    goal: Goal,
) -> bool:
    """Whether ``plan`` still runs from the belief (``objects``, ``state``) and ends with ``goal`` true.

    Run by the domain's own STRIPS semantics (``Domain.first_inapplicable``), from the same facts
    ``build_problem`` would give the planner: a False here means the belief changed what the plan relied on.
    """
    init, _ = planning_state(domain, objects, state)
    current = frozenset(init)
    for step in plan:
        if not domain.applicable(step, current):
            return False
        current = domain.apply(step, current)
    return goal.holds(objects, current, domain=domain)


def _check_names(domain: Domain, objects: Mapping[str, str]) -> None:
    bad_ids = sorted(i for i in objects if not is_name(i))
    if bad_ids:
        raise ProblemError(f"object ids must be lower-case PDDL names (a letter, then letters, digits, '_' or "
                           f"'-'), got {bad_ids}")
    bad_classes = sorted({c for c in objects.values() if not is_name(c)})
    if bad_classes:
        raise ProblemError(f"object classes must be lower-case PDDL names, got {bad_classes}")
    clashes = sorted(i for i in objects if i in domain.constants)
    if clashes:
        raise ProblemError(f"object ids {clashes} clash with constants of domain {domain.name!r}")


def _problem_text(
    name: str, domain_name: str, objects: list[tuple[str, str]], init: tuple[Atom, ...], goal: Goal
) -> str:
    lines = [
        "; generated by ogamus.planning.build_problem",
        f"(define (problem {name})",
        f"  (:domain {domain_name})",
        "  (:objects",
        *(f"    {object_id} - {cls}" for object_id, cls in objects),
        "  )",
        "  (:init",
        *(f"    {atom}" for atom in init),
        "  )",
        f"  (:goal {goal.to_pddl()})",
        ")",
        "",
    ]
    return "\n".join(lines)
