"""The re-analysed recording: a new MCAP with the new ``/belief`` and detections, pointing at its source.

Messages of the source are copied byte for byte (``/agent/state``, pose, plan, grid, action, ground-truth
objects and atoms, ...), except ``/perception/detections``, ``/camera/annotations``, ``/belief`` and ``/scene/belief``,
which are re-encoded from the replay. Sensor frames (``/camera/rgb``, ``/camera/depth``,
``/ground_truth/instance_mask``) are copied only with ``copy_sensors``: without them the file is small
but cannot be re-analysed again (``ogamus inspect`` then reports the missing frames).

Metadata: the source's episode and domain records; an ``ogamus.config`` whose plug-ins are the replay's
(with the whole ``PipelineConfig`` under ``"pipeline"``, so replaying this file reproduces it);
``ogamus.replay`` naming the source and the plug-ins, written first; and at the end
``ogamus.replay.outcome`` (complete or stopped, skipped steps, error), the step index, and the source's
result when the replay went through. Every step is flushed as it is written (``McapSink.end_step``),
and a replay stopped by an error still finishes the file properly.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from ogamus.core import EpisodeInfo, RecordingError, StepRecord
from ogamus.perception.pipeline import PipelineConfig
from recorder import codec
from recorder import topics as T
from recorder.reader import EpisodeReader, RecordedMessage
from recorder.writer import McapSink, episode_metadata, steps_metadata, topic_schema
from replay.errors import ReplayError

METADATA_REPLAY = "ogamus.replay"
METADATA_REPLAY_OUTCOME = "ogamus.replay.outcome"
SENSOR_TOPICS: tuple[str, ...] = (T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_GT_MASK)
REPLACED_TOPICS: tuple[str, ...] = (T.TOPIC_DETECTIONS, T.TOPIC_ANNOTATIONS, T.TOPIC_BELIEF, T.TOPIC_SCENE_BELIEF)
STATUS_COMPLETE = "complete"
STATUS_STOPPED = "stopped"


def copied_topics(copy_sensors: bool) -> frozenset[str]:
    """Source topics copied into the replay output."""
    dropped = set(REPLACED_TOPICS) | (set() if copy_sensors else set(SENSOR_TOPICS))
    return frozenset(t for t in T.STEP_TOPIC_ORDER if t not in dropped)


def replay_config(source_config: Mapping[str, Any], pipeline: PipelineConfig) -> dict[str, Any]:
    """The source's episode config with the replay's plug-ins (agent shape) and its whole pipeline config."""
    config = {k: v for k, v in source_config.items() if k not in ("detector_config", "predictor_config")}
    config.update(detector=pipeline.detector, detector_args=dict(pipeline.detector_args),
                  predictor=pipeline.predictor, predictor_args=dict(pipeline.predictor_args),
                  epsilon=pipeline.state.epsilon, min_sightings=pipeline.anchoring.min_sightings,
                  pipeline=pipeline.to_dict())
    return config


class ReplayWriter:
    """Writes one replay output; a context manager (leaving it on an exception still finishes the file)."""

    def __init__(self, path: str | os.PathLike[str], source: EpisodeReader, pipeline: PipelineConfig, *,
                 copy_sensors: bool = False, on_error: str = "stop") -> None:
        self.path = Path(path)
        self.source = source
        self.pipeline = pipeline
        self.copy_sensors = copy_sensors
        self.on_error = on_error
        self.topics = copied_topics(copy_sensors)
        self._file: IO[bytes] | None = None
        self._sink: McapSink | None = None
        self._index: list[tuple[int, int]] = []
        self._entities = codec.SceneEntities()
        self._channels: dict[str, int] = {}  # the sink's channel ids by topic, looked up once

    @property
    def steps_written(self) -> int:
        return len(self._index)

    def open(self) -> ReplayWriter:
        if self._file is not None:
            raise RecordingError(f"{self.path}: ReplayWriter.open() called twice")
        if self.path.resolve() == self.source.path.resolve():
            raise ReplayError(f"the replay output {self.path} is its own source; choose another --out")
        info = self.source.info
        records = episode_metadata(EpisodeInfo(info.spec, info.domain_text,
                                               replay_config(info.config, self.pipeline), info.code_version,
                                               info.simulator))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 - held until finish()
        try:
            self._sink = McapSink(self._file)
            self._sink.start()
            for name, data in records:
                self._sink.metadata(name, data)
            self._sink.metadata(METADATA_REPLAY, self._replay_record())
            self._sink.end_step()
        except BaseException:
            self._file.close()
            self._file = None
            raise
        return self

    def _replay_record(self) -> dict[str, str]:
        from ogamus import __version__

        source = self.source
        config = source.info.config
        return {
            "source": str(source.path.resolve()), "source_name": source.path.name,
            "source_status": source.status, "source_steps": str(len(source)),
            "source_config": codec.dump_json(codec.to_jsonable(config, "the source config"), "the source config",
                                             sort_keys=True),
            "detector": self.pipeline.detector,
            "detector_config": codec.dump_json({"config": dict(self.pipeline.detector_args)}, "the detector config",
                                               sort_keys=True),
            "predictor": self.pipeline.predictor,
            "predictor_config": codec.dump_json({"config": dict(self.pipeline.predictor_args)},
                                                "the predictor config", sort_keys=True),
            "copy_sensors": str(self.copy_sensors).lower(), "on_error": self.on_error,
            "topics_copied": codec.dump_json({"topics": sorted(self.topics)}, "the copied topics"),
            "code_version": __version__,
        }

    def __enter__(self) -> ReplayWriter:
        return self.open() if self._file is None else self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._sink is not None:
            reason = "the replay ended before finish()" if exc is None else f"{type(exc).__name__}: {exc}"
            self.finish(STATUS_STOPPED, error=reason)

    def write(self, raw: Mapping[str, RecordedMessage], record: StepRecord, belief: bytes | None = None) -> None:
        """One step: ``raw`` are the source messages of the step by topic (any topics; those not copied are
        ignored), ``record`` the re-analysed step whose detections and belief replace the logged ones;
        ``belief``: its ``/belief`` message when already encoded (``codec.encode_belief``)."""
        sink = self._require_open()
        step = record.step
        by_topic = {topic: m for topic, m in raw.items() if m.step == step}
        action = by_topic.get(T.TOPIC_ACTION)
        if action is None:
            raise RecordingError(f"{self.source.path}: step {step} has no {T.TOPIC_ACTION} message to copy")
        ns = action.log_time
        new = {
            T.TOPIC_DETECTIONS: codec.dump_json({"step": step, "detections": [d.to_dict() for d in record.detections]},
                                                f"step {step} {T.TOPIC_DETECTIONS}").encode(),
            T.TOPIC_ANNOTATIONS: codec.encode_annotations(record.detections, ns),
            T.TOPIC_BELIEF: codec.encode_belief(step, record.belief) if belief is None else belief,
            T.TOPIC_SCENE_BELIEF: codec.encode_scene_belief(record.belief, ns, self._entities),
        }
        for topic in T.STEP_TOPIC_ORDER:
            if topic in new:
                sink.add(self._channel(sink, topic), ns, new[topic], step)
            elif topic in self.topics and topic in by_topic:
                message = by_topic[topic]
                sink.add(self._channel(sink, topic), message.log_time, message.data, step)
        sink.end_step()
        self._index.append((step, ns))

    def _channel(self, sink: McapSink, topic: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:  # first use: the sink adds its schema and channel records to the open chunk
            channel = self._channels[topic] = sink.channel(topic, *topic_schema(topic))
        return channel

    def finish(self, status: str, *, skipped: Sequence[Mapping[str, Any]] = (), error: str | None = None) -> None:
        """The outcome record, the source's result (when complete), the step index, summary and footer."""
        sink, stream = self._sink, self._file
        if sink is None or stream is None:
            raise RecordingError(f"{self.path}: finish() needs an open ReplayWriter")
        self._sink = None
        try:
            sink.metadata(METADATA_REPLAY_OUTCOME, {
                "status": status, "steps": str(len(self._index)), "error": error or "",
                "skipped": json.dumps({"skipped": list(skipped)}, sort_keys=True),
            })
            result = self.source.metadata.get(T.METADATA_RESULT)
            if status == STATUS_COMPLETE and result is not None:
                sink.metadata(T.METADATA_RESULT, result)
            sink.metadata(T.METADATA_STEPS, steps_metadata(self._index))
            sink.finish()
        finally:
            stream.close()
            self._file = None

    def _require_open(self) -> McapSink:
        if self._sink is None:
            raise RecordingError(f"{self.path}: write() needs an open ReplayWriter (use 'with ReplayWriter(...)')")
        return self._sink


def replay_metadata(reader: EpisodeReader) -> dict[str, Any] | None:
    """What a replay output says about its source and outcome (None for a recording made by the agent)."""
    md = reader.metadata
    record = md.get(METADATA_REPLAY)
    if record is None:
        return None
    out: dict[str, Any] = dict(record)
    outcome = md.get(METADATA_REPLAY_OUTCOME)
    if outcome is not None:
        out["outcome"] = {"status": outcome.get("status", ""), "steps": int(outcome.get("steps", "0")),
                          "error": outcome.get("error") or None,
                          "skipped": json.loads(outcome.get("skipped", '{"skipped": []}'))["skipped"]}
    return out
