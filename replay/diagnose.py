"""``diagnose``: from a recording alone, how each episode ended and the one cause that explains a failure.

Everything comes from the recording (``replay.diagnose_facts`` reads it): the ground truth, belief,
detections, plan, actions and result. No simulator, agent or image is needed.

Outcome
    ``success`` (the episode's result says so); ``wrong_stop`` (the agent stopped, the goal false in ground
    truth); ``budget`` (the steps ran out); ``aborted`` (the run was interrupted); ``incomplete`` (the file
    holds no result: a killed run, a damaged file's intact prefix). Without a result, a prefix ending in
    ``Stop`` is judged on the recorded ground truth of that step, as ``ogamus eval`` judges it.

Symbols and objects
    A belief symbol *stands for* the ground-truth object of its class that it matches (``ogamus eval``'s
    matching: within 0.5 m of the object's box; see ``replay.diagnose_facts``), or failing that the one it
    matched last; a *phantom* never matched one. A class is *known* once a confirmed symbol
    (``min_sightings`` sightings, as the agent requires) of it stands for an object.

Causes (``cause`` in the JSON; ``None`` for a success), in order of precedence: the first that holds is
the episode's one primary cause.

1. ``planning`` - the planner's last call failed (``error``, ``timeout`` or ``unsolvable``) while every goal
   class was known: the goal was reachable, the planner did not find the way. First because nothing after
   it can be judged (the agent never had a plan to carry out) and its fix (planner, domain, timeout) is
   unambiguous.
2. ``false_detection`` - a phantom of a goal class was acted on (a plan step or a manipulation aimed at it),
   or a wrong stop rested on one. Before the predicate causes: atoms about a phantom are neither true nor
   false, and the fix is the detector's.
3. ``wrong_pickup`` - the agent carried one object believing it held another: a PickUp meant for a symbol of a
   goal class took the thing on it or beside it (ground truth's ``holding``), so whatever the agent did with
   "its" object afterwards was done to the other one. Before the predicate causes, whose wrong atoms (the
   put object believed on the receptacle) it explains; the fix is the aim or a check after the PickUp.
4. ``predicate_error`` - at the decisive step a goal literal over real objects was believed one way and is
   the other way in ground truth. For a wrong stop the decisive step is the stop, the literal one that the
   stop relied on and that is false; for an episode that ran out, the last plan the planner found, the
   literal one it planned from (``close_to`` / ``viewing`` left out there: they change as the agent walks).
   Names the atom, its probability, the truth, and the first step of the belief's wrong run.
5. ``goal_never_seen`` - some goal class never had an object in view (ground-truth ``viewing``: at least
   ``IN_VIEW_PIXELS`` = 20 pixels of it in the instance mask): exploration did not bring one into view.
6. ``goal_not_detected`` - every goal class was in view, but the detector never reported one class on its
   object there (a detection of that class with the object's mask id, or with none: a learned detector's).
   Says in which steps, and the largest view in pixels.
7. ``goal_not_anchored`` - detected, but the class never became known (too few sightings, boxes truncated
   at the image border, or merged into a symbol that stands for another object).
8. ``navigation`` - every goal class was known and the goal reachable in ground truth (a finite shortest
   path in the result), but the agent never came within reach (ground-truth ``close_to``) of a target of its
   plan, with ``MIN_FAILED_MOVES`` or more failed moves toward it or a give-up for want of a path.
9. ``budget`` - none of the above and the steps ran out; the evidence splits the steps (below).

Why this order: perception and exploration (5-7) are judged only when the agent did not fail on something
it believed (1-4), because a wrong belief that was acted upon is the more specific, actionable explanation
(the agent would have failed on it even had it seen everything); 5-7 follow the chain from seeing to
anchoring, so the cause named is its first broken link; navigation and budget (8-9) are what is left once
the agent knew all it needed. A success, or a prefix that shows none of them, gets ``cause: None``.

First divergence
    ``first_divergence_step`` is the first step ``t`` whose logged belief (the one the agent decided with at
    ``t``, made from observation ``t``) holds a goal-relevant falsehood against the ground truth of step
    ``t``: (a) a confirmed phantom of a goal class, or (b) a goal literal over objects that known symbols
    stand for, believed otherwise than it is. The belief *satisfies* a literal over given objects when its
    thresholded state (closed world: absent is false) satisfies it under some binding of confirmed symbols
    standing for them (two symbols of one table: either will do, as for the agent's goal check). Wrong:
    satisfied in the belief and not in truth, or - except for ``close_to`` / ``viewing``, which are seen again
    a step later - satisfied in truth and under no binding. Steps before ``t`` held no such falsehood, so a
    branch that re-runs the prefix and swaps perception from step ``t`` on (``ogamus branch``) starts where
    the belief first went wrong. ``first_divergence`` says what it was; both are ``None`` when it never was.

Step split and wasted steps
    Each step is one of ``exploring`` (an ``explore:`` or ``idle:`` subgoal), ``recovering`` (setting down an
    object given up on, retrying after a failed action, or redoing a plan step whose action had already
    succeeded), ``acting`` (a manipulation, ``Stop``, or looking where a put object landed) or
    ``approaching`` (the rest: walking and turning for a plan step), read from ``/plan``'s subgoal and the
    action. ``wasted_steps``: recovering steps and steps whose action failed.

Damaged files are diagnosed on their intact prefix (``recovered``/``problems`` say what was lost); a file
that cannot be read at all gets an ``error`` and the others go on.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from ogamus.belief.anchoring import touches_border
from ogamus.belief.vocabulary import SUPPORT
from ogamus.core import MANIPULATION, ActionKind, Atom, ConfigError, GTObject, ObjectBelief, OgamusError
from ogamus.core.workers import Worker, WorkerError, make_backend, run_in_order
from recorder import topics as T
from replay.diagnose_facts import IN_VIEW_PIXELS, EpisodeFacts, StepFacts, read_facts
from replay.diagnose_goal import Literal
from replay.errors import DiagnoseError

CAUSES: tuple[str, ...] = (
    "planning", "false_detection", "wrong_pickup", "predicate_error", "goal_never_seen", "goal_not_detected",
    "goal_not_anchored", "navigation", "budget",
)
OUTCOMES: tuple[str, ...] = ("success", "wrong_stop", "budget", "aborted", "incomplete")
STEP_KINDS: tuple[str, ...] = ("exploring", "approaching", "acting", "recovering")
FAILED_PLANS = frozenset({"error", "timeout", "unsolvable"})
NAVIGATION_FAILURES = ("no path", "blocked while moving")  # the agent's give-up reasons that are the navigator's
MIN_FAILED_MOVES = 3  # failed MoveAheads toward a target that count as trouble (one or two are ordinary bumps)
PUT_CHECK = "looking where the put object landed"  # the agent's look after a Put: part of acting


@dataclass(frozen=True)
class Finding:
    cause: str
    summary: str  # one line for people
    evidence: dict[str, Any]  # JSON-able: steps, symbols, objects, atoms


@dataclass(frozen=True)
class EpisodeDiagnosis:
    """One recording's diagnosis; ``to_dict`` is its JSON."""

    file: str
    episode: str = ""
    task: str = ""
    goal: str = ""
    success: bool | None = None
    outcome: str = "incomplete"
    reason: str = ""
    cause: str | None = None
    summary: str = ""
    evidence: Mapping[str, Any] = field(default_factory=dict)
    first_divergence_step: int | None = None
    first_divergence: Mapping[str, Any] | None = None
    steps: int = 0
    max_steps: int = 0
    step_split: Mapping[str, int] = field(default_factory=dict)
    wasted_steps: int = 0
    recovered: bool = False
    problems: tuple[str, ...] = ()
    error: str | None = None

    @staticmethod
    def failed(name: str, error: str) -> EpisodeDiagnosis:
        return EpisodeDiagnosis(file=name, summary=f"not diagnosed: {error}", error=error)

    def to_dict(self) -> dict[str, Any]:
        return {
            "episode": self.episode, "file": self.file, "task": self.task, "goal": self.goal,
            "success": self.success, "outcome": self.outcome, "reason": self.reason, "cause": self.cause,
            "summary": self.summary, "evidence": dict(self.evidence),
            "first_divergence_step": self.first_divergence_step,
            "first_divergence": None if self.first_divergence is None else dict(self.first_divergence),
            "steps": self.steps, "max_steps": self.max_steps, "step_split": dict(self.step_split),
            "wasted_steps": self.wasted_steps, "recovered": self.recovered, "problems": list(self.problems),
            "error": self.error,
        }


