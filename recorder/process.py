"""Recording off the agent's process: a writer child that encodes, compresses and writes the steps.

Encoding a step (JSON, protobuf, PNG-like depth and mask, JPEG) is pure Python and holds the GIL, so a writer
thread cannot take it off the agent's path. ``WriterProcess`` starts ``python -m recorder.process`` once and
keeps it for every episode of a recorder; ``ProcessEpisodeWriter`` has ``EpisodeWriter``'s interface and sends
it each step as one pickle over a pipe (about 700 KB and 2 ms for a 224 x 224 step) while the child runs a
real ``EpisodeWriter``. Crash safety is the in-process writer's: one step in flight at most (``write_step``
waits for the child to have written the step before it sends the next one; ``sync`` waits for the last), so a
SIGKILL of the agent loses no more than that step. A child whose parent died reads the end of its pipe and
exits without finishing the file, as a killed in-process writer leaves it (``recover`` reads it). The child
ignores SIGINT: Ctrl-C reaches the agent, which aborts the episode through the child.

Wire format, both ways: an 8-byte big-endian length and a pickle. Requests are tuples naming a command;
replies are ``("ok", value)`` or ``("error", description)``.
"""

from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from ogamus.core import EpisodeInfo, EpisodeResult, RecordingError, StepRecord
from recorder import topics as T
from recorder.writer import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_JPEG_QUALITY,
    StepOrder,
    check_writer_options,
    describe_exception,
    episode_metadata,
)

HEADER = struct.Struct(">Q")
PIPE_BYTES = 1 << 20  # a whole step fits in the pipe: the agent's write returns without waiting for the child


class WriterProcessError(RecordingError):
    """The writer child is gone or answered with an error."""


def _read_exactly(stream: IO[bytes], size: int) -> bytes | None:
    chunks: list[bytes] = []
    while size:
        chunk = stream.read(size)
        if not chunk:
            return None
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


def _receive(stream: IO[bytes]) -> Any:
    """The next message, or None when the other side closed the pipe (also mid-message)."""
    header = _read_exactly(stream, HEADER.size)
    if header is None:
        return None
    body = _read_exactly(stream, HEADER.unpack(header)[0])
    return None if body is None else pickle.loads(body)


def _send(stream: IO[bytes], message: Any) -> None:
    body = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(HEADER.pack(len(body)))
    stream.write(body)
    stream.flush()


def _widen_pipe(stream: IO[bytes]) -> None:
    """Best effort: a pipe of ``PIPE_BYTES`` (Linux; elsewhere the default, and writes wait for the reader)."""
    try:
        import fcntl

        fcntl.fcntl(stream.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)
    except (ImportError, OSError, ValueError):
        pass


class WriterProcess:
    """The writer child: started on first use, one request in flight, replies read in order."""

    def __init__(self) -> None:
        self._child: subprocess.Popen[bytes] | None = None
        self._waiting: list[str] = []  # what each request sent and not yet answered was (for errors)

    def _start(self) -> subprocess.Popen[bytes]:
        root = str(Path(__file__).resolve().parents[1])  # the directory holding ``recorder`` and ``ogamus``
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
        child = subprocess.Popen([sys.executable, "-m", "recorder.process"], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, env=env)
        assert child.stdin is not None
        _widen_pipe(child.stdin)
        self._child = child
        return child

    def start(self) -> None:
        """Start the child now (it imports while the caller goes on); ``send`` starts it otherwise."""
        if self._child is None:
            self._start()

    def ping(self) -> float:
        """Seconds until the child answers: its start-up, when called right after ``start``."""
        import time

        began = time.perf_counter()
        self.call("waiting for the writer process", "ping")
        return time.perf_counter() - began

    def send(self, what: str, *request: Any) -> None:
        """Send a request; its reply is read by the next ``reply`` (after the replies before it)."""
        child = self._child if self._child is not None else self._start()
        assert child.stdin is not None
        try:
            _send(child.stdin, request)
        except (BrokenPipeError, OSError) as exc:
            raise self._gone(f"sending {what}", exc) from exc
        self._waiting.append(what)

    def reply(self) -> Any:
        """The value the oldest unanswered request returned; its error is raised here."""
        child = self._child
        if child is None or not self._waiting:
            raise RecordingError("WriterProcess.reply() with no request in flight")
        what = self._waiting.pop(0)
        assert child.stdout is not None
        message = _receive(child.stdout)
        if message is None:
            raise self._gone(what, None)
        status, value = message
        if status != "ok":
            raise WriterProcessError(f"{what} failed in the writer process: {value}")
        return value

    def drain(self) -> None:
        """Wait for every request in flight (their errors are raised)."""
        while self._waiting:
            self.reply()

    def call(self, what: str, *request: Any) -> Any:
        self.drain()
        self.send(what, *request)
        return self.reply()

    def close(self) -> None:
        """Ask the child to exit and wait for it (killed if it does not within 30 s)."""
        child, self._child = self._child, None
        self._waiting.clear()
        if child is None:
            return
        assert child.stdin is not None
        try:
            _send(child.stdin, ("exit",))
            child.stdin.close()
        except OSError:
            pass
        try:
            child.wait(timeout=30)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        if child.stdout is not None:
            child.stdout.close()

    def _gone(self, what: str, exc: BaseException | None) -> WriterProcessError:
        code = None if self._child is None else self._child.poll()
        why = f"exit status {code}" if code is not None else (describe_exception(exc) if exc else "no reply")
        return WriterProcessError(f"{what}: the recorder's writer process is gone ({why}); the steps written "
                                  f"before it are in the file (recorder.recover reads it)")


