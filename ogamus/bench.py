"""``ogamus bench TARGET --json``: benchmarks that print JSON. Timings live here, never in tests.

Each target names a ``module:function`` taking the parsed arguments and returning a JSON-able dict;
the module is imported only when its target runs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ogamus.core.registry import resolve_reference

TARGETS: dict[str, str] = {
    "sim": "ogamus.sim.bench:bench_sim",
    "agent": "ogamus.agent.bench:bench_agent",
    "record": "ogamus.agent.bench:bench_record",
    "recorder": "recorder.bench:bench_record",
    "eval": "ogamus.eval.bench:bench_eval",
    "memory": "ogamus.eval.memory:bench_memory",
    "mapping": "ogamus.mapping.bench:bench_mapping",
    "perception": "ogamus.perception.bench:bench_perception",
    "detector": "ogamus.learning.bench:bench_detector",
    "planner": "ogamus.planning.bench:bench_planner",
    "replay": "replay.bench:bench_replay",
    "diagnose": "replay.bench:bench_diagnose",
}
# with --rerun: the same target with a live Rerun viewer beside it, timed against it without one
LIVE_TARGETS: dict[str, str] = {"agent": "replay.bench:bench_agent_live"}


def add_bench_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser("bench", help="benchmarks (JSON on stdout with --json)")
    parser.add_argument("target", choices=sorted(TARGETS), help="the stage to measure")
    parser.add_argument("--json", action="store_true", help="print only the JSON result")
    parser.add_argument("--steps", type=int, default=None, help="steps to time (target default if omitted)")
    parser.add_argument("--layout", action="append", default=None, help="layouts to bench (repeatable)")
    parser.add_argument("--seed", type=int, default=0, help="scene / agent seed of the measured runs")
    parser.add_argument("--rerun", metavar="FILE.rrd|spawn|serve", default=None,
                        help=f"with {', '.join(sorted(LIVE_TARGETS))}: also run with a live Rerun viewer (a file that "
                             f"grows as it runs, or a viewer) and report both speeds and the overhead")
    parser.add_argument("--save", metavar="FILE.json", type=Path, default=None,
                        help="also write the JSON result to FILE.json (what 'ogamus bench-report' reads)")
    parser.set_defaults(func=run_bench)


def _command(args: argparse.Namespace) -> str:
    """The command line that makes this result again."""
    words = ["ogamus", "bench", args.target]
    if args.steps is not None:
        words += ["--steps", str(args.steps)]
    for layout in args.layout or []:
        words += ["--layout", layout]
    if args.seed:
        words += ["--seed", str(args.seed)]
    return " ".join(words)


def add_bench_report_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "bench-report", help="the benchmarks' headline table (Markdown) from saved 'bench --save' JSON files")
    parser.add_argument("files", nargs="+", type=Path, help="JSON files written by 'ogamus bench TARGET --save'")
    parser.add_argument("--update", metavar="README.md", type=Path, default=None,
                        help=f"replace the text between {TABLE_BEGIN} and {TABLE_END} in this file with the table")
    parser.set_defaults(func=run_bench_report)


TABLE_BEGIN = "<!-- bench-table:begin -->"
TABLE_END = "<!-- bench-table:end -->"


def headline_table(results: Sequence[tuple[str, dict[str, Any]]]) -> str:
    """One row per headline figure of each saved result: what, measured, floor or reference, target, met."""
    rows = ["| benchmark | measured | floor / reference | target | met |", "|---|---:|---|---:|:---:|"]
    for name, result in results:
        for h in result.get("headline", []):
            spread = f" ± {h['spread']}" if "spread" in h else ""
            against = h.get("floor", h.get("reference", ""))
            detail = f" ({h['detail']})" if "detail" in h else ""
            rows.append(f"| `{name}`: {h['what']}{detail} | {h['measured']}{spread} {h['unit']} | {against} | "
                        f"{h['target']} | {'yes' if h['met'] else 'no'} |")
    return "\n".join(rows)


def run_bench_report(args: argparse.Namespace) -> int:
    from ogamus.core.errors import ConfigError

    results = []
    for path in args.files:
        try:
            saved = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: not a saved benchmark ({exc})") from exc
        if not isinstance(saved, dict) or "target" not in saved or "result" not in saved:
            raise ConfigError(f"{path}: expected the JSON 'ogamus bench TARGET --save' writes "
                              f"(keys target, result), got {type(saved).__name__}")
        results.append((str(saved["target"]), saved["result"]))
    table = headline_table(results)
    if args.update is None:
        print(table)
        return 0
    text = args.update.read_text()
    if TABLE_BEGIN not in text or TABLE_END not in text:
        raise ConfigError(f"{args.update}: no {TABLE_BEGIN} ... {TABLE_END} markers to put the table between")
    head, rest = text.split(TABLE_BEGIN, 1)
    _, tail = rest.split(TABLE_END, 1)
    args.update.write_text(f"{head}{TABLE_BEGIN}\n{table}\n{TABLE_END}{tail}")
    print(f"updated {args.update} ({len(table.splitlines()) - 2} rows)")
    return 0


def run_bench(args: argparse.Namespace) -> int:
    from ogamus.core.errors import ConfigError

    target = TARGETS[args.target]
    if args.rerun is not None:
        if args.target not in LIVE_TARGETS:
            raise ConfigError(f"--rerun is for bench {', '.join(sorted(LIVE_TARGETS))}, not {args.target}")
        target = LIVE_TARGETS[args.target]
    result: dict[str, Any] = resolve_reference(target, "benchmark")(args)
    if args.save is not None:
        saved = {"target": args.target, "command": _command(args), "date": time.strftime("%Y-%m-%d"),
                 "cpus": os.cpu_count(), "result": result}
        args.save.parent.mkdir(parents=True, exist_ok=True)
        args.save.write_text(json.dumps(saved, indent=2, sort_keys=True) + "\n")
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
    else:
        for key, value in sorted(result.items()):
            print(f"{key:>28}: {json.dumps(value)}")
    return 0
