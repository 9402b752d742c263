"""Recorder errors: all are ``ogamus.core.RecordingError`` subclasses."""

from __future__ import annotations

from ogamus.core import RecordingError


class UnsupportedFormatError(RecordingError):
    """A recording written in a format major version this reader does not understand."""

    def __init__(self, path: str, found: str, supported: str) -> None:
        self.path = path
        self.found = found
        self.supported = supported
        super().__init__(
            f"{path}: recording format version {found!r} is not readable here; this reader understands "
            f"major version {supported.split('.')[0]} (format {supported})"
        )


class DamagedRecordingError(RecordingError):
    """Nothing usable could be read: not an MCAP file, or no intact metadata at its start."""
