"""Episode metrics: success-weighted path length, grounding and predicate precision/recall, Wilson intervals.

Grounding (P_C, R_C): belief objects against ground-truth objects, matched one-to-one by class when the
belief position lies within ``match_distance`` (0.5 m) of the GT object's box. Precision counts confirmed
belief objects at the end of the episode; recall counts the GT objects that were visible at some step.

Predicates (P_Y, R_Y): at every step the thresholded belief atoms are mapped to GT ids through the
current matching and compared with the GT atoms restricted to matched objects (as the paper does:
only objects that match GT ones count), micro-averaged over the episode, also per predicate.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from ogamus.belief.scoring import PrecisionRecall, compare_atoms, match_objects
from ogamus.core.types import Belief, EpisodeInfo, EpisodeResult, GroundTruth, GTObject, StepRecord


def wilson_interval(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval for a binomial proportion (``(0, 1)`` for no trials)."""
    if trials < 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes}/{trials}")
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def spl(success: bool, shortest: float, path: float) -> float:
    """Success weighted by path length (Anderson et al. 2018); path lengths in metres."""
    if not success:
        return 0.0
    if shortest <= 0.0:
        return 1.0
    return shortest / max(path, shortest)


def soft_spl(start_distance: float, end_distance: float, shortest: float, path: float) -> float:
    """SoftSPL: the success bit replaced by progress ``1 - d_end / d_start`` (clipped to [0, 1])."""
    if not math.isfinite(start_distance) or start_distance <= 0.0:
        progress = 1.0 if end_distance <= 0.0 else 0.0
    else:
        progress = min(1.0, max(0.0, 1.0 - end_distance / start_distance))
    if shortest <= 0.0:
        return progress
    return progress * shortest / max(path, shortest)


@dataclass
class PerceptionScore:
    """Accumulates P_C/R_C/P_Y/R_Y over the steps of one episode. Also an ``Observer``."""

    min_sightings: int = 2
    match_distance: float = 0.5
    min_visible_pixels: int = 20
    predicates: PrecisionRecall = field(default_factory=PrecisionRecall)
    per_predicate: dict[str, PrecisionRecall] = field(default_factory=dict)
    seen_truth: dict[str, GTObject] = field(default_factory=dict)
    last_belief: Belief | None = None

    def on_episode_start(self, info: EpisodeInfo) -> None:
        self.predicates = PrecisionRecall()
        self.per_predicate = {}
        self.seen_truth = {}
        self.last_belief = None

    def on_step(self, record: StepRecord) -> None:
        truth = record.observation.ground_truth
        if truth is None:
            return
        self.add(record.belief, truth)

    def on_episode_end(self, result: EpisodeResult) -> None:
        return None

    def add(self, belief: Belief, truth: GroundTruth) -> None:
        for g in truth.objects:
            if g.visible_pixels >= self.min_visible_pixels:
                self.seen_truth[g.id] = g
        objects = [o for o in belief.objects if o.sightings >= self.min_sightings]
        matching = match_objects(objects, truth.objects, self.match_distance)
        predicted, actual = compare_atoms(belief.state, truth.atoms, matching)
        self.predicates.add(predicted, actual)
        for name in {a.predicate for a in predicted | actual}:
            self.per_predicate.setdefault(name, PrecisionRecall()).add(
                {a for a in predicted if a.predicate == name}, {a for a in actual if a.predicate == name}
            )
        self.last_belief = belief

    def summary(self) -> dict[str, float]:
        out: dict[str, float] = {"P_Y": self.predicates.precision, "R_Y": self.predicates.recall}
        for name, pr in sorted(self.per_predicate.items()):
            out[f"P_Y[{name}]"] = pr.precision
            out[f"R_Y[{name}]"] = pr.recall
        objects = [] if self.last_belief is None else [
            o for o in self.last_belief.objects if o.sightings >= self.min_sightings
        ]
        truth = list(self.seen_truth.values())
        matching = match_objects(objects, truth, self.match_distance)
        out["P_C"] = len(matching) / len(objects) if objects else 1.0
        out["R_C"] = len(matching) / len(truth) if truth else 1.0
        return out


@dataclass(frozen=True)
class Aggregate:
    episodes: int
    successes: int
    success_rate: float
    success_interval: tuple[float, float]
    means: Mapping[str, float]

    def to_dict(self) -> dict[str, object]:
        return {"episodes": self.episodes, "successes": self.successes, "success_rate": self.success_rate,
                "success_ci95": list(self.success_interval), "means": dict(self.means)}


def aggregate(results: Sequence[EpisodeResult]) -> Aggregate:
    """Success rate with its Wilson interval and the means of every numeric field and metric."""
    n = len(results)
    wins = sum(r.success for r in results)
    sums: dict[str, float] = {}
    counts: dict[str, int] = {}
    for r in results:
        fields = {"spl": r.spl, "soft_spl": r.soft_spl, "dts": r.dts, "steps": float(r.steps),
                  "path_length": r.path_length, "planner_calls": float(r.planner_calls),
                  "planner_calls_per_step": r.planner_calls / max(1, r.steps), **r.metrics}
        for key, value in fields.items():
            if math.isfinite(value):
                sums[key] = sums.get(key, 0.0) + value
                counts[key] = counts.get(key, 0) + 1
    means = {k: sums[k] / counts[k] for k in sorted(sums)}
    return Aggregate(n, wins, wins / n if n else 0.0, wilson_interval(wins, n), means)
