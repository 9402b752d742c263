"""Errors of the replay tool. All are ``OgamusError``s, so ``ogamus replay`` reports them in one line."""

from __future__ import annotations

from pathlib import Path

from ogamus.core.errors import OgamusError, PluginError


class ReplayError(OgamusError):
    """A recording cannot be re-analysed as asked (found before the run starts, nothing is written)."""


class MissingSensorsError(ReplayError, PluginError):
    """The chosen plug-ins need data the recording does not hold (ground truth, depth)."""


class ReplayStepError(ReplayError, PluginError):
    """A detector or predictor raised while re-analysing one step.

    ``recording`` and ``step`` name where; ``reason`` is the plug-in's error in one line. The original
    exception is chained (``__cause__``).
    """

    def __init__(self, recording: Path, step: int, reason: str, plugins: str) -> None:
        self.recording = recording
        self.step = step
        self.reason = reason
        super().__init__(f"{recording}: step {step}: {plugins} raised {reason}")


class DiagnoseError(ReplayError):
    """Recordings cannot be diagnosed as asked (no recordings there, no ground truth in them, a worker died)."""
