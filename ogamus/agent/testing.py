"""Helpers for tests and notebooks that run the agent."""

from __future__ import annotations

from ogamus.core.types import EpisodeInfo, EpisodeResult, StepRecord


class StepCollector:
    """An observer that keeps the step records and the result of the episode it last watched."""

    def __init__(self) -> None:
        self.records: list[StepRecord] = []
        self.result: EpisodeResult | None = None
        self.ended = False

    def on_episode_start(self, info: EpisodeInfo) -> None:
        self.records.clear()
        self.result, self.ended = None, False

    def on_step(self, record: StepRecord) -> None:
        self.records.append(record)

    def on_episode_end(self, result: EpisodeResult) -> None:
        self.result, self.ended = result, True
