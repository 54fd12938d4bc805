"""Traces: reading them (spec/trace-format.md section 4), replaying and confirming them
(spec/checking.md section 5, "Counterexamples and replay"; ``model_check.counterexample``).

Real counterexamples from traces/ are broken one field at a time: each bad trace is refused in
one line naming its field (exit 2), and each trace that leaves the model diverges at the step
and field where it does (exit 1).
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model_check import counterexample
from model_check.cli import main
from model_check.counterexample import (
    TraceError,
    confirm,
    load_trace,
    read_trace,
)
from model_check.standard import ROOT, SCENARIOS, TRACES
from model_check.strategies import runs, scenarios
from reference.model import Choice, choices, initial, step
from reference.scenario_yaml import load_scenario

from .conftest import cli


def _replay_edited(
    kept: Path, edit: Any, tmp_path: Path
) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """``help-alliance replay`` of the trace ``kept`` once ``edit`` has changed it."""
    trace = json.loads(kept.read_text())
    edit(trace)
    edited = tmp_path / "edited.itf.json"
    edited.write_text(json.dumps(trace))
    return edited, cli("replay", str(edited), "--quiet")


def test_replay_names_the_first_divergence(tmp_path: Path) -> None:
    """spec/checking.md section 5 (replay): a counterexample edited by one field no longer
    replays: exit 1, naming the step and the field."""
    kept = sorted(TRACES.glob("*.itf.json"))[0]
    box = next(iter(json.loads(kept.read_text())["states"][2]["boxes"]))

    def edit(trace: Any) -> None:
        trace["states"][2]["boxes"][box]["remaining"] += 5

    _, done = _replay_edited(kept, edit, tmp_path)
    assert done.returncode == 1
    assert f"step 2: the model reaches another state 2: states[2].boxes.{box}.remaining" in (
        done.stdout
    )
    assert cli("replay", str(kept), "--quiet").returncode == 0


# --- reading a trace (spec/trace-format.md section 4) ----------------------------------------
SHORT = TRACES / "two-robots-two-heavy.one-active-behaviour.no-inhibition.itf.json"
LASSO = TRACES / "two-robots-one-heavy-crash.no-stuck-behaviour.no-give-up.itf.json"
"""Real counterexamples to break: the shortest with messages in flight; the shortest lasso."""
NOT_READ = {"doing", "phase_name", "index", "step", "vars", "format", "format-description"}
NOT_READ |= {"source", "property", "choice-indices"}
Keys = tuple[str | int, ...]


def _main(*args: str) -> tuple[int, str]:
    """``help-alliance ARGS`` in this process, faster than ``cli``: the exit code, stderr."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(list(args))
    return code, err.getvalue()


def _scenario_of(trace: Path) -> str:
    return str(ROOT / json.loads(trace.read_text())["#meta"]["scenario-file"])


def _nodes(value: Any, path: str, at: Keys) -> Iterator[tuple[str, Keys]]:
    """Every value a reader reads, with its path as messages write it and its keys."""
    if path:
        yield path, at
    if isinstance(value, dict):
        for key, v in value.items():
            if key not in NOT_READ:
                yield from _nodes(v, f"{path}.{key}" if path else key, (*at, key))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _nodes(v, f"{path}[{i}]", (*at, i))


def _kind(value: object) -> str:
    return type(value).__name__  # bool apart from int, as a reader tells them apart


JSON_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=5),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_a_value_of_the_wrong_type_is_refused_by_its_path(
    tmp_path_factory: pytest.TempPathFactory, data: st.DataObject
) -> None:
    """spec/trace-format.md sections 3 and 4: any one value of a real trace replaced by one of
    another JSON type is refused, exit 2, in one line naming the value's path; replay and
    conform read a trace alike (conform reads neither scenario-file nor mutant)."""
    source = data.draw(st.sampled_from([SHORT, LASSO]))
    command = "replay" if source == SHORT else data.draw(st.sampled_from(["replay", "conform"]))
    doc = json.loads(source.read_text())
    skip = {"#meta.scenario-file", "#meta.mutant"} if command == "conform" else set()
    nodes = [n for n in _nodes(doc, "", ()) if n[0] not in skip]
    path, at = data.draw(st.sampled_from(nodes))
    holder = doc
    for key in at[:-1]:
        holder = holder[key]
    holder[at[-1]] = data.draw(JSON_VALUES.filter(lambda v: _kind(v) != _kind(holder[at[-1]])))
    trace = tmp_path_factory.mktemp("wrong") / "t.itf.json"
    trace.write_text(json.dumps(doc))
    if command == "replay":
        code, err = _main("replay", str(trace), "--quiet")
    else:
        code, err = _main("conform", _scenario_of(source), str(trace))
    assert code == 2
    assert err.count("\n") == 1
    assert err.startswith(f"help-alliance: error: {trace}: {path}: "), err


