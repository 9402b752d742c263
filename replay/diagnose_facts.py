"""What ``diagnose`` reads from a recording: per step, the few facts about the goal it needs, cheaply.

One pass over seven topics (``DIAGNOSE_TOPICS``) through ``EpisodeReader.messages``; no image is decoded:

* **In view** comes from the ground-truth ``(viewing o)`` atoms: the simulator sets them when at least
  ``IN_VIEW_PIXELS`` (20) of the object's pixels are in the instance mask, the same floor as the ``gt``
  detector's. The pixel counts themselves are ``/ground_truth/objects``' ``visible_pixels`` (the object's
  pixels in the mask), decoded only for steps with a goal object in view and only when a cause asks
  (``EpisodeFacts.pixels``). The 16-bit ``/ground_truth/instance_mask`` is never read.
* **Ground-truth geometry** (``/ground_truth/objects``, 15 kB of JSON a step) is decoded at the first step
  and again only after a step whose action could move something: a successful manipulation, or any step
  with an object held (it moves with the agent). The simulator moves objects in no other way.
* **The belief** (up to 80 kB a step with a noisy detector) is decoded with ``parse_float=str``, which
  halves ``json.loads``' time; only the objects of the goal's classes are made into ``ObjectBelief``s,
  and of its atoms only the goal's literals grounded on those symbols are kept.

Every belief symbol of a goal class is matched to the ground-truth object it stands for with the
matching ``ogamus eval`` and ``replay.diff`` use (``ogamus.eval.metrics.match_objects``: same class,
position within 0.5 m of the object's box), one symbol at a time, so that two symbols of one table
both stand for it; a held symbol stands for the held object of its class. A symbol that matches nothing
now keeps standing for the object it matched last: its estimate drifted (a put object is placed where the
agent aimed), it did not become a phantom. A symbol that never matched an object stands for none.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ogamus.core import (
    MANIPULATION,
    Action,
    ActionKind,
    Detection,
    EpisodeInfo,
    EpisodeResult,
    GTObject,
    Intrinsics,
    ObjectBelief,
    PlanRecord,
    Pose,
    RecordingError,
)
from recorder import codec
from recorder import topics as T
from recorder.reader import EpisodeReader, RecordedMessage
from replay.diagnose_goal import GoalTerms, parse_goal_terms
from replay.errors import DiagnoseError

DIAGNOSE_TOPICS: tuple[str, ...] = (
    T.TOPIC_CALIBRATION, T.TOPIC_DETECTIONS, T.TOPIC_BELIEF, T.TOPIC_PLAN, T.TOPIC_GT_OBJECTS, T.TOPIC_GT_ATOMS,
    T.TOPIC_ACTION,
)
IN_VIEW_PIXELS = 20  # the simulator's viewing floor (SimConfig.viewing_pixels) and the gt detector's min_pixels
MATCH_DISTANCE = 0.5  # metres from a symbol's position to the object's box, as ogamus eval matches


@dataclass(frozen=True)
class StepFacts:
    """One recorded step, reduced to the goal. Symbols are belief ids, objects ground-truth ids."""

    step: int
    plan: PlanRecord | None
    action: Action | None
    success: bool  # of the action
    reason: str  # why the action failed ('' when it succeeded)
    detections: tuple[Detection, ...]  # those of a goal class, or on a goal object's pixels (mask id)
    symbols: tuple[ObjectBelief, ...]  # belief objects of a goal class, confirmed or not
    matches: Mapping[str, str | None]  # symbol -> the ground-truth object it stands for (None: never matched one)
    state: frozenset[str]  # the goal's literals, grounded on confirmed symbols, that the thresholded state holds
    probabilities: Mapping[str, float]  # ... and the probabilities the belief gives them
    holding: str | None
    pose: Pose | None  # the agent's camera pose (map frame)
    truth: frozenset[str]  # ground-truth atoms over an object of a goal class
    viewing: frozenset[str]  # objects of a goal class in view (>= IN_VIEW_PIXELS pixels)
    geometry: tuple[GTObject, ...]  # objects of a goal class: boxes and state (pixel counts: EpisodeFacts.pixels)
    held_object: str | None = None  # the object the agent really holds (any class), from ground truth

    @property
    def stopped(self) -> bool:
        return self.action is not None and self.action.kind is ActionKind.STOP


@dataclass
class EpisodeFacts:
    path: Path
    info: EpisodeInfo
    result: EpisodeResult | None
    status: str  # finished | aborted | incomplete
    recovered: bool
    problems: list[str]
    goal: GoalTerms
    intrinsics: Intrinsics | None
    steps: list[StepFacts]
    _raw_objects: dict[int, bytes] = field(default_factory=dict, repr=False)

    @property
    def min_sightings(self) -> int:
        return int(self.info.config.get("min_sightings", 2))

    @property
    def max_steps(self) -> int:
        return self.info.spec.max_steps

    def pixels(self, step: int) -> dict[str, int]:
        """Visible pixels of the goal-class objects in view at ``step`` (decoded now, from the kept message)."""
        data = self._raw_objects.get(step)
        if data is None:
            return {}
        classes = self.goal.classes
        objects = _json(data, T.TOPIC_GT_OBJECTS, self.path, step)["objects"]
        return {str(o["id"]): int(o["visible_pixels"]) for o in objects if o["type"] in classes}


def read_facts(path: str | Path) -> EpisodeFacts:
    """Open ``path`` and reduce every complete step to its facts; damaged files give their intact prefix
    (``recovered``/``problems`` say so) and unreadable ones raise ``RecordingError``."""
    path = Path(path)
    reader = EpisodeReader(path)
    info = reader.info
    if not reader.topics().get(T.TOPIC_GT_ATOMS):
        raise DiagnoseError(f"{path}: no {T.TOPIC_GT_ATOMS} messages: diagnose compares the belief with the "
                            f"recorded ground truth (record with ground truth on)")
    goal = parse_goal_terms(info.spec.goal)
    scan = _Scan(path, goal, int(info.config.get("min_sightings", 2)))
    for step, group in _step_groups(reader.messages(DIAGNOSE_TOPICS)):
        scan.add(step, group)
    return EpisodeFacts(path, info, reader.result, reader.status, reader.recovered,
                        [*reader.problems, *scan.problems], goal, scan.intrinsics, scan.steps, scan.raw_objects)


def _step_groups(messages: Iterator[RecordedMessage]) -> Iterator[tuple[int, dict[str, RecordedMessage]]]:
    """Messages come in log-time order, a step's together; group them by step."""
    group: dict[str, RecordedMessage] = {}
    current: int | None = None
    for message in messages:
        if message.step != current:
            if current is not None:
                yield current, group
            group, current = {}, message.step
        group[message.topic] = message
    if current is not None:
        yield current, group


