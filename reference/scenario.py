"""The scenario: a frozen, validated description of one mission (spec/scenario-format.md).

A scenario is to this project what a TLC ``.cfg`` is to a TLA+ spec: the constants the model
is run with. :func:`load_scenario` (a file) and :func:`parse_scenario` (a string) read YAML,
check it against the JSON Schema ``spec/scenario.schema.json`` (a symlink to the package data
file ``reference/scenario.schema.json``, see :func:`scenario_schema`) and then against the
semantic rules of spec/scenario-format.md section 3. Every failure is a :class:`ScenarioError`
whose one-line message names the file, the line, the field, what was expected and what was
found (section 4).
"""

from __future__ import annotations

import copy
import difflib
import functools
import importlib.resources
import json
import os
import re
import stat
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, BinaryIO

import jsonschema
import jsonschema.validators
import yaml
from jsonschema.exceptions import ValidationError

from reference.errors import ScenarioError, quote

HEAVY, FAULT = 0, 1
REQUEST_TYPES = ("heavy", "fault")


@dataclass(frozen=True)
class Params:
    """The constants of equation (1) for one robot (spec/motivation.md section 2)."""

    theta: int = 6
    delta_fast: int = 2
    delta_slow: int = 1
    tau: int = 8
    phi: int = 6
    psi: int = 4
    lam: int = 60
    broadcast_period: int = 2
    request_period: int = 2
    reset_period: int = 6
    help_interval: int = 4
    help_value: int = 1
    type_weight: tuple[int, int] = (1, 2)


@dataclass(frozen=True)
class Robot:
    """One robot (spec/scenario-format.md section 2.3); ``params`` are already merged (2.2)."""

    name: str
    strength: int
    speed: int = 1
    efficiency: int = 1
    params: Params = field(default_factory=Params)


@dataclass(frozen=True)
class Box:
    """One box, that is, one task (spec/scenario-format.md section 2.4)."""

    name: str
    weight: int
    distance: int
    search: tuple[int, int] = (1, 1)
    priority: int = 0
    criticality: int = 1


@dataclass(frozen=True)
class Channel:
    """The broadcast channel (spec/scenario-format.md section 2.5)."""

    delay_min: int = 0
    delay_max: int = 0
    loss_budget: int = 0


@dataclass(frozen=True)
class Fault:
    """A fault the environment may inject once, at a tick in ``window`` (inclusive).

    ``window[1] is None`` means no upper end. ``forced`` faults (written ``at: T``) happen
    exactly at tick T; the others may happen at any tick of their window, or never.
    """

    robot: int
    kind: str  # "partial" or "crash"
    strength: int  # the strength left after a partial fault; 0 for a crash
    window: tuple[int, int | None]
    forced: bool


@dataclass(frozen=True)
class Simulation:
    """How ``simulate`` resolves the environment's choices (spec/simulation.md)."""

    ticks: int = 300
    loss_probability: float = 0.1


@dataclass(frozen=True)
class Scenario:
    """One mission; ``source`` is the file it was loaded from (spec/scenario-format.md)."""

    name: str
    robots: tuple[Robot, ...]
    boxes: tuple[Box, ...]
    channel: Channel = Channel()
    faults: tuple[Fault, ...] = ()
    simulation: Simulation = Simulation()
    description: str = ""
    source: str = "<memory>"
    mutant: str = ""  # a named variant of the rules (reference.model.MUTANTS); "" is the model

    # Cached: the model reads them a few times per robot per tick.
    @functools.cached_property
    def n(self) -> int:
        return len(self.robots)

    @functools.cached_property
    def m(self) -> int:
        return len(self.boxes)


# ---------------------------------------------------------------------------------------------
# Loading (spec/scenario-format.md). Three stages, each of which stops at its first problem in
# document order: YAML (syntax, duplicate keys, non-text keys), the JSON Schema
# (reference/scenario.schema.json), the semantic rules (spec/scenario-format.md section 3).
# ---------------------------------------------------------------------------------------------

FieldPath = tuple[str | int, ...]

_SCHEMA_FILE = "scenario.schema.json"
# A document may use anchors and aliases, but may not expand to more values than this; an alias
# "bomb" would otherwise make validation (and the validator's own messages) exponential.
MAX_VALUES = 100_000

