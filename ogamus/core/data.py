"""The data that ships with ogamus: task sets, suites and weights.

In the repository it is the top-level ``datasets/`` folder; ``ogamus/datasets`` links to it, so the same
files are the package ``ogamus.datasets`` in a checkout, an editable install and the wheel (which copies
them in at build time). Code finds them here, through ``importlib.resources``, and nowhere else.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from ogamus.core.errors import ConfigError

PACKAGE = "ogamus.datasets"
TASK_SETS = "tasks"
SUITES = "suites"
WEIGHTS = "weights"


def shipped(folder: str, *parts: str) -> Path:
    """The path of a shipped folder or file (``shipped("tasks", "test_on.json")``); it may not exist."""
    try:
        root = importlib.resources.files(PACKAGE)
    except ModuleNotFoundError as exc:
        raise ConfigError(f"the shipped data ({PACKAGE}) is missing from this installation of ogamus: reinstall it "
                          f"(in a checkout, ogamus/datasets must link to ../datasets)") from exc
    for part in (folder, *parts):  # one part at a time: a namespace package's root joins one name at a time
        root = root / part
    return Path(str(root))


def shipped_names(folder: str) -> list[str]:
    """The names (file stems) of the shipped ``*.json`` files in ``folder`` (``"tasks"``, ``"suites"``)."""
    directory = shipped(folder)
    return sorted(p.stem for p in directory.glob("*.json")) if directory.is_dir() else []


def resolve_shipped(source: str | Path, folder: str, what: str) -> Path:
    """``source`` as a path when it names a file, else the shipped ``folder/<source>.json`` of that name.

    A bare name that is not shipped, or a path that does not exist, raises a ``ConfigError`` listing the
    shipped names."""
    path = Path(source)
    if path.is_file():
        return path
    text = str(source)
    names = shipped_names(folder)
    if path.suffix == "" and "/" not in text and "\\" not in text:
        candidate = shipped(folder, f"{text}.json")
        if candidate.is_file():
            return candidate
        raise ConfigError(f"no shipped {what} named {text!r}; shipped: {', '.join(names) or '(none)'} (or give the "
                          f"path of a .json file)")
    raise ConfigError(f"no {what} file at {text!r} (shipped {what}s, by name: {', '.join(names) or '(none)'})")