def _edit(edit: Any) -> str:
    doc = json.loads(SHORT.read_text())
    edit(doc)
    return json.dumps(doc)


def _set(*at: str | int, to: Any) -> Any:
    def edit(doc: Any) -> None:
        for key in at[:-1]:
            doc = doc[key]
        doc[at[-1]] = to

    return edit


RAW = SHORT.read_text()
R1 = ("states", 2, "robots", "r1")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            RAW.replace('"strength": 2', '"strength": 1e999', 1),
            "states[0].robots.r0.strength: expected an integer, found infinity",
        ),
        (
            RAW.replace('"found": []', '"found": [1e999]', 1),
            "states[1].#meta.choice.found[0]: expected an integer, found infinity",
        ),
        (
            _edit(_set(*R1, "strength", to="2")),
            "states[2].robots.r1.strength: expected an integer, found the string '2'",
        ),
        (_edit(_set(*R1, "strength", to=2.7)), "strength: expected an integer, found 2.7"),
        (
            _edit(_set(*R1, "strength", to=2.0)),
            "found 2.0 (a number with a decimal point; write 2)",
        ),
        (
            _edit(_set(*R1, "strength", to={"#bigint": "2"})),
            "strength: expected an integer, found a mapping",
        ),
        (
            _edit(_set(*R1, "elapsed", to=True)),
            "states[2].robots.r1.elapsed: expected an integer, "
            "found the boolean true (a boolean is not a number)",
        ),
        (
            _edit(_set(*R1, "alive", to="false")),
            "states[2].robots.r1.alive: expected true or false, found the string 'false'",
        ),
        (
            _edit(_set(*R1, "m", to=[0])),
            "states[2].robots.r1.m: expected a list of 6 integers, found a list of 1 item",
        ),
        (
            _edit(_set("states", 0, "robots", "r9", to={})),
            "states[0].robots.r9: expected only the fields r0, r1, found an unknown field",
        ),
        (
            _edit(_set(*R1, "speed", to=1)),
            "states[2].robots.r1.speed: expected only the fields alive, strength, behaviour,",
        ),
        (
            _edit(lambda d: d["states"][2].pop("boxes")),
            "states[2].boxes: expected this field, found nothing: the field is missing",
        ),
        (
            _edit(lambda d: d["states"][3]["#meta"].pop("choice")),
            "states[3].#meta.choice: expected this field, found nothing",
        ),
        (
            _edit(_set("states", 3, "channel", 0, "kind", to="hello")),
            "states[3].channel[0].kind: "
            "expected a message kind (ready, declare, request, accept, prepared, start, done), "
            "found the string 'hello'",
        ),
        (
            _edit(_set("states", 2, "tick", to=3)),
            "states[2].tick: expected 2, the index of the state, found 3",
        ),
        (
            _edit(_set("#meta", "mutant", to=[1])),
            "#meta.mutant: expected a string with no NUL byte, found a list of 1 item",
        ),
        (
            _edit(_set("#meta", "mutant", to="nope")),
            "#meta.mutant: expected a known mutant, found the string 'nope'",
        ),
        (
            _edit(_set("#meta", "scenario-file", to="spec/\0.yaml")),
            "#meta.scenario-file: "
            "expected a string with no NUL byte, found the string 'spec/\\x00.yaml'",
        ),
        (
            _edit(_set("#meta", "scenario-file", to="x" * 5000)),
            # looked up first in the trace's folder (spec/trace-format.md section 4)
            "/" + "x" * 5000 + ": cannot read the scenario: File name too long",
        ),
        (
            _edit(_set("#meta", "scenario-file", to="/nonexistent/x.yaml")),
            "#meta.scenario-file: expected a scenario file (or give --scenario), found"
            " '/nonexistent/x.yaml', which does not exist",
        ),
        (
            _edit(_set("#meta", "scenario", to="two-robots-one-heavy")),
            "#meta.scenario: the trace "
            "is of 'two-robots-one-heavy', but the scenario given is 'two-robots-two-heavy'",
        ),
        (
            _edit(_set("loop", to=True)),
            "loop: expected a state index between 0 and 3, found the boolean true",
        ),
        (_edit(_set("loop", to=0)), "#meta.loop-choice: expected this field, found nothing"),
        (_edit(_set("states", to=[])), "states: expected the initial state at least"),
        (
            RAW.replace('"strength": 2', '"strength": 2, "strength": 2', 1),
            "t.itf.json: states[0].robots.r0: field 'strength' appears twice",
        ),
        (RAW.replace('"strength": 2', '"strength": NaN', 1), "NaN is not a number this format"),
        (RAW.replace('"strength": 2', '"strength": ' + "9" * 5000, 1), "a number too long"),
        (
            '{"states": [' + "[" * 100_000,
            "not JSON this format allows (a number too long or too deep)",
        ),
        ("[]", "(top level): expected an ITF trace (a mapping), found an empty list"),
        ("{}", "states: expected a list of states, found nothing"),
        ('{"states": [}', ":1: expected JSON: Expecting value (column 13)"),
    ],
)
def test_a_bad_trace_is_refused_in_one_line(text: str, message: str, tmp_path: Path) -> None:
    """spec/trace-format.md section 4: the examples, where the message is the point."""
    (tmp_path / "t.itf.json").write_text(text)
    code, err = _main("replay", str(tmp_path / "t.itf.json"), "--quiet")
    assert code == 2
    assert err.count("\n") == 1
    assert err.startswith(f"help-alliance: error: {tmp_path / 't.itf.json'}")
    assert message in err, err


