"""``replay`` benchmark: re-analysis steps per second, Rerun export and plot time, on synthetic recordings.

Recordings are made with ``replay.testing.record_live`` at the simulator's frame size (224x224), then
replayed with their own plug-ins (faithful, checked) and with a swapped predictor.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from ogamus.core import ConfigError

FRAME = 224


def bench_replay(args: argparse.Namespace) -> dict[str, Any]:
    from replay.plot import plot_episode
    from replay.rerun_export import export_rrd
    from replay.runner import ReplayOptions, replay_directory, replay_recording
    from replay.testing import record_live

    steps = args.steps or 100
    seed = args.seed
    out: dict[str, Any] = {"frame": f"{FRAME}x{FRAME}", "steps": steps}
    with tempfile.TemporaryDirectory(prefix="ogamus-bench-replay-") as tmp:
        root = Path(tmp)
        cases = {"gt+gt": ("gt", "gt", "geometric"), "noisy-gt+geometric": ("noisy-gt", "geometric", "gt")}
        for label, (detector, predictor, swapped) in cases.items():
            source = root / f"{label}.mcap"
            record_live(source, detector, predictor, steps=steps, seed=seed, size=FRAME)
            same = replay_recording(source, root / f"{label}.same.mcap")
            if same.diff is None or same.diff.totals["identical_steps"] != steps:
                raise ConfigError(f"benchmark {label}: the faithful replay differs from the recording")
            copied = replay_recording(source, root / f"{label}.copy.mcap", ReplayOptions(copy_sensors=True))
            other = replay_recording(source, root / f"{label}.swap.mcap", ReplayOptions(predictor=swapped))
            out[label] = {"replay_steps_per_s": round(same.steps_per_second, 1),
                          "replay_copy_sensors_steps_per_s": round(copied.steps_per_second, 1),
                          f"replay_with_{swapped}_steps_per_s": round(other.steps_per_second, 1),
                          "source_bytes": source.stat().st_size,
                          "output_bytes": (root / f"{label}.same.mcap").stat().st_size}
        source = root / "gt+gt.mcap"
        start = time.perf_counter()
        export_rrd(source, root / "ep.rrd", compare=root / "gt+gt.swap.mcap")
        out["export_rrd_compare_s"] = round(time.perf_counter() - start, 3)
        out["rrd_bytes"] = (root / "ep.rrd").stat().st_size
        start = time.perf_counter()
        plot_episode(source, root / "ep.png")
        out["plot_s"] = round(time.perf_counter() - start, 3)
        pool = root / "pool"
        pool.mkdir()
        for i in range(4):
            record_live(pool / f"ep{i}.mcap", "gt", "gt", steps=steps, seed=seed + i, size=FRAME, episode=f"ep{i}")
        for workers in (1, 2):
            start = time.perf_counter()
            replay_directory(pool, root / f"pool-out-{workers}", ReplayOptions(predictor="geometric"), workers=workers)
            out[f"directory_4x{steps}_workers{workers}_s"] = round(time.perf_counter() - start, 3)
    return out
