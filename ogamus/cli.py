"""The ``ogamus`` command: composition root. Sub-commands live in their rooms and are imported lazily.

Each entry below names a module with ``add_parser(subparsers)``; that function adds one sub-command
whose ``func(args) -> int`` runs it. Modules must stay light at import (heavy imports inside ``func``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from ogamus.core.errors import OgamusError

SUBCOMMANDS: tuple[str, ...] = (
    "ogamus.sim.cli",  # sim view, tasks generate
    "ogamus.agent.cli",  # run, demo
    "ogamus.bench",  # bench sim|agent|record|eval
    "recorder.cli",  # inspect
    "replay.cli",  # replay, view, plot
    "replay.diagnose_cli",  # diagnose
    "ogamus.learning.cli",  # dataset, train, eval-perception
    "ogamus.eval.cli",  # eval
    "ogamus.whatif",  # branch
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ogamus", description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in SUBCOMMANDS:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:  # a room not built yet; anything else is a real error
                continue
            raise
        for add in [getattr(module, n) for n in dir(module) if n.startswith("add_") and n.endswith("_parser")]:
            add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code: int = args.func(args)
    except OgamusError as exc:
        print(f"ogamus {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"ogamus {args.command}: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
