"""The test matrix: property x mutant x standard scenario (spec/checking.md section 4).

The verdicts are those of the verdict matrix of spec/properties.md section 4.1, read from
the spec (``MATRIX``), never copied here: for every standard scenario that ``check`` explores
by default, and for the model and each mutant, the properties whose verdict is not
``holds``. Every other property must hold, except in the rows the spec marks bounded, whose
graphs are too large to finish and where the other verdicts may be unknown. From the table the
tests assert that every property holds on the model, that every mutant is caught by at least
one property, that every property catches at least one mutant, and that the spec's prose
claims nothing the table does not say.

The ``-lossy`` scenarios take seconds to a minute each per run; the model is checked on them
(exhaustively), not every mutant.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from model_check import commands, render
from model_check.bfs.check import (
    HOLDS,
    NO_WITNESS,
    NOT_APPLICABLE,
    UNKNOWN,
    VIOLATED,
    PythonEngine,
    check,
)
from model_check.counterexample import (
    confirm,
    load_trace,
    trace_path,
    write_counterexample,
)
from model_check.engine import Bounds, Findings, Stats, Status, Verdict
from model_check.properties import BY_NAME, CATALOGUE, able
from model_check.report import CheckReport, Judged, check_exit_code
from model_check.standard import ROOT, SCENARIOS, TRACES, checked
from reference.model import MUTANTS, State, choices, initial, step
from reference.scenario import Box, Fault, Scenario
from reference.scenario_yaml import load_scenario

from .conftest import cli, make

CHECKED = checked()
MATRIX_BOUNDS = Bounds(max_states=20000)
SPEC = ROOT / "spec" / "properties.md"
EVERY = "every"  # a row for the model and every mutant of its scenario
WORDS = {s.value: s for s in (VIOLATED, NO_WITNESS, NOT_APPLICABLE)}
CAUGHT = (VIOLATED, NO_WITNESS)


def _section(heading: str) -> str:
    """The text of one section of spec/properties.md, to the next heading of its level."""
    text = SPEC.read_text(encoding="utf-8")
    start = text.index(f"\n{heading}\n")
    level = len(heading) - len(heading.lstrip("#"))
    end = re.compile(rf"^#{{1,{level}}} ", re.M).search(text, start + len(heading) + 2)
    return text[start : end.start() if end else len(text)]


def _names(text: str) -> list[str]:
    return re.findall(r"`([^`]+)`", text)


def _read_matrix() -> tuple[dict[tuple[str, str], dict[str, Status]], set[tuple[str, str]]]:
    """spec/properties.md 4.1: per (scenario, mutant; "" the model, EVERY all of them) the
    verdicts other than holds, and the rows marked bounded."""
    rows: dict[tuple[str, str], dict[str, Status]] = {}
    bounded = set()
    for line in _section("### 4.1 The verdict matrix").splitlines():
        if not line.startswith("| `"):
            continue
        where, rules, said = (c.strip() for c in line.strip().strip("|").split("|"))
        (scenario,) = _names(where)
        word = rules.split()[0]
        mutant = {"model": "", EVERY: EVERY}.get(word) if "`" not in word else _names(word)[0]
        assert mutant is not None, f"spec/properties.md 4.1: rules {rules!r}"
        if "(bounded)" in rules:
            bounded.add((scenario, mutant))
        verdicts = {}
        for group in said.split(";"):
            if group.strip() != "—":
                status, _, names = group.partition(":")
                verdicts |= dict.fromkeys(_names(names), WORDS[status.strip()])
        assert (scenario, mutant) not in rows, f"spec/properties.md 4.1: two rows {line}"
        rows[(scenario, mutant)] = verdicts
    return rows, bounded


MATRIX, BOUNDED = _read_matrix()


def expected(scenario: str, mutant: str) -> dict[str, Status]:
    """The spec's verdict of every property on ``scenario`` under ``mutant`` ("" the model)."""
    said = {**MATRIX.get((scenario, EVERY), {}), **MATRIX.get((scenario, mutant), {})}
    return {p.name: said.get(p.name, HOLDS) for p in CATALOGUE}


EXPECTED = {
    s: {m: tuple(p for p, v in expected(s, m).items() if v == VIOLATED) for m in ["", *MUTANTS]}
    for s in CHECKED
    if not s.endswith("-lossy")
}
"""Per scenario of the matrix and mutant, the properties violated (tests/test_spin.py)."""

