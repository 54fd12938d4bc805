"""Reading a scenario from its YAML file (spec/scenario-format.md).

:func:`load_scenario` (a file) and :func:`parse_scenario` (a string) read YAML, check it
against the JSON Schema (:mod:`reference.scenario_schema`) and then against the semantic rules
of spec/scenario-format.md section 3 (:func:`reference.scenario.problems`). Every failure is a
:class:`ScenarioError` whose one-line message names the file, the line, the field, what was
expected and what was found (section 4).

Three stages, each of which stops at its first problem in document order: YAML (syntax,
duplicate keys, non-text keys), the schema, the semantic rules.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import yaml

from reference.errors import ScenarioError, quote
from reference.io import read_input
from reference.scenario import (
    PARAM_FIELDS,
    Box,
    Channel,
    Fault,
    FieldPath,
    Params,
    Robot,
    Scenario,
    Simulation,
    Written,
    field_name,
    problems,
)
from reference.scenario_schema import schema_problems

# A document may use anchors and aliases, but may not expand to more values than this; an alias
# "bomb" would otherwise make validation (and the validator's own messages) exponential.
MAX_VALUES = 100_000
_YAML_TAG = "tag:yaml.org,2002:"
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
    _raise_first(source, (_located(lines, *p) for p in schema_problems(data)))
    scenario = _build(data, source)
    _raise_first(source, (_located(lines, *p) for p in problems(scenario, _Document(data, lines))))
    return scenario


def with_params(text: str, values: Mapping[str, object], source: str = "<string>") -> str:
    """The YAML text of the scenario ``text`` with each parameter of ``values`` (named as a file
    names it, a key of ``PARAM_FIELDS``) set for the whole team: in the team's ``params``, and
    taken out of every robot's own, so every robot has the value (spec/sweep.md section 2).
    The text returned is not validated: :func:`parse_scenario` says what is wrong with it."""
    data, _ = _read_yaml(text, source)
    if isinstance(data, dict):
        robots = data.get("robots")
        for robot in robots if isinstance(robots, list) else []:
            own = robot.get("params") if isinstance(robot, dict) else None
            if isinstance(own, dict):  # emptied first: it may be the team's, by an alias
                for name in values:
                    own.pop(name, None)
        team = data.setdefault("params", {})
        if isinstance(team, dict):
            team.update(values)
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


# --- problems, in document order -----------------------------------------------------------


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


def _located(
    lines: _Lines, path: FieldPath, text: str, missing_from: FieldPath | None = None
) -> _Problem:
    """A problem of the schema or the rules on the line of its field (or of the nearest
    enclosing one that is written); a missing field's at the end of its mapping."""
    order = None if missing_from is None else lines.end(missing_from)
    return _Problem.at(lines.line(path), path, text, order)


def _raise_first(source: str, problems: Iterable[_Problem]) -> None:
    first = min(problems, default=None)
    if first is not None:
        raise ScenarioError(f"{source}:{first.line}: {field_name(first.path)}: {first.text}")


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


# --- building the dataclasses ---------------------------------------------------------------


def _params(base: Params, raw: Mapping[str, Any]) -> Params:
    changes: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "type_weight":
            heavy, fault = base.type_weight
            changes["type_weight"] = (value.get("heavy", heavy), value.get("fault", fault))
        else:
            changes[PARAM_FIELDS[key]] = value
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


class _Document(Written):
    """How the file wrote the scenario, for the messages of the semantic rules."""

    def __init__(self, data: Mapping[str, Any], lines: _Lines) -> None:
        self.data = data
        self.lines = lines

    def sets(self, path: FieldPath) -> bool:
        # The document as read, so a value a "<<" merge brings counts as set where it lands.
        *where, key = path
        node: Any = self.data
        for part in where:  # the robots and their mappings are there: the schema holds
            node = node.get(part, {}) if isinstance(part, str) else node[part]
        return key in node

    def line(self, path: FieldPath) -> str:
        return f", line {self.lines.line(path)}"

    def default(self, path: FieldPath) -> str:
        return "" if path in self.lines.of else " (the default)"

    def fault_robot(self, k: int, fault: Fault) -> object:
        return self.data["faults"][k]["robot"]