_PARAM_FIELDS = {
    "theta": "theta",
    "delta_fast": "delta_fast",
    "delta_slow": "delta_slow",
    "tau": "tau",
    "phi": "phi",
    "psi": "psi",
    "lambda": "lam",
    "broadcast_period": "broadcast_period",
    "request_period": "request_period",
    "reset_period": "reset_period",
    "help_interval": "help_interval",
    "help_value": "help_value",
}
_PATTERN_WORDS = {
    "^[a-z0-9-]+$": "made of lowercase letters, digits and '-'",
    "^[A-Za-z0-9_-]+$": "made of letters, digits, '_' and '-'",
}
_YAML_TAG = "tag:yaml.org,2002:"
MAX_INTEGER = 10**9
"""The largest integer a scenario may hold (spec/scenario-format.md section 2): far above any
meaningful tick count, distance or strength, and small enough for every integer of a state
to fit the explorer's 64-bit keys whatever the arithmetic on it."""
MAX_SCENARIO_BYTES = 1 << 20
"""A scenario file larger than this is refused unread (spec/scenario-format.md section 4.1)."""


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read, validate and return the scenario in the YAML file at ``path``.

    Raises :class:`ScenarioError` (spec/scenario-format.md section 4) for a file that cannot be
    read, is not UTF-8, is not YAML, or breaks the schema or a semantic rule.
    """
    source = os.fspath(path)
    raw = read_input(source, "the scenario", ScenarioError, MAX_SCENARIO_BYTES)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(
            f"{source}:{line}: expected UTF-8 text, found the byte 0x{raw[exc.start]:02x}"
            f" (offset {exc.start}), which is not UTF-8"
        ) from None
    return parse_scenario(text, source)


def read_input(
    path: str | os.PathLike[str], what: str, error: type[ValueError], limit: int
) -> bytes:
    """The bytes of an input file, or ``error`` saying in one line why they cannot be read.

    At most ``limit`` bytes are read: a larger file (or an endless one, ``/dev/zero``) is
    refused before it fills the memory."""
    name = os.fspath(path)
    with open_input(name, what, error, limit) as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(cannot_read(name, what, exc)) from None
    if len(data) > limit:
        raise error(too_large(name, what, limit))
    return data


def open_input(
    path: str | os.PathLike[str], what: str, error: type[ValueError], limit: int
) -> BinaryIO:
    """An input file opened for reading in binary, or ``error`` saying why it cannot be.

    A regular file larger than ``limit`` bytes is refused at once, so a reader that goes
    line by line refuses it before reading a line, as :func:`read_input` does; one of unknown
    size (a pipe, a device) is the reader's to count (:func:`too_large`)."""
    name = os.fspath(path)
    try:
        f = open(name, "rb")  # noqa: SIM115 - the caller closes it, the with block is theirs
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the name
        raise error(cannot_read(name, what, exc)) from None
    try:
        info = os.fstat(f.fileno())
    except OSError as exc:
        f.close()
        raise error(cannot_read(name, what, exc)) from None
    if stat.S_ISREG(info.st_mode) and info.st_size > limit:
        f.close()
        raise error(too_large(name, what, limit))
    return f


def cannot_read(name: str, what: str, exc: OSError | ValueError) -> str:
    """Why the input file ``name`` cannot be opened or read, in one line."""
    if not name:
        return f"'': cannot read {what}: expected a file name, found an empty one"
    if isinstance(exc, FileNotFoundError):
        return f"{name}: cannot read {what}: no such file"
    if isinstance(exc, IsADirectoryError):
        return f"{name}: cannot read {what}: it is a directory"
    if isinstance(exc, OSError):
        return f"{name}: cannot read {what}: {exc.strerror or exc}"
    return f"{name!r}: cannot read {what}: {exc}"


def too_large(name: str, what: str, limit: int) -> str:
    """The refusal of an input file larger than ``limit`` bytes."""
    return f"{name}: cannot read {what}: expected at most {size_text(limit)}, found more"


def size_text(limit: int) -> str:
    """A byte count as messages give it: in MiB when it is one or more."""
    return f"{limit >> 20} MiB" if limit >= 1 << 20 else f"{limit} bytes"


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Validate the YAML ``text`` of a scenario and return it; ``source`` names it in errors.

    ``source`` also becomes :attr:`Scenario.source`.
    """
    data, lines = _read_yaml(text, source)
    if data is None:
        raise ScenarioError(
            f"{source}:1: expected a scenario (a mapping with name, robots and boxes),"
            " found an empty document"
        )
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{source}:{lines.line(())}: expected a mapping at the top level (name, robots,"
            f" boxes, ...), found {quote(data)}"
        )
    _raise_first(source, _schema_problems(data, lines))
    scenario = _build(data, source)
    _raise_first(source, _semantic_problems(scenario, data, lines))
    return scenario


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario (a copy of reference/scenario.schema.json)."""
    return copy.deepcopy(_schema())


