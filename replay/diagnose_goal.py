"""The goal as ``diagnose`` needs it: its classes, its literals with their polarity, their groundings.

A goal such as ``(exists (?o1 - bread ?o2 - diningtable) (on ?o1 ?o2))`` quantifies over classes; a
*binding* gives each variable a symbol (a belief id, or a ground-truth id), and a *ground literal* is one
of the goal's atoms with the binding substituted, kept with its polarity (``(not (open ?o))`` is a
negative literal). Literals over the derived predicates (``discovered``, ``inspected``, ``manipulated``)
are left out: the ground truth has no such atoms, so there is nothing to compare them with.

The goal is parsed by ``ogamus.planning.goal`` (imported when a goal is parsed: it needs only the
standard library and ``ogamus.core``), so a goal means here exactly what it means to the agent.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ogamus.belief.vocabulary import DERIVED, RECOMPUTED
from ogamus.core import Atom

if TYPE_CHECKING:
    from ogamus.planning.goal import Formula, Goal


@dataclass(frozen=True)
class Literal:
    """One atom of the goal, over variables or constants; ``positive`` is False under an odd number of ``not``."""

    predicate: str
    terms: tuple[str, ...]
    positive: bool

    @property
    def volatile(self) -> bool:
        """``close_to`` / ``viewing``: they change whenever the agent moves, so a missed one costs a step, not
        the episode; only believing one that is false misleads the agent (it may stop)."""
        return self.predicate in RECOMPUTED

    def ground(self, binding: Mapping[str, str]) -> str:
        """The atom's text with the binding's symbols substituted, e.g. ``(on bread_0 diningtable_0)``."""
        return "(" + " ".join((self.predicate, *(binding.get(t, t) for t in self.terms))) + ")"


@dataclass(frozen=True)
class GoalTerms:
    """A goal's variables (with their classes) and its comparable literals."""

    text: str
    goal: Goal
    variables: tuple[tuple[str, str], ...]  # (variable, class) in order of appearance
    literals: tuple[Literal, ...]

    @property
    def classes(self) -> frozenset[str]:
        """The classes the goal quantifies over (``object`` is no class)."""
        return frozenset(cls for _, cls in self.variables if cls != "object")

    def bindings(self, symbols: Mapping[str, Sequence[str]]) -> Iterator[dict[str, str]]:
        """Every assignment of a symbol of its class (``symbols``: class -> ids) to each variable."""
        pools = [symbols.get(cls, ()) for _, cls in self.variables]
        names = [var for var, _ in self.variables]
        for choice in itertools.product(*pools):
            yield dict(zip(names, choice, strict=True))

    def holds(self, objects: Mapping[str, str], state: AbstractSet[Atom]) -> bool:
        """Closed-world truth of the goal over ``objects`` (id -> class), as the agent and ``ogamus eval`` judge."""
        return self.goal.holds(objects, state)


def parse_goal_terms(text: str) -> GoalTerms:
    """Parse ``text`` (PDDL) into its terms; a malformed goal raises ``GoalParseError``."""
    from ogamus.planning.goal import parse_goal

    goal = parse_goal(text)
    variables: list[tuple[str, str]] = []
    literals: list[Literal] = []
    _collect(goal.formula, True, variables, literals)
    return GoalTerms(text, goal, tuple(dict(variables).items()), tuple(dict.fromkeys(literals)))


def _collect(formula: Formula, positive: bool, variables: list[tuple[str, str]], literals: list[Literal]) -> None:
    from ogamus.planning.goal import And, Exists, GoalAtom, Not, Or

    if isinstance(formula, GoalAtom):
        if formula.predicate != "=" and formula.predicate not in DERIVED:
            literals.append(Literal(formula.predicate, formula.terms, positive))
    elif isinstance(formula, Not):
        _collect(formula.operand, not positive, variables, literals)
    elif isinstance(formula, And | Or):
        for operand in formula.operands:
            _collect(operand, positive, variables, literals)
    elif isinstance(formula, Exists):
        variables.extend(formula.variables)
        _collect(formula.body, positive, variables, literals)