class _Scan:
    """Turns each step's messages into ``StepFacts``, keeping what later steps depend on."""

    def __init__(self, path: Path, goal: GoalTerms, min_sightings: int) -> None:
        self.path = path
        self.goal = goal
        self.classes = goal.classes
        self.steps: list[StepFacts] = []
        self.problems: list[str] = []
        self.raw_objects: dict[int, bytes] = {}
        self.intrinsics: Intrinsics | None = None
        self.geometry: tuple[GTObject, ...] = ()
        self.geometry_version = -1
        self.refresh = True  # decode the ground-truth geometry at this step
        self.matcher = _Matcher()
        self.anchors: dict[str, str] = {}  # symbol -> the object it last matched
        self.about_goal: dict[str, bool] = {}
        self.min_sightings = min_sightings

    def add(self, step: int, group: Mapping[str, RecordedMessage]) -> None:
        if T.TOPIC_ACTION not in group:
            self.problems.append(f"step {step} has no {T.TOPIC_ACTION} message (incomplete) and was left out")
            return
        try:
            self.steps.append(self._facts(step, group))
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            raise RecordingError(f"{self.path}: step {step} does not decode ({type(exc).__name__}: {exc}); its "
                                 f"messages do not follow the recording's schemas") from exc

    def _facts(self, step: int, group: Mapping[str, RecordedMessage]) -> StepFacts:
        if T.TOPIC_CALIBRATION in group:
            self.intrinsics = codec.decode_calibration(group[T.TOPIC_CALIBRATION].data)
        action_payload = self._load(group, T.TOPIC_ACTION, step)
        action = Action.from_dict(action_payload["action"]) if action_payload.get("action") else None
        success = bool(action_payload.get("success", False))
        plan = PlanRecord.from_dict(self._load(group, T.TOPIC_PLAN, step)["plan"]) if T.TOPIC_PLAN in group else None
        truth, held_now = self._truth(group, step)
        detections = self._detections(group, step)
        belief = self._belief(group, step)
        facts = StepFacts(
            step=step, plan=plan, action=action, success=success, reason=str(action_payload.get("reason", "")),
            detections=detections, symbols=belief.symbols,
            matches=self._matches(belief),
            state=belief.state, probabilities=belief.probabilities, holding=belief.holding, pose=belief.pose,
            truth=truth, viewing=_viewing(truth), geometry=self.geometry, held_object=held_now,
        )
        if facts.viewing and T.TOPIC_GT_OBJECTS in group:
            self.raw_objects[step] = group[T.TOPIC_GT_OBJECTS].data
        # what this step's action did shows in the next step's ground truth
        self.refresh = held_now is not None or (success and action is not None and action.kind in MANIPULATION)
        return facts

    def _matches(self, belief: _Belief) -> dict[str, str | None]:
        """Each symbol's object: the one it matches now, else the last it matched (an estimate that drifted,
        or a put object's aimed-at place, still anchors that object); None for one that never matched."""
        out: dict[str, str | None] = {}
        for s in belief.symbols:
            now = self.matcher(s, self.geometry, self.geometry_version, belief.holding)
            if now is not None:
                self.anchors[s.id] = now
            out[s.id] = self.anchors.get(s.id)
        return out

    def _detections(self, group: Mapping[str, RecordedMessage], step: int) -> tuple[Detection, ...]:
        """Detections of a goal class, and those on a goal object's pixels whatever their class (a confusion)."""
        if T.TOPIC_DETECTIONS not in group:
            return ()
        masks = {o.mask_id for o in self.geometry}
        return tuple(Detection.from_dict(d) for d in self._load(group, T.TOPIC_DETECTIONS, step)["detections"]
                     if d["cls"] in self.classes or d.get("mask_id") in masks)

    def _truth(self, group: Mapping[str, RecordedMessage], step: int) -> tuple[frozenset[str], str | None]:
        """Ground-truth atoms over goal-class objects (geometry first, when due), and the held object if any."""
        if T.TOPIC_GT_OBJECTS in group and self.refresh:
            objects = json.loads(group[T.TOPIC_GT_OBJECTS].data, parse_float=str)["objects"]
            self.geometry = tuple(GTObject.from_dict(o) for o in objects if o["type"] in self.classes)
            self.geometry_version += 1
        if T.TOPIC_GT_ATOMS not in group:
            return frozenset(), None
        atoms = self._load(group, T.TOPIC_GT_ATOMS, step)["atoms"]
        held = next((_arguments(a)[0] for a in atoms if a.startswith("(holding ")), None)
        return frozenset(a for a in atoms if self._about_goal(a)), held

    def _about_goal(self, atom: str) -> bool:
        """Whether a ground-truth atom names an object of a goal class (remembered: the same atoms recur)."""
        known = self.about_goal.get(atom)
        if known is None:
            ids = {o.id for o in self.geometry}
            known = self.about_goal[atom] = any(x in ids for x in _arguments(atom))
        return known

    def _belief(self, group: Mapping[str, RecordedMessage], step: int) -> _Belief:
        if T.TOPIC_BELIEF not in group:
            return _Belief((), frozenset(), {}, None, None)
        try:
            belief = belief_parts(group[T.TOPIC_BELIEF].data, self.classes)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise RecordingError(f"{T.TOPIC_BELIEF}: message of step {step} is not valid JSON: {exc}") from exc
        symbols = tuple(ObjectBelief.from_dict(o) for o in belief["objects"])
        confirmed: dict[str, list[str]] = {}  # the goal is judged on confirmed symbols only, as the agent does
        for s in symbols:
            if s.sightings >= self.min_sightings:
                confirmed.setdefault(s.cls, []).append(s.id)
        grounded = {literal.ground(b) for b in self.goal.bindings(confirmed) for literal in self.goal.literals}
        pose = belief.get("agent_pose")
        return _Belief(symbols, frozenset(grounded.intersection(belief["state"])),
                       {a["atom"]: float(a["p"]) for a in belief["atoms"] if a["atom"] in grounded},
                       belief.get("holding"), None if pose is None else Pose.from_dict(pose))

    def _load(self, group: Mapping[str, RecordedMessage], topic: str, step: int) -> dict[str, Any]:
        return _json(group[topic].data, topic, self.path, step)


