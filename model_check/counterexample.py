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
from pathlib import Path
from typing import Any

from model_check.explore import replay
from model_check.liveness import Lasso
from reference.model import MUTANTS, Choice, Message, State, choices, initial, step
from reference.scenario import Scenario, ScenarioError, load_scenario
from reference.simulate import Tick, timeline
from reference.trace import (
    choice_from_itf,
    choice_to_itf,
    state_from_itf,
    state_to_itf,
    trace_to_itf,
    write_json,
)

ROOT = Path(__file__).resolve().parent.parent
"""The repository: scenario files under it are named relative to it in traces."""


def portable(scenario_file: str) -> str:
    """``scenario_file`` relative to the repository when inside it, so a trace written in one
    checkout is byte-identical to the one written in another."""
    path = Path(scenario_file).resolve()
    return path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else scenario_file


def locate(scenario_file: str) -> str:
    """A scenario file named in a trace: as given, else relative to the repository."""
    if Path(scenario_file).exists() or Path(scenario_file).is_absolute():
        return scenario_file
    return str(ROOT / scenario_file)


class TraceError(ValueError):
    """A trace file that cannot be read as a trace of this model (exit 2)."""


def trace_path(folder: Path, scenario: Scenario, prop: str) -> Path:
    suffix = f".{scenario.mutant}" if scenario.mutant else ""
    return folder / f"{scenario.name}.{prop}{suffix}.itf.json"


def write_counterexample(
    path: Path, scenario: Scenario, scenario_file: str, prop: str, lasso: Lasso
) -> tuple[list[State], list[Choice]]:
    """Write the counterexample to ``path``; return its states and choices."""
    walked = replay(scenario, lasso.stem + lasso.cycle)
    states = [initial(scenario)] + [s for _, s in walked]
    steps = [c for c, _ in walked]
    loop_choice = None
    if lasso.cycle:
        states.pop()  # the last step leads back to states[loop]
        loop_choice = steps.pop()
    trace = trace_to_itf(scenario, states, steps, source="help-alliance check", loop=lasso.loop)
    trace["#meta"].update(
        {
            "scenario-file": portable(scenario_file),
            "mutant": scenario.mutant,
            "property": prop,
            "choice-indices": lasso.stem + lasso.cycle,
        }
    )
    if loop_choice is not None:
        trace["#meta"]["loop-choice"] = choice_to_itf(loop_choice)
    write_json(path, trace)
    return states, steps


def print_path(scenario: Scenario, states: list[State], steps: list[Choice]) -> list[str]:
    """The timeline of a path, tick by tick, with the factors of equation (1)."""
    lines = []
    for t, choice in enumerate(steps, 1):
        record: list[tuple[int, Any]] = []
        sent: list[Message] = []
        after = step(scenario, states[t - 1], choice, record, sent=sent)
        lines.extend(timeline(scenario, states[t - 1], Tick(t, choice, after, record, sent)))
    return lines


def load_trace(path: str, scenario_file: str | None) -> tuple[Scenario, dict[str, Any]]:
    """Read a trace and the scenario (and mutant) it names, or ``scenario_file``."""
    trace = read_trace(path)
    raw_meta = trace.get("#meta")
    meta: dict[str, Any] = raw_meta if isinstance(raw_meta, dict) else {}
    source = scenario_file or meta.get("scenario-file")
    if not isinstance(source, str):
        raise TraceError(f"{path}: #meta names no scenario-file: give --scenario")
    try:
        scenario = load_scenario(source if scenario_file else locate(source))
    except ScenarioError as e:
        raise TraceError(f"{path}: its scenario does not load: {e}") from None
    mutant = meta.get("mutant", "")
    if mutant and mutant not in MUTANTS:
        raise TraceError(f"{path}: #meta.mutant: expected a known mutant, found {mutant!r}")
    return dataclasses.replace(scenario, mutant=mutant or ""), trace


def read_trace(path: str) -> dict[str, Any]:
    """Read an ITF trace file: a JSON object with a list of states."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise TraceError(f"{path}: cannot read the trace: {e.strerror}") from None
    except UnicodeDecodeError:
        raise TraceError(f"{path}: expected UTF-8 JSON, found binary data") from None
    try:
        trace = json.loads(text)
    except json.JSONDecodeError as e:
        raise TraceError(f"{path}:{e.lineno}: expected JSON: {e.msg}") from None
    if not isinstance(trace, dict) or not isinstance(trace.get("states"), list):
        raise TraceError(f"{path}: expected an ITF trace (an object with states), found none")
    return trace


def confirm(scenario: Scenario, trace: dict[str, Any], path: str) -> list[str]:
    """Replay ``trace`` through the model; the problems found (empty: every step confirmed)."""
    records = trace["states"]
    try:
        states = [state_from_itf(scenario, r) for r in records]
        steps = [choice_from_itf(r["#meta"]["choice"]) for r in records[1:]]
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise TraceError(f"{path}: a state does not fit the scenario: {e!r}") from None
    if not states:
        raise TraceError(f"{path}: the trace has no state")
    if states[0] != initial(scenario):
        return ["state 0 is not the initial state of the scenario"]
    for t, choice in enumerate(steps, 1):
        if choice not in choices(scenario, states[t - 1]):
            return [f"step {t}: the environment has no such choice in state {t - 1}: {choice}"]
        reached = step(scenario, states[t - 1], choice)
        if reached != states[t]:
            differ = _differences(state_to_itf(scenario, reached, t), records[t])
            return [f"step {t}: the model reaches another state {t}: {differ}"]
    loop = trace.get("loop")
    if loop is not None:
        meta = trace.get("#meta", {})
        try:
            back = choice_from_itf(meta["loop-choice"])
        except (KeyError, TypeError, ValueError) as e:
            raise TraceError(f"{path}: a lasso needs #meta.loop-choice: {e!r}") from None
        if not (isinstance(loop, int) and 0 <= loop < len(states)):
            raise TraceError(f"{path}: loop: expected a state index, found {loop!r}")
        if back not in choices(scenario, states[-1]):
            return [f"loop: the environment has no such choice in the last state: {back}"]
        if step(scenario, states[-1], back) != states[loop]:
            return [f"loop: the last state does not lead back to state {loop}"]
    return []


def _differences(model: Any, recorded: Any, where: str = "") -> str:
    """The first few fields where the model's state and the recorded one differ."""
    found: list[str] = []

    def walk(a: Any, b: Any, path: str) -> None:
        if len(found) >= 3:
            return
        if isinstance(a, dict) and isinstance(b, dict):
            for key in a:
                if key in ("doing", "phase_name", "#meta"):
                    continue  # labels for readers, not state
                walk(a[key], b.get(key), f"{path}.{key}" if path else key)
        elif a != b:
            found.append(f"{path} is {json.dumps(b)} in the trace, {json.dumps(a)} in the model")

    walk(model, recorded, where)
    return "; ".join(found) or "they differ"
