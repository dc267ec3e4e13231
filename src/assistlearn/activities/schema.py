"""JSON schema of an activity file (YAML)."""

from __future__ import annotations

from .._schema import NAME_FORMAT
from ..states import ActivityState, FunctioningState, SpeechLabel

MAX_NAME = 255
"""Longest activity name, and longest id, demonstrator, activity, behavior or step of a demonstration:
``VARCHAR(255)`` in the repository's tables. SQLite ignores the length but PostgreSQL does not;
checking it in the files makes one that ``demos check`` passes import into either."""

_ID = {"type": "string", **NAME_FORMAT, "pattern": "^[a-z][a-z0-9_]*$", "maxLength": MAX_NAME}
_NAMES_OR_LIST = {
    "oneOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}, "minItems": 1}]
}

ACTIVITY_SCHEMA: dict = {
    "type": "object",
    "required": ["name", "behaviors", "steps", "assistance", "start"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string", **NAME_FORMAT, "minLength": 1, "maxLength": MAX_NAME},
        "description": {"type": "string"},
        "behaviors": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["id", "name"],
                "additionalProperties": False,
                "properties": {
                    "id": _ID,
                    "name": {"type": "string", **NAME_FORMAT},
                    "description": {"type": "string"},
                    "phrases": {
                        "type": "object",
                        "additionalProperties": False,
                        "properties": {
                            label: {"type": "array", "minItems": 1, "items": {"type": "string", "minLength": 1}}
                            for label in SpeechLabel.names()
                        },
                    },
                },
            },
        },
        "steps": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["id", "behavior", "action"],
                "additionalProperties": False,
                "properties": {
                    "id": _ID,
                    "behavior": {"type": "string"},
                    "action": {"type": "string", "minLength": 1},
                    "objects": {"type": "array", "items": {"type": "string"}},
                    "optional": {"type": "boolean"},
                },
            },
        },
        "assistance": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["when", "behavior"],
                "additionalProperties": False,
                "properties": {
                    "when": {
                        "type": "object",
                        "additionalProperties": False,
                        "properties": {"step": _NAMES_OR_LIST, "functioning": _NAMES_OR_LIST},
                    },
                    "behavior": {"type": "string"},
                },
            },
        },
        "start": {
            "type": "object",
            "required": ["step", "functioning", "activity"],
            "additionalProperties": False,
            "properties": {
                "step": {"type": "string"},
                "functioning": {"enum": list(FunctioningState.names())},
                "activity": {"enum": list(ActivityState.names())},
            },
        },
        "demonstrations": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["number", "text", "behavior", "scenario"],
                "additionalProperties": False,
                "properties": {
                    "number": {"type": "integer", "minimum": 1},
                    "text": {"type": "string"},
                    "behavior": {"type": "string"},
                    "scenario": {
                        "type": "object",
                        "required": ["step", "functioning", "activity"],
                        "additionalProperties": False,
                        "properties": {
                            "step": _NAMES_OR_LIST,
                            "functioning": _NAMES_OR_LIST,
                            "activity": _NAMES_OR_LIST,
                        },
                    },
                },
            },
        },
    },
}