# The counterexamples checked in under traces/: each mutant on the first scenario above that
# catches it, every property it violates there.
CHECKED_IN = [
    (scenario, mutant)
    for mutant in MUTANTS
    for scenario in [next(s for s in EXPECTED if EXPECTED[s][mutant])]
]


def _verdicts(scenario_name: str, mutant: str) -> dict[str, str]:
    sc = dataclasses.replace(load_scenario(SCENARIOS / f"{scenario_name}.yaml"), mutant=mutant)
    _, verdicts = check(sc, CATALOGUE, MATRIX_BOUNDS)
    return {v.prop.name: v.status for v in verdicts}


ROWS = [(s, m) for s in EXPECTED for m in EXPECTED[s]]


@pytest.mark.parametrize(
    ("scenario", "mutant"), ROWS, ids=[f"{s}[{m or 'model'}]" for s, m in ROWS]
)
def test_matrix_row(scenario: str, mutant: str) -> None:
    """spec/properties.md 4.1: every property has the verdict the matrix gives it (in a
    bounded row, one the matrix does not name may be unknown)."""
    _agree_with_the_matrix(scenario, mutant, _verdicts(scenario, mutant))


def _agree_with_the_matrix(scenario: str, mutant: str, got: dict[str, str]) -> None:
    said = MATRIX.get((scenario, EVERY), {}) | MATRIX.get((scenario, mutant), {})
    unknown_allowed = (scenario, mutant) in BOUNDED
    wrong = [
        f"{p}: {got[p]}, the spec says {want}"
        for p, want in expected(scenario, mutant).items()
        if got[p] != want and not (unknown_allowed and p not in said and got[p] == UNKNOWN)
    ]
    assert wrong == []


BY_CONSTRUCTION = {"no-deadlock"}
"""Properties no mutant can break: a mutant changes the rules, never the environment that
makes them hold (spec/properties.md 3.9, section 5)."""


def test_every_property_holds_on_the_model_and_bites() -> None:
    """spec/checking.md section 4: the model violates nothing; every mutant is caught (a
    property violated, or without a witness where the model has one); every property
    catches one, but those that hold by construction. The matrix names only standard
    scenarios, mutants and properties, and every scenario checked by default."""
    names = {p.name for p in CATALOGUE} - BY_CONSTRUCTION
    assert all(VIOLATED not in expected(s, "").values() for s in CHECKED)
    caught: dict[str, set[str]] = {m: set() for m in MUTANTS}
    for s in EXPECTED:
        model = expected(s, "")
        for m in MUTANTS:
            caught[m] |= {p for p, v in expected(s, m).items() if v in CAUGHT and model[p] == HOLDS}
    assert [m for m in MUTANTS if not caught[m]] == []
    assert set().union(*caught.values()) == names
    assert {s for s, _ in MATRIX} == set(CHECKED)
    assert {m for _, m in MATRIX} <= {"", EVERY, *MUTANTS}
    assert {p for said in MATRIX.values() for p in said} <= set(BY_NAME)
    assert all(m != EVERY and not s.endswith("-lossy") for s, m in BOUNDED)


def _claims(text: str, prop: str) -> list[tuple[str, str, str]]:
    """(property, mutant, scenario) for each mutant named before a scenario in ``text``."""
    found, pending = [], []
    for name in _names(text):
        if name in MUTANTS:
            pending.append(name)
        elif name in CHECKED:
            found += [(prop, m, name) for m in pending]
            pending = []
    return found


def test_the_spec_claims_only_what_the_matrix_says() -> None:
    """spec/properties.md section 4.1 is the one place the verdicts are stated: each
    **Mutant** entry of section 3 that pairs a mutant with a scenario, and each row of 4.2,
    says what the matrix says (the property violated there, or without a witness)."""
    claims = []
    entries = re.split(r"\n### 3\.\d+ ", _section("## 3 The properties"))[1:]
    for entry in entries:
        prop = _names(entry.splitlines()[0])[0]
        bullet = re.search(r"\n- \*\*Mutants?\*\*:(.*?)(?=\n- \*\*|\Z)", entry, re.S)
        assert bullet is not None, f"spec/properties.md: {prop} names no mutant"
        claims += _claims(bullet.group(1), prop)
    for line in _section("### 4.2 The properties that catch each mutant").splitlines():
        if line.startswith("| `"):
            cells = line.strip().strip("|").split("|")
            (mutant,) = _names(cells[0])
            for props, scenarios in zip(cells[2].split(";"), cells[3].split(";"), strict=True):
                claims += [(p, mutant, s) for p in _names(props) for s in _names(scenarios)]
    assert len(claims) > 20  # the parse found the claims: a test that reads nothing fails
    wrong = [c for c in claims if expected(c[2], c[1])[c[0]] not in CAUGHT]
    assert wrong == []