# --------------------------------------------------------------------------- entry points


def diagnose_recording(path: str | Path, name: str | None = None) -> EpisodeDiagnosis:
    """Diagnose one recording (``name``: how to call it, default its file name); raises ``RecordingError`` /
    ``DiagnoseError`` when it cannot be read at all."""
    path = Path(path)
    return diagnose_facts(read_facts(path), name or path.name)


def diagnose_file(path: Path, name: str) -> EpisodeDiagnosis:
    """One recording; our errors become the diagnosis' ``error``, so the other recordings go on."""
    try:
        return diagnose_recording(path, name)
    except OgamusError as exc:
        return EpisodeDiagnosis.failed(name, f"{type(exc).__name__}: {exc}")


@dataclass(frozen=True)
class DiagnoseJob:
    """One recording as a unit of work for the backends of ``ogamus.core.workers`` (picklable)."""

    path: Path
    name: str

    def run_in(self, worker: Worker) -> EpisodeDiagnosis:
        return diagnose_file(self.path, self.name)


def recordings_in(source: Path) -> list[tuple[Path, str]]:
    """``(path, name)`` of ``source`` itself, or of the ``*.mcap`` files in a directory and its sub-folders (``ogamus
    eval --record`` writes one folder per worker), named by their path below it, in name order."""
    if source.is_file():
        return [(source, source.name)]
    if not source.is_dir():
        raise DiagnoseError(f"no recording or directory at {source}")
    files = sorted(p for p in source.rglob("*.mcap") if p.is_file())
    if not files:
        raise DiagnoseError(f"no .mcap recordings in {source} or its sub-folders")
    return [(p, p.relative_to(source).as_posix()) for p in files]


def diagnose_paths(recordings: Sequence[tuple[Path, str]], *, workers: int | None = 1, ray: str | None = None,
                   progress: bool = False) -> list[EpisodeDiagnosis]:
    """Every ``(path, name)`` (diagnoses in that order) on the backends ``replay`` and ``eval`` run on: ``workers``
    local processes or the Ray cluster at ``ray``. A file that cannot be read gets an ``error``; the rest go on."""
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    jobs = [DiagnoseJob(path, name) for path, name in recordings]
    backend = make_backend(None if workers is None else min(workers, max(1, len(jobs))), ray)
    bar = _progress(len(jobs), progress)
    try:
        diagnoses: list[EpisodeDiagnosis] = run_in_order(
            backend, jobs, lambda job: job.name, lambda diagnosis: diagnosis.file,
            None if bar is None else lambda _: bar.update(1))
    except WorkerError as exc:
        raise DiagnoseError(f"{exc}; rerun with --workers 1 to see the error") from exc
    finally:
        if bar is not None:
            bar.close()
    return diagnoses


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="diagnose", unit="episode")


