"""The JSON messages validate against the JSON Schemas shipped as package data."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import pytest
from recorder_helpers import Episode

from recorder import EpisodeReader
from recorder import topics as T
from recorder.jsonschemas import load_schema, schema_bytes, validate


def test_every_json_message_validates(recording: Path) -> None:
    seen: set[str] = set()
    for message in EpisodeReader(recording).messages():
        if message.schema in T.JSON_SCHEMA_FILES:
            validate(message.schema, message.decode())
            seen.add(message.schema)
    assert seen == set(T.JSON_SCHEMA_FILES)


def test_channels_carry_the_shipped_schema(recording: Path) -> None:
    from mcap.reader import make_reader

    with open(recording, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert schema.name == T.TOPIC_SCHEMAS[channel.topic]
        if schema.name in T.JSON_SCHEMA_FILES:
            assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
            assert schema.data == schema_bytes(schema.name)
        else:
            assert (schema.encoding, channel.message_encoding) == ("protobuf", "protobuf")


def test_schemas_are_package_data() -> None:
    names = {p.name for p in resources.files("recorder.schemas").iterdir() if p.name.endswith(".json")}
    assert names == set(T.JSON_SCHEMA_FILES.values())
    for name in T.JSON_SCHEMA_FILES:
        assert json.loads(schema_bytes(name))["title"] == name


def test_a_wrong_message_is_rejected(recording: Path) -> None:
    message = next(EpisodeReader(recording).messages(topics=[T.TOPIC_BELIEF])).decode()
    message["belief"]["atoms"].append({"atom": "on a b", "p": 0.5})
    with pytest.raises(Exception, match=r"does not match schema 'ogamus\.Belief'"):
        validate(T.SCHEMA_BELIEF, message)


def _declared(schema: dict, node: dict) -> set[str]:  # type: ignore[type-arg]
    while "$ref" in node:
        node = schema["$defs"][node["$ref"].split("/")[-1]]
    return set(node.get("properties", {}))


def test_schemas_describe_every_field_the_core_types_emit(episode: Episode) -> None:
    """Drift check: a field added to a core type's to_dict must be added to the shipped schema."""
    record = next(r for r in episode.records if r.detections and r.belief.objects and r.action is not None)
    belief = load_schema(T.SCHEMA_BELIEF)
    defs = belief["$defs"]
    assert set(record.belief.to_dict()) <= _declared(belief, defs["belief"])
    assert set(record.belief.objects[0].to_dict()) <= _declared(belief, defs["object"])
    detections = load_schema(T.SCHEMA_DETECTIONS)
    assert set(record.detections[0].to_dict()) <= set(detections["properties"]["detections"]["items"]["properties"])
    plan = load_schema(T.SCHEMA_PLAN)
    assert record.plan is not None and set(record.plan.to_dict()) <= _declared(plan, plan["$defs"]["plan"])
    state = load_schema(T.SCHEMA_STATE)
    assert record.action is not None
    assert set(record.action.to_dict()) <= _declared(state, state["$defs"]["action"])
    assert set(record.observation.pose.to_dict()) <= _declared(state, state["$defs"]["pose"])
    truth = record.observation.ground_truth
    assert truth is not None
    objects = load_schema(T.SCHEMA_GT_OBJECTS)
    assert set(truth.objects[0].to_dict()) <= _declared(objects, objects["$defs"]["object"])
