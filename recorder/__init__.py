"""Episode recordings: an MCAP writer that observes the agent, a typed reader, crash recovery.

``EpisodeRecorder`` (an ``ogamus.core.Observer``) writes ``DIR/<task>-<episode>.mcap`` per episode and
``DIR/manifest.json``; ``EpisodeReader`` gives the steps back as ``StepRecord``s; ``recover`` rewrites
what a killed run left. The layout (topics, schemas, metadata names, format version) is declared in
``recorder.topics``. Names are imported lazily, so ``import recorder`` (and ``recorder.cli``) stays light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from recorder.errors import DamagedRecordingError, UnsupportedFormatError
    from recorder.reader import EpisodeReader, RecordedMessage, RecordedObservation, StepNotFoundError
    from recorder.recorder import EpisodeRecorder
    from recorder.recovery import RecoveryReport, recover
    from recorder.writer import EpisodeWriter

_EXPORTS: dict[str, str] = {
    "DamagedRecordingError": "recorder.errors",
    "UnsupportedFormatError": "recorder.errors",
    "EpisodeReader": "recorder.reader",
    "RecordedMessage": "recorder.reader",
    "RecordedObservation": "recorder.reader",
    "StepNotFoundError": "recorder.reader",
    "EpisodeRecorder": "recorder.recorder",
    "RecoveryReport": "recorder.recovery",
    "recover": "recorder.recovery",
    "EpisodeWriter": "recorder.writer",
}

__all__ = [
    "DamagedRecordingError",
    "EpisodeReader",
    "EpisodeRecorder",
    "EpisodeWriter",
    "RecordedMessage",
    "RecordedObservation",
    "RecoveryReport",
    "StepNotFoundError",
    "UnsupportedFormatError",
    "recover",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'recorder' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
