"""What a verdict says (spec/checking.md section 2): an n/a's reason, a vacuous holds, a
bounded unknown, the summary, --json and --strict; the words of properties.md section 2,
"Vacuity". Small scenarios only: tiny files written here and the two-robot standard ones.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from model_check import render
from model_check.bfs.check import check
from model_check.engine import Bounds, Status
from model_check.properties import BY_NAME, CATALOGUE
from model_check.standard import SCENARIOS
from reference.model import initial, successors
from reference.scenario_yaml import load_scenario

from .conftest import cli

TWO = str(SCENARIOS / "two-robots-one-heavy.yaml")
THREE = str(SCENARIOS / "three-robots-one-heavy.yaml")
ONE_ROBOT = """name: one-robot-light
robots:
  - {id: r0, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 2}
"""
LIGHT = """name: two-robots-light
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 2}
"""
WEAKENED = """name: two-robots-one-weakened
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 2}
faults:
  - {robot: r1, kind: partial, strength: 0, window: [1, 2]}
"""
ONLY_R0 = "only robot r0 can still push once faults happen (strength 2), and box b0 (weight 3)"


def _file(tmp_path: Path, text: str) -> str:
    name = text.split("\n", 1)[0].removeprefix("name: ")
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return str(path)


def _json(done: object) -> dict[str, object]:
    data = json.loads(done.stdout)  # type: ignore[attr-defined]
    assert isinstance(data, dict)
    return data


def _rows(data: dict[str, object]) -> dict[str, dict[str, object]]:
    rows = data["verdicts"]
    assert isinstance(rows, list)
    return {r["property"]: r for r in rows}


# --- 2.2 n/a says its reason -----------------------------------------------------------------
def test_na_names_the_robot_and_the_box(tmp_path: Path) -> None:
    """spec/checking.md 2.2: when only one robot can still push, the n/a of a scenario-wide
    assumption (joint-push-held's) says which robot and which box, in the text, the summary
    and --json's reason; the liveness properties judge their assumption per run (spec
    properties.md section 2) and so are decided here, on the runs where r1 keeps its strength."""
    file = _file(tmp_path, WEAKENED)
    done = cli("check", file, "--quiet", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stdout.splitlines() if x.startswith("  joint-push-held "))
    assert f"n/a: {ONLY_R0} needs two" in line
    assert "any two robots" not in done.stdout  # the two-robot clause is not quoted
    assert "summary: 12 holds (0 vacuous), 0 VIOLATED, 0 unknown, 2 n/a" in done.stdout
    # past 100 columns, the reason on its own line and the scenario under it (checking.md 2.2)
    assert f"  n/a, {ONLY_R0} needs two:\n    two-robots-one-weakened: joint-push-held\n" in (
        done.stdout
    )
    data = _json(cli("check", file, "--json", "--out", str(tmp_path / "t")))
    rows = _rows(data)
    assert rows["joint-push-held"]["reason"] == f"{ONLY_R0} needs two"
    assert rows["mission-completes"]["verdict"] == "holds"
    assert rows["priority-preemption-possible"]["reason"] == "every box has priority 0"
    assert rows["one-active-behaviour"]["reason"] is None
    summary = data["summary"]
    assert isinstance(summary, dict)
    assert summary["n/a"] == 2
    reasons = {r["reason"]: r["properties"] for r in summary["n/a_reasons"]}
    assert reasons[f"{ONLY_R0} needs two"] == ["joint-push-held"]


def test_na_reasons_of_the_other_assumptions() -> None:
    """spec/checking.md 2.2: a crash, a pair too weak, a channel that makes a robot look
    silent, and no priorities to tell apart each name what breaks the assumption."""
    crash = load_scenario(SCENARIOS / "two-robots-one-heavy-crash.yaml")
    assert BY_NAME["joint-push-held"].not_applicable(crash) == "robot r1 may crash"
    two = load_scenario(TWO)
    weak = dataclasses.replace(
        two, boxes=(dataclasses.replace(two.boxes[0], weight=5),), name="weak"
    )
    pair = (
        "robot r0 (2) and robot r1 (2), the weakest pair once faults happen, cannot push box"
        " b0 (weight 5) together"
    )
    assert BY_NAME["joint-push-held"].not_applicable(weak) == pair
    # no run of weak ends where the pair can move the box: its liveness n/a names the pair
    (live,) = check(weak, [BY_NAME["every-request-eventually-answered"]])[1]
    assert live.status == Status.NOT_APPLICABLE
    assert live.detail.startswith(
        f"no run ends where the survivors can move every box left: {pair}"
    )
    lossy = load_scenario(SCENARIOS / "two-robots-one-heavy-lossy.yaml")
    if not BY_NAME["joint-push-held"].applies(lossy):
        assert "may look silent" in BY_NAME["joint-push-held"].not_applicable(lossy)
    tight = dataclasses.replace(two, channel=dataclasses.replace(two.channel, loss_budget=9))
    assert (
        BY_NAME["joint-push-held"]
        .not_applicable(tight)
        .startswith("robot r0 may look silent: (loss_budget 9 + 1) * period")
    )
    assert BY_NAME["mission-completes"].applies(tight)  # only joint-push-held assumes it
    (v,) = check(two, [BY_NAME["priority-preemption-possible"]])[1]
    assert (v.status, v.detail) == (Status.NOT_APPLICABLE, "every box has priority 0")


# --- 2.3 vacuous holds -----------------------------------------------------------------------
def test_vacuous_holds_names_what_never_happened(tmp_path: Path) -> None:
    """spec/checking.md 2.3 and properties.md 2 "Vacuity": one robot and a light box: no copy
    is ever in flight, no acceptance sent, no pair pushes, no heavy box, nobody waits; the box
    does move short of the wall, so heavy-box-never-moves-alone is not vacuous."""
    file = _file(tmp_path, ONE_ROBOT)
    done = cli("check", file, "--quiet", "--verbose", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    lines = _verdict_lines(done.stdout)
    assert (
        "holds (vacuous: no message copy ever in flight): exhaustive, 6 states"
        in (lines["delivery-within-bound"])
    )
    assert "holds (vacuous: no heavy box)" in lines["every-heavy-box-eventually-shared"]
    assert "vacuous" not in lines["heavy-box-never-moves-alone"]
    assert "vacuous" not in lines["mission-completes"]  # never vacuous: always an instance
    assert "summary: 13 holds (6 vacuous), 0 VIOLATED, 0 unknown, 1 n/a" in done.stdout
    assert (
        "  vacuous, no acceptance ever sent: one-robot-light: help-answered-only-after-reset"
        in (done.stdout)
    )
    table = next(x for x in done.stdout.splitlines() if x.startswith("  one-robot-light "))
    marks = ["+", "+", "+", "~", "+", "~", "~", "~", "+", "+", "~", "~", "+", "-"]
    assert table.split()[1:15] == marks
    data = _json(cli("check", file, "--json", "--out", str(tmp_path / "t")))
    rows = _rows(data)
    assert rows["every-request-eventually-answered"]["vacuous"] == "no robot ever asked for help"
    assert rows["every-request-eventually-answered"]["verdict"] == "holds"
    assert rows["no-deadlock"]["vacuous"] is None
    summary = data["summary"]
    assert isinstance(summary, dict)
    assert (summary["holds"], summary["vacuous"]) == (13, 6)
    nevers = {r["reason"] for r in summary["vacuous_reasons"]}
    assert "no pair ever pushed a box jointly" in nevers


def test_a_property_exercised_is_not_vacuous() -> None:
    """properties.md 2 "Vacuity": on two-robots-one-heavy every trigger happens (a request,
    an acceptance, a joint push): nothing holds vacuously; under no-help no acceptance is
    ever sent, and the handshake's step properties hold vacuously."""
    two = load_scenario(TWO)
    assert all(v.vacuous is None for v in check(two, CATALOGUE)[1])
    no_help = dataclasses.replace(two, mutant="no-help")
    vacuous = {v.prop.name: v.vacuous for v in check(no_help, CATALOGUE)[1] if v.vacuous}
    assert vacuous["help-answered-only-after-reset"] == "no acceptance ever sent"
    assert vacuous["joint-push-held"] == "no pair ever pushed a box jointly"
    assert all(
        v.status == Status.HOLDS for v in check(no_help, CATALOGUE)[1] if v.prop.name in vacuous
    )


