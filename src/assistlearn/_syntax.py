"""YAML and JSON text as a user may give it: aliases, a key given twice, deep nesting and huge
integers refused, so that each is one line naming the place instead of a traceback or an exhausted
machine."""

from __future__ import annotations

import json
import re
from typing import Any

import yaml

from ._text import excerpt

MAX_NESTING = 64
"""The deepest nesting of lists and mappings read from a YAML or JSON file (ours need a few levels;
a hostile file nested thousands deep would exhaust Python's stack)."""
MAX_DIGITS = 100
"""The longest integer read from a YAML or JSON file (Python refuses to convert more than 4300 digits,
and every integer assistlearn reads is far below 2**63)."""
MAX_YAML_BYTES = 4 * 2**20
"""The largest YAML file read (activities, profiles, scenarios and lexicons are kilobytes; the YAML
parser needs about 125 MB of memory and 4 s per MB)."""


CORE_SCHEMA = {
    "tag:yaml.org,2002:null": (r"~|null|Null|NULL|", "~nN"),
    "tag:yaml.org,2002:bool": (r"true|True|TRUE|false|False|FALSE", "tTfF"),
    "tag:yaml.org,2002:int": (r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
    "tag:yaml.org,2002:float": (r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                                r"|[-+]?(\.inf|\.Inf|\.INF)|\.nan|\.NaN|\.NAN", "-+.0123456789"),
}
"""YAML 1.2's core schema (its section 10.3.2): which plain scalars are null, booleans, integers and
floats, as pattern and first characters; every other plain scalar is text. So ``1:30``, ``1_000``,
``0b11``, ``yes``, ``off`` and ``2024-05-01`` are text, as written, not YAML 1.1's 90, 1000, 3,
true, false and a date (which PyYAML reads); ``017`` is 17, not octal 15; ``0x10`` is 16 and
``0o17`` is 15 in both."""

_CORE_INT = re.compile(CORE_SCHEMA["tag:yaml.org,2002:int"][0])
_CORE_FLOAT = re.compile(CORE_SCHEMA["tag:yaml.org,2002:float"][0])


class RefusedYAML(yaml.MarkedYAMLError):
    """What :class:`NoAliasLoader` refuses of a YAML text that parses: its ``problem`` says what, its
    ``problem_mark`` where."""

    def __init__(self, problem: str, mark) -> None:
        super().__init__(problem=problem, problem_mark=mark)


class NoAliasLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses aliases (``*name``): an alias bomb of a few lines
    expands to gigabytes, and no file of assistlearn needs one. It also refuses a mapping that
    names a key twice (which value was meant?), nesting deeper than :data:`MAX_NESTING`, and
    integers longer than :data:`MAX_DIGITS`. Its plain scalars are read by :data:`CORE_SCHEMA`."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            raise RefusedYAML("YAML aliases (*name) are not allowed", self.peek_event().start_mark)
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_NESTING:
                raise RefusedYAML(f"nested more than {MAX_NESTING} levels deep", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                    continue
                if key_node.value in seen:
                    raise RefusedYAML(f"key {excerpt(key_node.value)} given twice", key_node.start_mark)
                seen.add(key_node.value)
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):
        text = self.construct_scalar(node)
        if len(text) > MAX_DIGITS:
            raise RefusedYAML(f"an integer of {len(text)} digits", node.start_mark)
        if not _CORE_INT.fullmatch(text):
            raise RefusedYAML(f"{excerpt(text)} is not an integer (YAML 1.2)", node.start_mark)
        sign, digits = (-1, text[1:]) if text[0] == "-" else (1, text.lstrip("+"))
        base = {"0x": 16, "0o": 8}.get(digits[:2], 10)
        return sign * int(digits[2:] if base != 10 else digits, base)

    def construct_yaml_float(self, node):
        text = self.construct_scalar(node)
        if not _CORE_FLOAT.fullmatch(text):
            raise RefusedYAML(f"{excerpt(text)} is not a number (YAML 1.2)", node.start_mark)
        return float(text.lower().replace(".inf", "inf").replace(".nan", "nan"))


def _add_core_schema(cls: type) -> None:
    for tag, (pattern, first) in CORE_SCHEMA.items():
        cls.add_implicit_resolver(tag, re.compile(f"^(?:{pattern})$"), list(first) + [""] * (tag.endswith("null")))


NoAliasLoader.yaml_implicit_resolvers = {}  # YAML 1.1's are PyYAML's default
_add_core_schema(NoAliasLoader)
NoAliasLoader.add_constructor("tag:yaml.org,2002:int", NoAliasLoader.construct_yaml_int)
NoAliasLoader.add_constructor("tag:yaml.org,2002:float", NoAliasLoader.construct_yaml_float)


class QuotingDumper(yaml.SafeDumper):
    """``yaml.SafeDumper`` that quotes every text that YAML 1.1 or 1.2 would read as something else
    (``'yes'``, ``'0o17'``, ``'1e3'``), so that :func:`parse_yaml` and a YAML 1.1 reader both read
    back what was written. It writes a list used twice twice, not as an alias (which is refused)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


_add_core_schema(QuotingDumper)  # beside YAML 1.1's


def parse_yaml(text: str):
    """``yaml.safe_load`` as :class:`NoAliasLoader` reads it: for every file a user gives."""
    return yaml.load(text, Loader=NoAliasLoader)  # noqa: S506 -- a SafeLoader subclass


class JSONProblem(ValueError):
    """Why a JSON text was refused (:func:`parse_json`), and where (``line`` and ``column``, if known)."""

    def __init__(self, problem: str, line: int | None = None, column: int | None = None) -> None:
        super().__init__(problem)
        self.problem, self.line, self.column = problem, line, column


def _pairs(pairs: list[tuple[str, Any]]) -> dict:
    data = dict(pairs)
    if len(data) < len(pairs):
        seen: set[str] = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise JSONProblem(f"key {excerpt(twice)} given twice")
    return data


def _integer(text: str) -> int:
    if len(text.lstrip("-")) > MAX_DIGITS:
        raise JSONProblem(f"an integer of {len(text.lstrip('-'))} digits")
    return int(text)


def parse_json(text: str) -> Any:
    """``json.loads`` for a file a user gives; :class:`JSONProblem` for what it refuses: bad JSON, a
    key given twice, nesting Python's stack cannot hold, an integer of more than :data:`MAX_DIGITS`
    digits. NaN and Infinity parse (as floats) so that a field check can name them."""
    try:
        return json.loads(text, object_pairs_hook=_pairs, parse_int=_integer)
    except json.JSONDecodeError as exc:
        raise JSONProblem(exc.msg, exc.lineno, exc.colno) from None
    except RecursionError:
        raise JSONProblem("nested too deeply") from None
