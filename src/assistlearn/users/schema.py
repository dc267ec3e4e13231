"""JSON schema of a user profile file (YAML)."""

from __future__ import annotations

from .._files import SAFE_NAME
from .._schema import NAME_FORMAT
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel

_PROB = {"type": "number", "minimum": 0.0, "maximum": 1.0}
_NAMES_OR_LIST = {
    "oneOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}, "minItems": 1}]
}
_PREFERRED = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "speech": {"enum": list(SpeechLabel.names())},
        "movement": {"enum": list(MovementLabel.names())},
    },
}
_UNDESIRABLE_FNC = [f for f in FunctioningState.names() if f != "focused"]
_OVERRIDES = {
    "type": "array",
    "items": {
        "type": "object",
        "required": ["when", "preferred"],
        "additionalProperties": False,
        "properties": {
            "when": {
                "type": "object",
                "additionalProperties": False,
                "minProperties": 1,
                "properties": {"step": _NAMES_OR_LIST, "functioning": _NAMES_OR_LIST},
            },
            "preferred": {**_PREFERRED, "minProperties": 1},
        },
    },
}
KIND_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
"""A profile's ``kind``: a short label such as ``by-step`` (letters, digits, ``_.-``)."""

PROFILE_SCHEMA: dict = {
    "type": "object",
    "required": ["name", "preferred"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string", **NAME_FORMAT, "pattern": SAFE_NAME},  # it names the user's session logs
        "kind": {"type": "string", **NAME_FORMAT, "minLength": 1, "maxLength": 40, "pattern": KIND_PATTERN},
        "description": {"type": "string"},
        "preferred": {**_PREFERRED, "required": ["speech", "movement"]},
        "compliance": _PROB,
        "partial_success": {
            "type": "object",
            "additionalProperties": False,
            "properties": {"speech_only": _PROB, "movement_only": _PROB},
        },
        "lapse": {
            "type": "object",
            "additionalProperties": False,
            "properties": {f: _PROB for f in _UNDESIRABLE_FNC},
        },
        "persistence": _PROB,
        "activity_response": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                f: {
                    "type": "object",
                    "additionalProperties": False,
                    "properties": {a: _PROB for a in ActivityState.names()},
                }
                for f in FunctioningState.names()
            },
        },
        "activity_persistence": _PROB,
        "noise": _PROB,
        "seed": {"type": "integer", "minimum": 0},
        "declines": {"type": "object", "additionalProperties": _PROB},
        "overrides": _OVERRIDES,
        "drift": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["from_episode"],
                "additionalProperties": False,
                "properties": {
                    "from_episode": {"type": "integer", "minimum": 0},
                    "preferred": {**_PREFERRED, "minProperties": 1},
                    "overrides": _OVERRIDES,
                    "compliance": _PROB,
                },
            },
        },
    },
}