def diagnose_facts(facts: EpisodeFacts, name: str) -> EpisodeDiagnosis:
    """The diagnosis of an episode read by ``read_facts``, called ``name``."""
    episode = _Episode(facts)
    finding = None if episode.outcome == "success" else episode.cause()
    divergence = first_divergence(episode)
    spec = facts.info.spec
    kinds = step_kinds(facts.steps)
    return EpisodeDiagnosis(
        file=name, episode=spec.episode, task=spec.task, goal=spec.goal, success=episode.success,
        outcome=episode.outcome, reason=episode.reason, cause=None if finding is None else finding.cause,
        summary=episode.summary(finding), evidence={} if finding is None else finding.evidence,
        first_divergence_step=None if divergence is None else int(divergence["step"]),
        first_divergence=divergence, steps=len(facts.steps), max_steps=facts.max_steps,
        step_split={k: kinds.count(k) for k in STEP_KINDS},
        wasted_steps=sum(k == "recovering" or not f.success for k, f in zip(kinds, facts.steps, strict=True)),
        recovered=facts.recovered, problems=tuple(facts.problems),
    )


# --------------------------------------------------------------------------- the episode


class _Episode:
    """An episode's facts with what several causes ask of them, each computed once."""

    def __init__(self, facts: EpisodeFacts) -> None:
        self.facts = facts
        self.steps = facts.steps
        self.goal = facts.goal
        self.min_sightings = facts.min_sightings
        self.outcome, self.success, self.reason = _outcome(facts)

    def cause(self) -> Finding | None:
        checks: tuple[Callable[[_Episode], Finding | None], ...] = (
            _planning, _false_detection, _wrong_pickup, _predicate_error, _never_seen, _not_detected, _not_anchored,
            _navigation, _budget)
        for check in checks:
            finding = check(self)
            if finding is not None:
                return finding
        return None

    def summary(self, finding: Finding | None) -> str:
        if finding is not None:
            return finding.summary
        if self.outcome == "success":
            return f"succeeded in {len(self.steps)} steps"
        last = self.steps[-1].step if self.steps else "-"
        if self.outcome in ("aborted", "incomplete"):
            return f"the recording ends at step {last} ({self.outcome}); its prefix shows none of the causes"
        return f"{self.outcome} at step {last}: none of the causes explains it"

    # ------------------------------------------------------------------ symbols and objects
    def confirmed(self, f: StepFacts) -> list[ObjectBelief]:
        return [s for s in f.symbols if s.sightings >= self.min_sightings]

    def real(self, f: StepFacts) -> dict[str, list[str]]:
        """Class -> the confirmed symbols that stand for a ground-truth object at ``f``."""
        out: dict[str, list[str]] = {}
        for s in self.confirmed(f):
            if f.matches.get(s.id) is not None:
                out.setdefault(s.cls, []).append(s.id)
        return out

    @cached_property
    def types(self) -> dict[str, GTObject]:
        """Ground-truth objects of the goal's classes, by id, as first recorded."""
        out: dict[str, GTObject] = {}
        for f in self.steps:
            for g in f.geometry:
                out.setdefault(g.id, g)
        return out

    @cached_property
    def ever_real(self) -> frozenset[str]:
        """Symbols that stood for a ground-truth object at some step (a phantom never does)."""
        return frozenset(sym for f in self.steps for sym, gid in f.matches.items() if gid is not None)

    @cached_property
    def anchored(self) -> dict[str, int]:
        """Class -> the first step at which a confirmed symbol of it stood for a real object."""
        out: dict[str, int] = {}
        for f in self.steps:
            for cls in self.real(f):
                out.setdefault(cls, f.step)
        return out

    @cached_property
    def stop_binding(self) -> dict[str, str] | None:
        """At a stop, the goal's binding to confirmed symbols under which the belief's state satisfied it."""
        if not self.steps or not self.steps[-1].stopped:
            return None
        stop = self.steps[-1]
        by_class: dict[str, list[str]] = {}
        for s in self.confirmed(stop):
            by_class.setdefault(s.cls, []).append(s.id)
        classes = {s.id: s.cls for s in stop.symbols}
        state = {Atom.parse(a) for a in stop.state}
        for binding in self.goal.bindings({c: sorted(ids) for c, ids in by_class.items()}):
            if self.goal.holds({sym: classes[sym] for sym in binding.values()}, state):
                return binding
        return None

    def mapped(self, f: StepFacts, binding: Mapping[str, str]) -> dict[str, str] | None:
        """The binding's symbols replaced by the objects they stand for at ``f`` (None if one stands for none)."""
        out = {}
        for var, sym in binding.items():
            gid = f.matches.get(sym)
            if gid is None:
                return None
            out[var] = gid
        return out

    def literal_values(self, f: StepFacts, literal: Literal, binding: Mapping[str, str]) -> tuple[bool, bool] | None:
        """(believed, true) of a literal's atom at ``f``, or None when a symbol stands for no object there."""
        mapped = self.mapped(f, binding)
        if mapped is None:
            return None
        return literal.ground(binding) in f.state, literal.ground(mapped) in f.truth


