"""The code version a result or recording was made with: the release and a digest of the source itself.

The release number alone does not change between commits; the digest does, with any change of a module, a
shipped PDDL domain or a recording schema, so an evaluation never reuses a result of other code.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PACKAGES = ("ogamus", "recorder", "replay")
SUFFIXES = (".py", ".pddl", ".json")
SKIPPED = ("datasets",)  # data, not code: weights are fingerprinted on their own (Registry data files)


@functools.cache
def source_digest() -> str:
    """SHA-256 (12 hex digits) over the three packages' source files, by relative path and content."""
    import ogamus

    root = Path(ogamus.__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in PACKAGES:
        base = root / package
        for path in sorted(base.rglob("*")):
            relative = path.relative_to(root)
            if path.suffix in SUFFIXES and path.is_file() and not set(relative.parts) & set(SKIPPED):
                digest.update(relative.as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


def code_version() -> str:
    """``<release>+<source digest>``, e.g. ``0.1.0+3f2a9c1b7d04``."""
    from ogamus import __version__

    return f"{__version__}+{source_digest()}"