def test_an_empty_scenario_option_names_no_file() -> None:
    """spec/checking.md section 5 (replay): ``--scenario ''`` is a path like any other, one
    that names no file, so replay refuses it (exit 2) instead of loading the trace's own."""
    code, err = _main("replay", str(SHORT), "--scenario", "", "--quiet")
    assert code == 2
    assert err.startswith(f"help-alliance: error: {SHORT}: its scenario does not load: ")
    assert "'': cannot read the scenario: expected a file name, found an empty one" in err


def test_a_bad_trace_stops_replay_and_conform_without_a_traceback(tmp_path: Path) -> None:
    """spec/trace-format.md section 4: exit 2, one line, as a user runs the command."""
    bad = tmp_path / "bad.itf.json"
    bad.write_text(RAW.replace('"strength": 2', '"strength": 1e999', 1))
    sc = str(SCENARIOS / "two-robots-two-heavy.yaml")
    for args in (("replay", str(bad)), ("conform", sc, str(bad))):
        done = cli(*args)
        assert done.returncode == 2
        assert done.stderr == (
            f"help-alliance: error: {bad}: states[0].robots.r0.strength: "
            "expected an integer, found infinity\n"
        )


def test_a_trace_of_another_scenario_names_the_field(tmp_path: Path) -> None:
    """spec/trace-format.md section 4: without #meta.scenario, the first value that does not fit."""
    doc = json.loads(SHORT.read_text())
    del doc["#meta"]["scenario"]
    (tmp_path / "t.itf.json").write_text(json.dumps(doc))
    code, err = _main("conform", _scenario_of(LASSO), str(tmp_path / "t.itf.json"))
    assert code == 2
    assert err == (
        f"help-alliance: error: {tmp_path / 't.itf.json'}: states[0].robots.r0.m: "
        "expected a list of 3 integers, found a list of 6 items\n"
    )


