"""The test matrix: property x mutant x standard scenario (spec/checking.md section 4).

EXPECTED writes down, for every standard scenario that ``check`` explores by default (the
``-lossy`` ones aside, below) and for the model and each mutant, the properties that are
violated. Everything else must hold (or be n/a by its assumption), except in the rows of
BOUNDED, whose graphs are too large to finish and where the other verdicts may be unknown.
From the table the tests assert that every property holds on the model, that every mutant is
caught by at least one property, and that every property catches at least one mutant.

The ``-lossy`` scenarios take seconds to a minute each per run; the model is checked on them
(every property holds, exhaustively), not every mutant.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from model_check import commands, render
from model_check.bfs.check import HOLDS, NOT_APPLICABLE, UNKNOWN, VIOLATED, PythonEngine, check
from model_check.counterexample import (
    confirm,
    load_trace,
    trace_path,
    write_counterexample,
)
from model_check.engine import Bounds
from model_check.properties import BY_NAME, CATALOGUE, able
from model_check.report import check_exit_code
from model_check.standard import ROOT, SCENARIOS, TRACES, checked
from reference.model import MUTANTS, State, choices, initial, step
from reference.scenario import Box, Fault, Scenario
from reference.scenario_yaml import load_scenario

from .conftest import cli, make

CHECKED = checked()
MATRIX_BOUNDS = Bounds(max_states=20000)
BOUNDED = {
    ("three-robots-one-heavy", "late-delivery"),
    ("three-robots-partial-fault", "late-delivery"),
    ("four-robots-two-heavy", "late-delivery"),
    ("four-robots-one-heavy", "late-delivery"),
    ("three-robots-priority-crash", "late-delivery"),
}

EXPECTED = {
    "two-robots-one-heavy": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": (),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "two-robots-two-heavy": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (),
        "parker-suppression": (
            "every-heavy-box-eventually-shared",
            "every-request-eventually-answered",
            "mission-completes",
        ),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": ("one-active-behaviour",),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "two-robots-one-heavy-crash": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": (),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": ("no-stuck-behaviour",),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": (),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "two-robots-urgent-help": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (),
        "parker-suppression": (
            "every-heavy-box-eventually-shared",
            "every-request-eventually-answered",
            "mission-completes",
        ),
        "no-help-boost": (
            "every-heavy-box-eventually-shared",
            "every-request-eventually-answered",
            "mission-completes",
        ),
        "single-help-request": (),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": (),
        "solo-heavy": (),
        "late-delivery": (
            "delivery-within-bound",
            "every-heavy-box-eventually-shared",
            "every-request-eventually-answered",
            "mission-completes",
        ),
    },
    "three-robots-one-heavy": {
        "": (),
        "no-impatience-reset": ("help-answered-only-after-reset",),
        "no-arbitration": ("at-most-two-per-task", "handshake-in-order", "joint-push-held"),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": ("one-active-behaviour",),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "three-robots-partial-fault": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": ("at-most-two-per-task", "handshake-in-order", "joint-push-held"),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": (),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": ("one-active-behaviour",),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "four-robots-two-heavy": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": ("one-active-behaviour",),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "four-robots-one-heavy": {
        "": (),
        "no-impatience-reset": ("help-answered-only-after-reset",),
        "no-arbitration": ("at-most-two-per-task", "handshake-in-order", "joint-push-held"),
        "parker-suppression": (),
        "no-help-boost": (),
        "single-help-request": ("joint-push-held",),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": (),
        "solo-heavy": ("heavy-box-never-moves-alone",),
        "late-delivery": ("delivery-within-bound",),
    },
    "three-robots-priority-crash": {
        "": (),
        "no-impatience-reset": (),
        "no-arbitration": (
            "at-most-two-per-task",
            "handshake-in-order",
            "priority-preemption-possible",
        ),
        "parker-suppression": ("priority-preemption-possible",),
        "no-help-boost": ("priority-preemption-possible",),
        "single-help-request": (),
        "no-help": ("every-heavy-box-eventually-shared", "mission-completes"),
        "no-give-up": (),
        "no-saturation": ("motivation-bounded",),
        "no-inhibition": ("one-active-behaviour",),
        "solo-heavy": (),
        "late-delivery": ("delivery-within-bound",),
    },
}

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
    """spec/checking.md section 4: exactly the expected properties are violated; the others
    hold (or are n/a)."""
    got = _verdicts(scenario, mutant)
    violated = {p for p, status in got.items() if status == VIOLATED}
    assert violated == set(EXPECTED[scenario][mutant])
    allowed = {HOLDS, NOT_APPLICABLE} | ({UNKNOWN} if (scenario, mutant) in BOUNDED else set())
    assert {status for p, status in got.items() if p not in violated} <= allowed


BY_CONSTRUCTION = {"no-deadlock"}
"""Properties no mutant can break: a mutant changes the rules, never the environment that
makes them hold (spec/properties.md 3.9, section 5)."""


def test_every_property_holds_on_the_model_and_bites() -> None:
    """spec/checking.md section 4: the model violates nothing; every mutant is caught; every
    property catches one, but those that hold by construction."""
    names = {p.name for p in CATALOGUE} - BY_CONSTRUCTION
    assert all(EXPECTED[s][""] == () for s in EXPECTED)
    for mutant in MUTANTS:
        assert any(EXPECTED[s][mutant] for s in EXPECTED), f"{mutant} is caught by nothing"
    caught = {p for s in EXPECTED for m in MUTANTS for p in EXPECTED[s][m]}
    assert caught == names, f"never violated: {names - caught}"
    assert set(EXPECTED) == {s for s in CHECKED if not s.endswith("-lossy")}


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
    assert {v.status for v in verdicts} <= {HOLDS, NOT_APPLICABLE}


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
    rows = json.loads(done.stdout)
    row = next(r for r in rows if r["property"] == "heavy-box-never-moves-alone")
    assert row["verdict"] == "violated"
    assert Path(row["counterexample"]).exists()
    bounded = cli("check", two, "--max-states", "10", "--out", str(tmp_path))
    assert bounded.returncode == 2
    assert "unknown" in bounded.stdout
    assert "max-states" in bounded.stdout


def test_every_rendering_reads_one_report(tmp_path: Path) -> None:
    """spec/checking.md sections 2 and 5: the lines, the verdict table and --json all render
    one CheckReport: the same verdicts in the same order, and the counterexample it wrote."""
    file = str(SCENARIOS / "two-robots-one-heavy.yaml")
    scenario = dataclasses.replace(load_scenario(file), mutant="solo-heavy")
    report = commands.check_scenario(PythonEngine(), file, scenario, CATALOGUE, Bounds(), tmp_path)
    rows = json.loads(render.check_json([report]))
    assert [r["verdict"] for r in rows] == [j.verdict.status for j in report.judged]
    assert render.check_table([report], CATALOGUE)[-1].split()[2:-2] == [
        render.MARKS[j.verdict.status] for j in report.judged
    ]
    text = render.check_text(report, quiet=True)
    for row in rows:
        assert any(line.startswith(f"  {row['property']:36} {row['kind']:11}") for line in text)
    (written,) = [j.written for j in report.judged if j.written is not None]
    (row,) = [r for r in rows if "counterexample" in r]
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
