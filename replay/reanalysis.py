"""Re-analysis: a recording's observations fed through ``PerceptionPipeline.perceive`` again.

The pipeline is the very code the live agent runs; replay starts from ``Belief()`` and carries the
belief from step to step, exactly as ``Agent.run`` does. With the plug-ins that made the recording
(``pipeline_from_recording``) the re-analysed ``/belief`` equals the logged one at every step:

* depth is recorded as 16-bit millimetres and the simulator emits it already quantized
  (``ogamus.core.quantize_depth``), so the decoded depth is the array the agent perceived;
* pose, intrinsics, the last action and its result, and ground truth (objects, atoms, instance mask)
  round-trip exactly through ``/agent/state``, ``/camera/calibration`` and ``/ground_truth/*``;
* RGB is the JPEG the simulator's camera delivered (``Observation.rgb_jpeg``; the agent perceives its
  decode), stored byte for byte, so a detector that reads ``observation.rgb`` (a learned one) sees the
  pixels it saw live. Only frames of an ``Env`` that delivers raw RGB are JPEG-encoded by the recorder,
  and a pixel-reading plug-in's replay of those is lossy.

A plug-in that raises stops the run with a ``ReplayStepError`` naming the recording and the step,
or (``on_error="skip"``) the step is skipped: its belief is the previous one, its detections empty,
and the skip is reported in ``ReplayedStep.failure``.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ogamus.belief.anchoring import AnchoringConfig
from ogamus.belief.state import StateConfig
from ogamus.core import Belief, ConfigError, PluginConfigError, RecordingError, StepRecord
from ogamus.core.config import config_from_dict
from ogamus.perception.geometry import GeometryConfig
from ogamus.perception.pipeline import PerceptionPipeline, PipelineConfig
from recorder import codec
from recorder import topics as T
from recorder.reader import EpisodeReader, RecordedMessage
from replay.errors import MissingSensorsError, ReplayStepError

OnError = Literal["stop", "skip"]
ON_ERROR_CHOICES: tuple[str, ...] = ("stop", "skip")
DEFAULT_EPSILON = 0.1
DEFAULT_MIN_SIGHTINGS = 2

ReaderLike = EpisodeReader | str | os.PathLike[str]


def open_reader(recording: ReaderLike) -> EpisodeReader:
    return recording if isinstance(recording, EpisodeReader) else EpisodeReader(recording)


# --------------------------------------------------------------------------- plug-ins from metadata


@dataclass(frozen=True)
class PluginChoice:
    """A detector or predictor: registered name or ``module:attr``, and its keyword config."""

    name: str
    args: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def describe(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in sorted(self.args.items()))
        return f"{self.name}({args})" if args else self.name


def recorded_plugin(config: Mapping[str, Any], kind: str) -> PluginChoice | None:
    """The ``kind`` plug-in of an episode config, in either shape the recorder accepts:
    ``{"detector": "gt", "detector_args": {...}}`` (the agent's) or ``{"detector": {"name": ..., "config": ...}}``."""
    value = config.get(kind)
    if isinstance(value, str) and value:
        args = config.get(f"{kind}_args", config.get(f"{kind}_config", {}))
        return PluginChoice(value, dict(_mapping(args, f"{kind}_args")))
    if isinstance(value, Mapping):
        name = value.get("name", value.get("type"))
        if isinstance(name, str) and name:
            return PluginChoice(name, dict(_mapping(value.get("config", value.get("args", {})), f"{kind}.config")))
    return None


def _mapping(value: Any, where: str) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise RecordingError(f"recorded config {where} should be a mapping of keyword arguments, got {value!r}")
    return value


def recorded_pipeline_config(config: Mapping[str, Any]) -> PipelineConfig:
    """The ``PipelineConfig`` an episode config describes.

    A ``"pipeline"`` entry (``PipelineConfig.to_dict()``) is used whole when present. Otherwise the
    agent's settings are mapped as ``Agent`` builds its pipeline: ``epsilon`` into ``StateConfig``,
    ``min_sightings`` into ``AnchoringConfig``, everything else at its default.
    """
    detector = recorded_plugin(config, "detector")
    predictor = recorded_plugin(config, "predictor")
    if detector is None or predictor is None:
        missing = [k for k, v in (("detector", detector), ("predictor", predictor)) if v is None]
        raise RecordingError(
            f"the recording's config names no {' and no '.join(missing)} (keys found: {sorted(config)}); "
            f"give --detector and --predictor"
        )
    pipeline = config.get("pipeline")
    if isinstance(pipeline, Mapping):
        return PipelineConfig(
            detector=detector.name, detector_args=detector.args, predictor=predictor.name,
            predictor_args=predictor.args,
            geometry=config_from_dict(GeometryConfig, pipeline.get("geometry", {}), "recorded GeometryConfig"),
            anchoring=config_from_dict(AnchoringConfig, pipeline.get("anchoring", {}), "recorded AnchoringConfig"),
            state=config_from_dict(StateConfig, pipeline.get("state", {}), "recorded StateConfig"),
        )
    epsilon = float(config.get("epsilon", DEFAULT_EPSILON))
    min_sightings = int(config.get("min_sightings", DEFAULT_MIN_SIGHTINGS))
    return PipelineConfig(
        detector=detector.name, detector_args=detector.args, predictor=predictor.name,
        predictor_args=predictor.args, anchoring=AnchoringConfig(min_sightings=min_sightings),
        state=StateConfig(epsilon=epsilon),
    )


def replay_pipeline_config(
    recorded: PipelineConfig,
    detector: str | None = None,
    detector_args: Mapping[str, Any] | None = None,
    predictor: str | None = None,
    predictor_args: Mapping[str, Any] | None = None,
) -> PipelineConfig:
    """``recorded`` with plug-ins swapped. A new name starts from empty args; args given without a name
    update the recorded plug-in's args."""

    def choose(name: str | None, args: Mapping[str, Any] | None, old_name: str,
               old_args: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
        if name is not None and name != old_name:
            return name, dict(args or {})
        return old_name, {**old_args, **(args or {})}

    det, det_args = choose(detector, detector_args, recorded.detector, recorded.detector_args)
    pred, pred_args = choose(predictor, predictor_args, recorded.predictor, recorded.predictor_args)
    return dataclasses.replace(recorded, detector=det, detector_args=det_args, predictor=pred,
                               predictor_args=pred_args)


def pipeline_from_recording(
    recording: ReaderLike,
    *,
    detector: str | None = None,
    detector_args: Mapping[str, Any] | None = None,
    predictor: str | None = None,
    predictor_args: Mapping[str, Any] | None = None,
) -> PerceptionPipeline:
    """The pipeline that made ``recording`` (from its ``ogamus.config`` metadata), optionally with a
    detector and/or predictor swapped (see ``replay_pipeline_config``)."""
    reader = open_reader(recording)
    try:
        recorded = recorded_pipeline_config(reader.info.config)
    except RecordingError:
        if detector is None or predictor is None:
            raise
        recorded = PipelineConfig()  # both plug-ins given: the recording's choice does not matter
    config = replay_pipeline_config(recorded, detector, detector_args, predictor, predictor_args)
    try:
        return PerceptionPipeline.from_config(config)
    except PluginConfigError:
        raise  # the settings asked for are wrong, not the recording: it names the plug-in and its settings
    except ConfigError as exc:
        raise ConfigError(f"{reader.path}: cannot build the replay pipeline: {exc}") from exc


# --------------------------------------------------------------------------- checks before the run


def check_replayable(recording: ReaderLike, pipeline: PerceptionPipeline) -> None:
    """Raise ``MissingSensorsError`` before anything runs when the recording lacks what ``pipeline`` reads:
    depth on every step, and ground truth on every step for plug-ins that need it."""
    reader = open_reader(recording)
    steps = len(reader)
    counts = reader.topics()
    depth = counts.get(T.TOPIC_DEPTH, 0)
    if depth < steps:
        raise MissingSensorsError(
            f"{reader.path}: {T.TOPIC_DEPTH} holds {depth} frame(s) for {steps} step(s); perception needs depth "
            f"on every step (is this a replay output written without --copy-sensors?)"
        )
    if not pipeline.requires_ground_truth:
        return
    cfg = pipeline.config
    needs = " and ".join(f"{kind} {name!r}" for kind, name, plugin in (
        ("detector", cfg.detector, pipeline.detector), ("predictor", cfg.predictor, pipeline.predictor))
        if plugin.requires_ground_truth)
    short = {t: counts.get(t, 0) for t in (T.TOPIC_GT_OBJECTS, T.TOPIC_GT_ATOMS, T.TOPIC_GT_MASK)
             if counts.get(t, 0) < steps}
    if short:
        held = ", ".join(f"{t} {n}/{steps} steps" for t, n in short.items())
        raise MissingSensorsError(
            f"{reader.path}: {needs} need{'s' if ' and ' not in needs else ''} ground truth on every step, but the "
            f"recording holds {held}; choose plug-ins that use only the logged sensors "
            f"(e.g. --predictor geometric with a detector that does not read ground truth)"
        )


# --------------------------------------------------------------------------- the run


@dataclass(frozen=True)
class StepFailure:
    """A step whose perception raised and was skipped."""

    step: int
    error: str  # "ExceptionType: message"

    def to_dict(self) -> dict[str, Any]:
        return {"step": self.step, "error": self.error}


@dataclass(frozen=True, eq=False)
class ReplayedStep:
    """One step of a replay: the record as logged, and the same record with the re-analysed perception."""

    logged: StepRecord
    record: StepRecord
    failure: StepFailure | None = None
    messages: Mapping[str, RecordedMessage] = dataclasses.field(default_factory=dict)  # the step's raw messages
    belief_message: bytes | None = None  # ``record.belief`` as its /belief message (``codec.encode_belief``)


def describe_exception(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def plugins_label(pipeline: PerceptionPipeline) -> str:
    return f"perception (detector {pipeline.config.detector!r}, predictor {pipeline.config.predictor!r})"


def replay_steps(
    recording: ReaderLike, pipeline: PerceptionPipeline, *, on_error: OnError = "stop",
    start: Belief | None = None,
) -> Iterator[ReplayedStep]:
    """Re-analyse every step of ``recording`` (checked first with ``check_replayable``)."""
    if on_error not in ON_ERROR_CHOICES:
        raise ConfigError(f"on_error must be one of {ON_ERROR_CHOICES}, got {on_error!r}")
    reader = open_reader(recording)
    check_replayable(reader, pipeline)
    return _run(reader, pipeline, on_error, start or Belief())


def _run(reader: EpisodeReader, pipeline: PerceptionPipeline, on_error: OnError,
         belief: Belief) -> Iterator[ReplayedStep]:
    # The logged /belief is decoded only when the replayed belief, encoded as the output will hold it, is not
    # the very same bytes: the same bytes decode to a belief equal to the replayed one (to_dict and from_dict
    # round-trip exactly), so that one stands for it. A faithful replay thus never parses the logged belief
    # (an eighth of a gt + gt step). A logged belief that does not decode raises before the step is yielded,
    # and before a plug-in's error, as when the reader decoded it with the step.
    for logged, messages in reader.steps_with_messages(undecoded=(T.TOPIC_BELIEF,)):
        raw = messages.get(T.TOPIC_BELIEF)
        try:
            perception = pipeline.perceive(logged.observation, belief)
        except Exception as exc:  # a user's plug-in may raise anything; named and re-raised, or recorded
            logged = dataclasses.replace(logged, belief=reader.decode_belief(logged.step, raw))
            if on_error == "stop":
                raise ReplayStepError(reader.path, logged.step, describe_exception(exc),
                                      plugins_label(pipeline)) from exc
            yield ReplayedStep(logged, dataclasses.replace(logged, detections=(), belief=belief),
                               StepFailure(logged.step, describe_exception(exc)), messages,
                               codec.encode_belief(logged.step, belief))
            continue
        belief = perception.belief
        encoded = codec.encode_belief(logged.step, belief)
        same = raw is not None and raw.data == encoded
        logged = dataclasses.replace(logged, belief=belief if same else reader.decode_belief(logged.step, raw))
        yield ReplayedStep(logged, dataclasses.replace(logged, detections=perception.detections, belief=belief),
                           None, messages, encoded)


def reanalyze(recording: ReaderLike, pipeline: PerceptionPipeline, *,
              on_error: OnError = "stop") -> Iterator[StepRecord]:
    """The recorded steps with detections and belief re-computed by ``pipeline``; everything else
    (observation, grid, plan, action) as logged. Checks the recording before returning."""
    steps = replay_steps(recording, pipeline, on_error=on_error)
    return (s.record for s in steps)


def recording_path(recording: ReaderLike) -> Path:
    return open_reader(recording).path