# --- problems -------------------------------------------------------------------------------


@dataclass(frozen=True, order=True)
class _Problem:
    """One thing wrong with a scenario. Problems sort in document order: by ``order`` (the line,
    except that a missing field sorts at the end of its mapping, after the fields that are there,
    one of which may be the misspelt missing one), then by field path."""

    order: int
    key: tuple[tuple[int, int | str], ...]
    text: str
    line: int = field(compare=False)
    path: FieldPath = field(compare=False)

    @staticmethod
    def at(line: int, path: FieldPath, text: str, order: int | None = None) -> _Problem:
        key = tuple((0, p) if isinstance(p, int) else (1, p) for p in path)
        return _Problem(line if order is None else order, key, text, line, path)


def _raise_first(source: str, problems: Iterable[_Problem]) -> None:
    first = min(problems, default=None)
    if first is not None:
        raise ScenarioError(f"{source}:{first.line}: {_format_path(first.path)}: {first.text}")


def _format_path(path: Sequence[str | int]) -> str:
    """``("robots", 1, "strength")`` -> ``"robots[1].strength"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", part):
            out += f".{part}" if out else part
        else:
            out += f"[{part!r}]"
    return out or "(top level)"


# --- stage 1: YAML ------------------------------------------------------------------------------


class _Lines:
    """Field path -> the 1-based line of its key (mapping entries) or item (list entries)."""

    def __init__(self) -> None:
        self.of: dict[FieldPath, int] = {(): 1}
        self.ends: dict[FieldPath, int] = {}
        self.problems: list[_Problem] = []

    def line(self, path: FieldPath) -> int:
        """The line of ``path``, or of its nearest ancestor that is in the document."""
        while path not in self.of:
            path = path[:-1]
        return self.of[path]

    def end(self, path: FieldPath) -> int:
        """The last line of the mapping or list at ``path`` (for sorting missing fields)."""
        return max(self.ends.get(path, 0), self.line(path))

    def index(self, node: yaml.Node, path: FieldPath) -> None:
        end = node.end_mark
        self.ends[path] = end.line + (1 if end.column > 0 else 0)
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for key_node, value_node in node.value:
                line = key_node.start_mark.line + 1
                if key_node.tag == _YAML_TAG + "merge":
                    continue  # "<<": merged keys are located at their parent
                is_text = (
                    isinstance(key_node, yaml.ScalarNode) and key_node.tag == _YAML_TAG + "str"
                )
                if not is_text:
                    found = _key_found(key_node)
                    self.problems.append(
                        _Problem.at(line, path, f"expected a field name, found {found}")
                    )
                    continue
                key = str(key_node.value)
                if key in seen:
                    self.problems.append(
                        _Problem.at(
                            line,
                            (*path, key),
                            f"expected each field once per mapping, found {key} again"
                            f" (first on line {seen[key]})",
                        )
                    )
                    continue
                seen[key] = line
                self.of[(*path, key)] = line
                self.index(value_node, (*path, key))
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self.of[(*path, i)] = item.start_mark.line + 1
                self.index(item, (*path, i))


def _key_found(node: yaml.Node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "a mapping used as a key"
    if isinstance(node, yaml.SequenceNode):
        return "a list used as a key"
    kind = str(node.tag).removeprefix(_YAML_TAG)
    if kind == "null":
        return "an empty key"
    if kind == "bool":
        return f"the boolean {node.value} used as a key (quote it to mean text)"
    words = {"int": "the integer", "float": "the number", "timestamp": "the date"}
    return f"{words.get(kind, 'a ' + kind + ' value')} {node.value} used as a key (quote it)"


def _expanded_size(root: yaml.Node) -> int | None:
    """How many values ``root`` stands for once aliases are expanded; None if it contains itself."""
    memo: dict[int, int] = {}
    active: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in memo:
            return memo[key]
        if key in active:
            raise _Recursive
        active.add(key)
        total = 1
        if isinstance(node, yaml.MappingNode):
            total += sum(size(k) + size(v) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            total += sum(size(item) for item in node.value)
        active.discard(key)
        memo[key] = total = min(total, MAX_VALUES + 1)
        return total

    try:
        return size(root)
    except _Recursive:
        return None


class _Recursive(Exception):
    pass


def _read_yaml(text: str, source: str) -> tuple[Any, _Lines]:
    lines = _Lines()
    try:
        loader = yaml.SafeLoader(text)
    except yaml.reader.ReaderError as exc:
        raise ScenarioError(_reader_message(exc, text, source)) from None
    try:
        try:
            node = loader.get_single_node()
            if node is None:
                return None, lines
            size = _expanded_size(node)
            if size is None:
                raise ScenarioError(
                    f"{source}:{node.start_mark.line + 1}: YAML error: an alias refers to a value"
                    " that contains it (a recursive structure)"
                )
            if size > MAX_VALUES:
                raise ScenarioError(
                    f"{source}:{node.start_mark.line + 1}: YAML error: the document expands to"
                    f" more than {MAX_VALUES} values once aliases are expanded"
                )
            lines.of[()] = node.start_mark.line + 1
            lines.index(node, ())
            data = loader.construct_document(node)
        except yaml.MarkedYAMLError as exc:
            raise ScenarioError(_yaml_message(exc, source)) from None
        except yaml.reader.ReaderError as exc:
            raise ScenarioError(_reader_message(exc, text, source)) from None
        except yaml.YAMLError as exc:
            raise ScenarioError(f"{source}:1: YAML syntax error: {exc}") from None
        except RecursionError:
            message = f"{source}:1: YAML error: the document is nested too deeply"
            raise ScenarioError(message) from None
    finally:
        loader.dispose()
    _raise_first(source, lines.problems)
    return data, lines


def _reader_message(exc: yaml.reader.ReaderError, text: str, source: str) -> str:
    line = text.count("\n", 0, exc.position) + 1
    return (
        f"{source}:{line}: YAML syntax error: unacceptable character #x{exc.character:04x}"
        f" ({exc.reason})"
    )


def _yaml_message(exc: yaml.MarkedYAMLError, source: str) -> str:
    mark = exc.problem_mark or exc.context_mark
    line = mark.line + 1 if mark is not None else 1
    problem = exc.problem or "malformed YAML"
    constructing = isinstance(exc, yaml.constructor.ConstructorError)
    kind = "YAML error" if constructing else "YAML syntax error"
    if exc.context:
        where = ""
        if exc.context_mark is not None and exc.context_mark.line + 1 != line:
            where = f" (line {exc.context_mark.line + 1})"
        problem = f"{exc.context}{where}, {problem}"
    return f"{source}:{line}: {kind}: {problem}"


# --- stage 2: the schema --------------------------------------------------------------------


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


def _schema_problems(data: Mapping[str, Any], lines: _Lines) -> list[_Problem]:
    problems: list[_Problem] = []
    for error in _validator().iter_errors(data):
        problems.extend(_translate(error, lines))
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


def _translate(error: ValidationError, lines: _Lines) -> list[_Problem]:
    path: FieldPath = tuple(error.absolute_path)
    schema_path = list(error.absolute_schema_path)
    instance: Any = error.instance
    kind = error.validator
    value: Any = error.validator_value

    if kind == "required":
        missing = [name for name in value if name not in instance]
        return [
            _Problem.at(
                lines.line(path),
                (*path, name),
                f"expected {_describe(_property_schema(schema_path, name))}"
                f" (required{_condition(schema_path)}), found nothing: the field is missing",
                order=lines.end(path),
            )
            for name in missing
        ]
    if kind == "maximum" and value == MAX_INTEGER:
        return [
            _Problem.at(
                lines.line(path),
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
                _Problem.at(
                    lines.line((*path, name)),
                    (*path, name),
                    f"expected one of the fields {_either(known)}, found the unknown field"
                    f" {name}{hint}",
                )
            )
        return problems
    if kind == "not" and isinstance(value, dict) and set(value) == {"required"}:
        return [
            _Problem.at(
                lines.line((*path, name)),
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
                    _Problem.at(
                        lines.line((*path, present[1])),
                        (*path, present[1]),
                        f"expected exactly one of {either}, found both {' and '.join(present)}",
                    )
                ]
            return [
                _Problem.at(
                    lines.line(path),
                    path,
                    f"expected exactly one of {either}, found neither",
                    order=lines.end(path),
                )
            ]
        fitting = [i for i, b in enumerate(branches) if _type_fits(b, instance)]
        if len(fitting) == 1:
            inner = [c for c in error.context if c.relative_schema_path[0] == fitting[0]]
            if inner:
                return [p for c in inner for p in _translate(c, lines)]
    return [
        _Problem.at(
            lines.line(path),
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


# --- building the dataclasses ---------------------------------------------------------------


def _params(base: Params, raw: Mapping[str, Any]) -> Params:
    changes: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "type_weight":
            heavy, fault = base.type_weight
            changes["type_weight"] = (value.get("heavy", heavy), value.get("fault", fault))
        else:
            changes[_PARAM_FIELDS[key]] = value
    return replace(base, **changes)


def _pair(value: int | list[int] | None, default: tuple[int, int]) -> tuple[int, int]:
    if value is None:
        return default
    if isinstance(value, int):
        return (value, value)
    return (value[0], value[1])


def _build(data: Mapping[str, Any], source: str) -> Scenario:
    """The dataclasses of a scenario that passed the schema (the semantic rules come after)."""
    team = _params(Params(), data.get("params", {}))
    robots = tuple(
        Robot(
            name=r["id"],
            strength=r["strength"],
            speed=r.get("speed", 1),
            efficiency=r.get("efficiency", 1),
            params=_params(team, r.get("params", {})),
        )
        for r in data["robots"]
    )
    boxes = tuple(
        Box(
            name=b["id"],
            weight=b["weight"],
            distance=b["distance"],
            search=_pair(b.get("search"), (1, 1)),
            priority=b.get("priority", 0),
            criticality=b.get("criticality", 1),
        )
        for b in data["boxes"]
    )
    raw_channel = data.get("channel", {})
    delay = _pair(raw_channel.get("delay"), (0, 0))
    channel = Channel(delay[0], delay[1], raw_channel.get("loss_budget", 0))
    index = {r.name: i for i, r in reversed(list(enumerate(robots)))}
    faults = []
    for f in data.get("faults", []):
        if "at" in f:
            window: tuple[int, int | None] = (f["at"], f["at"])
        else:
            window = (f["window"][0], f["window"][1])
        faults.append(
            Fault(
                robot=index.get(f["robot"], -1),  # -1: unknown, reported by the semantic rules
                kind=f["kind"],
                strength=f.get("strength", 0) if f["kind"] == "partial" else 0,
                window=window,
                forced="at" in f,
            )
        )
    raw_sim = data.get("simulation", {})
    simulation = Simulation(
        ticks=raw_sim.get("ticks", Simulation.ticks),
        loss_probability=float(raw_sim.get("loss_probability", Simulation.loss_probability)),
    )
    return Scenario(
        name=data["name"],
        robots=robots,
        boxes=boxes,
        channel=channel,
        faults=tuple(faults),
        simulation=simulation,
        description=data.get("description", ""),
        source=source,
    )


# --- stage 3: semantic rules (spec/scenario-format.md section 3) ----------------------------


def _blame(
    i: int, own: Mapping[str, Any], team: Mapping[str, Any], keys: Sequence[str]
) -> tuple[FieldPath, str]:
    """The first of ``keys`` robot ``i`` sets, else the first the team sets, else ``keys[0]``."""
    for key in keys:
        if key in own:
            return ("robots", i, "params", key), key
    for key in keys:
        if key in team:
            return ("params", key), key
    return ("params", keys[0]), keys[0]


def _semantic_problems(sc: Scenario, data: Mapping[str, Any], lines: _Lines) -> list[_Problem]:
    problems: list[_Problem] = []

    def add(path: FieldPath, text: str) -> None:
        problems.append(_Problem.at(lines.line(path), path, text))

    team_raw: Mapping[str, Any] = data.get("params", {})

    # 3.1 ids are unique.
    for block, noun, names in (
        ("robots", "robot", [r.name for r in sc.robots]),
        ("boxes", "box", [b.name for b in sc.boxes]),
    ):
        first: dict[str, int] = {}
        for i, name in enumerate(names):
            if name in first:
                j = first[name]
                add(
                    (block, i, "id"),
                    f"expected a unique {noun} id, found {name!r} again"
                    f" (first at {block}[{j}].id, line {lines.line((block, j, 'id'))})",
                )
            else:
                first[name] = i

    # 3.2 - 3.5 relations between the params, on each robot's merged params.
    d_max = sc.channel.delay_max
    for i, robot in enumerate(sc.robots):
        own: Mapping[str, Any] = data["robots"][i].get("params", {})
        p = robot.params

        def default(path: FieldPath) -> str:
            return "" if path in lines.of else " (the default)"

        # 3.2 tau outlasts the longest silence of a live teammate.
        need = max(p.broadcast_period, p.request_period) + d_max + 1
        if p.tau < need:
            if "tau" in own or "broadcast_period" in own or "request_period" in own:
                path: FieldPath = ("robots", i, "params", "tau")
            else:
                path = ("params", "tau")
            add(
                path,
                f"expected an integer >= {need} for robot {robot.name}"
                f" (tau >= max(broadcast_period, request_period) + delay max + 1"
                f" = max({p.broadcast_period}, {p.request_period}) + {d_max} + 1;"
                f" otherwise a live teammate would be presumed stopped),"
                f" found {p.tau}{default(path)}",
            )

        for low, high, why in (
            ("psi", "lambda", "a robot yields (psi) before it gives up (lambda)"),
            ("delta_slow", "delta_fast", "Parker assumes the fast rate is faster"),
            (
                "request_period",
                "help_interval",
                "a re-broadcast request must keep Help_Request positive",
            ),
        ):
            low_value = getattr(p, _PARAM_FIELDS[low])
            high_value = getattr(p, _PARAM_FIELDS[high])
            if low_value <= high_value:
                continue
            # Blame the primary key of the rule (psi, delta_slow, help_interval) unless only the
            # other one is set where the robot's value comes from.
            primary, other = (high, low) if low == "request_period" else (low, high)
            path, key = _blame(i, own, team_raw, (primary, other))
            suffix = f" for robot {robot.name}" if path[0] == "robots" else ""
            if key == low:
                expected = f"an integer <= {high} ({high_value}){suffix}"
                found = low_value
            else:
                expected = f"an integer >= {low} ({low_value}){suffix}"
                found = high_value
            add(path, f"expected {expected}: {why}, found {found}{default(path)}")

    # 3.6 every box can be moved, by one robot (light) or two (heavy).
    strongest = sorted(sc.robots, key=lambda r: -r.strength)
    for j, box in enumerate(sc.boxes):
        if box.weight <= strongest[0].strength:
            continue
        if len(strongest) == 1:
            add(
                ("boxes", j, "weight"),
                f"expected a weight <= {strongest[0].strength}, the strength of"
                f" {strongest[0].name} (a heavy box needs two robots; the team has one),"
                f" found {box.weight}",
            )
            continue
        a, b = strongest[0], strongest[1]
        if box.weight > a.strength + b.strength:
            add(
                ("boxes", j, "weight"),
                f"expected a weight <= {a.strength + b.strength}, what the two strongest robots"
                f" push together ({a.name} {a.strength} + {b.name} {b.strength}; at most two"
                f" robots share a box), found {box.weight}",
            )

    # 3.7 ranges are ordered.
    def ordered(path: FieldPath, low: int, high: int | None, names: tuple[str, str]) -> None:
        if high is not None and low > high:
            a, b = names
            add(path, f"expected [{a}, {b}] with {a} <= {b}, found [{low}, {high}]")

    for j, box in enumerate(sc.boxes):
        ordered(("boxes", j, "search"), box.search[0], box.search[1], ("lo", "hi"))
    ordered(("channel", "delay"), sc.channel.delay_min, sc.channel.delay_max, ("d_min", "d_max"))
    if not 0.0 <= sc.simulation.loss_probability <= 1.0:  # only nan gets past the schema
        add(
            ("simulation", "loss_probability"),
            f"expected a number between 0 and 1, found {quote(sc.simulation.loss_probability)}",
        )

    # 3.8 faults name robots of the team, leave a partial robot weaker, crash a robot once.
    crashed: dict[int, int] = {}
    known = ", ".join(r.name for r in sc.robots)
    for k, fault in enumerate(sc.faults):
        if not fault.forced:
            ordered(("faults", k, "window"), fault.window[0], fault.window[1], ("lo", "hi"))
        if fault.robot < 0:
            add(
                ("faults", k, "robot"),
                f"expected a robot id (known: {known}), found unknown robot id"
                f" {data['faults'][k]['robot']!r}",
            )
            continue
        robot = sc.robots[fault.robot]
        if fault.kind == "partial" and fault.strength >= robot.strength:
            add(
                ("faults", k, "strength"),
                f"expected an integer < {robot.strength}, the strength of {robot.name}"
                f" (a partial fault leaves the robot weaker), found {fault.strength}",
            )
        if fault.kind == "crash":
            if fault.robot in crashed:
                j = crashed[fault.robot]
                add(
                    ("faults", k, "kind"),
                    f"expected at most one crash of robot {robot.name}, found a second crash"
                    f" (the first is faults[{j}], line {lines.line(('faults', j))})",
                )
            else:
                crashed[fault.robot] = k
    return problems
