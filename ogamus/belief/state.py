"""From atom probabilities and action results to the believed state (Algorithm 1, lines 17-20).

Policy, per kind of predicate (``ogamus.belief.vocabulary``):

* **Memory** (``on``, ``inside``, ``open``, users' predicates). A reported atom enters the state when
  ``p >= 1 - epsilon``, as in the paper. An atom already believed leaves it only when a report says
  it is false with the same confidence (``p <= epsilon``); an uncertain report (``epsilon < p < 1 -
  epsilon``) leaves the belief as it was. An atom nobody reports this step keeps its previous value
  and probability: objects out of view remember their last known atoms.
* **Recomputed** (``close_to``, ``viewing``): ``p >= 1 - epsilon`` of this step's report; absent = false.
* **Tracked** (``holding``, ``hand_free``): from ``Belief.holding``, changed only by successful
  ``PickUp``/``Put``. Reports of them are stored for the record and do not change the state.
* **Derived**: ``discovered o`` for confirmed objects (``min_sightings``); ``inspected o`` once ``o``
  was ``close_to`` and ``viewing`` at the same step (it then stays, as in the reference);
  ``manipulated o`` once an ``Open``/``Close`` of ``o`` succeeded (it stays).

**Action effects** of the action that produced the observation, when it succeeded:
``PickUp`` -> ``holding o`` and no ``on``/``inside`` of ``o``; ``Put`` -> hand free and ``on o r`` (or
``inside o r`` when ``r`` is a container and the target point is below its top) for the receptacle
``r`` nearest the target; ``Open``/``Close`` -> ``open o`` added/removed and ``manipulated o``. The
object is ``action.object_id`` when it names a known object of the right kind, else the nearest
plausible object to the target point (distance to its estimated box, within ``effect_radius``).

**Conflicts**: at the step of the effect, the effect wins over any prediction, with one exception: a
just-put object that this step's predictor sees resting on or in something else with ``p >= 1 - epsilon``
(and not confidently on or in what the Put named) rests there. The Put lands on the receptacle nearest its
point, not necessarily the symbol it named: a kettle put on a counter symbol that was a burner seen as a
counter stood on the burner, and the effect alone had the agent stop on a goal it had not reached. Afterwards the atom
is an ordinary memory atom, so by the rule above it persists through uncertain predictions and
while the object is out of view, and is overturned only by a confident contrary prediction (for
example, a fridge believed open after ``Open`` stays open until a predictor says ``open`` with
``p <= epsilon``).

The stored probabilities are the predictors' (never overwritten by effects), so the record shows
what perception said; atoms below ``keep_probability`` that are not believed are forgotten.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from ogamus.belief.anchoring import confirmed
from ogamus.belief.spatial import bounds_of, distance_to_bounds
from ogamus.belief.vocabulary import (
    CLOSE_TO,
    DISCOVERED,
    HAND_FREE,
    HOLDING,
    INSIDE,
    INSPECTED,
    MANIPULATED,
    ON,
    OPEN,
    RECOMPUTED,
    SUPPORT,
    VIEWING,
    is_memory,
)
from ogamus.core.classes import CONTAINER, OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.errors import ConfigError
from ogamus.core.types import ActionKind, Atom, Belief, ObjectBelief, Observation, Vec3


@dataclass(frozen=True)
class StateConfig:
    epsilon: float = 0.1  # state = atoms with p >= 1 - epsilon (the paper's threshold)
    keep_probability: float = 0.01  # probabilities below this are forgotten unless the atom is believed
    effect_radius: float = 1.0  # metres: how far from an action's target point its object may be
    container_depth: float = 0.05  # metres below a container's top from which a Put goes inside

    def __post_init__(self) -> None:
        if not 0.0 <= self.epsilon <= 1.0:
            raise ConfigError(f"epsilon must be in [0, 1], got {self.epsilon}")
        if not 0.0 <= self.keep_probability <= 1.0:
            raise ConfigError(f"keep_probability must be in [0, 1], got {self.keep_probability}")
        if self.effect_radius < 0.0 or self.container_depth < 0.0:
            raise ConfigError(
                f"effect_radius and container_depth must be >= 0, got {self.effect_radius}, {self.container_depth}"
            )


@dataclass(frozen=True)
class ActionEffect:
    """What the last action did to the belief. ``ActionEffect(holding=previous.holding)`` is 'nothing'."""

    holding: str | None  # the held object after the action
    added: frozenset[Atom] = field(default_factory=frozenset)
    deleted: frozenset[Atom] = field(default_factory=frozenset)
    released: str | None = None  # object whose on/inside atoms no longer hold (picked up or moved)
    placed: tuple[str, Vec3] | None = None  # object put down, and where
    manipulated: str | None = None  # object opened or closed


def nearest_object(
    objects: Iterable[ObjectBelief], point: Vec3, classes: frozenset[str], radius: float,
    exclude: frozenset[str] = frozenset(),
) -> ObjectBelief | None:
    """The object of one of ``classes`` nearest ``point`` (distance to its box, then to its position, then id)."""
    best: tuple[float, float, str] | None = None
    found: ObjectBelief | None = None
    for obj in objects:
        if obj.cls not in classes or obj.id in exclude:
            continue
        key = (distance_to_bounds(point, bounds_of(obj)), math.dist(point, obj.position), obj.id)
        if key[0] <= radius and (best is None or key < best):
            best, found = key, obj
    return found


def resolve_action_effect(
    observation: Observation, previous: Belief, config: StateConfig | None = None
) -> ActionEffect:
    """The effect of ``observation.last_action`` on ``previous`` (nothing unless it succeeded)."""
    cfg = config or StateConfig()
    action, result = observation.last_action, observation.last_result
    nothing = ActionEffect(holding=previous.holding)
    if action is None or result is None or not result.success or action.target is None:
        return nothing
    objects = {o.id: o for o in previous.objects}
    target = action.target

    def named_or_nearest(classes: frozenset[str], exclude: frozenset[str] = frozenset()) -> ObjectBelief | None:
        named = objects.get(action.object_id) if action.object_id else None
        if named is not None and named.cls in classes and named.id not in exclude:
            return named
        return nearest_object(previous.objects, target, classes, cfg.effect_radius, exclude)

    if action.kind is ActionKind.PICK_UP:
        item = named_or_nearest(PICKUPABLE)
        if item is None:
            return nothing
        return ActionEffect(holding=item.id, released=item.id)
    if action.kind is ActionKind.PUT:
        held = previous.holding
        if held is None:
            return ActionEffect(holding=None)
        receptacle = named_or_nearest(RECEPTACLE, frozenset({held}))
        if receptacle is None:
            return ActionEffect(holding=None, released=held, placed=(held, target))
        top = bounds_of(receptacle)[1][2]
        into = receptacle.cls in CONTAINER and target[2] < top - cfg.container_depth
        added = frozenset({Atom(INSIDE if into else ON, (held, receptacle.id))})
        return ActionEffect(holding=None, added=added, released=held, placed=(held, target))
    if action.kind in (ActionKind.OPEN, ActionKind.CLOSE):
        item = named_or_nearest(OPENABLE)
        if item is None:
            return nothing
        atom = frozenset({Atom(OPEN, (item.id,))})
        if action.kind is ActionKind.OPEN:
            return ActionEffect(holding=previous.holding, added=atom, manipulated=item.id)
        return ActionEffect(holding=previous.holding, deleted=atom, manipulated=item.id)
    return nothing


def update_state(
    previous: Belief,
    objects: Sequence[ObjectBelief],
    predictions: Mapping[Atom, float],
    effect: ActionEffect,
    config: StateConfig | None = None,
    min_sightings: int = 2,
) -> tuple[tuple[tuple[Atom, float], ...], frozenset[Atom]]:
    """``(probabilities, state)`` of the new belief; see the module doc for the policy."""
    cfg = config or StateConfig()
    high, low = 1.0 - cfg.epsilon, cfg.epsilon
    ids = {o.id for o in objects}
    old_p = previous.probability()
    believed = previous.state
    probabilities: dict[Atom, float] = {}
    state: set[Atom] = set()

    def known(atom: Atom) -> bool:
        return all(arg in ids for arg in atom.args)

    put = effect.placed[0] if effect.placed is not None else None

    def seen_resting(atom: Atom) -> bool:  # the just-put object, seen this step confidently on or in something
        return (put is not None and atom.predicate in SUPPORT and atom.args[:1] == (put,)
                and predictions.get(atom, 0.0) >= high)

    elsewhere = any(seen_resting(a) and a not in effect.added for a in predictions)
    added = frozenset(a for a in effect.added if not (elsewhere and a.predicate in SUPPORT and not seen_resting(a)))

    def overturned(atom: Atom) -> bool:
        return atom in effect.deleted or (
            atom.predicate in SUPPORT and effect.released is not None and atom.args[:1] == (effect.released,)
            and not seen_resting(atom)
        )

    memory = {a for a in (*old_p, *believed, *predictions) if is_memory(a.predicate) and known(a)}
    for atom in memory:
        p: float | None
        if atom in predictions:
            p = predictions[atom]
            holds = p >= high or (atom in believed and p > low)
        else:
            p = old_p.get(atom)
            holds = atom in believed
        holds = (holds and not overturned(atom)) or atom in added
        if p is not None and (holds or p >= cfg.keep_probability):
            probabilities[atom] = p
        if holds:
            state.add(atom)
    state.update(a for a in added if known(a))

    for atom, p in predictions.items():
        if is_memory(atom.predicate) or not known(atom):
            continue
        if p >= cfg.keep_probability:
            probabilities[atom] = p
        if atom.predicate in RECOMPUTED and p >= high:
            state.add(atom)

    holding = effect.holding if effect.holding in ids else None
    state.add(Atom(HOLDING, (holding,)) if holding is not None else Atom(HAND_FREE))
    state.update(Atom(DISCOVERED, (o.id,)) for o in confirmed(objects, min_sightings))
    state.update(a for a in believed if a.predicate in (INSPECTED, MANIPULATED) and known(a))
    state.update(Atom(INSPECTED, (o.id,)) for o in objects
                 if Atom(CLOSE_TO, (o.id,)) in state and Atom(VIEWING, (o.id,)) in state)
    if effect.manipulated is not None and effect.manipulated in ids:
        state.add(Atom(MANIPULATED, (effect.manipulated,)))
    return tuple(sorted(probabilities.items(), key=lambda item: item[0].order())), frozenset(state)
