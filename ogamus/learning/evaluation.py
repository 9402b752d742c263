"""``eval-perception``: every detector and every predictor's ``open``/``on``/``inside`` against ground truth.

Detectors: object-level precision/recall at IoU 0.5 (``ogamus.perception.metrics``) over every frame, at
the detector's own score threshold, and mAP@0.5 over its ranked detections (a plug-in that takes a
``score_threshold`` is asked down to ``AP_SCORE_FLOOR`` for the ranking; others rank what they return).
Predictors: each recording is re-perceived with the ``gt`` detector and the predictor under test; at
every frame the predictor's answer is compared with the ground-truth atoms over the belief objects
seen in that frame and matched to a GT object (``match_ground_truth``). An atom counts as predicted
when its probability is >= ``threshold`` (0.5). Atoms over objects not all seen now are left out on
both sides, so predictors that remember or guess beyond the frame are judged on the same atoms.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ogamus.belief.predictors import PREDICTORS, PredicatePredictor, match_ground_truth
from ogamus.core.errors import ConfigError, PluginConfigError, PluginError
from ogamus.core.types import Atom, Belief, ObjectBelief, Observation
from ogamus.perception.detectors import DETECTORS
from ogamus.perception.metrics import DetectionCounts, RankedHits, match_detections

PREDICATES: tuple[str, ...] = ("open", "on", "inside")
AP_SCORE_FLOOR = 0.05  # the lowest score a thresholded detector is asked for when ranking for mAP


@dataclass
class AtomCounts:
    true_positives: int = 0
    predicted: int = 0
    truth: int = 0

    def add(self, predicted: set[Atom], truth: set[Atom]) -> None:
        self.true_positives += len(predicted & truth)
        self.predicted += len(predicted)
        self.truth += len(truth)

    def to_dict(self) -> dict[str, float]:
        return {"precision": self.true_positives / self.predicted if self.predicted else 1.0,
                "recall": self.true_positives / self.truth if self.truth else 1.0,
                "true_positives": self.true_positives, "predicted": self.predicted, "truth": self.truth}


class _Capture:
    """Wraps a predictor and keeps its latest answer (the pipeline only returns the thresholded belief)."""

    def __init__(self, inner: PredicatePredictor) -> None:
        self.inner = inner
        self.last: dict[Atom, float] = {}
        self.requires_ground_truth = inner.requires_ground_truth

    def predict(self, observation: Observation, belief: Belief, objects: Sequence[ObjectBelief]) -> dict[Atom, float]:
        self.last = self.inner.predict(observation, belief, objects)
        return self.last


# the small things whose recall the report names (a fork or a card is a few pixels from across a room)
SMALL_CLASSES: tuple[str, ...] = ("fork", "knife", "creditcard", "cd", "watch")


@dataclass
class PerceptionReport:
    frames: int = 0
    recordings: list[str] = field(default_factory=list)
    detectors: dict[str, dict[str, Any]] = field(default_factory=dict)
    predictors: dict[str, dict[str, Any]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"frames": self.frames, "recordings": self.recordings, "detectors": self.detectors,
                "predictors": self.predictors}

    def table(self) -> str:
        rows = [f"{self.frames} frames from {len(self.recordings)} recording(s)", "",
                f"{'detector':<12} {'P@0.5':>7} {'R@0.5':>7} {'mAP@0.5':>8} {'dets':>7} {'gt':>7}"]
        for name, d in self.detectors.items():
            if "error" in d:
                rows.append(f"{name:<12} unavailable: {d['error']}")
            else:
                rows.append(f"{name:<12} {d['precision']:>7.3f} {d['recall']:>7.3f} {d['map50']:>8.3f} "
                            f"{d['detections']:>7} {d['ground_truth']:>7}")
                small = {c: k for c, k in d.get("per_class", {}).items() if c in SMALL_CLASSES and k["ground_truth"]}
                if small:
                    rows.append(" " * 13 + "recall of small things: " + ", ".join(
                        f"{c} {k['recall']:.2f} ({k['true_positives']}/{k['ground_truth']})" for c, k in small.items()))
        rows += ["", f"{'predictor':<12} " + " ".join(f"{p + ' P':>9} {p + ' R':>9} {'n':>6}" for p in PREDICATES)]
        for name, d in self.predictors.items():
            if "error" in d:
                rows.append(f"{name:<12} unavailable: {d['error']}")
            else:
                rows.append(f"{name:<12} " + " ".join(
                    f"{d[p]['precision']:>9.3f} {d[p]['recall']:>9.3f} {d[p]['truth']:>6}" for p in PREDICATES))
                wrong = {c: k for c, k in d["open"].get("per_class", {}).items()
                         if k["true_positives"] < max(k["predicted"], k["truth"])}
                if wrong:
                    rows.append(" " * 13 + "open, classes with errors (found/true, claimed): " + ", ".join(
                        f"{c} {k['true_positives']}/{k['truth']}, {k['predicted']}" for c, k in wrong.items()))
        return "\n".join(rows)


def _frames(files: Sequence[Path], every: int) -> list[list[Observation]]:
    from recorder import EpisodeReader

    episodes = []
    for path in files:
        obs = [r.observation for k, r in enumerate(EpisodeReader(path)) if k % every == 0]
        missing = [o.step for o in obs if o.ground_truth is None]
        if missing:
            raise PluginError(f"{path}: steps {missing[:5]} have no /ground_truth; cannot evaluate against it")
        episodes.append(obs)
    return episodes


def _create(registry: Any, name: str, args: Mapping[str, Any]) -> tuple[Any, str | None]:
    """The plug-in, or the reason it cannot be built (missing or mismatched weights) for the report."""
    try:
        return registry.create(name, **args), None
    except PluginConfigError:
        raise  # settings it cannot take are the caller's mistake, not a plug-in to leave out of the report
    except ConfigError as exc:
        return None, str(exc)


def evaluate_detectors(episodes: Sequence[Sequence[Observation]], names: Sequence[str],
                       args: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, dict[str, Any]]:
    from ogamus.perception.detectors import ground_truth_boxes

    out: dict[str, dict[str, Any]] = {}
    for name in names:
        config = dict((args or {}).get(name, {}))
        detector, error = _create(DETECTORS, name, config)
        if detector is None:
            out[name] = {"error": error}
            continue
        # mAP ranks every detection down to AP_SCORE_FLOOR when the plug-in takes a threshold, else what it gives
        thresholded = "score_threshold" in inspect.signature(DETECTORS.factory(name)).parameters
        ranking = DETECTORS.create(name, **{**config, "score_threshold": AP_SCORE_FLOOR}) if thresholded else detector
        total, ranked = DetectionCounts(), RankedHits()
        per_class: dict[str, DetectionCounts] = {}
        for frames in episodes:
            for obs in frames:
                assert obs.ground_truth is not None  # checked by _frames
                truth = [(b.object.type, b.bbox) for b in ground_truth_boxes(obs.ground_truth)]
                found = detector.detect(obs)
                total = total + match_detections(found, truth)
                for cls in {c for c, _ in truth} | {d.cls for d in found}:  # matching is within a class
                    counts = match_detections([d for d in found if d.cls == cls], [t for t in truth if t[0] == cls])
                    per_class[cls] = per_class.get(cls, DetectionCounts()) + counts
                ranked.add([(d.cls, d.score, d.bbox) for d in ranking.detect(obs)], truth)
        out[name] = {"precision": total.precision, "recall": total.recall, "detections": total.detections,
                     "ground_truth": total.ground_truth, "true_positives": total.true_positives,
                     "map50": ranked.mean_average_precision(),
                     "per_class": {c: {"precision": k.precision, "recall": k.recall, "ground_truth": k.ground_truth,
                                       "detections": k.detections, "true_positives": k.true_positives}
                                   for c, k in sorted(per_class.items())}}
    return out


def evaluate_predictors(episodes: Sequence[Sequence[Observation]], names: Sequence[str], threshold: float = 0.5,
                        args: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, dict[str, Any]]:
    from ogamus.perception.pipeline import PerceptionPipeline

    out: dict[str, dict[str, Any]] = {}
    for name in names:
        predictor, error = _create(PREDICTORS, name, (args or {}).get(name, {}))
        if predictor is None:
            out[name] = {"error": error}
            continue
        capture = _Capture(predictor)
        pipeline = PerceptionPipeline(DETECTORS.create("gt"), capture)
        counts = {p: AtomCounts() for p in PREDICATES}
        open_by_class: dict[str, AtomCounts] = {}
        for frames in episodes:
            belief = Belief()
            for obs in frames:
                belief = pipeline.step(obs, belief)
                assert obs.ground_truth is not None
                matched = match_ground_truth(belief.objects, obs.ground_truth)
                seen = {o.id for o in belief.objects if o.seen_now and o.id in matched}
                to_belief = {g: b for b, g in matched.items() if b in seen}
                truth = {Atom(a.predicate, tuple(to_belief[x] for x in a.args)) for a in obs.ground_truth.atoms
                         if a.predicate in PREDICATES and a.args and all(x in to_belief for x in a.args)}
                predicted = {a for a, p in capture.last.items() if a.predicate in PREDICATES and p >= threshold
                             and a.args and all(x in seen for x in a.args)}
                for p in PREDICATES:
                    counts[p].add({a for a in predicted if a.predicate == p}, {a for a in truth if a.predicate == p})
                classes = {o.id: o.cls for o in belief.objects}
                claimed, real = _open_by_class(predicted, classes), _open_by_class(truth, classes)
                for cls in claimed.keys() | real.keys():
                    open_by_class.setdefault(cls, AtomCounts()).add(claimed.get(cls, set()), real.get(cls, set()))
        result: dict[str, Any] = {p: c.to_dict() for p, c in counts.items()}
        result["open"] = {**result["open"], "per_class": {c: k.to_dict() for c, k in sorted(open_by_class.items())}}
        out[name] = result
    return out


def _open_by_class(atoms: set[Atom], classes: Mapping[str, str]) -> dict[str, set[Atom]]:
    """The ``open`` atoms among ``atoms``, grouped by their object's class."""
    grouped: dict[str, set[Atom]] = {}
    for a in atoms:
        if a.predicate == "open":
            grouped.setdefault(classes[a.args[0]], set()).add(a)
    return grouped


def evaluate_perception(files: Sequence[Path], *, detectors: Sequence[str] | None = None,
                        predictors: Sequence[str] | None = None, every: int = 1,
                        detector_args: Mapping[str, Mapping[str, Any]] | None = None,
                        predictor_args: Mapping[str, Mapping[str, Any]] | None = None) -> PerceptionReport:
    """Both tables over ``files``; ``*_args`` give a plug-in's config by name (e.g. weights of ``learned``)."""
    if every < 1:
        raise ConfigError(f"every must be >= 1, got {every}")
    episodes = _frames(files, every)
    report = PerceptionReport(frames=sum(len(e) for e in episodes), recordings=[p.name for p in files])
    report.detectors = evaluate_detectors(episodes, list(detectors or DETECTORS.names()), detector_args)
    report.predictors = evaluate_predictors(episodes, list(predictors or PREDICTORS.names()), args=predictor_args)
    return report
