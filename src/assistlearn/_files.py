"""Reading YAML and JSON data files with schema validation and one-line errors."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import yaml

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


def validate(data: Any, schema: dict, *, file: str | Path, error: type[AssistlearnError]) -> None:
    """Validate ``data`` against a JSON schema, raising ``error`` for the first problem."""
    validator = jsonschema.Draft202012Validator(schema)
    problems = sorted(validator.iter_errors(data), key=_error_order)
    if problems:
        first = problems[0]
        field = _field_path(first)
        message = first.message
        if first.validator == "required":
            message = "missing required field"
        elif first.validator == "additionalProperties":
            message = "unknown field"
        raise error(message, file=file, field=field)


def load_yaml(path: str | Path, schema: dict, *, error: type[AssistlearnError]) -> dict:
    """Load a YAML mapping from ``path`` and validate it against ``schema``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"cannot read file ({exc.strerror or exc})", file=path) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(f"not valid YAML{where}", file=path) from None
    if not isinstance(data, dict):
        raise error("expected a mapping at the top level", file=path)
    validate(data, schema, file=path, error=error)
    return data


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, creating parent folders."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    return path


def bundled_names(package: str, folder: str) -> list[str]:
    """Names of the YAML files shipped in ``package/folder``, without the suffix."""
    root = resources.files(package) / folder
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def resolve_data_file(
    name_or_path: str | Path, package: str, folder: str, kind: str, error: type[AssistlearnError]
) -> Path:
    """A YAML file path, or the bundled file of that name; ``error`` naming both otherwise."""
    path = Path(name_or_path)
    if path.suffix in {".yaml", ".yml"} or path.exists():
        return path
    names = bundled_names(package, folder)
    if str(name_or_path) in names:
        return Path(str(resources.files(package) / folder / f"{name_or_path}.yaml"))
    raise error(f"no such {kind} file or bundled {kind} (bundled: {', '.join(names)})", file=str(name_or_path))
