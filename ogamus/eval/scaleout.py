"""What a suite costs, from its measured episodes: per row, and on a cluster of N nodes.

Every job runs on one core, so a run's cost is the sum of its episodes' wall times, and its time on
``nodes`` x ``cores`` workers is the makespan of scheduling those episodes longest first onto that many
workers (LPT: within 4/3 of the best schedule). Workers' start-up (a Python process importing the
simulator and the models, seconds each) and the cluster's transfer of results are not included; the
episode times are as measured, so on a machine that was shared they are pessimistic.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

CLUSTERS: tuple[tuple[int, int], ...] = ((1, 2), (2, 2), (4, 2), (8, 2), (1, 16), (4, 16))  # (nodes, cores)


def makespan(seconds: Sequence[float], workers: int) -> float:
    """Longest-first list scheduling of ``seconds`` onto ``workers``: when the last worker finishes."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    loads = [0.0] * workers
    heapq.heapify(loads)
    for cost in sorted(seconds, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + cost)
    return max(loads) if seconds else 0.0


def cost_summary(episodes: Iterable[tuple[str, float]],
                 clusters: Sequence[tuple[int, int]] = CLUSTERS) -> dict[str, Any]:
    """``episodes``: (row, wall seconds) of each finished job. Per row: episodes, core-seconds and the mean;
    then the estimated hours of the whole set on each (nodes, cores per node)."""
    by_row: dict[str, list[float]] = {}
    for row, seconds in episodes:
        by_row.setdefault(row, []).append(float(seconds))
    every = [s for values in by_row.values() for s in values]
    rows = {row: {"episodes": len(v), "core_seconds": round(sum(v), 1),
                  "seconds_per_episode": round(sum(v) / len(v), 2), "longest_seconds": round(max(v), 1)}
            for row, v in by_row.items()}
    estimate = [{"nodes": n, "cores_per_node": c, "hours": round(makespan(every, n * c) / 3600.0, 3)}
                for n, c in clusters]
    return {"rows": rows, "core_hours": round(sum(every) / 3600.0, 3), "scale_out": estimate}


def cost_lines(cost: Mapping[str, Any]) -> list[str]:
    """The markdown of ``cost_summary``."""
    lines = ["## Cost", "", "| row | episodes | core-hours | s / episode | longest (s) |", "|---|---:|---:|---:|---:|"]
    for row, r in cost["rows"].items():
        lines.append(f"| {row} | {r['episodes']} | {r['core_seconds'] / 3600:.2f} | {r['seconds_per_episode']:.1f} | "
                     f"{r['longest_seconds']:.0f} |")
    lines += ["", "Estimated time of these episodes on a cluster (longest-first scheduling of the measured "
              "episode times, one per core; worker start-up not included):", "",
              "| nodes x cores | hours |", "|---|---:|"]
    lines += [f"| {e['nodes']} x {e['cores_per_node']} | {e['hours']:.2f} |" for e in cost["scale_out"]]
    return [*lines, ""]
