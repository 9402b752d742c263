"""Replaying recordings into new files: one recording, or a directory of them on a process pool.

``replay_recording(source, output, options)`` re-analyses one recording, writes the output MCAP
(``replay.output``) and returns a ``ReplayOutcome`` with the diff (``replay.diff``). A plug-in error
with ``on_error="stop"`` does not raise: the output is finished with the steps before the error and
the outcome says where it stopped (``status == "stopped"``). Problems found before the run (unknown
plug-in, missing ground truth or depth) raise before any file is written.

``replay_directory`` checks every recording first, then runs them as ``ReplayJob`` units on the backends
of ``ogamus.core.workers`` (``--workers N`` local processes, forked where safe, or ``--ray ADDRESS``), the
same code as ``eval``; a re-run skips outputs that are already complete.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ogamus.core import ConfigError, OgamusError, RecordingError
from ogamus.core.workers import Worker, WorkerError, make_backend, run_in_order
from ogamus.perception.pipeline import PerceptionPipeline
from recorder import topics as T
from recorder.reader import EpisodeReader
from replay.diff import ALL, EpisodeDiff, StepDiff, diff_beliefs
from replay.errors import ReplayError, ReplayStepError
from replay.output import STATUS_COMPLETE, STATUS_STOPPED, ReplayWriter, replay_config, replay_metadata
from replay.reanalysis import (
    ON_ERROR_CHOICES,
    OnError,
    PluginChoice,
    check_replayable,
    pipeline_from_recording,
    recorded_pipeline_config,
    recorded_plugin,
    replay_pipeline_config,
    replay_steps,
)

# what a reused replay's diff reads of its source: the logged belief and the ground truth it is scored on
REUSE_SOURCE_TOPICS: tuple[str, ...] = (T.TOPIC_BELIEF, T.TOPIC_GT_OBJECTS, T.TOPIC_GT_ATOMS)

STATUS_FAILED = "failed"  # the replay could not run through (damaged file ...); see ``error``
SUMMARY_NAME = "replay_summary.json"


@dataclass(frozen=True)
class ReplayOptions:
    """What to re-analyse with. ``None`` keeps the recording's plug-in (and args)."""

    detector: str | None = None
    detector_args: Mapping[str, Any] | None = None
    predictor: str | None = None
    predictor_args: Mapping[str, Any] | None = None
    copy_sensors: bool = False
    on_error: OnError = "stop"

    def __post_init__(self) -> None:
        if self.on_error not in ON_ERROR_CHOICES:
            raise ConfigError(f"on_error must be one of {ON_ERROR_CHOICES}, got {self.on_error!r}")
        for name in ("detector_args", "predictor_args"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, dict(value))

    def pipeline(self, reader: EpisodeReader) -> PerceptionPipeline:
        return pipeline_from_recording(reader, detector=self.detector, detector_args=self.detector_args,
                                       predictor=self.predictor, predictor_args=self.predictor_args)


@dataclass(frozen=True)
class ReplayOutcome:
    source: Path
    output: Path
    status: str  # complete | stopped | failed
    diff: EpisodeDiff | None
    error: str | None = None
    stopped_at: int | None = None
    steps_written: int = 0
    seconds: float = 0.0  # wall time of the replay (not part of the diff)
    problems: tuple[str, ...] = field(default_factory=tuple)  # of the source, found when it was opened

    @property
    def steps_per_second(self) -> float:
        return self.steps_written / self.seconds if self.seconds > 0 else 0.0

    def to_dict(self, per_step: bool = True) -> dict[str, Any]:
        return {"source": str(self.source), "output": str(self.output), "status": self.status,
                "error": self.error, "stopped_at": self.stopped_at, "steps_written": self.steps_written,
                "seconds": round(self.seconds, 4), "steps_per_second": round(self.steps_per_second, 2),
                "source_problems": list(self.problems),
                "diff": None if self.diff is None else self.diff.to_dict(per_step)}