def _outcome(facts: EpisodeFacts) -> tuple[str, bool | None, str]:
    """(outcome, success, reason) from the result record, or from the prefix when there is none."""
    steps, result = facts.steps, facts.result
    stopped = bool(steps) and steps[-1].stopped
    if facts.status == T.STATUS_ABORTED:
        return "aborted", False, result.reason if result is not None else "aborted"
    if result is not None:
        if result.success:
            return "success", True, result.reason
        return ("wrong_stop" if stopped else "budget" if len(steps) >= facts.max_steps else "incomplete",
                False, result.reason)
    if stopped:
        last = steps[-1]
        holds = facts.goal.holds({g.id: g.type for g in last.geometry}, {Atom.parse(a) for a in last.truth})
        return ("success" if holds else "wrong_stop", holds,
                "stop, judged on the recorded ground truth (the file has no result)")
    if len(steps) >= facts.max_steps:
        return "budget", False, "budget (the file has no result)"
    return "incomplete", None, f"the file ends after {len(steps)} step(s) without a result"


# --------------------------------------------------------------------------- step kinds and divergence


def step_kinds(steps: Sequence[StepFacts]) -> list[str]:
    """What each step was spent on (see the module docstring), from its subgoal and action."""
    kinds: list[str] = []
    done: set[str] = set()  # plan steps whose action succeeded: doing one again is recovering
    failed_in: str | None = None  # the subgoal whose action failed: its later steps retry it
    for f in steps:
        label = f.plan.subgoal if f.plan is not None else ""
        if label != failed_in:
            failed_in = None
        kinds.append(_kind(f, label, label in done or failed_in is not None))
        kind = f.action.kind if f.action is not None else None
        if kind in MANIPULATION and f.success and _plan_step(label) is not None:
            done.add(label)
        if not f.success and kind is not None and kind is not ActionKind.MOVE_AHEAD:
            failed_in = label
    return kinds


def _kind(f: StepFacts, label: str, again: bool) -> str:
    if label.startswith(("explore", "idle")) or (not label and f.plan is not None and f.plan.status == "exploring"):
        return "exploring"
    if label.startswith("set down ") or again:
        return "recovering"
    kind = f.action.kind if f.action is not None else None
    if kind in MANIPULATION or kind is ActionKind.STOP or label == PUT_CHECK:
        return "acting"
    return "approaching"


def _plan_step(label: str) -> tuple[str, list[str]] | None:
    """``(name, args)`` of a plan-step subgoal such as ``(pickup bread_0)``; None for other subgoals."""
    parts = label[1:-1].split() if label.startswith("(") and label.endswith(")") else []
    return (parts[0], parts[1:]) if parts else None


def first_divergence(episode: _Episode) -> dict[str, Any] | None:
    """The first goal-relevant falsehood of the belief (see the module docstring), with what it was."""
    for f in episode.steps:
        found = _falsehood(episode, f)
        if found is not None:
            return {"step": f.step, **found}
    return None


def _falsehood(episode: _Episode, f: StepFacts) -> dict[str, Any] | None:
    for s in episode.confirmed(f):
        if f.matches.get(s.id) is None:
            return {"kind": "false_symbol", "symbol": s.id, "class": s.cls, "sightings": s.sightings}
    bindings = episode.goal.bindings({c: sorted(ids) for c, ids in episode.real(f).items()})
    found = _contradiction(episode, f, bindings, misses=True, volatile=True)
    if found is None:
        return None
    return {"kind": "atom", "atom": found.atom, "truth_atom": found.truth_atom, "believed": found.believed,
            "true": found.true, "p": f.probabilities.get(found.atom)}


@dataclass(frozen=True)
class _Contradiction:
    literal: Literal
    binding: Mapping[str, str]  # variables -> symbols
    atom: str  # over symbols
    truth_atom: str  # over objects
    believed: bool
    true: bool


def _contradiction(episode: _Episode, f: StepFacts, bindings: Iterable[Mapping[str, str]], *, misses: bool,
                   volatile: bool) -> _Contradiction | None:
    """The first goal literal over real objects that the belief gets wrong at ``f``.

    A literal over given objects is *believed satisfied* when it is under some binding of symbols standing for
    them (two symbols of one table: either will do, as for the agent's goal check). Wrong: believed satisfied
    and not in truth; with ``misses``, also satisfied in truth and under no binding - never for ``close_to`` /
    ``viewing``, which a step later are seen again. ``volatile=False`` leaves those two out altogether."""
    claims: dict[tuple[Literal, str], list[tuple[Mapping[str, str], str, bool]]] = {}
    for binding in bindings:
        mapped = episode.mapped(f, binding)
        if mapped is None:
            continue
        for literal in episode.goal.literals:
            if literal.volatile and not volatile:
                continue
            atom = literal.ground(binding)
            claims.setdefault((literal, literal.ground(mapped)), []).append((binding, atom, atom in f.state))
    for (literal, truth_atom), options in claims.items():
        true = truth_atom in f.truth
        satisfied = [o for o in options if o[2] == literal.positive]
        if satisfied and true != literal.positive:
            chosen = satisfied[0]
        elif misses and not literal.volatile and not satisfied and true == literal.positive:
            chosen = options[0]
        else:
            continue
        return _Contradiction(literal, chosen[0], chosen[1], truth_atom, chosen[2], true)
    return None


