"""Validating the data of a user's file against a JSON schema, with one-line errors.

One rule for every file's data: the schema's first problem (in path order) named by its field,
and every number finite and within :data:`NUMBER_LIMIT`, which JSON schemas cannot say.
:func:`~assistlearn._files.load_yaml` reads a file and calls it; so do the JSON Lines readers.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import jsonschema

from ._text import excerpt, name_problem
from .errors import AssistlearnError


def _field_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    if error.validator == "required":
        # The missing property is in the message; name it as the field.
        missing = error.message.split("'")[1] if "'" in error.message else ""
        parts.append(missing)
    elif error.validator == "additionalProperties" and "'" in error.message:
        parts.append(error.message.split("'")[1])
    return ".".join(parts) or "(top level)"


def _error_order(error: jsonschema.ValidationError) -> tuple:
    # A path mixes list indices and mapping keys, and YAML keys need not be strings
    # (``{1: ..., sugar: ...}``): indices in numeric order, anything else as text, so
    # two path parts of different types are never compared.
    parts = [(0, p, "") if isinstance(p, int) else (1, 0, str(p)) for p in error.absolute_path]
    return len(parts), parts


NAME_FORMAT = {"format": "name"}
"""The schema keyword of a string that is a name or an id (:func:`._text.name_problem` says which
strings are): :func:`validate` checks it."""

_FORMATS = jsonschema.FormatChecker(formats=())


@_FORMATS.checks("name")
def _is_name(value: Any) -> bool:
    return not isinstance(value, str) or name_problem(value) is None  # "type" refuses what is no string


NUMBER_LIMIT = 2.0**53
"""The largest magnitude of any number in a user's file (beyond it integers are not exact)."""


def _bad_number(data: Any, skip: frozenset[str] = frozenset()) -> tuple[str, str] | None:
    """The first number in ``data`` that is not finite or beyond :data:`NUMBER_LIMIT`: (field, problem).

    JSON schemas cannot say "finite": NaN passes every ``minimum`` and ``maximum``
    (each comparison is false), and ``1e308`` is an ``integer`` to jsonschema.
    """
    if isinstance(data, dict) and skip:
        data = {k: v for k, v in data.items() if k not in skip}
    stack: list[tuple[tuple, Any]] = [((), data)]
    while stack:
        where, value = stack.pop()
        if isinstance(value, dict):
            stack.extend(((*where, k), v) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend(((*where, i), v) for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                problem = f"not a finite number ({value})"
            elif abs(value) > NUMBER_LIMIT:
                problem = "number out of range (more than 2**53 in magnitude)"
            else:
                continue
            return ".".join(str(p) for p in where) or "(top level)", problem
    return None


def validate(data: Any, schema: dict, *, file: str | Path, error: type[AssistlearnError],
             numbers_checked: frozenset[str] = frozenset()) -> None:
    """Validate ``data`` against a JSON schema, raising ``error`` for the first problem.

    Every number must also be finite and at most :data:`NUMBER_LIMIT` in magnitude,
    whatever the schema says (see :func:`_bad_number`), except under the top-level
    keys ``numbers_checked``, which the caller checks itself.
    """
    bad = _bad_number(data, numbers_checked)
    if bad is not None:
        raise error(bad[1], file=file, field=bad[0])
    validator = jsonschema.Draft202012Validator(schema, format_checker=_FORMATS)
    problems = sorted(validator.iter_errors(data), key=_error_order)
    if problems:
        first = problems[0]
        field = _field_path(first)
        message = first.message
        if first.validator == "required":
            message = "missing required field"
        elif first.validator == "additionalProperties":
            message = "unknown field"
        elif first.validator == "format" and first.validator_value == "name":
            message = name_problem(first.instance)
        elif first.validator == "pattern":  # a bounded excerpt of the value: it may be anything at all
            message = f"{excerpt(first.instance)} does not match {first.validator_value}"
        elif len(message) > 160:  # jsonschema quotes the whole value, which may be anything
            message = f"{excerpt(first.instance)} is not valid ({first.validator}: {excerpt(first.validator_value)})"
        raise error(message, file=file, field=field)
