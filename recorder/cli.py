"""``ogamus inspect FILE.mcap [--json] [--check] [--recover [OUT]]``: what a recording holds and what is wrong.

Light at import: the reader is imported when the command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def add_inspect_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "inspect", help="summarise an episode recording: metadata, topics, steps, result, problems")
    parser.add_argument("file", type=Path, help="an episode .mcap file")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--check", action="store_true",
                        help="also decode every message and validate JSON messages against the shipped schemas")
    parser.add_argument("--recover", nargs="?", const="", default=None, metavar="OUT",
                        help="rewrite the intact prefix of a crashed file as a finished one "
                             "(default OUT: NAME.recovered.mcap)")
    parser.set_defaults(func=run_inspect)


def inspect_recording(path: Path, check: bool = False) -> dict[str, Any]:
    """The summary ``ogamus inspect`` prints, as a JSON-able dict."""
    from recorder import topics as T
    from recorder.reader import EpisodeReader

    reader = EpisodeReader(path)
    metadata = reader.metadata
    index = reader.step_indices
    episode = metadata.get(T.METADATA_EPISODE, {})
    config = metadata.get(T.METADATA_CONFIG, {})
    counts = reader.topics()
    result = reader.result
    size = path.stat().st_size
    return {
        "file": str(path), "bytes": size, "format_version": reader.format_version, "status": reader.status,
        "recovered": reader.recovered, "steps": len(index), "first_step": index[0] if index else None,
        "last_step": index[-1] if index else None, "bytes_per_step": round(size / len(index)) if index else None,
        "episode": {k: episode.get(k) for k in ("episode", "task", "goal", "domain", "layout", "seed", "simulator",
                                                 "code_version")},
        "plugins": {k: config.get(k) for k in ("detector", "predictor", "explorer", "planner")},
        "topics": {topic: {"schema": T.TOPIC_SCHEMAS.get(topic, "?"), "messages": n} for topic, n in counts.items()},
        "result": None if result is None else result.to_dict(),
        "metadata": metadata,
        "problems": reader.check(deep=check),
    }


def run_inspect(args: argparse.Namespace) -> int:
    path: Path = args.file
    if not path.is_file():
        from ogamus.core import RecordingError

        raise RecordingError(f"no such recording: {path}")
    report: dict[str, Any] = inspect_recording(path, check=args.check)
    if args.recover is not None:
        from recorder.recovery import recover

        recovery = recover(path, Path(args.recover) if args.recover else None)
        report["recovery"] = recovery.to_dict()
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
    else:
        print(_format(report))
    # --check is a test: a script must see the problems it found (1), a plain look at a damaged file is not
    problems = report["problems"]
    if args.check and problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        print(f"ogamus inspect: error: {path}: {len(problems)} problem(s): {problems[0]}{more}", file=sys.stderr)
        return 1
    return 0


def _format(report: dict[str, Any]) -> str:
    ep = report["episode"]
    lines = [
        f"{report['file']}  ({report['bytes']} bytes, format {report['format_version']})",
        f"  status {report['status']}{' (recovered: read front to back)' if report['recovered'] else ''}, "
        f"{report['steps']} steps"
        + (f" ({report['first_step']}..{report['last_step']}, {report['bytes_per_step']} bytes/step)"
           if report["steps"] else ""),
        f"  episode {ep['episode']}  task {ep['task']}  scene {ep['layout']} seed {ep['seed']}  domain {ep['domain']}",
        f"  goal {ep['goal']}",
        "  " + "  ".join(f"{k} {v or '-'}" for k, v in report["plugins"].items()),
        f"  simulator {ep['simulator']}  code {ep['code_version']}",
    ]
    result = report["result"]
    if result is None:
        lines.append("  result: none recorded")
    else:
        lines.append(f"  result: success={result['success']} steps={result['steps']} reason={result['reason']!r} "
                     f"spl={result['spl']:.3f} soft_spl={result['soft_spl']:.3f} dts={result['dts']:.2f}")
    lines.append("  topics:")
    width = max((len(t) for t in report["topics"]), default=0)
    for topic, info in report["topics"].items():
        lines.append(f"    {topic:<{width}}  {info['messages']:>6}  {info['schema']}")
    lines.append("  metadata records: " + ", ".join(sorted(report["metadata"])))
    problems = report["problems"]
    lines.append("  problems: none" if not problems else "  problems:")
    lines.extend(f"    - {p}" for p in problems)
    if "recovery" in report:
        lines.append(f"  recovery: {report['recovery']['description']}")
    return "\n".join(lines)