MISSION = (
    "every-heavy-box-eventually-shared",
    "every-request-eventually-answered",
    "mission-completes",
)
WEAK_PAIR = make((1, 2, 2), (Box("b0", 4, 3),))
"""spec/properties.md 6.1: r0 + r1 cannot move b0, r1 + r2 could; r0 ends up requester."""
WEAK_PAIR_CRASH = dataclasses.replace(WEAK_PAIR, faults=(Fault(0, "crash", 0, (1, 3), False),))
"""The same, where r0 may crash early: then r1 and r2 are able."""


def _statuses(sc: Scenario) -> dict[str, str]:
    _, verdicts = check(sc, [BY_NAME[p] for p in MISSION])
    return {v.prop.name: v.status for v in verdicts}


def test_liveness_is_judged_per_run_after_a_crash() -> None:
    """spec/properties.md section 2 and 3.13: able is judged on each run's cycle or terminal
    state. Where no run ends able (6.1), the mission properties are n/a; where a crash can
    remove the weak robot, the runs after it are checked: they hold, and under no-help they
    are violated by a lasso that starts where able fails and loops where it holds."""
    assert _statuses(WEAK_PAIR) == dict.fromkeys(MISSION, NOT_APPLICABLE)
    assert not able(WEAK_PAIR, initial(WEAK_PAIR))
    assert _statuses(WEAK_PAIR_CRASH) == dict.fromkeys(MISSION, HOLDS)
    helpless = dataclasses.replace(WEAK_PAIR_CRASH, mutant="no-help")
    _, (verdict,) = check(helpless, [BY_NAME["mission-completes"]])
    assert verdict.status == VIOLATED
    assert verdict.counterexample is not None
    assert verdict.counterexample.cycle
    states = _run(helpless, verdict.counterexample.stem + verdict.counterexample.cycle)
    assert not able(helpless, states[0])
    assert all(able(helpless, s) for s in states[len(verdict.counterexample.stem) :])


def _run(sc: Scenario, path: list[int]) -> list[State]:
    """The states of a run given as choice indices (reference.model.choices order)."""
    states = [initial(sc)]
    for k in path:
        states.append(step(sc, states[-1], choices(sc, states[-1])[k]))
    return states


def test_able_is_pairwise_and_reads_the_survivors() -> None:
    """spec/properties.md section 1: able needs every pair of live robots with strength
    left to move every box not at the wall (alone when one is left)."""
    s0 = initial(WEAK_PAIR)
    assert not able(WEAK_PAIR, s0)
    assert able(WEAK_PAIR, s0._replace(alive=(0, 1, 1)))
    assert able(WEAK_PAIR, s0._replace(strength=(0, 2, 2)))
    assert not able(WEAK_PAIR, s0._replace(alive=(0, 0, 1)))
    assert able(WEAK_PAIR, s0._replace(alive=(0, 0, 1), remaining=(0,)))
    assert not able(WEAK_PAIR, s0._replace(alive=(0, 0, 0), remaining=(0,)))


BOTH_ON_THE_PRIORITY_BOX = """\
name: both-on-the-priority-box
description: both searches take both robots to the heavy priority box b1 first
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 3, search: [1, 1], priority: 0}
  - {id: b1, weight: 3, distance: 3, search: [1, 1], priority: 1}
simulation:
  ticks: 100
"""