@dataclass(frozen=True)
class _Belief:
    symbols: tuple[ObjectBelief, ...]
    state: frozenset[str]
    probabilities: dict[str, float]
    holding: str | None
    pose: Pose | None


class _Matcher:
    """``match_objects`` one symbol at a time, remembered while the symbol and the geometry stay put (most
    steps: a symbol moves only when detected, the geometry only when the agent manipulates something)."""

    def __init__(self) -> None:
        from ogamus.belief.scoring import match_objects

        self.match_objects = match_objects
        self.cache: dict[tuple[str, tuple[float, float, float], int, bool], str | None] = {}

    def __call__(self, symbol: ObjectBelief, geometry: tuple[GTObject, ...], version: int,
                 holding: str | None) -> str | None:
        held = symbol.id == holding
        key = (symbol.id, symbol.position, version, held)
        if key not in self.cache:
            self.cache[key] = self._match(symbol, geometry, held)
        return self.cache[key]

    def _match(self, symbol: ObjectBelief, geometry: tuple[GTObject, ...], held: bool) -> str | None:
        same_class = [g for g in geometry if g.type == symbol.cls]
        if held:  # carried: its estimate follows the camera, the object is in the hand
            carried = [g.id for g in same_class if g.held]
            if carried:
                return carried[0]
        return self.match_objects([symbol], same_class, MATCH_DISTANCE).get(symbol.id)


