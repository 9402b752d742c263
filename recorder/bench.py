"""``ogamus bench record``: bytes and milliseconds per recorded step.

By default the frames are synthetic but realistic 224x224 renders (``recorder.synthetic``: flat-shaded
room with furniture, exact planar depth, instance mask, belief, grid, plan). Pass ``frames`` (and the
matching ``info``) to time real simulator steps instead; they are materialised before timing, so only
the recorder is measured.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ogamus.core import EpisodeInfo, EpisodeResult, StepRecord

DEFAULT_STEPS = 60
STEP_BUDGET_MS = 50.0  # the agent's step time the recorder must stay within 10 % of
BYTES_BUDGET = 60_000


def bench_record(args: argparse.Namespace, frames: Iterable[StepRecord] | None = None,
                 info: EpisodeInfo | None = None) -> dict[str, Any]:
    from recorder.reader import EpisodeReader
    from recorder.recorder import EpisodeRecorder
    from recorder.synthetic import synthetic_info, synthetic_steps

    steps = int(getattr(args, "steps", None) or DEFAULT_STEPS)
    layouts = getattr(args, "layout", None) or ["synthetic-room"]
    seed = int(getattr(args, "seed", 0) or 0)
    source = "supplied" if frames is not None else "synthetic"
    records = list(frames) if frames is not None else list(synthetic_steps(steps, seed))
    if not records:
        raise ValueError("bench_record needs at least one step")
    episode_info = info or synthetic_info(seed, layouts[0])
    height, width = records[0].observation.rgb.shape[:2]

    with tempfile.TemporaryDirectory(prefix="ogamus-bench-record-") as tmp:
        # in this process: what encoding and writing a step cost (the agent's process sees only the hand-over)
        recorder = EpisodeRecorder(tmp, run_config={"bench": "record", "seed": seed}, separate_process=False)
        recorder.open()
        started = time.perf_counter()
        recorder.on_episode_start(episode_info)
        start_ms = (time.perf_counter() - started) * 1e3
        per_step: list[float] = []
        for record in records:
            t = time.perf_counter()
            recorder.on_step(record)
            per_step.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        recorder.on_episode_end(EpisodeResult(episode_info.spec.episode, episode_info.spec.task, False,
                                              len(records), "bench"))
        finish_ms = (time.perf_counter() - t) * 1e3
        recorder.close()
        path = recorder.last_file
        if path is None:  # pragma: no cover - on_episode_start sets it
            raise RuntimeError("the recorder wrote no file")
        size = path.stat().st_size
        read = _read_back(EpisodeReader(Path(path)), len(records))

    warm = per_step[1:] or per_step
    mean_ms = statistics.fmean(warm)
    return {
        "frames": source, "writer": "in-process", "steps": len(records), "image": f"{width}x{height}",
        "layout": layouts[0], "seed": seed,
        "file_bytes": size, "bytes_per_step": round(size / len(records)),
        "bytes_per_step_budget": BYTES_BUDGET, "within_size_budget": size / len(records) <= BYTES_BUDGET,
        "ms_per_step": round(mean_ms, 3), "ms_per_step_first": round(per_step[0], 3),
        "ms_per_step_p50": round(statistics.median(warm), 3),
        "ms_per_step_p95": round(sorted(warm)[int(0.95 * (len(warm) - 1))], 3),
        "ms_per_step_max": round(max(warm), 3),
        "overhead_vs_50ms_step": round(mean_ms / STEP_BUDGET_MS, 4),
        "episode_start_ms": round(start_ms, 3), "episode_end_ms": round(finish_ms, 3),
        **read,
    }


def _read_back(reader: Any, steps: int) -> dict[str, Any]:
    """Read-side costs and where the bytes go (message sizes before chunk compression)."""
    t = time.perf_counter()
    count = 0
    for record in reader:
        _ = record.observation.rgb
        count += 1
    read_ms = (time.perf_counter() - t) * 1e3 / max(count, 1)
    t = time.perf_counter()
    reader.step(steps // 2)
    seek_ms = (time.perf_counter() - t) * 1e3
    raw: dict[str, int] = {}
    for message in reader.messages():
        raw[message.topic] = raw.get(message.topic, 0) + len(message.data)
    return {
        "read_ms_per_step_with_rgb_decode": round(read_ms, 3), "seek_one_step_ms": round(seek_ms, 3),
        "uncompressed_bytes_per_step_by_topic": {k: round(v / steps) for k, v in sorted(raw.items())},
    }