def test_a_scenario_without_occasion_for_preemption_has_no_witness(tmp_path: Path) -> None:
    """spec/decisions.md D33, spec/properties.md 3.14: no robot is ever busy with b0 while
    b1 needs it, so the correct model has no witness: reported as `no witness`, exit 0, in
    the line, the table and --json, not as a violation."""
    file = tmp_path / "both.yaml"
    file.write_text(BOTH_ON_THE_PRIORITY_BOX)
    _, (verdict,) = check(load_scenario(file), [BY_NAME["priority-preemption-possible"]])
    assert verdict.status == NO_WITNESS
    done = cli("check", str(file), "--json", "--out", str(tmp_path))
    assert done.returncode == 0
    rows = {r["property"]: r["verdict"] for r in json.loads(done.stdout)["verdicts"]}
    assert rows["priority-preemption-possible"] == "no witness"
    assert set(rows.values()) == {"holds", "no witness"}
    text = cli("check", str(file), "--out", str(tmp_path)).stdout
    assert "no witness" in text


def test_a_recurrence_is_judged_by_its_kind_not_its_name() -> None:
    """spec/properties.md section 2 (recurrence), spec/checking.md section 3.1: a property of
    the kind is a search for a cycle inside one class, whatever its name; a property whose
    states are in no class holds."""
    sc = load_scenario(SCENARIOS / "two-robots-one-heavy-crash.yaml")
    stuck = BY_NAME["no-stuck-behaviour"]
    renamed = dataclasses.replace(stuck, name="renamed")
    nowhere = dataclasses.replace(stuck, name="nowhere", persists=lambda sc, s: (-1,))
    _, verdicts = check(dataclasses.replace(sc, mutant="no-give-up"), [renamed, nowhere])
    assert [v.status for v in verdicts] == [VIOLATED, HOLDS]
    assert verdicts[0].counterexample is not None
    assert verdicts[0].counterexample.cycle


@pytest.mark.parametrize("scenario", [s for s in CHECKED if s.endswith("-lossy")])
def test_every_property_holds_on_the_lossy_scenarios(scenario: str) -> None:
    """spec/checking.md section 4: delay and loss break no property (exhaustive, no bound)."""
    sc = load_scenario(SCENARIOS / f"{scenario}.yaml")
    graph, verdicts = check(sc, CATALOGUE)
    assert graph.complete
    _agree_with_the_matrix(scenario, "", {v.prop.name: v.status for v in verdicts})


@pytest.mark.parametrize(("scenario", "mutant"), CHECKED_IN, ids=[m for _, m in CHECKED_IN])
def test_checked_in_counterexamples_regenerate_identically(
    scenario: str, mutant: str, tmp_path: Path
) -> None:
    """spec/checking.md section 5: traces/ holds exactly what check writes; each trace
    replays through the model."""
    file = f"spec/scenarios/{scenario}.yaml"
    sc = dataclasses.replace(load_scenario(ROOT / file), mutant=mutant)
    _, verdicts = check(sc, CATALOGUE, MATRIX_BOUNDS)
    for v in verdicts:
        if v.status != VIOLATED:
            continue
        assert v.counterexample is not None
        fresh = trace_path(tmp_path, sc, v.prop.name)
        write_counterexample(fresh, sc, str(ROOT / file), v.prop.name, v.counterexample)
        kept = trace_path(TRACES, sc, v.prop.name)
        assert kept.exists(), (
            f"missing {kept.name}: run help-alliance check {file} --mutant {mutant} --quiet"
        )
        assert kept.read_bytes() == fresh.read_bytes(), (
            f"{kept.name} differs from what check writes"
        )
        replayed, trace = load_trace(str(kept), None)
        assert confirm(replayed, trace, str(kept)) == []


def test_traces_holds_no_stale_counterexample() -> None:
    """spec/checking.md section 5: each violation is written as
    <scenario>.<property>[.<mutant>].itf.json; traces/ holds exactly the files of the
    violations the matrix expects of the checked-in runs, none left from a property or
    mutant that no longer fails."""
    expected = set()
    for scenario, mutant in CHECKED_IN:
        sc = dataclasses.replace(load_scenario(SCENARIOS / f"{scenario}.yaml"), mutant=mutant)
        expected |= {trace_path(TRACES, sc, p).name for p in EXPECTED[scenario][mutant]}
    assert {p.name for p in TRACES.glob("*.itf.json")} == expected