def prepare(source: Path, options: ReplayOptions) -> tuple[EpisodeReader, PerceptionPipeline]:
    """Open ``source``, build the pipeline and check the recording holds what it needs (raises if not)."""
    reader = EpisodeReader(source)
    pipeline = options.pipeline(reader)
    check_replayable(reader, pipeline)
    return reader, pipeline


def _logged_plugins(reader: EpisodeReader) -> tuple[str, str]:
    config = reader.info.config
    found = [recorded_plugin(config, kind) for kind in ("detector", "predictor")]
    return (found[0].describe() if found[0] else "?", found[1].describe() if found[1] else "?")


def replay_recording(source: str | Path, output: str | Path, options: ReplayOptions | None = None, *,
                     progress: bool = False) -> ReplayOutcome:
    """Re-analyse ``source`` into ``output``; see the module docstring for what raises and what is reported."""
    source, output = Path(source), Path(output)
    options = options or ReplayOptions()
    if output.resolve() == source.resolve():
        raise ReplayError(f"the replay output {output} is its own source; choose another --out")
    start = time.perf_counter()
    reader, pipeline = prepare(source, options)
    cfg = pipeline.config
    plugins = (PluginChoice(cfg.detector, cfg.detector_args).describe(),
               PluginChoice(cfg.predictor, cfg.predictor_args).describe())
    logged_plugins = _logged_plugins(reader)
    min_sightings = cfg.anchoring.min_sightings
    diffs: list[StepDiff] = []
    skipped: list[dict[str, Any]] = []
    error: str | None = None
    stopped_at: int | None = None
    bar = _progress(len(reader), f"replay {source.name}", progress)
    with ReplayWriter(output, reader, cfg, copy_sensors=options.copy_sensors, on_error=options.on_error) as writer:
        try:
            for replayed in replay_steps(reader, pipeline, on_error=options.on_error):
                step = replayed.record.step
                writer.write(replayed.messages, replayed.record, replayed.belief_message)
                failure = replayed.failure
                if failure is not None:
                    skipped.append(failure.to_dict())
                diffs.append(diff_beliefs(replayed.logged.belief, replayed.record.belief,
                                          replayed.logged.observation.ground_truth, step=step,
                                          min_sightings=min_sightings,
                                          skipped=None if failure is None else failure.error))
                if bar is not None:
                    bar.update(1)
        except ReplayStepError as exc:
            error, stopped_at = str(exc), exc.step
            writer.finish(STATUS_STOPPED, skipped=skipped, error=error)
        else:
            writer.finish(STATUS_COMPLETE, skipped=skipped)
        finally:
            if bar is not None:
                bar.close()
        steps_written = writer.steps_written
    diff = EpisodeDiff.build(source.name, reader.info.spec.episode, plugins, logged_plugins, diffs, error,
                             stopped_at)
    return ReplayOutcome(source, output, STATUS_STOPPED if error else STATUS_COMPLETE, diff, error, stopped_at,
                         steps_written, time.perf_counter() - start, tuple(reader.problems))


