"""``ogamus diagnose``: why episodes failed, from their recordings alone (light at import: work is imported on use).

The command is registered by the composition root (``ogamus.whatif``), which adds ``--what-if``: branches need
the simulator and the agent, which this room may not import."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ogamus.core.terminal import progress_wanted


@dataclass(frozen=True)
class Addendum:
    """What a caller adds to the report (the composition root's what-if branches): JSON per episode (by file
    name) and for the whole run, and text and markdown sections appended to the reports."""

    episodes: Mapping[str, Any]
    summary: Mapping[str, Any]
    text: str
    markdown: str


Extension = Callable[[Sequence[Any], Sequence[tuple[Path, str]]], Addendum]  # (diagnoses, recordings) -> Addendum


def diagnose_arguments(sub: Any) -> argparse.ArgumentParser:
    """The ``diagnose`` sub-command's parser (its ``func`` is set by whoever registers it)."""
    from ogamus.core.workers import add_backend_arguments

    parser: argparse.ArgumentParser = sub.add_parser(
        "diagnose", help="from recordings alone: each episode's outcome and the one cause of a failure, with evidence",
        description="Read each recording's ground truth, belief, detections, plan, actions and result (no simulator, "
                    "no images) and name one primary cause per failed episode, by precedence: planning, "
                    "false_detection, wrong_pickup, predicate_error, goal_never_seen, goal_not_detected, "
                    "goal_not_anchored, navigation, budget (see replay.diagnose). Also the first step at which the "
                    "belief held a goal-relevant falsehood (where a branch would start) and how the steps were spent.")
    parser.add_argument("source", type=Path, metavar="REC.mcap|DIR", help="a recording, or a directory of them")
    parser.add_argument("--json", action="store_true", help="print the diagnosis as JSON")
    parser.add_argument("--out", type=Path, metavar="report.md", help="also write the report as markdown")
    add_backend_arguments(parser, "recordings of a directory")
    return parser


def diagnose_command(args: argparse.Namespace, extension: Extension | None = None) -> int:
    from replay.diagnose import diagnose_paths, recordings_in
    from replay.diagnose_report import markdown_report, report_json, text_report

    source: Path = args.source
    recordings = recordings_in(source)
    progress = source.is_dir() and progress_wanted(args.json)
    diagnoses = diagnose_paths(recordings, workers=None if args.ray else args.workers, ray=args.ray,
                               progress=progress)
    added = None if extension is None else extension(diagnoses, recordings)
    report = report_json(diagnoses)
    text, markdown = text_report(diagnoses), markdown_report(diagnoses)
    if added is not None:
        for episode in report["episodes"]:
            episode["what_if"] = added.episodes.get(episode["file"])
        report["what_if"] = dict(added.summary)
        text, markdown = f"{text}\n\n{added.text}", f"{markdown}\n{added.markdown}"
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(markdown, encoding="utf-8")
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
    else:
        print(text)
        if args.out is not None:
            print(f"report: {args.out}")
    broken = [d for d in diagnoses if d.error is not None]
    for d in broken:
        print(f"ogamus diagnose: {d.file}: {d.error}", file=sys.stderr)
    return 1 if broken else 0
