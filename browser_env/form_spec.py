"""Reading and validating a form spec: size, JSON, the schema, then the cross-references.

The format is ``form_spec.schema.json`` (JSON Schema 2020-12, the one place its keys, types and
limits are written down; docs/forms.md describes it for users). What a schema cannot say, that a
goal item's ``field`` is a key of every instruction and that keys are unique in an instruction,
is checked here. Every problem is a one-line :class:`FormSpecError` naming the file and the key
(``goal[0].check``), raised before any browser starts.
"""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Iterator
from pathlib import Path

import jsonschema

SPEC_SCHEMA = Path(__file__).with_name("form_spec.schema.json")
MAX_SPEC_BYTES = 1 << 20
MAX_DIGITS = 100  # an integer literal longer than this is no step count; Python refuses past 4300
_TYPE_NAMES = {"object": "an object", "array": "a list", "string": "a string", "integer": "an integer",
               "number": "a number", "boolean": "true or false", "null": "null"}
_PLAIN_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")


class FormSpecError(ValueError):
    """A form spec that cannot be used, with what is wrong."""


def load_form_spec(path: str | Path) -> dict:
    """Read and validate a form spec against ``form_spec.schema.json`` and its cross-references.

    Raises:
        FormSpecError: one line naming the file, the key (``goal[0].check``) and the problem.
    """
    path = Path(path)
    try:
        spec = _parse(_read(path))
        problem = _schema_problem(spec) or _reference_problem(spec)
    except FormSpecError as exc:
        raise FormSpecError(f"form spec {path}: {exc}") from None
    if problem:
        raise FormSpecError(f"form spec {path}: {problem}")
    for ins in spec["instructions"]:
        ins.setdefault("utterance", ", ".join(f"{k}: {v}" for k, v in ins["fields"]))
    return spec


def _read(path: Path) -> str:
    try:
        with path.open("rb") as f:
            # Read one byte past the cap rather than trust stat: a pipe or /dev/zero has no size.
            data = f.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise FormSpecError(f"cannot read it ({exc.strerror})") from None
    if len(data) > MAX_SPEC_BYTES:
        raise FormSpecError(f"larger than {MAX_SPEC_BYTES >> 20} MiB; a spec is a few kilobytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormSpecError(f"not UTF-8 text (byte {exc.start})") from None


def _parse(text: str) -> object:
    try:
        return json.loads(text, object_pairs_hook=_object, parse_int=_integer, parse_float=_float,
                          parse_constant=_constant)
    except json.JSONDecodeError as exc:
        raise FormSpecError(f"not valid JSON: {exc}") from None
    except RecursionError:
        # The C scanner gives up near Python's recursion limit; a spec is 5 levels deep.
        raise FormSpecError("not usable JSON: nested too deeply (a spec is 5 levels deep)") from None


def _object(pairs: list[tuple[str, object]]) -> dict:
    obj = dict(pairs)
    if len(obj) < len(pairs):
        seen = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise FormSpecError(f"key {_short(twice)} appears twice in one object")
    return obj


def _integer(text: str) -> int:
    if len(text.lstrip("-")) > MAX_DIGITS:
        raise FormSpecError(f"a number of {len(text.lstrip('-'))} digits is out of range")
    return int(text)


def _float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise FormSpecError(f"the number {_clip(text, 40)} is out of range")
    return value


def _constant(text: str) -> float:
    raise FormSpecError(f"{text} is not JSON (a number must be finite)")


@functools.cache
def _validator() -> jsonschema.protocols.Validator:
    schema = json.loads(SPEC_SCHEMA.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def _schema_problem(spec: object) -> str | None:
    # The shallowest error, the first in document order among equals: a goal that is a number
    # is reported as that, not as each thing its items lack.
    error = min(_validator().iter_errors(spec), key=lambda e: len(e.absolute_path), default=None)
    if error is None:
        return None
    path, what = list(error.absolute_path), _describe(error)
    if error.validator == "required":
        path.append(next(k for k in error.validator_value if k not in error.instance))
    elif error.validator == "additionalProperties":
        path.append(sorted(set(error.instance) - set(error.schema["properties"]))[0])
    if "then" in error.absolute_schema_path:
        # A rule of one check (an if/then of the schema's goal item): say which check made it.
        check = repr(spec["goal"][path[1]]["check"])
        what = what.replace("(required)", f"(required for check {check})") if "(required)" in what else f"{what} (check {check})"
    return f"{_where(path)}: {what}"


def _describe(error: jsonschema.ValidationError) -> str:
    """What is wrong, in words, quoting no more than a few characters of the spec."""
    kind, want, got = error.validator, error.validator_value, error.instance
    if kind == "type":
        return f"expected {_expected(want)}, got {_kind(got)}"
    if kind in ("minLength", "minItems") and want == 1:
        return "must not be empty"
    if kind in ("minItems", "maxItems") and "title" in error.schema:
        return f"has {len(got)} items, expected {error.schema['title']}"
    messages = {
        "required": lambda: "missing (required)",
        "additionalProperties": lambda: f"unknown key (known: {', '.join(error.schema['properties'])})",
        "maxLength": lambda: f"is {len(got)} characters long; at most {want}",
        "maxItems": lambda: f"has {len(got)} items; at most {want}",
        "minimum": lambda: f"must be at least {want}, got {_short(got)}",
        "maximum": lambda: f"must be at most {want}, got {_short(got)}",
        "enum": lambda: f"{_short(got)} is not one of {', '.join(want)}",
        # A "not" or "pattern" rule of the schema says in its description what it wants.
        "pattern": lambda: f"must be {error.schema.get('description', f'like {want}')}",
        "not": lambda: f"must be {error.schema['description']}" if "description" in error.schema else "is not allowed",
    }
    return messages[kind]() if kind in messages else error.message.splitlines()[0][:200]


def _reference_problem(spec: dict) -> str | None:
    """What the schema cannot say: keys unique in an instruction, goal fields that are keys."""
    for i, ins in enumerate(spec["instructions"]):
        seen = set()
        for j, (key, _) in enumerate(ins["fields"]):
            if key in seen:
                return f"instructions[{i}].fields[{j}][0]: key {_short(key)} appears twice in this instruction"
            seen.add(key)
    for j, g in enumerate(spec["goal"]):
        if "field" not in g and "equals" not in g and g["check"] != "clicked":
            return f"goal[{j}]: check {g['check']!r} needs equals or field (the value it compares with)"
        for i, keys in enumerate(_keys(spec)):
            if "field" in g and g["field"] not in keys:
                return (f"goal[{j}].field: {_short(g['field'])} is not a key of instructions[{i}] "
                        f"(keys: {_clip(', '.join(map(json.dumps, keys)), 80)})")
    return None


def _keys(spec: dict) -> Iterator[list[str]]:
    return ([k for k, _ in ins["fields"]] for ins in spec["instructions"])


def _where(path: list) -> str:
    parts = [f"[{p}]" if isinstance(p, int) else f".{p}" if _PLAIN_KEY.fullmatch(p) else f"[{_short(p)}]" for p in path]
    return "".join(parts).lstrip(".") or "top level"


def _expected(types: str | list[str]) -> str:
    if isinstance(types, str):
        return _TYPE_NAMES[types]
    words = ["a boolean" if t == "boolean" else _TYPE_NAMES[t] for t in types]
    return ", ".join(words[:-1]) + " or " + words[-1]


def _kind(value: object) -> str:
    if isinstance(value, float) and not value.is_integer():
        return _short(value)
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}
    return names.get(type(value), "a number")


def _short(value: object) -> str:
    return _clip(json.dumps(value), 40)


def _clip(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."