def test_a_trace_larger_than_the_limit_is_refused_unread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """spec/trace-format.md section 4: a file is read up to the limit and no further, so an
    endless one (/dev/zero) is refused as well."""
    monkeypatch.setattr(counterexample, "MAX_TRACE_BYTES", 2**20)
    big = tmp_path / "big.itf.json"
    big.write_text(" " * 2**20 + RAW)
    for path in (str(big), "/dev/zero"):
        with pytest.raises(TraceError, match="trace: expected at most 1 MiB, found more"):
            read_trace(path)
    big.write_text(" " * (2**20 - len(RAW)) + RAW)
    assert read_trace(str(big))["states"]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_an_impossible_choice_is_named_by_its_field(data: st.DataObject) -> None:
    """spec/checking.md section 5 (replay) against spec/model.md section 4.1: every drawn
    choice that ``choices`` does not list is explained by the first field that breaks an
    item's options (never by the catch-all), and every listed one breaks none."""
    scenario = data.draw(scenarios())
    run = data.draw(runs(scenario, max_ticks=12))
    state = run[-1][1] if run else initial(scenario)
    listed = choices(scenario, state)
    # A listed choice (or none) with one field edited once: an index added anywhere (out
    # of range, out of order, repeated, in deliver and lose, one loss too many) or dropped
    # (a forced item, a copy at its bound), so every way of missing the options comes up.
    choice = data.draw(st.sampled_from(listed)) if listed else Choice()
    name = data.draw(st.sampled_from(Choice._fields))
    count = {"faults": len(scenario.faults), "found": scenario.n}.get(name, len(state.channel))
    values = list(getattr(choice, name))
    if values and data.draw(st.booleans()):
        values.pop(data.draw(st.integers(0, len(values) - 1)))
    else:
        untouched = [x for x in range(count) if x not in [*values, *choice.deliver, *choice.lose]]
        anything = [-1, *range(count), count]
        added = data.draw(
            st.sampled_from(untouched if untouched and data.draw(st.booleans()) else anything)
        )
        values.insert(data.draw(st.integers(0, len(values))), added)
    choice = choice._replace(**{name: tuple(values)})
    if choice in listed:
        return
    wrong = counterexample.no_such_choice(scenario, state, choice, "states[1].#meta.choice")
    why = wrong.text
    assert why == f"{wrong.field}: expected {wrong.expected}, found {wrong.found}"
    assert wrong.field.startswith("states[1].#meta.choice")
    assert "found another" not in why
    if not state.losses_left:  # no copy may be lost: none is offered as one
        assert "lost in this tick (one of" not in why
        assert "delivered or lost" not in why


