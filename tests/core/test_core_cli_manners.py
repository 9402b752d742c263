"""The command line's manners: a version, exit codes that scripts can test, quiet ends of closed pipes."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ogamus import __version__
from ogamus.cli import EXIT_BROKEN_PIPE, main

OGAMUS = [sys.executable, "-m", "ogamus.cli"]


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"ogamus {__version__}"


def test_a_closed_pipe_ends_quietly(tmp_path: Path) -> None:
    from replay.testing import record_live

    recording = tmp_path / "r.mcap"
    record_live(recording, steps=2)
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte, as after `| head` has had enough
    try:
        done = subprocess.run([*OGAMUS, "inspect", str(recording), "--json"], stdout=write, stderr=subprocess.PIPE,
                              timeout=120, check=False)
    finally:
        os.close(write)
    assert b"Traceback" not in done.stderr and b"BrokenPipe" not in done.stderr
    assert done.returncode == EXIT_BROKEN_PIPE


def _missing_help(parser: argparse.ArgumentParser, path: str) -> list[str]:
    missing = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                missing += _missing_help(sub, f"{path} {name}")
        elif not action.help and action.dest != "help":
            missing.append(f"{path} {'/'.join(action.option_strings) or action.dest}")
    return missing


def test_every_option_of_every_command_has_help() -> None:
    from ogamus.cli import build_parser

    missing = _missing_help(build_parser(), "ogamus")
    assert not missing, f"options without --help text: {missing}"


def test_inspect_check_exits_non_zero_on_problems(tmp_path: Path) -> None:
    from replay.testing import record_live

    good = tmp_path / "good.mcap"
    record_live(good, steps=3)
    assert main(["inspect", str(good), "--check"]) == 0
    damaged = tmp_path / "damaged.mcap"
    data = good.read_bytes()
    damaged.write_bytes(data[: len(data) * 2 // 3])
    assert main(["inspect", str(damaged)]) == 0  # a look is not a test
    assert main(["inspect", str(damaged), "--check"]) == 1
