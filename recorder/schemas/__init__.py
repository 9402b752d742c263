"""JSON Schemas of the recorder's JSON topics (package data, loaded by ``recorder.jsonschemas``)."""
