"""``EpisodeRecorder``: the agent observer that records a run, one MCAP file per episode plus a manifest.

``DIR/<task>-<episode>.mcap`` per episode and ``DIR/manifest.json`` listing the run config, the code
version and every episode's file, status (``running``, ``finished``, ``aborted``) and result. The
manifest is rewritten atomically (temporary file + ``os.replace``) whenever an episode starts or ends,
so it is valid JSON at every moment; an episode still ``running`` in it after the process died was
killed, and ``recorder.recover`` reads what its file holds.

Use it as a context manager, or call ``abort(reason)`` / ``close()`` yourself: an exception (including
``KeyboardInterrupt`` from SIGINT) inside the ``with`` finishes the open episode's file properly and
marks it aborted.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from ogamus.core import EpisodeInfo, EpisodeResult, RecordingError, StepRecord
from recorder import codec
from recorder import topics as T
from recorder.process import ProcessEpisodeWriter, WriterProcess
from recorder.writer import DEFAULT_CHUNK_SIZE, DEFAULT_JPEG_QUALITY, EpisodeWriter, describe_exception


def episode_file_name(task: str, episode: str) -> str:
    """``<task>-<episode>.mcap`` with anything but letters, digits, ``.``, ``_`` and ``-`` replaced."""

    def safe(text: str) -> str:
        return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "unnamed"

    return f"{safe(task)}-{safe(episode)}.mcap"


def write_json_atomically(path: Path, payload: Mapping[str, Any]) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    with open(temporary, "w", encoding="utf-8") as stream:
        json.dump(payload, stream, indent=2)  # NaN metrics stay NaN (Python's json reads them back)
        stream.write("\n")
        stream.flush()
    os.replace(temporary, path)


class EpisodeRecorder:
    """Records every episode the agent runs into ``directory`` (an ``ogamus.core.Observer``)."""

    def __init__(self, directory: str | os.PathLike[str], *, run_config: Mapping[str, Any],
                 jpeg_quality: int = DEFAULT_JPEG_QUALITY, record_ground_truth: bool = True,
                 code_version: str | None = None, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 separate_process: bool = True) -> None:
        if not isinstance(jpeg_quality, int) or not 1 <= jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be an integer in [1, 100], got {jpeg_quality!r}")
        self.directory = Path(directory)
        self.run_config: dict[str, Any] = codec.to_jsonable(run_config, "run_config")
        self.jpeg_quality = jpeg_quality
        self.record_ground_truth = record_ground_truth
        self.code_version = code_version
        self.chunk_size = chunk_size
        self._entries: list[dict[str, Any]] = []
        self._session_files: set[str] = set()
        # encoding and writing in a child process keep the agent's own step time (see recorder.process)
        self._process = WriterProcess() if separate_process else None
        self._writer: EpisodeWriter | ProcessEpisodeWriter | None = None
        self._entry: dict[str, Any] | None = None
        self._opened = False
        self.last_file: Path | None = None  # the file of the latest episode started

    @property
    def manifest_path(self) -> Path:
        return self.directory / T.MANIFEST_NAME

    @property
    def current_file(self) -> Path | None:
        return None if self._writer is None else self._writer.path

    @property
    def episodes(self) -> list[dict[str, Any]]:
        """The manifest's episode entries (copies)."""
        return json.loads(json.dumps(self._entries))  # type: ignore[no-any-return]

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> EpisodeRecorder:
        """Create the directory and the manifest; keeps the entries of an earlier run with the same config."""
        if self._opened:
            return self
        self.directory.mkdir(parents=True, exist_ok=True)
        if self.manifest_path.exists():
            self._adopt(self.manifest_path)
        self._opened = True
        self._write_manifest()
        if self._process is not None:
            self._process.start()  # it imports while the caller builds its first scene
        return self

    def writer_start_seconds(self) -> float:
        """Wait for the writer process to be up; the seconds that took (0 without one). A benchmark calls it
        before timing, so that the one-off start-up is reported apart from the per-step cost."""
        self.open()
        return 0.0 if self._process is None else self._process.ping()

    def _adopt(self, path: Path) -> None:
        try:
            previous = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise RecordingError(f"{path} exists but cannot be read as JSON ({exc}); move it away or choose "
                                 f"another directory") from exc
        if not isinstance(previous, dict) or previous.get("format") != T.MANIFEST_FORMAT:
            raise RecordingError(f"{path} is not an ogamus recordings manifest (format "
                                 f"{previous.get('format') if isinstance(previous, dict) else previous!r})")
        if previous.get("run_config") != self.run_config:
            raise RecordingError(f"{self.directory} already holds recordings of a run with another configuration; "
                                 f"choose another directory (or delete {path})")
        self._entries = [dict(e) for e in previous.get("episodes", [])]
        if self.code_version is None and previous.get("code_version"):
            self.code_version = str(previous["code_version"])

    def __enter__(self) -> EpisodeRecorder:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc is not None:
            self.abort(describe_exception(exc))
        self.close()

    def close(self) -> None:
        """Abort an episode left open (no ``on_episode_end``) and write the manifest."""
        try:
            if self._writer is not None:
                self.abort("the recorder was closed before the episode ended")
            if self._opened:
                self._write_manifest()
        finally:
            if self._process is not None:
                self._process.close()

    # ------------------------------------------------------------------ Observer
    def on_episode_start(self, info: EpisodeInfo) -> None:
        if self._writer is not None:
            raise RecordingError(f"episode {info.spec.episode!r} started while {self._writer.path.name} is still "
                                 f"open; call on_episode_end or abort first")
        self.open()
        name = episode_file_name(info.spec.task, info.spec.episode)
        if name in self._session_files:
            raise RecordingError(f"episode {info.spec.episode!r} of task {info.spec.task!r} was already recorded in "
                                 f"this run as {name}; episode names must be unique within a run")
        if self.code_version is None:
            self.code_version = info.code_version
        options: dict[str, Any] = {"jpeg_quality": self.jpeg_quality, "record_ground_truth": self.record_ground_truth,
                                   "chunk_size": self.chunk_size}
        writer: EpisodeWriter | ProcessEpisodeWriter = (
            EpisodeWriter(self.directory / name, info, **options) if self._process is None
            else ProcessEpisodeWriter(self._process, self.directory / name, info, **options))
        writer.open()
        self._writer = writer
        self._session_files.add(name)
        self.last_file = writer.path
        entry: dict[str, Any] = {
            "file": name, "episode": info.spec.episode, "task": info.spec.task, "scene": info.spec.scene.to_dict(),
            "code_version": info.code_version, "status": T.STATUS_RUNNING, "steps": 0, "result": None,
        }
        self._entries = [e for e in self._entries if e.get("file") != name] + [entry]
        self._entry = entry
        self._write_manifest()

    def on_step(self, record: StepRecord) -> None:
        if self._writer is None:
            raise RecordingError(f"on_step (step {record.step}) without an open episode: call on_episode_start first")
        self._writer.write_step(record)

    def sync(self) -> None:
        """Return once every step given to ``on_step`` is in the file (steps are written beside the caller)."""
        self._require_episode("sync").sync()

    def on_episode_end(self, result: EpisodeResult) -> None:
        writer = self._require_episode("on_episode_end")
        self._writer = None
        try:
            writer.finish(result)
        except BaseException as exc:
            self._end(T.STATUS_ABORTED, result, writer.steps_written,
                      f"finishing the file failed: {describe_exception(exc)}")
            raise
        self._end(T.STATUS_FINISHED, result, writer.steps_written)

    def abort(self, reason: str) -> EpisodeResult | None:
        """Finish the open episode's file with an aborted result and mark it so; None when none is open."""
        if self._writer is None:
            return None
        writer = self._writer
        try:
            result = writer.abort(reason)
        finally:
            self._writer = None
        self._end(T.STATUS_ABORTED, result, writer.steps_written, reason)
        return result

    def _end(self, status: str, result: EpisodeResult, steps: int, reason: str | None = None) -> None:
        entry = self._entry
        self._writer, self._entry = None, None
        if entry is not None:
            entry.update(status=status, steps=steps, result=codec.to_jsonable(result.to_dict(), "result"))
            if reason is not None:
                entry["abort_reason"] = reason
        self._write_manifest()

    def _require_episode(self, what: str) -> EpisodeWriter | ProcessEpisodeWriter:
        if self._writer is None:
            raise RecordingError(f"{what} without an open episode: call on_episode_start first")
        return self._writer

    def _write_manifest(self) -> None:
        write_json_atomically(self.manifest_path, {
            "format": T.MANIFEST_FORMAT, "format_version": T.FORMAT_VERSION, "code_version": self.code_version,
            "run_config": self.run_config, "episodes": self._entries,
        })
