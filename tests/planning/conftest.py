"""Shared fixtures for the planning tests: a small pick-and-place belief and fake Fast Downward drivers."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from planning_helpers import FakeDriver


@pytest.fixture
def fake_driver(tmp_path: Path) -> FakeDriver:
    """Writes a Python script standing in for fast-downward.py; the body runs with ``argv`` and ``out`` (a
    folder outside the planner's temporary directory) defined."""

    def make(body: str) -> Path:
        out = tmp_path / "out"
        out.mkdir(exist_ok=True)
        script = tmp_path / f"fake_driver_{len(list(tmp_path.glob('fake_driver_*')))}.py"
        header = (f"import os, sys, time, subprocess\nfrom pathlib import Path\n"
                  f"argv = sys.argv[1:]\nout = Path({str(out)!r})\n")
        script.write_text(header + textwrap.dedent(body), encoding="utf-8")
        return script

    return make