class ProcessEpisodeWriter:
    """``EpisodeWriter``'s interface (what ``EpisodeRecorder`` uses) over a ``WriterProcess``.

    Bad steps (indices that do not increase, time going back, a frame of the wrong size) raise here, at the
    call, as they do in the in-process writer; what fails in the child (the disk) is raised at the next call.
    """

    def __init__(self, process: WriterProcess, path: str | os.PathLike[str], info: EpisodeInfo, *,
                 jpeg_quality: int = DEFAULT_JPEG_QUALITY, record_ground_truth: bool = True,
                 chunk_size: int = DEFAULT_CHUNK_SIZE,
                 extra_metadata: Sequence[tuple[str, Mapping[str, str]]] = ()) -> None:
        check_writer_options(jpeg_quality, chunk_size)
        self.process = process
        self.path = Path(path)
        self.info = info
        self.options: dict[str, Any] = {"jpeg_quality": jpeg_quality, "record_ground_truth": record_ground_truth,
                                        "chunk_size": chunk_size,
                                        "extra_metadata": [(name, dict(record)) for name, record in extra_metadata]}
        self._order = StepOrder()
        self.status = "new"

    @property
    def steps_written(self) -> int:
        return len(self._order.index)

    @property
    def is_open(self) -> bool:
        return self.status == T.STATUS_RUNNING

    def open(self) -> ProcessEpisodeWriter:
        if self.status != "new":
            raise RecordingError(f"{self.path}: open() called twice (status {self.status})")
        episode_metadata(self.info)  # a bad config raises here, before the child is asked
        self.process.drain()
        self.process.send(f"opening {self.path}", "open", str(self.path), self.info, self.options)
        self.status = T.STATUS_RUNNING  # its reply comes with the first step's: the child may still be starting
        return self

    def write_step(self, record: StepRecord) -> None:
        self._require_open("write_step")
        ns = self._order.check(record)
        self.process.drain()  # at most one step in flight: a kill loses no more than that one
        self.process.send(f"{self.path}: writing step {record.step}", "step", record)
        self._order.take(record.step, ns)

    def sync(self) -> None:
        """Return once every step handed to ``write_step`` is in the file, or raise its error."""
        self._require_open("sync")
        self.process.drain()

    def finish(self, result: EpisodeResult | None = None) -> None:
        self._require_open("finish")
        self.status = T.STATUS_FINISHED if result is not None else T.STATUS_INCOMPLETE
        self.process.call(f"{self.path}: finishing the file", "finish", result)

    def abort(self, reason: str) -> EpisodeResult:
        self._require_open("abort")
        self.status = T.STATUS_ABORTED
        try:
            self.process.drain()
        except RecordingError as exc:  # the abort still finishes the file, and its reason says this too
            reason = f"{reason}; and {exc}"
        result: EpisodeResult = self.process.call(f"{self.path}: aborting", "abort", reason)
        return result

    def close(self) -> None:
        if self.status == T.STATUS_RUNNING:
            self.status = T.STATUS_INCOMPLETE
            self.process.call(f"{self.path}: closing", "close")

    def _require_open(self, what: str) -> None:
        if self.status != T.STATUS_RUNNING:
            hint = "call open()" if self.status == "new" else "it is closed"
            raise RecordingError(f"{self.path}: {what} needs an open writer (status {self.status}); {hint}")


# --------------------------------------------------------------------------- the child


def serve(requests: IO[bytes], replies: IO[bytes]) -> None:
    """The child's loop: one ``EpisodeWriter`` at a time, every request answered in order."""
    from recorder.writer import EpisodeWriter

    writer: EpisodeWriter | None = None
    while True:
        request = _receive(requests)
        if request is None or request[0] == "exit":
            return  # the parent died (or is done): a file still open stays as a kill leaves it
        command, *args = request
        try:
            value: Any = None
            if command == "ping":
                pass
            elif command == "open":
                path, info, options = args
                writer = EpisodeWriter(path, info, **options).open()
            elif writer is None:
                raise RecordingError(f"{command} with no open episode")
            elif command == "step":
                writer.write_step(args[0])
                writer.sync()
            elif command == "finish":
                writer.finish(args[0])
                writer = None
            elif command == "abort":
                value = writer.abort(args[0])
                writer = None
            elif command == "close":
                writer.close()
                writer = None
            else:
                raise RecordingError(f"unknown request {command!r}")
        except Exception as exc:
            _send(replies, ("error", describe_exception(exc)))
            continue
        _send(replies, ("ok", value))


def main() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the agent's to handle; it aborts through us
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a stray print cannot corrupt the replies
    serve(sys.stdin.buffer, replies)


if __name__ == "__main__":
    main()