def test_a_choice_over_the_loss_budget_counts_in_the_singular() -> None:
    """spec/checking.md section 5 (replay): with one loss left, two copies lost is one too
    many, said as "at most 1 copy"."""
    scenario = load_scenario(SCENARIOS / "two-robots-one-heavy-lossy.yaml")
    state = initial(scenario)
    while len(state.channel) < 2:  # the first choice delivers every copy and loses none
        state = step(scenario, state, choices(scenario, state)[0])
    assert state.losses_left == 1
    why = counterexample.no_such_choice(scenario, state, Choice(lose=(0, 1)), "states[4].c")
    assert why.text == (
        "states[4].c.lose: expected at most 1 copy lost (what is left of the loss budget), found 2"
    )
    assert (why.field, why.found) == ("states[4].c.lose", "2")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda t: t["states"][1]["#meta"]["choice"].update(found=[-5]),
            "step 1: the environment has no such choice in state 0: states[1].#meta.choice"
            ".found[0]: expected a robot whose search may end in this tick (there is none),"
            " found -5",
        ),
        (
            lambda t: t["states"][4]["#meta"]["choice"].update(deliver=[1, 0]),
            "step 4: the environment has no such choice in state 3: "
            "states[4].#meta.choice.deliver[1]: expected indices in increasing order without"
            " repeats, found 0 after 1",
        ),
        (
            lambda t: t["states"][4]["#meta"]["choice"].update(deliver=[0], lose=[1]),
            "step 4: the environment has no such choice in state 3: "
            "states[4].#meta.choice.lose[0]: expected a copy in flight that may be lost in this"
            " tick (there is none: no loss is left in the budget), found 1",
        ),
        (
            lambda t: t["states"][4]["#meta"]["choice"].update(deliver=[0]),
            "step 4: the environment has no such choice in state 3: "
            "states[4].#meta.choice: expected copy 1 delivered (it is at its delay bound), found"
            " it held",
        ),
        (
            lambda t: t["states"][4]["#meta"]["choice"].update(found=[1]),
            "step 4: the environment has no such choice in state 3: "
            "states[4].#meta.choice.found: expected robot 0 in it (its search must end in this"
            " tick), found it missing",
        ),
        (
            lambda t: t["states"][0]["boxes"]["b0"].update(remaining=-1),
            "state 0 is not the initial state of the scenario: states[0].boxes.b0.remaining is"
            " -1 in the trace, 3 in the model",
        ),
        (
            lambda t: t["states"][3]["boxes"]["b0"].update(remaining=0),
            "step 3: the model reaches another state 3: states[3].boxes.b0.remaining is 0 in"
            " the trace, 3 in the model",
        ),
        (
            lambda t: t["states"][3]["channel"][0].update(age=1),
            "step 3: the model reaches another state 3: states[3].channel[0].age is 1 in the"
            " trace, 0 in the model",
        ),
        (
            lambda t: t["states"][3]["robots"]["r0"]["m"].__setitem__(1, 99),
            "step 3: the model reaches another state 3: states[3].robots.r0.m[1] is 99 in the"
            " trace, 0 in the model",
        ),
        (  # four fields differ: the first three are named
            lambda t: t["states"][3]["robots"]["r1"].update(m=[7, 7, 7], strength=1),
            "step 3: the model reaches another state 3: states[3].robots.r1.strength is 1 in"
            " the trace, 2 in the model; states[3].robots.r1.m[0] is 7 in the trace, 6 in the"
            " model; states[3].robots.r1.m[1] is 7 in the trace, 0 in the model",
        ),
        (
            lambda t: t["states"][3]["channel"].pop(),
            "step 3: the model reaches another state 3: states[3].channel has 1 item in the"
            " trace, 2 in the model",
        ),
        (
            lambda t: t.update(loop=23),
            "loop: the last state does not lead back to state 23: states[23].robots.r0"
            ".active_age is 20 in the trace, 21 in the model; states[23].robots.r0.send_age is 1"
            " in the trace, 0 in the model",
        ),
    ],
)
def test_replay_names_the_field_of_a_divergence(edit: Any, message: str, tmp_path: Path) -> None:
    """spec/checking.md section 5 (replay): a choice the environment does not have, a state
    the model does not reach (state 0 included) or a loop that does not close diverges
    (exit 1) in one short line naming the fields by their full paths in the trace."""
    edited, done = _replay_edited(LASSO, edit, tmp_path)
    assert done.returncode == 1
    assert done.stdout == f"{edited}: diverges: {message}\n"


def test_a_problem_names_its_step_and_first_field() -> None:
    """spec/checking.md section 5 (replay): ``confirm`` says where a trace leaves the model
    as fields, not only as a line: the step, the first wrong field's path, what the model
    has there and what the trace has, which ``conform`` reads too."""
    scenario, trace = load_trace(str(LASSO), None)
    trace["states"][3]["robots"]["r1"].update(m=[7, 7, 7], strength=1)
    (problem,) = confirm(scenario, trace, str(LASSO))
    assert (problem.step, problem.field) == (3, "states[3].robots.r1.strength")
    assert (problem.expected, problem.found) == ("2", "1")
    assert problem.context == "the model reaches another state 3"
    assert problem.message == f"step 3: {problem.context}: {problem.detail}"
    assert problem.detail.count(";") == 2  # the first three fields of four
    trace = load_trace(str(LASSO), None)[1]
    trace["loop"] = 23
    (loop,) = confirm(scenario, trace, str(LASSO))
    assert (loop.step, loop.field) == (None, "states[23].robots.r0.active_age")
    assert loop.message.startswith("loop: the last state does not lead back to state 23: ")


@pytest.mark.parametrize(
    ("edit", "where"),
    [
        (lambda t: t["states"][2]["robots"]["r0"]["m"].__setitem__(0, 10**4000), "m[0] is 1000"),
        (lambda t: t["states"][4]["#meta"]["choice"].update(deliver=[10**4000]), "found 1000"),
    ],
)
def test_a_huge_value_is_quoted_short(edit: Any, where: str, tmp_path: Path) -> None:
    """spec/checking.md section 5 (replay): a divergence is one short line, even when the
    trace holds a 4,000-digit integer where a small one belongs."""
    _, done = _replay_edited(LASSO, edit, tmp_path)
    assert done.returncode == 1
    assert where in done.stdout
    assert len(done.stdout) < 400
