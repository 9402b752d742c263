"""How a re-analysed belief differs from the logged one, and how both score against ground truth.

Per step: atoms whose probability appeared, disappeared or changed, atoms that entered or left the
thresholded state, objects (ids) only in one of the two beliefs, and for each belief the predicate
precision/recall against ``/ground_truth/atoms``, per predicate, computed as ``ogamus eval`` does
(``ogamus.eval.metrics``: objects seen ``min_sightings`` times, matched to GT objects by class within
0.5 m, atoms compared over matched objects). Totals add the counts over the steps (micro averages).
Atoms are compared by name: when the two pipelines number their objects differently, the same
physical object appears as a vanished id and an appeared one.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ogamus.belief.scoring import PrecisionRecall, compare_atoms, match_objects
from ogamus.core import Atom, Belief, GroundTruth

ALL = "all"  # key of the all-predicates score
PROBABILITY_TOLERANCE = 1e-9  # smaller differences are float noise, not a change


@dataclass(frozen=True)
class Counts:
    """Predicate counts in the form of ``PrecisionRecall``, immutable and JSON-able."""

    true_positives: int = 0
    predicted: int = 0
    actual: int = 0

    @property
    def precision(self) -> float:
        return PrecisionRecall(self.true_positives, self.predicted, self.actual).precision

    @property
    def recall(self) -> float:
        return PrecisionRecall(self.true_positives, self.predicted, self.actual).recall

    def __add__(self, other: Counts) -> Counts:
        return Counts(self.true_positives + other.true_positives, self.predicted + other.predicted,
                      self.actual + other.actual)

    def to_dict(self) -> dict[str, Any]:
        return {"tp": self.true_positives, "predicted": self.predicted, "actual": self.actual,
                "precision": self.precision, "recall": self.recall}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Counts:
        return Counts(int(d["tp"]), int(d["predicted"]), int(d["actual"]))


Score = dict[str, Counts]  # predicate (or ALL) -> counts


def score_belief(belief: Belief, truth: GroundTruth, min_sightings: int = 2, match_distance: float = 0.5) -> Score:
    """Predicate counts of ``belief.state`` against ``truth``, per predicate and under ``ALL``."""
    objects = [o for o in belief.objects if o.sightings >= min_sightings]
    matching = match_objects(objects, truth.objects, match_distance)
    predicted, actual = compare_atoms(belief.state, truth.atoms, matching)
    score: Score = {}
    for name in sorted({a.predicate for a in predicted | actual}):
        pr = PrecisionRecall()
        pr.add({a for a in predicted if a.predicate == name}, {a for a in actual if a.predicate == name})
        score[name] = Counts(pr.true_positives, pr.predicted, pr.actual)
    pr = PrecisionRecall()
    pr.add(predicted, actual)
    score[ALL] = Counts(pr.true_positives, pr.predicted, pr.actual)
    return score


def add_scores(total: Score, more: Mapping[str, Counts]) -> None:
    for name, counts in more.items():
        total[name] = total.get(name, Counts()) + counts


def _score_dict(score: Mapping[str, Counts] | None) -> dict[str, Any] | None:
    return None if score is None else {k: score[k].to_dict() for k in sorted(score)}


def _score_from(d: Mapping[str, Any] | None) -> Score | None:
    return None if d is None else {k: Counts.from_dict(v) for k, v in d.items()}


@dataclass(frozen=True)
class StepDiff:
    step: int
    added: tuple[tuple[str, float], ...] = ()  # atoms with a probability only in the re-analysed belief
    removed: tuple[tuple[str, float], ...] = ()  # ... only in the logged belief
    changed: tuple[tuple[str, float, float], ...] = ()  # (atom, logged p, re-analysed p)
    state_added: tuple[str, ...] = ()  # in the re-analysed state only
    state_removed: tuple[str, ...] = ()  # in the logged state only
    objects_appeared: tuple[str, ...] = ()  # object ids only in the re-analysed belief
    objects_vanished: tuple[str, ...] = ()  # ... only in the logged belief
    skipped: str | None = None  # the error, when perception raised and the step was skipped
    logged_score: Score | None = None  # None when the step has no ground truth
    replayed_score: Score | None = None

    @property
    def identical(self) -> bool:
        return not (self.added or self.removed or self.changed or self.state_added or self.state_removed
                    or self.objects_appeared or self.objects_vanished)

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": self.step, "identical": self.identical, "skipped": self.skipped,
            "added": [{"atom": a, "p": p} for a, p in self.added],
            "removed": [{"atom": a, "p": p} for a, p in self.removed],
            "changed": [{"atom": a, "logged": p, "replayed": q} for a, p, q in self.changed],
            "state_added": list(self.state_added), "state_removed": list(self.state_removed),
            "objects_appeared": list(self.objects_appeared), "objects_vanished": list(self.objects_vanished),
            "logged_score": _score_dict(self.logged_score), "replayed_score": _score_dict(self.replayed_score),
        }

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> StepDiff:
        return StepDiff(
            step=int(d["step"]),
            added=tuple((str(x["atom"]), float(x["p"])) for x in d["added"]),
            removed=tuple((str(x["atom"]), float(x["p"])) for x in d["removed"]),
            changed=tuple((str(x["atom"]), float(x["logged"]), float(x["replayed"])) for x in d["changed"]),
            state_added=tuple(d["state_added"]), state_removed=tuple(d["state_removed"]),
            objects_appeared=tuple(d["objects_appeared"]), objects_vanished=tuple(d["objects_vanished"]),
            skipped=d.get("skipped"), logged_score=_score_from(d.get("logged_score")),
            replayed_score=_score_from(d.get("replayed_score")),
        )


def diff_beliefs(logged: Belief, replayed: Belief, truth: GroundTruth | None = None, *, step: int | None = None,
                 min_sightings: int = 2, skipped: str | None = None) -> StepDiff:
    if logged is replayed:  # a faithful replay's (``replay.reanalysis``): nothing differs, one score for both
        score = None if truth is None else score_belief(logged, truth, min_sightings)
        return StepDiff(step=replayed.step if step is None else step, skipped=skipped, logged_score=score,
                        replayed_score=score)
    old, new = logged.probability(), replayed.probability()
    old_ids, new_ids = {o.id for o in logged.objects}, {o.id for o in replayed.objects}
    # Atom.order sorts as the atoms' own comparison does, as plain tuples
    changed = tuple(
        (str(a), old[a], new[a]) for a in sorted(old.keys() & new.keys(), key=Atom.order)
        if abs(old[a] - new[a]) > PROBABILITY_TOLERANCE
    )
    logged_score = replayed_score = None
    if truth is not None:
        logged_score = score_belief(logged, truth, min_sightings)
        # a score reads the objects and the state only: a faithful replay's equal ones score the same
        same = replayed.state == logged.state and replayed.objects == logged.objects
        replayed_score = logged_score if same else score_belief(replayed, truth, min_sightings)
    return StepDiff(
        step=replayed.step if step is None else step,
        added=tuple((str(a), new[a]) for a in sorted(new.keys() - old.keys(), key=Atom.order)),
        removed=tuple((str(a), old[a]) for a in sorted(old.keys() - new.keys(), key=Atom.order)),
        changed=changed,
        state_added=_names(replayed.state - logged.state),
        state_removed=_names(logged.state - replayed.state),
        objects_appeared=tuple(sorted(new_ids - old_ids)),
        objects_vanished=tuple(sorted(old_ids - new_ids)),
        skipped=skipped,
        logged_score=logged_score,
        replayed_score=replayed_score,
    )


def _names(atoms: Iterable[Atom]) -> tuple[str, ...]:
    return tuple(sorted(str(a) for a in atoms))


@dataclass(frozen=True)
class EpisodeDiff:
    """A replay's diff over one recording: every step and the totals."""

    recording: str  # file name of the source recording
    episode: str
    detector: str  # the re-analysis plug-ins, as "name(arg=value, ...)"
    predictor: str
    logged_detector: str  # the plug-ins that made the recording
    logged_predictor: str
    steps: tuple[StepDiff, ...] = ()
    error: str | None = None  # set when the replay stopped early
    stopped_at: int | None = None
    totals: Mapping[str, Any] = field(default_factory=dict)

    @staticmethod
    def build(recording: str, episode: str, plugins: tuple[str, str], logged_plugins: tuple[str, str],
              steps: Sequence[StepDiff], error: str | None = None, stopped_at: int | None = None) -> EpisodeDiff:
        return EpisodeDiff(recording, episode, plugins[0], plugins[1], logged_plugins[0], logged_plugins[1],
                           tuple(steps), error, stopped_at, summarize(steps))

    @property
    def skipped_steps(self) -> list[int]:
        return [s.step for s in self.steps if s.skipped is not None]

    def score(self, which: str) -> Score:
        """Summed counts of the ``logged`` or ``replayed`` belief over the steps with ground truth."""
        total: Score = {}
        for s in self.steps:
            part = s.logged_score if which == "logged" else s.replayed_score
            if part is not None:
                add_scores(total, part)
        return total

    def to_dict(self, per_step: bool = True) -> dict[str, Any]:
        out: dict[str, Any] = {
            "recording": self.recording, "episode": self.episode, "detector": self.detector,
            "predictor": self.predictor, "logged_detector": self.logged_detector,
            "logged_predictor": self.logged_predictor, "error": self.error, "stopped_at": self.stopped_at,
            "skipped_steps": self.skipped_steps, "totals": dict(self.totals),
        }
        if per_step:
            out["per_step"] = [s.to_dict() for s in self.steps]
        return out

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> EpisodeDiff:
        steps = tuple(StepDiff.from_dict(s) for s in d.get("per_step", []))
        return EpisodeDiff(str(d["recording"]), str(d["episode"]), str(d["detector"]), str(d["predictor"]),
                           str(d["logged_detector"]), str(d["logged_predictor"]), steps, d.get("error"),
                           d.get("stopped_at"), summarize(steps))


def summarize(steps: Sequence[StepDiff]) -> dict[str, Any]:
    """Totals of a sequence of step diffs (JSON-able)."""
    logged: Score = {}
    replayed: Score = {}
    with_truth = 0
    for s in steps:
        if s.logged_score is not None and s.replayed_score is not None:
            with_truth += 1
            add_scores(logged, s.logged_score)
            add_scores(replayed, s.replayed_score)
    return {
        "steps": len(steps),
        "identical_steps": sum(s.identical for s in steps),
        "skipped_steps": sum(s.skipped is not None for s in steps),
        "steps_with_ground_truth": with_truth,
        "atoms_added": sum(len(s.added) for s in steps),
        "atoms_removed": sum(len(s.removed) for s in steps),
        "atoms_changed": sum(len(s.changed) for s in steps),
        "state_added": sum(len(s.state_added) for s in steps),
        "state_removed": sum(len(s.state_removed) for s in steps),
        "objects_appeared": sum(len(s.objects_appeared) for s in steps),
        "objects_vanished": sum(len(s.objects_vanished) for s in steps),
        "logged": _score_dict(logged) if with_truth else None,
        "replayed": _score_dict(replayed) if with_truth else None,
    }
