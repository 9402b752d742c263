"""``ogamus diagnose``: why episodes failed, from their recordings alone (light at import: work is imported on use)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def add_diagnose_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "diagnose", help="from recordings alone: each episode's outcome and the one cause of a failure, with evidence",
        description="Read each recording's ground truth, belief, detections, plan, actions and result (no simulator, "
                    "no images) and name one primary cause per failed episode, by precedence: planning, "
                    "false_detection, predicate_error, goal_never_seen, goal_not_detected, goal_not_anchored, "
                    "navigation, budget (see replay.diagnose). Also the first step at which the belief held a "
                    "goal-relevant falsehood (where a branch would start) and how the steps were spent.")
    parser.add_argument("source", type=Path, metavar="REC.mcap|DIR", help="a recording, or a directory of them")
    parser.add_argument("--json", action="store_true", help="print the diagnosis as JSON")
    parser.add_argument("--out", type=Path, metavar="report.md", help="also write the report as markdown")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1,
                       help="with a directory: local worker processes (default 1: in this process)")
    where.add_argument("--ray", metavar="ADDRESS", default=None,
                       help="with a directory: run as Ray tasks ('auto', 'ray://host:10001', 'local'); needs "
                            "pip install 'ogamus[ray]'")
    parser.set_defaults(func=diagnose_command)


def diagnose_command(args: argparse.Namespace) -> int:
    from replay.diagnose import diagnose_paths, recordings_in
    from replay.diagnose_report import markdown_report, report_json, text_report

    source: Path = args.source
    recordings = recordings_in(source)
    progress = source.is_dir() and not args.json and sys.stderr.isatty()
    diagnoses = diagnose_paths(recordings, workers=None if args.ray else args.workers, ray=args.ray,
                               progress=progress)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(markdown_report(diagnoses), encoding="utf-8")
    if args.json:
        print(json.dumps(report_json(diagnoses), indent=2, sort_keys=True))
    else:
        print(text_report(diagnoses))
        if args.out is not None:
            print(f"report: {args.out}")
    broken = [d for d in diagnoses if d.error is not None]
    for d in broken:
        print(f"ogamus diagnose: {d.file}: {d.error}", file=sys.stderr)
    return 1 if broken else 0