# --------------------------------------------------------------------------- the belief, sliced

_DECODER = json.JSONDecoder(parse_float=str)  # floats stay text: converting them is half of json.loads' time
_BELIEF_KEYS = ("atoms", "state", "holding", "agent_pose")


def belief_parts(data: bytes, classes: frozenset[str]) -> dict[str, Any]:
    """The ``/belief`` message's ``atoms``, ``state``, ``holding``, ``agent_pose`` and its objects of ``classes``.

    A noisy detector's belief holds hundreds of objects (up to 280 kB of JSON a step), of which the goal's
    classes are a handful: decoding only the parts asked for takes a fifth of the time of decoding it all.
    The parts are found in the text the recorder writes (compact JSON, ``Belief.to_dict``'s keys, an object
    starting with its ``"id"``); any message that does not look so is decoded whole instead, with the same
    result."""
    text = data.decode("utf-8")
    try:
        return _sliced(text, classes)
    except (ValueError, KeyError, IndexError, TypeError):
        belief = _DECODER.decode(text)["belief"]
        return {**{key: belief.get(key) for key in _BELIEF_KEYS},
                "objects": [o for o in belief["objects"] if o["cls"] in classes]}


def _sliced(text: str, classes: frozenset[str]) -> dict[str, Any]:
    if not text.startswith('{"step":') or '"belief":{"step":' not in text[:64]:
        raise ValueError("not the recorder's compact belief message")
    parts: dict[str, Any] = {}
    for key in _BELIEF_KEYS:  # they follow the objects: look from the end
        at = text.rindex(f'"{key}":') + len(key) + 3
        parts[key], _ = _DECODER.raw_decode(text, at)
    objects = []
    for cls in sorted(classes):
        needle = f'"cls":"{cls}"'
        at = text.find(needle)
        while at >= 0:
            start = text.rindex('{"id":', 0, at)
            found, _ = _DECODER.raw_decode(text, start)
            if found["cls"] != cls:
                raise ValueError("an object's keys are not in the recorder's order")
            objects.append((start, found))
            at = text.find(needle, at + len(needle))
    parts["objects"] = [o for _, o in sorted(objects, key=lambda pair: pair[0])]  # the belief's own order
    return parts


def _arguments(atom: str) -> list[str]:
    return atom[1:-1].split()[1:]


def _viewing(truth: frozenset[str]) -> frozenset[str]:
    return frozenset(a[len("(viewing "):-1] for a in truth if a.startswith("(viewing "))


def _json(data: bytes, topic: str, path: Path, step: int) -> dict[str, Any]:
    try:
        return codec.load_json(data, topic)
    except RecordingError as exc:
        raise RecordingError(f"{path}: step {step}: {exc}") from exc