def test_vacuity_is_the_trigger_over_the_reachable_graph() -> None:
    """properties.md 2 "Vacuity": a property holds vacuously exactly when its trigger holds in
    no reachable state and on no step, judged here by a plain walk over ``successors``."""
    for name, mutant in (("two-robots-one-heavy", "no-help"), ("two-robots-urgent-help", "")):
        sc = dataclasses.replace(load_scenario(SCENARIOS / f"{name}.yaml"), mutant=mutant)
        seen, todo, states, steps = {initial(sc)}, [initial(sc)], [initial(sc)], []
        while todo:
            s = todo.pop()
            for choice, t in successors(sc, s):
                steps.append((s, choice, t))
                if t not in seen:
                    seen.add(t)
                    todo.append(t)
                    states.append(t)
        for v in check(sc, CATALOGUE)[1]:
            trig = v.prop.vacuity
            if v.status != Status.HOLDS or trig is None:
                continue
            happens = trig.scenario(sc) and (
                (trig.state is None and trig.step is None)
                or (trig.state is not None and any(trig.state(sc, s) for s in states))
                or (trig.step is not None and any(trig.step(sc, *st) for st in steps))
            )
            assert (v.vacuous is None) == happens, (name, mutant, v.prop.name)


# --- 2.4 bounded results ---------------------------------------------------------------------
def test_a_bound_says_how_far_the_search_got(tmp_path: Path) -> None:
    """spec/checking.md 2.4: a safety property under a bound says how many states it judged,
    the depth to which the search is complete and the frontier; liveness stays plain."""
    done = cli("check", THREE, "--max-states", "50", "--quiet", "--out", str(tmp_path))
    assert done.returncode == 2
    lines = _verdict_lines(done.stdout)
    assert lines["one-active-behaviour"].endswith(
        "unknown (max-states 50): no violation among 50 states, complete to depth 8,"
        " frontier at depth 9"
    )
    assert lines["mission-completes"].endswith(
        "unknown (max-states 50): no verdict short of the whole graph"
    )
    assert "summary: 0 holds (0 vacuous), 0 VIOLATED, 13 unknown, 1 n/a" in done.stdout
    data = _json(cli("check", THREE, "--max-states", "50", "--json", "--out", str(tmp_path)))
    rows = _rows(data)
    row = rows["handshake-in-order"]
    assert (row["verdict"], row["bound"], row["limit"]) == ("unknown", "max-states", 50)
    assert (row["complete_depth"], row["frontier_depth"]) == (8, 9)
    (search,) = data["scenarios"]  # type: ignore[misc]
    assert (search["states"], search["stopped"], search["exhaustive"]) == (50, "max-states", False)
    assert rows["priority-preemption-possible"]["bound"] is None  # n/a


