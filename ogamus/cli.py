"""The ``ogamus`` command: composition root. Sub-commands live in their rooms and are imported lazily.

Each entry below names a module with ``add_parser(subparsers)``; that function adds one sub-command
whose ``func(args) -> int`` runs it. Modules must stay light at import (heavy imports inside ``func``).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from ogamus.core.errors import OgamusError

SUBCOMMANDS: tuple[str, ...] = (
    "ogamus.sim.cli",  # sim view, tasks generate
    "ogamus.agent.cli",  # run, demo
    "ogamus.bench",  # bench sim|agent|record|eval
    "recorder.cli",  # inspect
    "replay.cli",  # replay, view, plot
    "ogamus.learning.cli",  # dataset, train, eval-perception
    "ogamus.eval.cli",  # eval
    "ogamus.eval.priors",  # priors build
    "ogamus.whatif",  # branch, diagnose (replay.diagnose_cli's, with --what-if)
)


LOGGERS: tuple[str, ...] = ("ogamus", "recorder", "replay")  # the three packages' logger trees


def build_parser() -> argparse.ArgumentParser:
    from ogamus import __version__

    parser = argparse.ArgumentParser(prog="ogamus", description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--version", action="version", version=f"ogamus {__version__}")
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument("-v", "--verbose", action="count", default=0,
                          help="log more (-v: info, -vv: debug) on standard error")
    loudness.add_argument("-q", "--quiet", action="store_true", help="log errors only")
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


EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader went away


def configure_logging(verbose: int, quiet: bool) -> None:
    """One handler on standard error for the ``ogamus`` loggers (warnings by default)."""
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("ogamus: %(levelname)s: %(name)s: %(message)s"))
    for name in LOGGERS:
        logger = logging.getLogger(name)
        logger.handlers[:] = [handler]
        logger.setLevel(level)
        logger.propagate = False


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(args.verbose, args.quiet)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code: int = args.func(args)
        sys.stdout.flush()
    except BrokenPipeError:
        # the reader (`| head`) is gone: no traceback, and no second error when Python flushes stdout at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OgamusError as exc:
        print(f"ogamus {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"ogamus {args.command}: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