# --------------------------------------------------------------------------- 1. planning


def _planning(episode: _Episode) -> Finding | None:
    calls = [f for f in episode.steps if f.plan is not None and f.plan.replanned]
    if not calls or calls[-1].plan is None or calls[-1].plan.status not in FAILED_PLANS:
        return None  # never asked, or its last answer was a plan: whatever failed, it was not the planner
    last, plan = calls[-1], calls[-1].plan
    real = episode.real(last)
    if set(real) != episode.goal.classes:
        return None  # asked about phantoms only: the planner may have been right
    failed = [f for f in calls if f.plan is not None and f.plan.status in FAILED_PLANS]
    objects = {sym: last.matches[sym] for ids in real.values() for sym in ids}
    statuses = Counter(f.plan.status for f in failed if f.plan is not None)
    return Finding("planning", (
        f"the planner answered {plan.status} ({plan.message}) at {len(failed)} of {len(calls)} calls, the last at "
        f"step {last.step}, while every goal object was known and real ({_pairs(objects)})"), {
        "calls": len(calls), "failed_calls": len(failed), "statuses": dict(sorted(statuses.items())),
        "first_failed_step": failed[0].step, "last_call_step": last.step, "message": plan.message,
        "objects": objects})


# --------------------------------------------------------------------------- 2. false detection


def _false_detection(episode: _Episode) -> Finding | None:
    if episode.outcome == "wrong_stop":
        return _false_at_stop(episode)
    acted: dict[str, list[int]] = {}
    for f in episode.steps:
        for sym in _targets(f):
            if sym in f.matches and sym not in episode.ever_real:  # an estimate far off at first is no phantom
                acted.setdefault(sym, []).append(f.step)
    if not acted:
        return None
    sym = max(sorted(acted), key=lambda s: len(acted[s]))
    steps = acted[sym]
    evidence = {**_phantom(episode, sym, steps[0]), "at_stop": False, "steps": len(steps),
                "first_step": steps[0], "last_step": steps[-1]}
    return Finding("false_detection", (
        f"the agent acted on {sym} at {len(steps)} step(s) ({_span(steps)}), but no {evidence['class']} is there "
        f"{_nearest_text(evidence)}"), evidence)


def _false_at_stop(episode: _Episode) -> Finding | None:
    """A wrong stop explained by its own symbols only (a phantom acted on earlier did not make it stop)."""
    stop = episode.steps[-1]
    binding = episode.stop_binding
    symbols = sorted(binding.values()) if binding is not None else sorted(s.id for s in episode.confirmed(stop))
    phantoms = [s for s in symbols if stop.matches.get(s) is None]
    if not phantoms:
        return None
    evidence = {**_phantom(episode, phantoms[0], stop.step), "at_stop": True, "binding": binding,
                "phantoms": phantoms}
    return Finding("false_detection", (
        f"the agent stopped at step {stop.step} with {phantoms[0]}, but no {evidence['class']} is there "
        f"{_nearest_text(evidence)}"), evidence)


def _targets(f: StepFacts) -> set[str]:
    """The symbols a step acted on: the arguments of the plan step it works for, the manipulation's object."""
    out: set[str] = set()
    label = f.plan.subgoal if f.plan is not None else ""
    parsed = _plan_step(label)
    if parsed is not None:
        out.update(parsed[1])
    if f.action is not None and f.action.kind in MANIPULATION and f.action.object_id:
        out.add(f.action.object_id)
    return out


def _phantom(episode: _Episode, sym: str, step: int) -> dict[str, Any]:
    f = next(x for x in episode.steps if x.step == step)
    symbol = next(s for s in f.symbols if s.id == sym)
    nearest = min(((round(_box_distance(symbol.position, g), 2), g.id) for g in f.geometry if g.type == symbol.cls),
                  default=None)
    return {"symbol": sym, "class": symbol.cls, "sightings": symbol.sightings, "first_seen": symbol.first_seen,
            "position": [round(v, 2) for v in symbol.position],
            "nearest_object": None if nearest is None else nearest[1],
            "nearest_distance": None if nearest is None else nearest[0]}


def _nearest_text(evidence: Mapping[str, Any]) -> str:
    if evidence["nearest_object"] is None:
        return f"(the scene has no {evidence['class']}; {evidence['sightings']} sightings from step " \
               f"{evidence['first_seen']})"
    return (f"(nearest {evidence['nearest_object']} {evidence['nearest_distance']} m away; {evidence['sightings']} "
            f"sightings from step {evidence['first_seen']})")


def _box_distance(point: Sequence[float], g: GTObject) -> float:
    """Metres from ``point`` to ``g``'s box (0 inside), as the matching measures it."""
    nearest = [min(max(p, lo), hi) for p, lo, hi in zip(point, g.aabb_min, g.aabb_max, strict=True)]
    return math.dist(point, nearest)


# --------------------------------------------------------------------------- 3. wrong pickup


