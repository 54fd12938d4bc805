"""Counterexamples as ITF traces: written by ``check``, confirmed by ``replay``.

A counterexample is a path of choice indices (``Lasso``). Writing it replays the indices
through the model and stores every state with its choice (spec/trace-format.md), plus, for a
lasso, ``loop`` and the choice that closes the loop. Replaying a trace reads it back, checks
that each recorded choice is one the environment had in the state before, and that ``step``
gives exactly the next recorded state.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any, NamedTuple

from model_check.engine import Lasso
from model_check.standard import ROOT
from reference.errors import InputError, Invalid, ScenarioError, quote
from reference.formats.itf import (
    choice_from_itf,
    choice_to_itf,
    expect_field,
    state_from_itf,
    state_to_itf,
    trace_text,
    trace_to_itf,
)
from reference.formats.kind import LOG, file_kind
from reference.formats.strict_json import strict_json
from reference.io import read_input, write_text
from reference.model import (
    MUTANTS,
    VARIANTS,
    Choice,
    Message,
    State,
    choices,
    initial,
    is_terminal,
    options,
    slot_name,
    step,
)
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario
from reference.simulate import Tick
from reference.timeline import timeline


def portable(scenario_file: str, trace: str | os.PathLike[str]) -> str:
    """How the trace at ``trace`` names ``scenario_file``: relative to the repository when
    inside it, so a trace written in one checkout is byte-identical to the one written in
    another; else relative to the trace's folder, so the two can move together and be
    replayed from any folder (spec/trace-format.md section 4)."""
    path = Path(scenario_file).resolve()
    if path.is_relative_to(ROOT):
        return path.relative_to(ROOT).as_posix()
    return Path(os.path.relpath(path, Path(os.path.realpath(trace)).parent)).as_posix()


def locate(scenario_file: str, trace: str) -> str | None:
    """The scenario file that the trace at ``trace`` names: as given when absolute, else
    relative to the trace's real folder (the one :func:`portable` names it from), then to
    the folder it is reached from, then to the repository; None if in none."""
    given = Path(scenario_file)
    folders = (Path(os.path.realpath(trace)).parent, Path(trace).parent, ROOT)
    places = [given] if given.is_absolute() else [folder / given for folder in folders]
    for place in places:
        try:
            if place.exists():
                return str(place)
        except OSError:  # a name the system cannot look up (too long): reading it says why
            return str(place)
    return None


class TraceError(InputError):
    """A trace file that cannot be read as a trace of this model (exit 2)."""


def trace_path(
    folder: Path, scenario: Scenario, prop: str, cell: str = "", simulated: bool = False
) -> Path:
    """Where a counterexample of ``prop`` goes; ``cell`` names a sweep's parameter values
    (``lambda=6,psi=4``, spec/sweep.md section 4); ``simulated``: one a random run found
    (``check --simulate``), named apart so that it never takes the place of the explorer's
    shortest one (spec/checking.md section 8)."""
    suffix = f".{scenario.rules_name}" if scenario.rules_name else ""
    at = f".{cell}" if cell else ""
    random = ".simulated" if simulated else ""
    return folder / f"{scenario.name}{at}.{prop}{suffix}{random}.itf.json"


def replay(scenario: Scenario, indices: list[int]) -> list[tuple[Choice, State]]:
    """The states along a path given as choice indices, from the initial state."""
    state = initial(scenario)
    path = []
    for k in indices:
        options = choices(scenario, state)
        if not 0 <= k < len(options):
            raise ValueError(f"choice index {k} out of range: {len(options)} choices")
        choice = options[k]
        state = step(scenario, state, choice)
        path.append((choice, state))
    return path


def write_counterexample(
    path: Path,
    scenario: Scenario,
    scenario_file: str,
    prop: str,
    lasso: Lasso,
    meta: dict[str, object] | None = None,
) -> tuple[list[State], list[Choice]]:
    """Write the counterexample (or another run of interest, said in ``meta``, fields added
    to the trace's ``#meta``) to ``path``; return its states and choices."""
    walked = replay(scenario, lasso.stem + lasso.cycle)
    loop_choice = None
    if lasso.cycle:
        loop_choice, _ = walked.pop()  # the last step leads back to states[loop]
    start = initial(scenario)
    trace = trace_to_itf(scenario, start, walked, source="help-alliance check", loop=lasso.loop)
    trace["#meta"].update(
        {
            "scenario-file": portable(scenario_file, path),
            "mutant": scenario.mutant,
            "property": prop,
            "choice-indices": lasso.stem + lasso.cycle,
            **(meta or {}),
        }
    )
    if loop_choice is not None:
        trace["#meta"]["loop-choice"] = choice_to_itf(loop_choice)
    write_text(path, trace_text(trace))
    states = [start] + [s for _, s in walked]
    steps = [c for c, _ in walked]
    return states, steps


def print_path(
    scenario: Scenario,
    states: list[State],
    steps: list[Choice],
    loop: int | None = None,
    start: int = 0,
    full: bool = False,
) -> list[str]:
    """The timeline of a path from tick ``start + 1`` (spec/checking.md section 5), with the
    factors of equation (1). Unless ``full``, only what changed: tick 0 and the last tick in
    whole, and in between the robots whose behaviour, phase, partner, strength or life
    changed, the boxes when one moved, every fault and message; quiet ticks fold into one
    line. A lasso ends with the step back to ``loop``."""
    lines: list[str] = []
    if start == 0:
        lines.extend(_initial_lines(scenario, states[0]))
    quiet: list[int] = []
    for t in range(start + 1, len(steps) + 1):
        choice, before = steps[t - 1], states[t - 1]
        record: list[tuple[int, Any]] = []
        sent: list[Message] = []
        after = step(scenario, before, choice, record, sent=sent)
        tick = Tick(t, choice, after, record, sent)
        if full or t == len(steps):
            lines.extend(_quiet_line(quiet) + timeline(scenario, before, tick))
            quiet = []
            continue
        changed = [i for i in range(scenario.n) if _changed(before, after, i)]
        moved = before.remaining != after.remaining
        if not (changed or moved or choice.faults or choice.deliver or choice.lose or sent):
            quiet.append(t)
            continue
        lines.extend(_quiet_line(quiet) + timeline(scenario, before, tick, changed, moved))
        quiet = []
    if loop is not None:
        lines.append(f"t={len(steps) + 1}  back to the state of t={loop}: the loop repeats")
    return lines


def _changed(before: State, after: State, i: int) -> bool:
    """Robot ``i`` changed in a way the compact timeline shows (motivation alone does not)."""
    b, a = before.robots[i], after.robots[i]
    return (
        (b.behaviour, b.phase, b.partner) != (a.behaviour, a.phase, a.partner)
        or before.alive[i] != after.alive[i]
        or before.strength[i] != after.strength[i]
    )


def _initial_lines(scenario: Scenario, s: State) -> list[str]:
    robots = ", ".join(
        f"{r.name} {slot_name(scenario, s.robots[i].behaviour)}"
        for i, r in enumerate(scenario.robots)
    )
    boxes = " ".join(f"{b.name}:{s.remaining[j]}" for j, b in enumerate(scenario.boxes))
    return ["t=0", f"  {robots}; boxes {boxes}"]


def _quiet_line(ticks: list[int]) -> list[str]:
    if not ticks:
        return []
    span = f"t={ticks[0]}" if len(ticks) == 1 else f"t={ticks[0]}..{ticks[-1]}"
    return [f"{span}  no behaviour, phase or box changes, no messages (motivation grows)"]


def load_trace(path: str, scenario_file: str | None) -> tuple[Scenario, dict[str, Any]]:
    """Read a trace and the scenario (and mutant) it names, or ``scenario_file``."""
    trace = read_trace(path)
    try:
        # An empty --scenario is a path that names no file, refused as such, not left out.
        source = scenario_file if scenario_file is not None else _meta_text(trace, "scenario-file")
        if source is None:
            raise Invalid(
                "#meta.scenario-file: expected the scenario of the trace (or give --scenario),"
                " found nothing: the field is missing"
            )
        mutant, variant = trace_rules(trace)
    except Invalid as e:
        raise TraceError(f"{path}: {e}") from None
    found = scenario_file if scenario_file is not None else locate(source, path)
    if found is None:
        if Path(source).is_absolute():
            raise TraceError(
                f"{path}: #meta.scenario-file: expected a scenario file (or give --scenario),"
                f" found {source!r}, which does not exist"
            )
        raise TraceError(
            f"{path}: #meta.scenario-file: expected a scenario file, relative to the trace's"
            f" folder or to the repository (or give --scenario), found {source!r}, in neither"
        )
    try:
        scenario = load_scenario(found)
    except ScenarioError as e:
        raise TraceError(f"{path}: its scenario does not load: {e}") from None
    return dataclasses.replace(scenario, mutant=mutant, variant=variant), trace


def trace_rules(trace: dict[str, Any]) -> tuple[str, str]:
    """The mutant ("" for none) and the variant a trace's ``#meta`` names (spec/trace-format.md
    section 1); :class:`Invalid` for a name that is neither, or for both at once."""
    mutant = _meta_text(trace, "mutant") or ""
    if mutant not in MUTANTS and mutant:
        raise Invalid(f"#meta.mutant: expected a known mutant, found {quote(mutant)}")
    variant = _meta_text(trace, "variant") or "help"
    if variant not in VARIANTS:
        known = ", ".join(VARIANTS)
        raise Invalid(f"#meta.variant: expected a variant ({known}), found {quote(variant)}")
    if mutant and variant != "help":
        raise Invalid(
            f"#meta.variant: expected help with #meta.mutant {mutant}, found {quote(variant)}"
        )
    return mutant, variant


MAX_TRACE_BYTES = 256 * 2**20
"""A trace is read whole; a larger file is refused before it fills the memory."""


def read_trace(path: str) -> dict[str, Any]:
    """Read an ITF trace file: a JSON object with a list of states (spec/trace-format.md 4)."""
    data = read_input(path, "the trace", TraceError, MAX_TRACE_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise TraceError(
            f"{path}: expected UTF-8 JSON, found the byte 0x{data[e.start]:02x}"
            f" (offset {e.start}), which is not UTF-8"
        ) from None
    try:
        trace = strict_json(text)
        if not isinstance(trace, dict):
            raise Invalid(f"(top level): expected an ITF trace (a mapping), found {quote(trace)}")
        if not isinstance(trace.get("states"), list):
            found = quote(trace["states"]) if "states" in trace else "nothing: the field is missing"
            raise Invalid(f"states: expected a list of states, found {found}")
        _meta(trace)
    except (json.JSONDecodeError, Invalid) as e:
        if file_kind(path) == LOG:  # the other format: say which command takes it
            raise TraceError(
                f"{path}: expected an ITF trace, found an event log: help-alliance conform"
                f" SCENARIO {path} judges it"
            ) from None
        if isinstance(e, json.JSONDecodeError):
            raise TraceError(
                f"{path}:{e.lineno}: expected JSON: {e.msg} (column {e.colno})"
            ) from None
        raise TraceError(f"{path}: {e}") from None
    return trace


def _meta(value: dict[str, Any], where: str = "#meta") -> dict[str, Any]:
    """The ``#meta`` of the trace or of a state: optional, a mapping of anything."""
    meta = value.get("#meta", {})
    if not isinstance(meta, dict):
        raise Invalid(f"{where}: expected a mapping, found {quote(meta)}")
    return meta


def _meta_text(trace: dict[str, Any], key: str) -> str | None:
    meta = _meta(trace)
    if key not in meta:
        return None
    value = meta[key]
    if not isinstance(value, str) or "\0" in value:
        raise Invalid(f"#meta.{key}: expected a string with no NUL byte, found {quote(value)}")
    return value


@dataclasses.dataclass(frozen=True)
class Run:
    """The states and choices of a trace, as the model's values."""

    states: list[State]
    steps: list[Choice]
    loop: int | None = None
    back: Choice | None = None
    """The choice that leads from the last state back to ``states[loop]``."""


def read_run(scenario: Scenario, trace: dict[str, Any], path: str) -> Run:
    """The run recorded in ``trace`` (from :func:`read_trace`), or a ``TraceError`` naming the
    first value that is not one of ``scenario``'s (spec/trace-format.md section 4)."""
    try:
        return _run(scenario, trace)
    except Invalid as e:
        raise TraceError(f"{path}: {e}") from None


def _run(scenario: Scenario, trace: dict[str, Any]) -> Run:
    named = _meta_text(trace, "scenario")
    if named is not None and named != scenario.name:
        raise Invalid(
            f"#meta.scenario: the trace is of {named!r}, "
            f"but the scenario given is {scenario.name!r}"
        )
    records = trace["states"]
    if not records:
        raise Invalid("states: expected the initial state at least, found an empty list")
    run = Run([], [])
    for t, record in enumerate(records):
        where = f"states[{t}]"
        run.states.append(state_from_itf(scenario, record, where))
        if record["tick"] != t:
            raise Invalid(
                f"{where}.tick: expected {t}, the index of the state, found {record['tick']}"
            )
        meta = _meta(record, f"{where}.#meta")
        if t:
            choice = expect_field(meta, "choice", f"{where}.#meta")
            run.steps.append(choice_from_itf(choice, f"{where}.#meta.choice"))
    if "loop" not in trace:
        return run
    loop = trace["loop"]
    if not isinstance(loop, int) or isinstance(loop, bool) or not 0 <= loop < len(records):
        last = len(records) - 1
        raise Invalid(f"loop: expected a state index between 0 and {last}, found {quote(loop)}")
    back = choice_from_itf(expect_field(_meta(trace), "loop-choice", "#meta"), "#meta.loop-choice")
    return dataclasses.replace(run, loop=loop, back=back)


class Wrong(NamedTuple):
    """The first field of a trace that is not what the model has or allows there: its full
    path, what the model expected, what the trace has, and the words that name it (with
    the next few fields found wrong, for a state)."""

    field: str
    expected: str
    found: str
    text: str


@dataclasses.dataclass(frozen=True)
class Problem:
    """Where a trace leaves the model (spec/checking.md section 5), as ``confirm`` finds it."""

    step: int | None  # 0: the initial state; t: step t; None: the step that closes the loop
    context: str  # what is wrong there: "the model reaches another state 3"
    field: str  # the full field path of the first wrong field: "states[3].channel[0].age"
    expected: str  # what the model has or allows there
    found: str  # what the trace has
    detail: str  # the wrong fields in words, the first few of a state

    @property
    def message(self) -> str:
        """The one line ``replay`` prints after "diverges: "."""
        at = "" if self.step == 0 else "loop: " if self.step is None else f"step {self.step}: "
        return f"{at}{self.context}: {self.detail}"


def _problem(step: int | None, context: str, wrong: Wrong) -> Problem:
    return Problem(step, context, wrong.field, wrong.expected, wrong.found, wrong.text)


def confirm(scenario: Scenario, trace: dict[str, Any], path: str) -> list[Problem]:
    """Replay ``trace`` through the model; the problems found (empty: every step confirmed),
    the first one only: a trace that leaves the model is not followed further."""
    run = read_run(scenario, trace, path)
    states, records = run.states, trace["states"]
    start = initial(scenario)
    if states[0] != start:
        differ = _differences(scenario, start, records, 0)
        return [_problem(0, "state 0 is not the initial state of the scenario", differ)]
    for t, choice in enumerate(run.steps, 1):
        if choice not in choices(scenario, states[t - 1]):
            why = no_such_choice(scenario, states[t - 1], choice, f"states[{t}].#meta.choice")
            return [_problem(t, f"the environment has no such choice in state {t - 1}", why)]
        reached = step(scenario, states[t - 1], choice)
        if reached != states[t]:
            differ = _differences(scenario, reached, records, t)
            return [_problem(t, f"the model reaches another state {t}", differ)]
    if run.loop is not None and run.back is not None:
        if run.back not in choices(scenario, states[-1]):
            why = no_such_choice(scenario, states[-1], run.back, "#meta.loop-choice")
            return [_problem(None, "the environment has no such choice in the last state", why)]
        back = step(scenario, states[-1], run.back)
        if back != states[run.loop]:
            differ = _differences(scenario, back, records, run.loop)
            context = f"the last state does not lead back to state {run.loop}"
            return [_problem(None, context, differ)]
    return []


def _expected(field: str, expected: str, found: str) -> Wrong:
    return Wrong(field, expected, found, f"{field}: expected {expected}, found {found}")


def no_such_choice(scenario: Scenario, state: State, choice: Choice, where: str) -> Wrong:
    """Why ``choice``, at field path ``where``, is none of the choices of ``state``: the first
    item it gets wrong against ``options`` (spec/model.md section 4). ``choices`` decides;
    this only names the field."""
    if is_terminal(state):
        return _expected(where, "no choice", "one: the mission is over in that state")
    opts = options(scenario, state)
    for name in Choice._fields:
        picked = getattr(choice, name)
        for k in range(1, len(picked)):
            if picked[k] <= picked[k - 1]:
                return _expected(
                    f"{where}.{name}[{k}]",
                    "indices in increasing order without repeats",
                    f"{quote(picked[k], json=True)} after {quote(picked[k - 1], json=True)}",
                )
    faults = dict(opts.faults)
    found = dict(opts.found)
    deliverable = [x for x, _, _ in opts.copies]
    losable = [x for x, _, can_lose in opts.copies if can_lose]
    spent = "" if opts.losses_left else ": no loss is left in the budget"
    items = (
        ("faults", list(faults), "a fault that may fire in this tick", ""),
        ("found", list(found), "a robot whose search may end in this tick", ""),
        ("deliver", deliverable, "a copy in flight that may be delivered in this tick", ""),
        ("lose", losable, "a copy in flight that may be lost in this tick", spent),
    )
    for name, allowed, what, why_none in items:
        for k, x in enumerate(getattr(choice, name)):
            if x not in allowed:
                listed = f"one of {', '.join(map(str, allowed))}" if allowed else "there is none"
                return _expected(
                    f"{where}.{name}[{k}]", f"{what} ({listed}{why_none})", quote(x, json=True)
                )
    musts = (
        ("faults", faults, "fault {} in it (it is forced in this tick)"),
        ("found", found, "robot {} in it (its search must end in this tick)"),
    )
    for name, forced, what in musts:
        for x, must in forced.items():
            if must and x not in getattr(choice, name):
                return _expected(f"{where}.{name}", what.format(x), "it missing")
    for k, x in enumerate(choice.lose):
        if x in choice.deliver:
            return _expected(f"{where}.lose[{k}]", "a copy not delivered too", f"{x}, in deliver")
    if len(choice.lose) > opts.losses_left:
        return _expected(
            f"{where}.lose",
            f"at most {_count(opts.losses_left, 'copy', 'copies')} lost"
            " (what is left of the loss budget)",
            str(len(choice.lose)),
        )
    for x, can_hold, can_lose in opts.copies:
        if not can_hold and x not in choice.deliver and x not in choice.lose:
            fates = "delivered or lost" if can_lose else "delivered"
            return _expected(where, f"copy {x} {fates} (it is at its delay bound)", "it held")
    listed = _count(len(choices(scenario, state)), "choice", "choices")
    return _expected(where, f"a choice of that state ({listed} in all)", "another")


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


MAX_DIFFERENCES = 3
"""A divergence names this many differing fields at most, so its message stays one short line."""


def _differences(scenario: Scenario, model: State, records: list[Any], t: int) -> Wrong:
    """The first few fields of the recorded ``records[t]`` that differ from the model's state
    ``model``, each by its full field path in the trace (``states[t]....``) with both values:
    lists of equal length item by item, so one changed item is named alone."""
    found: list[Wrong] = []

    def walk(a: Any, b: Any, path: str) -> None:
        if len(found) >= MAX_DIFFERENCES:
            return
        if isinstance(a, dict) and isinstance(b, dict):
            for key in a:
                if key in ("doing", "phase_name", "#meta"):
                    continue  # labels for readers, not state
                walk(a[key], b.get(key), f"{path}.{key}")
        elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
            for k, (x, y) in enumerate(zip(a, b, strict=True)):
                walk(x, y, f"{path}[{k}]")
        elif isinstance(a, list) and isinstance(b, list):
            # Both lists whole would make a line of thousands of characters (a channel).
            had = _count(len(b), "item", "items")
            text = f"{path} has {had} in the trace, {len(a)} in the model"
            found.append(Wrong(path, _count(len(a), "item", "items"), had, text))
        elif a != b:
            text = (
                f"{path} is {quote(b, json=True)} in the trace, {quote(a, json=True)} in the model"
            )
            found.append(Wrong(path, quote(a, json=True), quote(b, json=True), text))

    walk(state_to_itf(scenario, model, t), records[t], f"states[{t}]")
    if not found:
        return Wrong(f"states[{t}]", "the model's state", "another", "they differ")
    first = found[0]
    return first._replace(text="; ".join(w.text for w in found))