def _progress(total: int, desc: str, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", leave=False)


# --------------------------------------------------------------------------- many recordings


# plug-in modules every replay worker imports: a spawned process registers only what it imports itself
DEFAULT_PLUGIN_MODULES: tuple[str, ...] = ("ogamus.learning",)


@dataclass(frozen=True)
class ReplayJob:
    """One recording to replay, as a unit of work for the backends of ``ogamus.core.workers``."""

    source: Path
    output: Path
    options: ReplayOptions
    modules: tuple[str, ...] = DEFAULT_PLUGIN_MODULES

    def run_in(self, worker: Worker) -> ReplayOutcome:
        for module in self.modules:
            importlib.import_module(module)
        reused = finished_replay(self.source, self.output, self.options)
        return reused if reused is not None else run_job(self)


def run_job(job: ReplayJob) -> ReplayOutcome:
    """One recording; our errors become a failed outcome."""
    try:
        return replay_recording(job.source, job.output, job.options)
    except OgamusError as exc:
        return ReplayOutcome(job.source, job.output, STATUS_FAILED, None, f"{type(exc).__name__}: {exc}")


def finished_replay(source: Path, output: Path, options: ReplayOptions) -> ReplayOutcome | None:
    """The outcome of an earlier complete replay of ``source`` into ``output`` with the same plug-ins and options
    (its diff computed again from the two files, without perception), else None: a re-run skips such files."""
    if not output.is_file():
        return None
    start = time.perf_counter()
    try:
        source_reader, replayed = EpisodeReader(source), EpisodeReader(output)
        meta = replay_metadata(replayed)
        config = replay_pipeline_config(recorded_pipeline_config(source_reader.info.config), options.detector,
                                        options.detector_args, options.predictor, options.predictor_args)
        same = (meta is not None and meta.get("outcome", {}).get("status") == STATUS_COMPLETE
                and meta.get("source") == str(source.resolve())
                and meta.get("copy_sensors") == str(options.copy_sensors).lower()
                and meta.get("on_error") == options.on_error
                and replayed.info.config == replay_config(source_reader.info.config, config))
        if not same or meta is None:
            return None
        skipped = {int(k["step"]): str(k["error"]) for k in meta.get("outcome", {}).get("skipped", [])}
        diffs = [diff_beliefs(logged.belief, new.belief, logged.observation.ground_truth, step=logged.step,
                              min_sightings=config.anchoring.min_sightings, skipped=skipped.get(logged.step))
                 for logged, new in zip(source_reader.steps(topics=REUSE_SOURCE_TOPICS),
                                        replayed.steps(topics=[T.TOPIC_BELIEF]), strict=True)]
    except (RecordingError, ConfigError, ValueError, KeyError):
        return None  # unreadable or of another shape: replayed anew
    plugins = (PluginChoice(config.detector, config.detector_args).describe(),
               PluginChoice(config.predictor, config.predictor_args).describe())
    diff = EpisodeDiff.build(source.name, source_reader.info.spec.episode, plugins, _logged_plugins(source_reader),
                             diffs, None, None)
    return ReplayOutcome(source, output, STATUS_COMPLETE, diff, None, None, len(diffs),
                         time.perf_counter() - start, tuple(source_reader.problems))


def recordings_in(directory: Path) -> list[Path]:
    """The recordings in ``directory`` and its sub-folders (``ogamus eval --record`` writes one per worker)."""
    files = sorted(p for p in directory.rglob("*.mcap") if p.is_file())
    if not files:
        raise ReplayError(f"no .mcap recordings in {directory} or its sub-folders")
    return files


def replay_directory(source: str | Path, output: str | Path, options: ReplayOptions | None = None, *,
                     workers: int | None = 1, ray: str | None = None, progress: bool = False) -> list[ReplayOutcome]:
    """Every recording under ``source`` into ``output/<same relative path>``; outcomes in file-name order.

    All recordings are checked before any replay starts, so a missing-ground-truth problem stops the
    whole run up front. A plug-in error stops (or skips, per ``on_error``) only the recording it
    happened in; the others run to the end. Outputs already complete with the same plug-ins and options
    are not replayed again (their diff is re-computed from the files). Runs on the eval backends:
    ``workers`` local processes or the Ray cluster at ``ray``.
    """
    source, output = Path(source), Path(output)
    options = options or ReplayOptions()
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if output.resolve() == source.resolve():
        raise ReplayError(f"--out {output} is the source directory; the outputs would replace the recordings")
    files = recordings_in(source)
    for path in files:
        prepare(path, options)
    jobs = [ReplayJob(path, output / path.relative_to(source), options) for path in files]
    for module in DEFAULT_PLUGIN_MODULES:
        importlib.import_module(module)  # here too: forked workers start with them
    # a replay runs no simulator: its workers may be forked from this process, which has imported what they
    # need (spawned ones import it anew, about half a second of CPU each)
    backend = make_backend(min(workers, len(jobs)) if workers is not None else None, ray, fork=True)
    bar: Any = None

    def done(_: ReplayOutcome) -> None:
        # the bar is made at the first outcome, when the workers are running: a bar's monitor thread made
        # before them would have made the pool spawn them (see LocalPool.start_method)
        nonlocal bar
        if bar is None:
            from tqdm import tqdm

            bar = tqdm(total=len(jobs), desc="replay", unit="episode")
        bar.update(1)

    try:
        outcomes: list[ReplayOutcome] = run_in_order(
            backend, jobs, lambda job: job.source, lambda outcome: outcome.source, done if progress else None)
    except WorkerError as exc:
        raise ReplayError(f"{exc}; rerun with --workers 1 to see the error") from exc
    finally:
        if bar is not None:
            bar.close()
    return outcomes


# --------------------------------------------------------------------------- reports


def _pr(totals: Mapping[str, Any], which: str, key: str = ALL) -> tuple[float, float] | None:
    score = totals.get(which)
    if not score or key not in score:
        return None
    return float(score[key]["precision"]), float(score[key]["recall"])


def _arrow(old: float | None, new: float | None) -> str:
    if old is None or new is None:
        return "-"
    return f"{old:.2f}->{new:.2f}"


def summary(outcomes: Sequence[ReplayOutcome]) -> dict[str, Any]:
    """Totals over episodes (counts summed, so P/R are micro averages over every step of every episode)."""
    from replay.diff import Counts

    keys = ("steps", "identical_steps", "skipped_steps", "atoms_added", "atoms_removed", "atoms_changed",
            "state_added", "state_removed", "objects_appeared", "objects_vanished")
    total: dict[str, Any] = {k: 0 for k in keys}
    scores: dict[str, dict[str, Counts]] = {"logged": {}, "replayed": {}}
    for outcome in outcomes:
        if outcome.diff is None:
            continue
        for k in keys:
            total[k] += outcome.diff.totals[k]
        for which in ("logged", "replayed"):
            for name, counts in outcome.diff.score(which).items():
                scores[which][name] = scores[which].get(name, Counts()) + counts
    for which in ("logged", "replayed"):
        total[which] = {k: v.to_dict() for k, v in sorted(scores[which].items())} or None
    total["episodes"] = len(outcomes)
    total["status"] = {s: sum(o.status == s for o in outcomes) for s in (STATUS_COMPLETE, STATUS_STOPPED,
                                                                         STATUS_FAILED)}
    return total


def summary_table(outcomes: Sequence[ReplayOutcome]) -> str:
    """One row per episode and a total row: what changed, and P_Y/R_Y logged -> re-analysed."""
    header = ("recording", "steps", "same", "skip", "+atoms", "-atoms", "~p", "+obj", "-obj", "P_Y", "R_Y", "status")
    rows: list[tuple[str, ...]] = []
    for o in outcomes:
        if o.diff is None:
            rows.append((o.source.name, "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", f"{o.status}: {o.error}"))
            continue
        t = o.diff.totals
        rows.append(_row(o.source.name, t, o.status if o.stopped_at is None else f"stopped at step {o.stopped_at}"))
    rows.append(_row("all", summary(outcomes), ""))
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i in (0, len(header) - 1) else c.rjust(w)
                       for i, (c, w) in enumerate(zip(row, widths, strict=True))).rstrip()
             for row in (header, *rows)]
    lines.insert(1, "-" * len(lines[0]))
    lines.insert(len(lines) - 1, "-" * len(lines[0]))
    return "\n".join(lines)


