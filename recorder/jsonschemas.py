"""The JSON Schemas shipped in ``recorder/schemas/``: loading, and validation of decoded messages."""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

from ogamus.core import RecordingError
from recorder.topics import JSON_SCHEMA_FILES, TOPIC_SCHEMAS


@cache
def _load(name: str) -> str:
    try:
        file_name = JSON_SCHEMA_FILES[name]
    except KeyError:
        raise RecordingError(f"no JSON schema named {name!r}; known: {', '.join(sorted(JSON_SCHEMA_FILES))}") from None
    return resources.files("recorder.schemas").joinpath(file_name).read_text(encoding="utf-8")


def load_schema(name: str) -> dict[str, Any]:
    """The JSON Schema (a fresh dict) for a schema name such as ``"ogamus.Belief"``."""
    schema: dict[str, Any] = json.loads(_load(name))
    return schema


@cache
def schema_bytes(name: str) -> bytes:
    """Compact, canonical bytes of a schema, as stored in the MCAP Schema record."""
    return json.dumps(load_schema(name), sort_keys=True, separators=(",", ":")).encode()


def schema_for_topic(topic: str) -> dict[str, Any]:
    name = TOPIC_SCHEMAS.get(topic)
    if name is None or name not in JSON_SCHEMA_FILES:
        raise RecordingError(f"topic {topic!r} has no JSON schema; JSON topics: "
                             f"{', '.join(t for t, s in TOPIC_SCHEMAS.items() if s in JSON_SCHEMA_FILES)}")
    return load_schema(name)


def validate(name: str, payload: Any) -> None:
    """Raise ``RecordingError`` naming the first violation when ``payload`` does not match schema ``name``."""
    import jsonschema

    try:
        jsonschema.validate(payload, load_schema(name))
    except jsonschema.ValidationError as exc:
        where = "/".join(str(p) for p in exc.absolute_path) or "(top level)"
        raise RecordingError(f"message does not match schema {name!r} at {where}: {exc.message}") from exc