def _wrong_pickup(episode: _Episode) -> Finding | None:
    """The first run of steps where the belief holds a goal-class symbol and ground truth holds another object
    than the one that symbol stood for."""
    for i, f in enumerate(episode.steps):
        sym, taken = f.holding, f.held_object
        meant = f.matches.get(sym) if sym is not None else None
        if sym is None or taken is None or meant is None or meant == taken or sym not in {s.id for s in f.symbols}:
            continue
        picked = next((g.step for g in reversed(episode.steps[:i]) if g.action is not None
                       and g.action.kind is ActionKind.PICK_UP and g.success), None)
        until = f.step
        for g in episode.steps[i + 1:]:
            if g.holding != sym or g.held_object != taken:
                break
            until = g.step
        at = f"the PickUp at step {picked}" if picked is not None else "a PickUp"
        return Finding("wrong_pickup", (
            f"{at} meant {sym} ({meant}) but took {taken}: the agent carried {taken} believing it held {sym} "
            f"(steps {f.step}-{until})"), {
            "pickup_step": picked, "symbol": sym, "meant": meant, "taken": taken, "first_step": f.step,
            "last_step": until})
    return None


# --------------------------------------------------------------------------- 4. predicate error


def _predicate_error(episode: _Episode) -> Finding | None:
    if episode.outcome == "wrong_stop":
        binding = episode.stop_binding
        if binding is None:
            return None
        stop = episode.steps[-1]
        found = _contradiction(episode, stop, [binding], misses=False, volatile=True)
        return None if found is None else _predicate_finding(episode, stop, found)
    solved = [f for f in episode.steps if f.plan is not None and f.plan.replanned and f.plan.status == "solved"]
    if not solved:
        return None
    decisive = solved[-1]
    found = _contradiction(episode, decisive, _plan_bindings(episode, decisive), misses=True, volatile=False)
    return None if found is None else _predicate_finding(episode, decisive, found)


def _plan_bindings(episode: _Episode, f: StepFacts) -> Iterator[dict[str, str]]:
    """Bindings of the goal to the real symbols a plan names (the ones it was built on)."""
    named = {arg for action in (f.plan.actions if f.plan is not None else ()) for arg in action[1:-1].split()[1:]}
    real = {cls: sorted(set(ids) & named) for cls, ids in episode.real(f).items()}
    yield from episode.goal.bindings(real)


def _predicate_finding(episode: _Episode, f: StepFacts, found: _Contradiction) -> Finding:
    literal, atom, truth_atom = found.literal, found.atom, found.truth_atom
    mapped = episode.mapped(f, found.binding) or {}
    since, first = _wrong_run(episode, f.step, literal, mapped)
    p = f.probabilities.get(atom)
    subject = mapped.get(literal.terms[0], "") if literal.terms else ""
    related = SUPPORT if literal.predicate in SUPPORT else {literal.predicate}  # where the thing really is
    context = sorted(a for a in f.truth if a != truth_atom and any(a.startswith(f"({p} {subject} ") for p in related))
    at = "stopped" if f.stopped else "planned"
    prob = "no probability: an action's effect" if p is None else f"p {p:.2f}"
    return Finding("predicate_error", (
        f"{at} at step {f.step} believing {atom} {_truth_word(found.believed)} ({prob}); in ground truth "
        f"{truth_atom} is {_truth_word(found.true)}{' (' + ', '.join(context) + ')' if context else ''}; wrong "
        f"since step {since}" + (f" (first wrong at step {first})" if first != since else "")), {
        "decisive_step": f.step, "decisive": "stop" if f.stopped else "plan", "atom": atom, "truth_atom": truth_atom,
        "believed": found.believed, "true": found.true, "p": p, "since_step": since, "first_wrong_step": first,
        "binding": dict(found.binding), "objects": {found.binding[v]: mapped[v] for v in found.binding},
        "truth_context": context})


def _truth_word(value: bool) -> str:
    return "true" if value else "false"


def _wrong_run(episode: _Episode, step: int, literal: Literal, objects: Mapping[str, str]) -> tuple[int, int]:
    """The first step of the belief's wrong run about ``literal`` over ``objects`` (variable -> object) that
    reaches ``step``, and the first step it was ever wrong about it."""
    wrong = [(f.step, _wrong_about(episode, f, literal, objects)) for f in episode.steps if f.step <= step]
    since = step
    for s, bad in reversed(wrong):
        if not bad:
            break
        since = s
    first = next((s for s, bad in wrong if bad), step)
    return since, first


def _wrong_about(episode: _Episode, f: StepFacts, literal: Literal, objects: Mapping[str, str]) -> bool:
    """Whether the belief at ``f`` gets ``literal`` over ``objects`` wrong, by ``_contradiction``'s rule: under
    any binding of symbols standing for those objects, the misses counted except for close_to/viewing."""
    variables = [t for t in literal.terms if t in objects]
    over = {v: objects[v] for v in variables}
    bindings = [b for b in episode.goal.bindings({c: sorted(ids) for c, ids in episode.real(f).items()})
                if {v: f.matches.get(b[v]) for v in variables} == over]
    satisfied = any((literal.ground(b) in f.state) == literal.positive for b in bindings)
    true = (literal.ground(over) in f.truth) == literal.positive
    return (satisfied and not true) or (not literal.volatile and bool(bindings) and not satisfied and true)


# --------------------------------------------------------------------------- 5-7. seeing, detecting, anchoring


def _in_view(episode: _Episode) -> dict[str, list[tuple[int, str]]]:
    """Class -> the (step, object) pairs with an object of the class in view."""
    out: dict[str, list[tuple[int, str]]] = {cls: [] for cls in episode.goal.classes}
    for f in episode.steps:
        for gid in sorted(f.viewing):
            g = episode.types.get(gid)
            if g is not None:
                out.setdefault(g.type, []).append((f.step, gid))
    return out