def _row(name: str, t: Mapping[str, Any], status: str) -> tuple[str, ...]:
    old, new = _pr(t, "logged"), _pr(t, "replayed")
    return (name, str(t["steps"]), str(t["identical_steps"]), str(t["skipped_steps"]), str(t["atoms_added"]),
            str(t["atoms_removed"]), str(t["atoms_changed"]), str(t["objects_appeared"]), str(t["objects_vanished"]),
            _arrow(old[0] if old else None, new[0] if new else None),
            _arrow(old[1] if old else None, new[1] if new else None), status)


def format_outcome(outcome: ReplayOutcome, max_steps: int = 30, examples: int = 3) -> str:
    """The diff of one replay for people: differing steps (first ``max_steps``), totals, P/R per predicate."""
    diff = outcome.diff
    lines = [f"replay {outcome.source} -> {outcome.output}  ({outcome.steps_written} steps written, {outcome.status})"]
    lines.extend(f"  source problem: {p}" for p in outcome.problems)
    if diff is None:
        lines.append(f"  error: {outcome.error}")
        return "\n".join(lines)
    lines.append(f"  detector  {diff.logged_detector} -> {diff.detector}")
    lines.append(f"  predictor {diff.logged_predictor} -> {diff.predictor}")
    differing = [s for s in diff.steps if not s.identical or s.skipped]
    t = diff.totals
    lines.append(f"  {t['identical_steps']} of {t['steps']} steps identical to the logged belief")
    if differing:
        lines.append("  step  +atoms  -atoms  ~p  +state  -state  +obj  -obj  examples")
    for s in differing[:max_steps]:
        shown = ([f"+{a} {p:.2f}" for a, p in s.added] + [f"-{a} {p:.2f}" for a, p in s.removed]
                 + [f"~{a} {p:.2f}->{q:.2f}" for a, p, q in s.changed])[:examples]
        note = f"SKIPPED ({s.skipped})  " if s.skipped else ""
        lines.append(f"  {s.step:>4}  {len(s.added):>6}  {len(s.removed):>6}  {len(s.changed):>2}  "
                     f"{len(s.state_added):>6}  {len(s.state_removed):>6}  {len(s.objects_appeared):>4}  "
                     f"{len(s.objects_vanished):>4}  {note}{', '.join(shown)}")
    if len(differing) > max_steps:
        lines.append(f"  ... {len(differing) - max_steps} more differing step(s) (--json lists every step)")
    lines.append(f"  totals: atoms +{t['atoms_added']} -{t['atoms_removed']} ~{t['atoms_changed']}, "
                 f"state +{t['state_added']} -{t['state_removed']}, "
                 f"objects +{t['objects_appeared']} -{t['objects_vanished']}, skipped {t['skipped_steps']}")
    logged, replayed = t.get("logged"), t.get("replayed")
    if logged is None or replayed is None:
        lines.append("  precision/recall: the recording has no /ground_truth/atoms")
    else:
        lines.append(f"  precision / recall against ground truth over {t['steps_with_ground_truth']} steps "
                     f"(tp/predicted, tp/actual; '-' where that belief has no such atoms):")
        lines.append(f"    {'predicate':<12} {'logged P':>16} {'R':>16}   {'re-analysed P':>16} {'R':>16}   "
                     f"{'dP':>6} {'dR':>6}")
        for name in [*sorted((set(logged) | set(replayed)) - {ALL}), ALL]:
            a, b = logged.get(name), replayed.get(name)
            delta = (f"{b['precision'] - a['precision']:>+6.3f} {b['recall'] - a['recall']:>+6.3f}" if a and b
                     else f"{'-':>6} {'-':>6}")
            lines.append(f"    {name:<12} {_cell(a, 'precision', 'predicted')} {_cell(a, 'recall', 'actual')}   "
                         f"{_cell(b, 'precision', 'predicted')} {_cell(b, 'recall', 'actual')}   {delta}")
    if outcome.error:
        lines.append(f"  stopped: {outcome.error}")
    return "\n".join(lines)


def _cell(counts: Mapping[str, Any] | None, rate: str, of: str) -> str:
    if counts is None:
        return f"{'-':>16}"
    return f"{counts[rate]:.3f} ({counts['tp']}/{counts[of]})".rjust(16)
