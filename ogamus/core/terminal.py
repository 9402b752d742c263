"""How commands talk to a person: progress bars only where someone watches."""

from __future__ import annotations

import sys


def progress_wanted(machine_output: bool = False) -> bool:
    """Progress bars go to standard error when it is a terminal and the output is not for a program (``--json``):
    a log file or a pipe gets none."""
    return not machine_output and sys.stderr.isatty()