def _never_seen(episode: _Episode) -> Finding | None:
    seen = _in_view(episode)
    unseen = sorted(cls for cls, views in seen.items() if not views)
    if not unseen:
        return None
    cls = unseen[0]
    objects = sorted(g.id for g in episode.types.values() if g.type == cls)
    where = _whereabouts(episode, objects)
    exploring = step_kinds(episode.steps).count("exploring")
    scene = (f"the scene has {len(objects)}: " + ", ".join(f"{o} {where[o]}".strip() for o in objects)
             if objects else f"the scene has no {cls}")
    return Finding("goal_never_seen", (
        f"no {cls} was ever in view (>= {IN_VIEW_PIXELS} px) in {len(episode.steps)} steps ({exploring} exploring); "
        f"{scene}"), {
        "class": cls, "classes": unseen, "objects": objects, "whereabouts": where, "exploring_steps": exploring,
        "min_pixels": IN_VIEW_PIXELS})


def _whereabouts(episode: _Episode, objects: Sequence[str]) -> dict[str, str]:
    """Where each object is in the first step's ground truth: ``on x``, ``inside x (closed)``."""
    truth = episode.steps[0].truth if episode.steps else frozenset()
    out = {}
    for gid in objects:
        g = episode.types[gid]
        if g.parent is None:
            out[gid] = ""
            continue
        closed = g.inside and f"(open {g.parent})" not in truth
        out[gid] = f"{'inside' if g.inside else 'on'} {g.parent}{' (closed)' if closed else ''}"
    return out


def _detected(f: StepFacts, g: GTObject) -> bool:
    """A detection of the object's class on it (its mask id), or of its class with no mask id (a learned
    detector's, which cannot say which object it saw)."""
    return any(d.cls == g.type and d.mask_id in (g.mask_id, None) for d in f.detections)


def _not_detected(episode: _Episode) -> Finding | None:
    views = _in_view(episode)
    by_step = {f.step: f for f in episode.steps}
    for cls in sorted(views):
        pairs = views[cls]
        if any(_detected(by_step[s], episode.types[gid]) for s, gid in pairs):
            continue
        return _not_detected_finding(episode, cls, pairs, by_step)
    return None


def _not_detected_finding(episode: _Episode, cls: str, pairs: list[tuple[int, str]],
                          by_step: Mapping[int, StepFacts]) -> Finding:
    steps = sorted({s for s, _ in pairs})
    counts = {s: episode.facts.pixels(s) for s in steps}  # decoded only now, for this cause only
    pixels, step, gid = max(((counts[s].get(g, 0), s, g) for s, g in pairs), key=lambda t: (t[0], -t[1]))
    mask = episode.types[gid].mask_id
    instead = sorted({d.cls for d in by_step[step].detections if d.mask_id == mask})
    reported = f"; reported there as {', '.join(instead)}" if instead else ""
    return Finding("goal_not_detected", (
        f"{gid} was in view at {len(steps)} step(s) ({_span(steps)}), up to {pixels} px at step {step}, but the "
        f"detector never reported a {cls} there{reported}"), {
        "class": cls, "objects": sorted({g for _, g in pairs}), "in_view_steps": len(steps), "steps": steps[:50],
        "largest": {"object": gid, "pixels": pixels, "step": step}, "reported_instead": instead,
        "min_pixels": IN_VIEW_PIXELS})


def _not_anchored(episode: _Episode) -> Finding | None:
    missing = sorted(episode.goal.classes - set(episode.anchored))
    if not missing:
        return None
    cls = missing[0]
    detections = [(f, d) for f in episode.steps for d in f.detections if d.cls == cls]
    intrinsics = episode.facts.intrinsics
    truncated = sum(intrinsics is not None and touches_border(d.bbox, intrinsics) for _, d in detections)
    near: dict[str, int] = {}  # symbols of the class that stood for an object, unconfirmed: best sightings
    elsewhere: dict[str, str | None] = {}  # confirmed symbols of the class standing for another object or none
    for f in episode.steps:
        for s in f.symbols:
            if s.cls != cls:
                continue
            if s.sightings < episode.min_sightings and f.matches.get(s.id) is not None:
                near[s.id] = max(near.get(s.id, 0), s.sightings)
            elif s.sightings >= episode.min_sightings:
                elsewhere[s.id] = f.matches.get(s.id)
    reasons = _anchoring_reasons(episode, len(detections), truncated, near, elsewhere)
    steps = sorted({f.step for f, _ in detections})
    return Finding("goal_not_anchored", (
        f"{cls} was detected {len(detections)} time(s) ({_span(steps)}) but never became a confirmed symbol of a "
        f"real {cls}: {'; '.join(reasons)}"), {
        "class": cls, "detections": len(detections), "detection_steps": steps[:50], "truncated": truncated,
        "unconfirmed": near, "confirmed_elsewhere": elsewhere, "min_sightings": episode.min_sightings,
        "reasons": reasons})


def _anchoring_reasons(episode: _Episode, detections: int, truncated: int, near: Mapping[str, int],
                       elsewhere: Mapping[str, str | None]) -> list[str]:
    reasons = []
    if near:
        best = max(sorted(near), key=lambda s: near[s])
        reasons.append(f"too few sightings ({best}: {near[best]}, {episode.min_sightings} needed)")
    if truncated:
        reasons.append(f"{truncated} of {detections} boxes truncated at the image border (they make no symbol)")
    for sym, gid in sorted(elsewhere.items()):
        reasons.append(f"merged into {sym}, which " + ("stands for no object" if gid is None else f"stands for {gid}"))
    return reasons or ["no symbol of its class was made from the detections"]


