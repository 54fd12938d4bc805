"""The JSON Schema of a scenario, and its errors in words (spec/scenario-format.md 2 and 4).

The schema is ``reference/scenario.schema.json`` (``spec/scenario.schema.json`` is a symlink
to it), shipped as package data. :func:`schema_problems` validates a document against it and
says each error as spec/scenario-format.md section 4 does: the field, what the schema
expected in words ("an integer >= 1"), what was found (:func:`reference.errors.quote`).
"""

from __future__ import annotations

import copy
import difflib
import functools
import importlib.resources
import json
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import jsonschema
import jsonschema.validators
from jsonschema.exceptions import ValidationError

from reference.errors import quote
from reference.scenario import FieldPath

_SCHEMA_FILE = "scenario.schema.json"
_PATTERN_WORDS = {
    "^[a-z0-9-]+$": "made of lowercase letters, digits and '-'",
    "^[A-Za-z0-9_-]+$": "made of letters, digits, '_' and '-'",
}
MAX_INTEGER = 10**9
"""The largest integer a scenario may hold (spec/scenario-format.md section 2): far above any
meaningful tick count, distance or strength, and small enough for every integer of a state
to fit the explorer's 64-bit keys whatever the arithmetic on it."""


class SchemaProblem(NamedTuple):
    """A field the schema refuses, and why. ``missing_from``: for a field that is missing, the
    mapping it is missing from; the problem sorts at that mapping's end, after the fields that
    are there, one of which may be the misspelt missing one."""

    path: FieldPath
    text: str
    missing_from: FieldPath | None = None


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario (a copy of reference/scenario.schema.json)."""
    return copy.deepcopy(_schema())


@functools.cache
def _schema() -> dict[str, Any]:
    here = Path(__file__).with_name(_SCHEMA_FILE)
    try:
        text = here.read_text(encoding="utf-8")
    except OSError:
        try:
            resource = importlib.resources.files(__package__ or "reference") / _SCHEMA_FILE
            text = resource.read_text(encoding="utf-8")
        except (OSError, ModuleNotFoundError) as exc:
            raise RuntimeError(
                f"{here} is missing: the package data of 'reference' must include {_SCHEMA_FILE}"
            ) from exc
    schema: dict[str, Any] = json.loads(text)
    return schema


def _is_integer(_checker: object, value: object) -> bool:
    # JSON Schema counts 2.0 as an integer and YAML's true as a boolean; a scenario takes neither.
    return isinstance(value, int) and not isinstance(value, bool)


def _pattern(
    validator: Any, pattern: str, instance: object, _subschema: Mapping[str, Any]
) -> Iterator[ValidationError]:
    # ECMA-262 semantics: "$" matches only at the very end ("abc\n" does not match "^[a-z]+$").
    if not isinstance(instance, str):
        return
    match = re.search(pattern, instance)
    if match is None or match.end() != len(instance):
        yield ValidationError(f"{instance!r} does not match {pattern!r}")


@functools.cache
def _validator() -> Any:
    base = jsonschema.Draft202012Validator
    cls = jsonschema.validators.extend(  # type: ignore[no-untyped-call]
        base,
        validators={"pattern": _pattern},
        type_checker=base.TYPE_CHECKER.redefine("integer", _is_integer),
    )
    return cls(_schema())


def schema_problems(data: Mapping[str, Any]) -> list[SchemaProblem]:
    """What in ``data`` breaks the schema, each error of the validator in words."""
    problems: list[SchemaProblem] = []
    for error in _validator().iter_errors(data):
        problems.extend(_translate(error))
    return problems


def _resolve(schema: Any) -> Any:
    """Follow local ``$ref`` (the only kind the scenario schema uses)."""
    while isinstance(schema, dict) and "$ref" in schema:
        target: Any = _schema()
        for part in str(schema["$ref"]).removeprefix("#/").split("/"):
            target = target[part]
        rest = {k: v for k, v in schema.items() if k != "$ref"}
        schema = {**target, **rest}
    return schema


def _walk_schema(schema_path: Iterable[str | int]) -> list[Any]:
    """The subschemas met along an absolute schema path, root first."""
    node: Any = _schema()
    seen = [node]
    for part in schema_path:
        if isinstance(node, dict) and part not in node:
            node = _resolve(node)
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            break
        seen.append(node)
    return seen


def _condition(schema_path: Sequence[str | int]) -> str:
    """For an error under ``if``/``then``, the condition in words: " when kind is partial"."""
    parts = list(schema_path)
    if "then" not in parts:
        return ""
    at = len(parts) - 1 - parts[::-1].index("then")
    holder = _walk_schema(parts[:at])[-1]
    condition = holder.get("if", {}) if isinstance(holder, dict) else {}
    words = [
        f"{name} is {sub['const']}"
        for name, sub in condition.get("properties", {}).items()
        if isinstance(sub, dict) and "const" in sub
    ]
    return " when " + " and ".join(words) if words else ""


def _property_schema(schema_path: Sequence[str | int], name: str) -> Any:
    for node in reversed(_walk_schema(schema_path)):
        node = _resolve(node)
        if isinstance(node, dict) and name in node.get("properties", {}):
            return _resolve(node["properties"][name])
    return {}


def _translate(error: ValidationError) -> list[SchemaProblem]:
    path: FieldPath = tuple(error.absolute_path)
    schema_path = list(error.absolute_schema_path)
    instance: Any = error.instance
    kind = error.validator
    value: Any = error.validator_value

    if kind == "required":
        missing = [name for name in value if name not in instance]
        return [
            SchemaProblem(
                (*path, name),
                f"expected {_describe(_property_schema(schema_path, name))}"
                f" (required{_condition(schema_path)}), found nothing: the field is missing",
                path,
            )
            for name in missing
        ]
    if kind == "maximum" and value == MAX_INTEGER:
        return [
            SchemaProblem(
                path,
                f"expected an integer <= {MAX_INTEGER} (every integer of a scenario is),"
                f" found {quote(instance, _expected(error.schema))}",
            )
        ]
    if kind == "additionalProperties":
        known = list(_resolve(error.schema).get("properties", {}))
        problems = []
        for name in instance:
            if name in known:
                continue
            guess = difflib.get_close_matches(str(name), known, n=1)
            hint = f" (did you mean {guess[0]}?)" if guess else ""
            problems.append(
                SchemaProblem(
                    (*path, name),
                    f"expected one of the fields {_either(known)}, found the unknown field"
                    f" {name}{hint}",
                )
            )
        return problems
    if kind == "not" and isinstance(value, dict) and set(value) == {"required"}:
        return [
            SchemaProblem(
                (*path, name),
                f"expected no {name} field{_condition(schema_path)}, found {quote(instance[name])}",
            )
            for name in value["required"]
            if name in instance
        ]
    if kind in ("oneOf", "anyOf"):
        branches = [_resolve(b) for b in value]
        if all(isinstance(b, dict) and set(b) == {"required"} for b in branches):
            names = [name for b in branches for name in b["required"]]
            either = " or ".join(names)
            present = [name for name in names if name in instance]
            if len(present) > 1:
                return [
                    SchemaProblem(
                        (*path, present[1]),
                        f"expected exactly one of {either}, found both {' and '.join(present)}",
                    )
                ]
            return [
                SchemaProblem(
                    path,
                    f"expected exactly one of {either}, found neither",
                    path,
                )
            ]
        fitting = [i for i, b in enumerate(branches) if _type_fits(b, instance)]
        if len(fitting) == 1:
            inner = [c for c in error.context if c.relative_schema_path[0] == fitting[0]]
            if inner:
                return [p for c in inner for p in _translate(c)]
    return [
        SchemaProblem(
            path,
            f"expected {_describe(error.schema)}, found {quote(instance, _expected(error.schema))}",
        )
    ]


def _either(names: Sequence[str]) -> str:
    """``["a", "b", "c"]`` -> ``"a, b or c"``."""
    return ", ".join(names[:-1]) + " or " + names[-1] if len(names) > 1 else "".join(names)


def _type_fits(schema: Any, instance: object) -> bool:
    if not isinstance(schema, dict) or "type" not in schema:
        return True
    types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
    return any(_validator().is_type(instance, t) for t in types)


def _describe(schema: Any) -> str:
    """What ``schema`` accepts, in words: "an integer >= 1", "a list of 1 to 8 robot entries"."""
    schema = _resolve(schema)
    if not isinstance(schema, dict):
        return "a value"
    for combinator in ("oneOf", "anyOf"):
        if combinator in schema:
            return " or ".join(_describe(b) for b in schema[combinator])
    if "enum" in schema:
        return " or ".join(str(v) for v in schema["enum"])
    if "const" in schema:
        return str(schema["const"])
    types = schema.get("type")
    if isinstance(types, list):
        return " or ".join(_describe({**schema, "type": t}) for t in types)
    if types in ("integer", "number"):
        noun = "an integer" if types == "integer" else "a number"
        low, high = schema.get("minimum"), schema.get("maximum")
        if high == MAX_INTEGER:
            high = None  # every integer's cap, said only to a value above it (_translate)
        if low is not None and high is not None:
            return f"{noun} between {low} and {high}"
        if "exclusiveMinimum" in schema:
            return f"{noun} > {schema['exclusiveMinimum']}"
        if low is not None:
            return f"{noun} >= {low}"
        if high is not None:
            return f"{noun} <= {high}"
        return noun
    if types == "string":
        words = _PATTERN_WORDS.get(schema.get("pattern", ""))
        return f"a non-empty string {words}" if words else "a string"
    if types == "null":
        return "null"
    if types == "boolean":
        return "true or false"
    if types == "object":
        title = schema.get("title")
        return f"a mapping of {title} fields" if title else "a mapping"
    if types == "array":
        low, high = schema.get("minItems"), schema.get("maxItems")
        if "prefixItems" in schema:
            items = [_describe(s) for s in schema["prefixItems"]]
            if len(set(items)) == 1 and low == high == len(items) == 2:
                return f"a list of two {_plural(items[0])}"
            return f"a list of {len(items)} items: " + ", then ".join(items)
        title = _resolve(schema.get("items", {})).get("title")
        what = f"{title} entries" if title else "items"
        if low is not None and high is not None:
            return f"a list of {low} to {high} {what}"
        if low is not None:
            return f"a list of at least {low} {what}"
        return f"a list of {what}"
    return "a value"


def _plural(description: str) -> str:
    for one, many in (("an integer", "integers"), ("a number", "numbers")):
        if description.startswith(one):
            return many + description[len(one) :]
    return description


def _expected(schema: Any) -> str | None:
    """The type ``schema`` accepts, for :func:`quote`'s hint; None for none or several."""
    schema = _resolve(schema)
    kind = schema.get("type") if isinstance(schema, dict) else None
    return kind if isinstance(kind, str) else None