def test_check_exit_codes_and_json(tmp_path: Path) -> None:
    """README: 0 when every property holds, 1 on a violation, 2 when a bound is hit."""
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    assert cli("check", two, "--out", str(tmp_path)).returncode == 0
    done = cli("check", two, "--mutant", "solo-heavy", "--json", "--out", str(tmp_path))
    assert done.returncode == 1
    rows = json.loads(done.stdout)["verdicts"]
    row = next(r for r in rows if r["property"] == "heavy-box-never-moves-alone")
    assert row["verdict"] == "violated"
    assert Path(row["counterexample"]).exists()
    bounded = cli("check", two, "--max-states", "10", "--out", str(tmp_path))
    assert bounded.returncode == 2
    assert "unknown" in bounded.stdout
    assert "max-states" in bounded.stdout


def _verdict_words() -> dict[str, int]:
    """spec/checking.md 2.1's table of verdict words: each word and its exit code."""
    text = (ROOT / "spec" / "checking.md").read_text(encoding="utf-8")
    section = text.split("### 2.1 The words\n")[1].split("\n### ")[0]
    rows = re.findall(r"^\| `([^`]+)` \| (\d) \|", section, re.M)
    return {word: int(code) for word, code in rows}


def test_the_verdict_words_are_the_specs() -> None:
    """spec/checking.md 2.1: the table of verdict words is every word check prints, each with
    its exit code; `no violation` (check --simulate, section 8) is among them, never holds."""
    words = _verdict_words()
    shown = {render.WORDS.get(s, str(s)): s for s in Status}
    assert set(words) == set(shown)
    scenario = load_scenario(SCENARIOS / "two-robots-one-heavy.yaml")
    for word, code in words.items():
        verdict = Verdict(CATALOGUE[0], shown[word], "")
        findings = Findings("python", (verdict,), Stats(1, 0, 0, 0.0, 0.0), None)
        report = CheckReport("", scenario, findings, (Judged(verdict),))
        assert check_exit_code([report]) == code, word


def test_every_rendering_reads_one_report(tmp_path: Path) -> None:
    """spec/checking.md sections 2 and 5: the lines, the verdict table and --json all render
    one CheckReport: the same verdicts in the same order, and the counterexample it wrote."""
    file = str(SCENARIOS / "two-robots-one-heavy.yaml")
    scenario = dataclasses.replace(load_scenario(file), mutant="solo-heavy")
    report = commands.check_scenario(PythonEngine(), file, scenario, CATALOGUE, Bounds(), tmp_path)
    rows = json.loads(render.check_json([report], Bounds()))["verdicts"]
    assert [r["verdict"] for r in rows] == [j.verdict.status for j in report.judged]
    table = render.check_table([report], CATALOGUE)
    line = next(line for line in table if line.startswith(f"  {scenario.name} "))
    assert line.split()[2:-2] == [render.mark(j.verdict) for j in report.judged]
    text = render.check_text(report, quiet=True, verbose=True)
    for row in rows:
        assert any(line.startswith(f"  {row['property']:36} {row['kind']:11}") for line in text)
    (written,) = [j.written for j in report.judged if j.written is not None]
    (row,) = [r for r in rows if r["counterexample"] is not None]
    assert (row["counterexample"], row["steps"]) == (str(written.path), written.length)
    assert written.path.exists()
    assert check_exit_code([report]) == 1


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("check", "--max-states", "0"), "expected a number >= 1"),
        (("check", "--max-seconds", "-1"), "expected a number of seconds"),
        (("check", "--mutant", "nope"), "--mutant nope: expected one of"),
        (("check", "--property", "nope"), "--property nope: expected one of"),
        (("check", "/no/such.yaml"), "/no/such.yaml"),
        (("replay", "/no/such.itf.json"), "/no/such.itf.json"),
    ],
)
def test_bad_check_and_replay_arguments_exit_2(args: tuple[str, ...], needle: str) -> None:
    """README "Command line": a bad flag or file exits 2 with one line naming it."""
    done = cli(*args)
    assert done.returncode == 2
    assert needle in done.stderr
    assert "Traceback" not in done.stderr


def test_listings() -> None:
    """spec/checking.md section 4: --list-properties prints the catalogue, --list-mutants
    the mutants."""
    props = cli("check", "--list-properties").stdout
    assert all(p.name in props for p in CATALOGUE)
    mutants = cli("check", "--list-mutants").stdout
    assert all(m in mutants for m in MUTANTS)