# --------------------------------------------------------------------------- 8-9. navigation, budget


def _navigation(episode: _Episode) -> Finding | None:
    if episode.outcome in ("success", "wrong_stop") or set(episode.anchored) != episode.goal.classes:
        return None
    result = episode.facts.result
    if result is not None and not math.isfinite(result.shortest_path):
        return None  # no path in ground truth either: not the navigator's fault
    for target, gid, steps in _approaches(episode):
        finding = _failed_approach(episode, target, gid, steps)
        if finding is not None:
            return finding
    return None


def _approaches(episode: _Episode) -> list[tuple[str, str, list[StepFacts]]]:
    """(target symbol, the object it stands for, the steps spent on plan steps aimed at it), by first step."""
    found: dict[tuple[str, str], list[StepFacts]] = {}
    for f in episode.steps:
        parsed = _plan_step(f.plan.subgoal if f.plan is not None else "")
        if parsed is None or not parsed[1]:
            continue
        target = parsed[1][-1]  # the object acted on is the last argument, as the agent compiles plan steps
        gid = f.matches.get(target)
        if gid is not None:
            found.setdefault((target, gid), []).append(f)
    return [(t, g, steps) for (t, g), steps in sorted(found.items(), key=lambda item: item[1][0].step)]


def _failed_approach(episode: _Episode, target: str, gid: str, steps: list[StepFacts]) -> Finding | None:
    if any(f"(close_to {gid})" in f.truth for f in episode.steps if f.step >= steps[0].step):
        return None  # it got there
    moves = [f for f in steps if f.action is not None and f.action.kind is ActionKind.MOVE_AHEAD]
    failed = [f for f in moves if not f.success]
    gave_up = sorted({f.plan.message for f in episode.steps if f.plan is not None and target in f.plan.message
                      and any(reason in f.plan.message for reason in NAVIGATION_FAILURES)})
    if len(failed) < MIN_FAILED_MOVES and not gave_up:
        return None
    g = episode.types[gid]
    closest = min((_horizontal(f, g) for f in steps if f.pose is not None), default=None)
    reasons = [f"{len(failed)} of {len(moves)} moves toward it failed"] + [f"the agent {m}" for m in gave_up]
    return Finding("navigation", (
        f"{target} ({gid}) was known and reachable, but the agent never got close to it in {len(steps)} step(s) "
        f"({_span([f.step for f in steps])}): {'; '.join(reasons)}"
        + ("" if closest is None else f"; closest {closest:.2f} m")), {
        "target": target, "object": gid, "approach_steps": len(steps), "first_step": steps[0].step,
        "moves": len(moves), "failed_moves": len(failed), "gave_up": gave_up,
        "failures": sorted({f.reason for f in failed})[:5],
        "closest_distance": None if closest is None else round(closest, 2)})


def _gave_up(message: str) -> bool:
    """The agent's own words for an object or a routine it abandoned (``ogamus.agent``'s plan messages)."""
    return message.startswith(("gave up on", "setting down")) or "did not land" in message


def _horizontal(f: StepFacts, g: GTObject) -> float:
    """Horizontal metres from the camera to ``g``'s box."""
    assert f.pose is not None
    point = (f.pose.x, f.pose.y)
    nearest = [min(max(p, lo), hi) for p, lo, hi in zip(point, g.aabb_min[:2], g.aabb_max[:2], strict=True)]
    return math.dist(point, nearest)


def _budget(episode: _Episode) -> Finding | None:
    if episode.outcome != "budget":
        return None
    kinds = step_kinds(episode.steps)
    split = {k: kinds.count(k) for k in STEP_KINDS}
    gave_up = sorted({f.plan.message for f in episode.steps if f.plan is not None and _gave_up(f.plan.message)})
    failures = Counter(f.action.kind.value for f in episode.steps if f.action is not None and not f.success)
    known = None if set(episode.anchored) != episode.goal.classes else max(episode.anchored.values())
    # exploring once every goal object was known: the agent gave objects up, or did not trust what it saw
    late = 0 if known is None else sum(k == "exploring" for k, f in zip(kinds, episode.steps, strict=True)
                                       if f.step > known)
    return Finding("budget", (
        f"ran out of {len(episode.steps)} steps: " + ", ".join(f"{k} {split[k]}" for k in STEP_KINDS)
        + (f"; {late} exploring after every goal object was known (step {known})" if late else "")
        + (f"; {'; '.join(gave_up[:3])}" if gave_up else "")), {
        "step_split": split, "gave_up": gave_up, "failed_actions": dict(sorted(failures.items())),
        "known_classes": dict(sorted(episode.anchored.items())), "all_known_step": known,
        "exploring_after_known": late,
        "last_subgoal": episode.steps[-1].plan.subgoal if episode.steps and episode.steps[-1].plan else ""})


# --------------------------------------------------------------------------- text helpers


def _span(steps: Sequence[int]) -> str:
    if not steps:
        return "-"
    return f"step {steps[0]}" if len(steps) == 1 or steps[0] == steps[-1] else f"steps {steps[0]}..{steps[-1]}"


def _pairs(mapping: Mapping[str, str | None]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in sorted(mapping.items()))