def test_the_complete_depth_is_complete() -> None:
    """spec/checking.md 2.4: "complete to depth D" means every state within D steps of the
    initial state was found (and judged): the graph holds as many states of depth <= D as a
    plain walk over ``successors`` finds."""
    sc = load_scenario(THREE)
    for limit in (20, 50, 70):
        graph, verdicts = check(sc, CATALOGUE, Bounds(max_states=limit))
        reach = verdicts[0].reach
        assert reach is not None
        assert reach.complete_depth is not None
        level = {initial(sc)}
        found = set(level)
        for _ in range(reach.complete_depth):
            level = {t for s in level for _, t in successors(sc, s)} - found
            found |= level
        within = [u for u in range(graph.states) if graph.depth(u) <= reach.complete_depth]
        assert len(within) == len(found)
        assert reach.frontier_depth == graph.max_depth


def test_max_depth_is_a_bounded_verdict(tmp_path: Path) -> None:
    """spec/checking.md 2.4: --max-depth K on a safety property: no violation up to depth K,
    still unknown and exit 2; liveness plain unknown."""
    done = cli("check", THREE, "--max-depth", "4", "--quiet", "--out", str(tmp_path))
    assert done.returncode == 2
    lines = _verdict_lines(done.stdout)
    assert "unknown (max-depth 4): no violation up to depth 4 (" in lines["no-deadlock"]
    assert "holds" not in lines["no-deadlock"]
    assert "up to depth" not in lines["no-stuck-behaviour"]
    first = check(load_scenario(THREE), CATALOGUE, Bounds(max_depth=4))[1][0]
    assert render.verdict_line(first) == lines["one-active-behaviour"].split(None, 2)[2]


# --- 2.5 --strict ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("scenario", "args", "plain", "strict"),
    [
        (TWO, ("--property", "mission-completes"), 0, 0),  # exercised
        (TWO, (), 0, 1),  # priority-preemption-possible is n/a
        ("one-robot", ("--property", "delivery-within-bound"), 0, 1),  # vacuous
        ("weakened", ("--property", "joint-push-held"), 0, 1),  # n/a (a scenario-wide assumption)
        (TWO, ("--mutant", "solo-heavy"), 1, 1),  # a violation
        (TWO, ("--max-states", "10"), 2, 2),  # a bound
    ],
)
def test_strict_exit_codes(
    scenario: str, args: tuple[str, ...], plain: int, strict: int, tmp_path: Path
) -> None:
    """spec/checking.md 2.5: --strict makes an n/a and a vacuous holds exit 1; a violation
    stays 1 and a bound 2."""
    file = {"one-robot": lambda: _file(tmp_path, ONE_ROBOT)}.get(scenario)
    file = file or {"weakened": lambda: _file(tmp_path, WEAKENED)}.get(scenario)
    path = file() if file else scenario
    out = ("--quiet", "--out", str(tmp_path / "t"))
    assert cli("check", path, *args, *out).returncode == plain
    assert cli("check", path, *args, *out, "--strict").returncode == strict


def test_help_documents_the_exit_codes() -> None:
    done = cli("check", "--help")
    assert "--strict" in done.stdout
    said = " ".join(done.stdout.split())
    assert (
        "exit codes: 0 every property holds, is n/a or has no witness (--simulate: or has no"
        in said
    )
    assert "violation) 1 a property is" in said
    assert "(with --strict, also: one is n/a, holds vacuously or has no witness)" in said


def _verdict_lines(stdout: str) -> dict[str, str]:
    """check's verdict lines by property, those above the matrix (whose staircase of names
    is indented too)."""
    above = stdout.split("\nverdicts (")[0]
    return {x.split()[0]: x for x in above.splitlines() if x.startswith("  ")}
