"""The conformance oracle (spec/conformance.md): vectors, explanations, the API, the command
line, and the fuzz test that it never crashes and never calls a contradiction conforming."""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections import Counter
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model_check import render
from model_check.cli import conform as conform_cli
from model_check.cli import main
from model_check.conformance import oracle as oracle_module
from model_check.conformance.explain import divergence_lines
from model_check.conformance.oracle import (
    Divergence,
    Oracle,
    _deliverable,
    _may_match,
    conform,
)
from model_check.conformance.tally import Tally
from model_check.conformance.tally import judge as judge_step
from model_check.conformance.vectors import FOLDER, manifest, vectors
from model_check.engine import Bounds, default_memory_mib
from model_check.report import ConformReport
from model_check.strategies import event_logs, runs, scenarios
from reference.errors import LogError
from reference.formats.event_log import COMPLETABLE, Line, dumps, open_log, parse_log, read_log
from reference.model import Message, State, choices, initial, iter_choices, step
from reference.observe import Event, observe
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

from .conftest import LOG_FIELDS, SCENARIO_DIR, cli

ROOT = Path(__file__).resolve().parent.parent
EXPECTED = [json.loads(x) for x in (FOLDER / "expected.jsonl").read_text().splitlines()]
SCENARIOS = {p.stem: load_scenario(p) for p in sorted(SCENARIO_DIR.glob("*.yaml"))}
THREE = SCENARIOS["three-robots-one-heavy"]
FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def tally(lines: list[Line]) -> Tally:
    out = Tally()
    for ln in lines:
        out.add(ln.number, ln.event)
    return out


def judge(scenario: Scenario, lines: list[dict[str, Any]], bounds: Bounds = Bounds()) -> Any:
    data = "".join(dumps(x) for x in lines).encode()
    return conform(scenario, parse_log(data, scenario, "log.jsonl"), bounds)


# --- section 5: the vectors ------------------------------------------------------------------
def test_the_vectors_regenerate_identically() -> None:
    """traces/conformance/ holds exactly what model_check/conformance/vectors.py writes, and
    nothing else."""
    made = vectors()
    for v in made:
        kept = FOLDER / v.name
        assert kept.exists(), f"missing {v.name}: run python -m model_check.conformance.vectors"
        assert kept.read_text() == v.text, f"{v.name} differs from what vectors.py writes"
    assert (FOLDER / "expected.jsonl").read_text() == manifest(made)
    assert {p.name for p in FOLDER.glob("*.jsonl")} == {v.name for v in made} | {"expected.jsonl"}


def test_every_scenario_has_conforming_and_diverging_vectors() -> None:
    """Section 5: each standard scenario has simulator logs in full and partial observation,
    and logs of implementation bugs."""
    for name in SCENARIOS:
        rows = [r for r in EXPECTED if r["log"].startswith(name + ".")]
        verdicts = Counter(r["verdict"] for r in rows if r["scenario"].endswith(f"/{name}.yaml"))
        assert verdicts["conforms"] == 6, name
        assert verdicts["diverges"] >= 3, name
    bugs = {r["log"].split(".")[-2] for r in EXPECTED if r["verdict"] == "diverges"}
    assert bugs == {
        "wrong-factor",
        "missing-reset",
        "two-helpers",
        "never-rebroadcast",
        "out-of-order",
        "acted-on-lost",
    }


@pytest.mark.parametrize("row", EXPECTED, ids=[r["log"] for r in EXPECTED])
def test_every_vector_gets_its_expected_verdict(row: dict[str, Any]) -> None:
    scenario = load_scenario(ROOT / row["scenario"])
    verdict = conform(scenario, read_log(FOLDER / row["log"], scenario), Bounds(max_seconds=120))
    assert verdict.status == row["verdict"], verdict
    if row["verdict"] == "diverges":
        assert verdict.divergence is not None
        assert verdict.divergence.tick == row["tick"], verdict
        assert verdict.divergence.why, "a divergence says why"


# --- section 3: explanations -----------------------------------------------------------------
def test_the_example_of_the_spec_is_the_oracles_own_words() -> None:
    """spec/conformance.md section 3 quotes a report: it is what the oracle prints."""
    spec = (ROOT / "spec" / "conformance.md").read_text()
    block = spec.split("a log of an implementation\nthat forgot the impatience reset")[1]
    quoted = block.split("```")[1].strip("\n").splitlines()
    log = FOLDER / "three-robots-one-heavy.missing-reset.jsonl"
    verdict = conform(THREE, read_log(log, THREE))
    assert verdict.divergence is not None
    assert divergence_lines(verdict.divergence) == quoted


def _full_log(scenario: Scenario, seed: int) -> list[dict[str, Any]]:
    return [json.loads(x) for x in (FOLDER / f"{scenario.name}.seed{seed}.full.jsonl").open()]


def test_a_wrong_factor_is_named_with_the_factors_of_equation_1() -> None:
    """An activation the model does not make: the report gives the motivation and theta."""
    lines = _full_log(THREE, 1)
    at = next(i for i, x in enumerate(lines) if x["kind"] == "activate" and x["task"] == "help")
    fake = dict(lines[at], tick=lines[at]["tick"] - 1)
    before = next(i for i, x in enumerate(lines) if x.get("tick") == fake["tick"])
    lines.insert(before, fake)
    verdict = judge(THREE, lines)
    d = verdict.divergence
    assert verdict.status == "diverges"
    assert d is not None
    assert d.line == before + 1
    assert d.says.startswith(f"the log says {fake['robot']} activated help")
    assert any("equation (1)" in w and "theta = 6" in w for w in d.why)


LATER_LINES = {
    "motivation": {
        "kind": "motivation",
        "task": "help",
        "box": "b0",
        "requester": "r0",
        "value": 6,
    },
    "receive": {"kind": "receive", "from": "r0", "message": "start", "box": "b0", "helper": "r1"},
    "send": {"kind": "send", "message": "prepared", "box": "b0", "requester": "r0"},
}


@pytest.mark.parametrize("before", [False, True], ids=["after-the-fault", "before-the-fault"])
@pytest.mark.parametrize("kind", sorted(LATER_LINES))
def test_a_crash_and_another_line_of_the_robot_in_its_tick_are_named_as_the_conflict(
    kind: str, before: bool
) -> None:
    """spec/conformance.md section 3 and D32: the log says r1 crashed at tick 9 and has another
    line of r1 at tick 9 (in either order). No run has both; the reason given is that
    conflict, with both lines, never a copy in flight or the fault's window."""
    crash = SCENARIOS["two-robots-one-heavy-crash"]
    lines = _full_log(crash, 1)
    at = next(i for i, x in enumerate(lines) if x["kind"] == "fault")
    assert (lines[at]["tick"], lines[at]["robot"], lines[at]["fault"]) == (9, "r1", "crash")
    lines.insert(at if before else at + 1, {"tick": 9, "robot": "r1", **LATER_LINES[kind]})
    fault, other = (at + 2, at + 1) if before else (at + 1, at + 2)
    d = judge(crash, lines).divergence
    assert d is not None
    assert d.tick == 9
    assert d.line in (fault, other)
    assert len(d.why) == 1, d.why
    assert d.why[0].startswith(f"the log says r1 crashed in this tick (line {fault}) and also")
    assert f"(line {other}): a robot that crashes shows its fault and nothing else" in d.why[0]
    assert "D32" in d.why[0]


def test_a_line_of_a_robot_the_furthest_run_crashes_is_explained_by_the_crash() -> None:
    """spec/conformance.md section 3 and D32: with faults not complete, a motivation line of r1
    in the tick where the run that gets furthest crashes it is explained by that crash, not by
    the factors of a robot that no longer has any ('nobody helps itself')."""
    crash = SCENARIOS["two-robots-one-heavy-crash"]
    lines = _full_log(crash, 1)
    lines[0]["complete"].remove("fault")
    at = next(i for i, x in enumerate(lines) if x["kind"] == "fault")
    lines[at] = {"tick": 9, "robot": "r1", **LATER_LINES["motivation"], "value": 0}
    d = judge(crash, lines).divergence
    assert d is not None
    assert (d.tick, d.line) == (9, at + 1)
    assert d.why == [
        "r1 crashes in this tick in the run that gets furthest, and a robot that crashes shows "
        "its fault and nothing else (D32)"
    ]


@pytest.mark.parametrize(
    ("log", "periodic"),
    [
        ("two-robots-one-heavy.never-rebroadcast.jsonl", True),
        ("four-robots-one-heavy.two-helpers.jsonl", False),
        ("three-robots-partial-fault.never-rebroadcast.jsonl", False),
    ],
    ids=["a-request-not-repeated", "prepared-when-a-search-ends", "request-naming-a-new-partner"],
)
def test_the_period_is_given_as_the_reason_only_where_the_period_decides(
    log: str, periodic: bool
) -> None:
    """spec/conformance.md section 3 and D13: the note that a robot re-broadcasts its phase's
    message every period comes only with a message the period decides (the robot stays in its
    phase, and the message is that phase's), not with one a transition sends: a preparation
    report when a search ends, a request naming a new partner."""
    scenario = SCENARIOS[log.split(".")[0]]
    verdict = conform(scenario, read_log(FOLDER / log, scenario))
    assert verdict.divergence is not None
    assert "sent" in verdict.divergence.says
    notes = [w for w in verdict.divergence.why if "re-broadcasts its phase's message" in w]
    assert len(notes) == int(periodic), verdict.divergence.why


def test_an_event_after_the_mission_is_a_divergence() -> None:
    lines = _full_log(SCENARIOS["two-robots-one-heavy"], 1)
    end = lines[-1]["tick"]
    lines[-1:] = [
        {"tick": end + 2, "robot": "r0", "kind": "send", "message": "ready"},
        {"tick": end + 2, "kind": "end"},
    ]
    d = judge(SCENARIOS["two-robots-one-heavy"], lines).divergence
    assert d is not None
    assert d.tick == end + 2
    assert "after the mission ended" in d.says
    quiet = _full_log(SCENARIOS["two-robots-one-heavy"], 1)
    quiet[-1] = {"tick": end + 5, "kind": "end"}
    assert judge(SCENARIOS["two-robots-one-heavy"], quiet).status == "conforms"


# --- section 2, "Silent stretches" and "Bounds": long empty stretches ---------------------------
LONG = 10**9  # the largest end tick spec/event-log.md allows


def _silent(scenario: Scenario, complete: list[str], gaps: list[list[int]], *events: Any) -> Any:
    header = {**_full_log(scenario, 1)[0], "complete": complete, "gaps": gaps}
    return [header, *events, {"tick": LONG, "kind": "end"}]


@pytest.mark.parametrize("wide", [4096, 1], ids=["breadth-first", "depth-first"])
@pytest.mark.parametrize(
    ("complete", "gaps"), [([], []), (list(COMPLETABLE), [[1, LONG]])], ids=["nothing", "a-gap"]
)
def test_a_huge_silent_stretch_conforms(wide: int, complete: list[str], gaps: Any) -> None:
    """spec/conformance.md section 2, "Silent stretches": a run that ends its mission and idles
    to tick 10^9 conforms, without a step per tick (a step bound far below 10^9 holds)."""
    sc = SCENARIOS["two-robots-one-heavy"]
    lines = _silent(sc, complete, gaps)
    log = parse_log("".join(dumps(x) for x in lines).encode(), sc)
    oracle = Oracle(sc, log.complete, log.gaps, Bounds(max_states=10**5), wide=wide)
    verdict = oracle.finish(log.end, log.end_line)
    assert (verdict.status, verdict.ticks) == ("conforms", LONG), verdict


def test_a_line_after_a_huge_silent_stretch_is_judged() -> None:
    """spec/conformance.md section 2: the skip is exact, so a move logged after the mission
    ended, a billion ticks in, is the divergence the model's terminal state gives."""
    sc = SCENARIOS["two-robots-one-heavy"]
    moved = {"tick": LONG - 1, "kind": "moved", "box": "b0", "remaining": 3}
    verdict = judge(sc, _silent(sc, [], [], moved), Bounds(max_states=10**5))
    assert verdict.status == "diverges"
    assert (verdict.divergence.line, verdict.divergence.tick) == (2, LONG - 1)
    assert "after the mission ended" in verdict.divergence.says


def test_a_huge_stretch_past_the_search_ends_unknown_at_a_bound() -> None:
    """spec/conformance.md section 2, "Bounds": depth first cannot prove this divergence
    without entering every tick of the stretch, so the step bound ends it as unknown."""
    sc = SCENARIOS["three-robots-one-heavy-lossy"]
    moved = {"tick": LONG - 1, "kind": "moved", "box": "b0", "remaining": 3}
    verdict = judge(sc, _silent(sc, [], [], moved), Bounds(max_states=20000))
    assert verdict.status == "unknown"
    assert verdict.exit_code == 2
    assert verdict.bound is not None
    assert verdict.bound.startswith("max-states: 20000")


@pytest.mark.parametrize("name", ["two-robots-one-heavy-crash", "three-robots-one-heavy"])
@pytest.mark.parametrize("complete", [[], ["fault", "moved"], ["activate"]])
def test_the_silent_skip_gives_the_frontier_of_every_tick(name: str, complete: list[str]) -> None:
    """spec/conformance.md section 2, "Silent stretches": after a skip the frontier is, in
    order, the one stepping every tick gives, and a divergence is at the same tick."""
    sc = SCENARIOS[name]
    for end in (1, 9, 40, 97):
        stepped = Oracle(sc, complete)
        stepped._file(1, end, Tally(), 1.5)
        diverged = None
        try:
            while stepped.tick < end:
                assert stepped._advance()
        except Divergence as d:
            diverged = d.tick
        skipped = Oracle(sc, complete)
        verdict = skipped.finish(end)
        assert (verdict.divergence.tick if verdict.divergence else None) == diverged, end
        if diverged is None:
            assert list(skipped.frontier) == list(stepped.frontier), end


@pytest.mark.parametrize("wide", [4, 50])
def test_the_widest_frontier_counts_the_tick_that_goes_depth_first(wide: int) -> None:
    """spec/conformance.md section 2, "The search", and the fields of --json: once a tick's
    frontier passes ``wide`` the oracle goes depth first; the widest frontier it reports is
    then at least ``wide + 1`` (that tick's, never held whole) and says so, not the one of
    a tick before or the one state a depth-first run holds per tick."""
    sc = SCENARIOS["two-robots-one-heavy-lossy"]
    log = read_log(FOLDER / "two-robots-one-heavy-lossy.seed3.sends-only.jsonl", sc)

    def run(wide: int) -> Any:
        oracle = Oracle(sc, log.complete, log.gaps, wide=wide)
        for line in log.lines:
            oracle.feed(line)
        return oracle.finish(log.end, log.end_line)

    breadth, depth = run(10**6), run(wide)
    assert (breadth.status, breadth.depth_first) == ("conforms", None)
    assert depth.status == "conforms"
    assert depth.depth_first is not None
    assert wide < depth.widest <= breadth.widest
    report = ConformReport("run.jsonl", sc.name, depth)
    assert json.loads(render.conform_json(report))["depth_first_from"] == depth.depth_first
    said = f"widest search at least {depth.widest} states, depth first from tick "
    assert said + str(depth.depth_first) in render.conform_text(report)[0]


# --- section 2, "Reading and memory" and "Bounds": a log judged as it is read ------------------
MOTIVATION = {
    "tick": 1,
    "robot": "r0",
    "kind": "motivation",
    "task": "push",
    "box": "b0",
    "value": 2,
}


def _one_long_tick(tmp_path: Path, lines: int) -> Path:
    """A log of two-robots-one-heavy whose ``lines`` events are all of tick 1 (so reading them
    judges nothing), then a line that is not JSON."""
    path = tmp_path / "long.jsonl"
    header = _full_log(SCENARIOS["two-robots-one-heavy"], 1)[0]
    path.write_text(dumps(header) + dumps(MOTIVATION) * lines + "not json\n")
    return path


def test_the_bounds_hold_while_the_log_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """spec/conformance.md section 2, "Bounds": time and memory are looked at every
    CHECK_EVERY lines read, judged or not; a bound hit there names the line, and the rest of
    the log is not read (the line that is not JSON is never reached)."""
    sc = SCENARIOS["two-robots-one-heavy"]
    path = _one_long_tick(tmp_path, 100)
    monkeypatch.setattr(oracle_module, "CHECK_EVERY", 10)
    with open_log(path, sc) as log:
        verdict = conform(sc, log, Bounds(max_memory_mib=1))
    assert (verdict.status, verdict.ticks) == ("unknown", 0)
    assert verdict.bound == "max-memory: 1 MiB resident, reading line 11 at tick 1"
    clock = itertools.count()  # one second per look: the clock starts at 0 with the oracle
    monkeypatch.setattr(oracle_module, "time", SimpleNamespace(monotonic=lambda: next(clock)))
    with open_log(path, sc) as log:
        verdict = conform(sc, log, Bounds(max_seconds=3))
    assert verdict.bound == "max-seconds: 3 s, reading line 31 at tick 1"
    with open_log(path, sc) as log, pytest.raises(LogError, match=r"long\.jsonl:102: not JSON"):
        conform(sc, log, Bounds(max_seconds=1000))


def test_conform_stops_reading_at_a_bound(tmp_path: Path) -> None:
    """spec/conformance.md section 2, "Bounds", from the command line: exit 2, unknown, the
    line reached, and no complaint about the line it never read."""
    path = _one_long_tick(tmp_path, 300)
    done = cli(
        "conform", str(SCENARIO_DIR / "two-robots-one-heavy.yaml"), str(path), "--max-memory", "1"
    )
    assert done.returncode == 2, done.stderr
    assert done.stdout == (
        f"{path}: unknown: a bound was hit (max-memory: 1 MiB resident, reading line 257 at "
        "tick 1); judged up to tick 0\n"
    )
    assert done.stderr == ""


def test_breadth_first_the_oracle_holds_a_few_ticks_of_a_long_log(tmp_path: Path) -> None:
    """spec/conformance.md section 2, "Reading and memory": while judging a log of 3000 ticks
    the oracle holds the lines of the tick being judged and a few ticks of runs, however far
    into the log it is."""
    sc = SCENARIOS["two-robots-one-heavy-crash"]
    path = tmp_path / "long.jsonl"
    scenario_file = str(SCENARIO_DIR / "two-robots-one-heavy-crash.yaml")
    main(["simulate", scenario_file, "--ticks", "3000", "--quiet", "--log", str(path)])
    with open_log(path, sc) as log:
        oracle = Oracle(sc, log.complete, log.gaps)
        for line in log:
            oracle.feed(line)
            assert len(oracle._blocks) <= 3, line
        assert log.end is not None
        verdict = oracle.finish(log.end, log.end_line)
    assert (verdict.status, verdict.ticks) == ("conforms", 3000), verdict
    for node in oracle.frontier.values():
        run: Any = node
        ticks = 0
        while run.parent is not None:
            run, ticks = run.parent, ticks + 1
        assert ticks <= 2 * oracle._memory


def test_the_tick_being_read_is_held_as_its_tally_not_its_lines() -> None:
    """spec/event-log.md section 5 and spec/conformance.md section 2, "Reading and memory":
    the oracle keeps, of the tick being read, each distinct event once with its count and
    its line numbers as runs, never the lines: 30,000 identical lines, then 30,000 that
    alternate between two events, hold one run and then 15,000 runs of each (what each
    costs in bytes is the measurement's in the spec, not a test's). The verdict and the line
    it names are those of the lines themselves."""
    sc = SCENARIOS["two-robots-one-heavy"]
    header = _full_log(sc, 1)[0]
    r1 = {**MOTIVATION, "robot": "r1"}
    oracle = Oracle(sc, header["complete"], header["gaps"])
    for _ in range(30000):
        oracle.feed(MOTIVATION)
    held = oracle._open
    assert held.count == 30000
    assert [(r.count, len(r.starts)) for r in held.events.values()] == [(30000, 1)]
    for i in range(30000):
        oracle.feed(r1 if i % 2 else MOTIVATION)
    assert held.count == 60000
    assert [(r.count, len(r.starts)) for r in held.events.values()] == [
        (45000, 15000),
        (15000, 15000),
    ]
    runs = held.events[Event("motivation", 0, slot=0, value=2)]
    assert [runs.nth(k) for k in (0, 29999, 30000, 30001)] == [2, 30001, 30002, 30004]
    verdict = oracle.finish(1)
    assert verdict.status == "conforms", verdict


# --- section 3: lines count as a multiset -----------------------------------------------------
def _literal(
    events: list[Event], after: State, lines: list[Line], complete: set[str], after_block: float
) -> list[tuple[float, str, Event]]:
    """Every disagreement of a step with a tick's lines as section 3 words it, line by line in
    file order: the test's own reading of the rule, to hold ``tally.judge`` to."""
    produced = Counter(events)
    out: list[tuple[float, str, Event]] = []
    for ln in lines:
        ev = ln.event
        if ev.kind == "motivation":
            if not after.alive[ev.robot] or after.robots[ev.robot].m[ev.slot] != ev.value:
                out.append((ln.number, "value", ev))
        elif produced[ev] > 0:
            produced[ev] -= 1
        else:
            out.append((ln.number, "unlogged", ev))
    for ev in events:
        if ev.kind in complete and produced[ev] > 0:
            produced[ev] -= 1
            out.append((after_block, "missing", ev))
    return out


@FUZZ
@given(st.data())
def test_a_step_fails_at_the_first_line_it_does_not_produce(data: st.DataObject) -> None:
    """spec/conformance.md section 3: judged event by event, with identical lines among them,
    a step fails where reading the lines one by one in file order first finds it wrong, and
    has as many disagreements."""
    scenario = data.draw(scenarios(max_robots=3, max_boxes=2))
    walked = data.draw(runs(scenario, max_ticks=10))
    before = walked[-1][1] if walked else initial(scenario)
    steps = []
    for choice in choices(scenario, before):
        sent: list[Message] = []
        after = step(scenario, before, choice, sent=sent)
        steps.append((observe(scenario, before, choice, after, sent), after))
    theta = scenario.robots[0].params.theta
    motivations = [
        Event("motivation", r, slot=s, value=v)
        for r in range(scenario.n)
        for s in range(len(before.robots[r].m))
        for v in (0, theta)
    ]
    pool = sorted({e for events, _ in steps for e in events} | set(motivations), key=repr)
    drawn = data.draw(st.lists(st.tuples(st.sampled_from(pool), st.integers(1, 3)), max_size=6))
    events_of_lines = data.draw(st.permutations([e for e, k in drawn for _ in range(k)]))
    lines = [Line(n, 1, e) for n, e in enumerate(events_of_lines, 2)]
    complete = set(data.draw(st.sets(st.sampled_from(COMPLETABLE))))
    after_block = len(lines) + 1.5
    for events, after in steps:
        literal = _literal(events, after, lines, complete, after_block)
        failure, wrong = judge_step(events, after, tally(lines), complete, after_block, False)
        assert wrong == len(literal)
        got = None if failure is None else (failure.position, failure.problem, failure.event)
        assert got == (literal[0] if literal else None)


def test_identical_lines_are_judged_as_one_event() -> None:
    """spec/conformance.md section 3: 20,000 copies of a send at one tick diverge at the
    second copy with the report two copies give. The tick's tally holds the send once, with
    every line number, so a step is compared with one event, not with 20,000 lines (the
    speed of it is the benchmark's to measure, not a test's)."""
    sc = SCENARIOS["four-robots-two-heavy-lossy"]
    lines = [json.loads(x) for x in (FOLDER / f"{sc.name}.seed1.no-found.jsonl").open()]
    at = next(i for i, x in enumerate(lines) if x.get("tick") == 5 and x["kind"] == "send")
    verdicts = []
    for copies in (2, 20000):
        log = parse_log(
            "".join(dumps(x) * (copies if i == at else 1) for i, x in enumerate(lines)).encode(), sc
        )
        verdicts.append(conform(sc, log))
    copied = [ln for ln in log.lines if ln.number >= at + 1][:20000]
    two, many = verdicts
    assert two.divergence is not None
    assert many.divergence is not None
    assert divergence_lines(many.divergence) == divergence_lines(two.divergence)
    assert many.divergence.line == at + 2
    counted = tally(copied)
    assert list(counted.events) == [copied[0].event]
    runs = counted.events[copied[0].event]
    assert [runs.nth(k) for k in range(runs.count)] == [ln.number for ln in copied]
    assert len(runs.starts) == 1, "consecutive lines are one run, however many"


# --- section 4: the API ----------------------------------------------------------------------
def test_feed_raises_at_the_tick_that_has_no_run() -> None:
    """Oracle.feed judges a tick as soon as a later one begins and raises the divergence."""
    row = next(r for r in EXPECTED if r["log"] == "three-robots-one-heavy.missing-reset.jsonl")
    lines = [json.loads(x) for x in (FOLDER / row["log"]).open()]
    oracle = Oracle(THREE)
    raised = None
    for line in lines[1:-1]:
        try:
            oracle.feed(line)
        except Divergence as d:
            raised = d
            break
    assert raised is not None
    assert raised.tick == row["tick"]
    assert line["tick"] == row["tick"] + 1, "raised when the next tick began"
    read = conform(THREE, read_log(FOLDER / row["log"], THREE)).divergence
    assert read is not None
    assert raised.line == read.line, "fed or read from the file, lines are counted alike"
    good = Oracle(THREE)
    for line in _full_log(THREE, 2)[1:-1]:
        good.feed(line)
    verdict = good.finish(_full_log(THREE, 2)[-1]["tick"])
    assert verdict.status == "conforms"
    assert verdict.exit_code == 0


def test_feed_refuses_malformed_events() -> None:
    """spec/conformance.md section 4: ``feed`` refuses a line as ``conform`` refuses it in a
    file, numbered as in a file (the header is line 1, the first event fed line 2)."""
    fresh = Oracle(THREE)
    with pytest.raises(
        LogError, match=r"^line 2: kind: unknown event kind 'bogus' \(expected one of send, "
    ):
        fresh.feed({"tick": 1, "kind": "bogus"})
    with pytest.raises(LogError, match=r"^line 3: kind: expected an event, found the end line$"):
        fresh.feed({"tick": 1, "kind": "end"})
    oracle = Oracle(THREE)
    with pytest.raises(LogError, match=r"^line 2: robot: expected a robot"):
        oracle.feed({"tick": 1, "kind": "found", "robot": "r7", "box": "b0"})
    oracle.feed(
        {"tick": 2, "kind": "motivation", "robot": "r0", "task": "push", "box": "b0", "value": 4}
    )
    with pytest.raises(LogError, match="goes back"):
        oracle.feed({"tick": 1, "kind": "found", "robot": "r0", "box": "b0"})
    with pytest.raises(LogError, match="past the end 1"):
        oracle.finish(1)


# --- section 2: every run of the model conforms, in any observation ---------------------------
@FUZZ
@given(st.data())
def test_every_run_of_the_model_conforms(data: st.DataObject) -> None:
    """A log of any model run conforms, in full and with kinds or ticks left out."""
    scenario = data.draw(scenarios(max_robots=3, max_boxes=2))
    lines = data.draw(event_logs(scenario, max_ticks=20))
    assert judge(scenario, lines).status == "conforms"
    hidden = data.draw(st.sets(st.sampled_from(COMPLETABLE)))
    end = lines[-1]["tick"]
    gap = data.draw(st.none() | st.tuples(st.integers(1, 20), st.integers(0, 2)))
    header = dict(lines[0], complete=[k for k in COMPLETABLE if k not in hidden])
    if gap is not None:
        header["gaps"] = [[gap[0], gap[0] + gap[1]]]
    kept = [x for x in lines[1:-1] if x["kind"] not in hidden or data.draw(st.booleans())]
    verdict = judge(scenario, [header, *kept, lines[-1]], Bounds(max_seconds=30))
    assert verdict.status in ("conforms", "unknown"), verdict
    assert end == verdict.ticks or verdict.status == "unknown"


@FUZZ
@given(st.data())
def test_the_shortcuts_never_skip_a_matching_choice(data: st.DataObject) -> None:
    """spec/conformance.md section 2: the prefilter and may_deliver keep every choice whose
    events are the tick's receptions and search ends."""
    scenario = data.draw(scenarios(max_robots=3, max_boxes=2))
    walked = data.draw(runs(scenario, max_ticks=12))
    state = walked[-1][1] if walked else initial(scenario)
    for choice in choices(scenario, state):
        sent: list[Message] = []
        after = step(scenario, state, choice, sent=sent)
        events = observe(scenario, state, choice, after, sent)
        got: Counter[tuple[int, Message | None]] = Counter(
            (e.robot, e.msg) for e in events if e.kind == "receive"
        )
        found = {e.robot for e in events if e.kind == "found"}
        assert _may_match(state, choice, {"receive", "found"}, got, found)
        allowed = iter_choices(scenario, state, _deliverable(scenario, state, set(got)))
        assert choice in list(allowed)


# --- section 6 of the issue: untrusted input; never "conforms" of a contradiction -------------
CONTRADICTIONS = ("motivation-above-theta", "activated-twice", "received-unsent")


def _contradict(scenario: Scenario, lines: list[dict[str, Any]], how: str, at: int) -> int | None:
    """Insert one line no run of the model can explain at tick ``at`` (at most the end
    tick); its tick, or None."""
    events = lines[1:-1]
    at = min(at, lines[-1]["tick"])
    if at == 0:
        return None
    robot = scenario.robots[0].name
    box = scenario.boxes[0].name
    if how == "motivation-above-theta":
        theta = scenario.robots[0].params.theta
        line = {
            "tick": at,
            "robot": robot,
            "kind": "motivation",
            "task": "push",
            "box": box,
            "value": theta + 1,
        }
    elif how == "activated-twice":
        found = [x for x in events if x["kind"] == "activate"]
        if not found:
            return None
        line = dict(found[0])
        at = line["tick"]
    else:
        sent = any(x["kind"] == "send" and x["message"] == "done" for x in events)
        if sent or scenario.n < 2:
            return None
        line = {
            "tick": at,
            "robot": robot,
            "kind": "receive",
            "from": scenario.robots[1].name,
            "message": "done",
            "box": box,
        }
    where = next(i for i, x in enumerate(lines) if i > 0 and (x["tick"] > at or x["kind"] == "end"))
    lines.insert(where, line)
    return at


@FUZZ
@given(st.data())
def test_conform_never_calls_a_contradiction_conforming(data: st.DataObject) -> None:
    """A log of a model run with one impossible line inserted diverges at that line's tick."""
    scenario = data.draw(scenarios(max_robots=3, max_boxes=2))
    lines = data.draw(event_logs(scenario, max_ticks=15))
    how = data.draw(st.sampled_from(CONTRADICTIONS))
    tick = _contradict(scenario, lines, how, data.draw(st.integers(1, 16)))
    if tick is None:
        return
    verdict = judge(scenario, lines)
    assert verdict.status == "diverges", (how, verdict)
    assert verdict.divergence is not None
    assert verdict.divergence.tick == tick


VALUES = st.one_of(
    st.sampled_from(["r0", "r1", "b0", "push", "help", "request", "ready", "declare", "heavy"]),
    st.integers(0, 8),
    st.none(),
    st.booleans(),
    st.floats(allow_nan=False, allow_infinity=False),
    st.lists(st.sampled_from(["heavy", "r0", 1]), max_size=2),  # type confusion: unhashable
    st.dictionaries(st.sampled_from(["heavy", "r0"]), st.none(), max_size=1),
)


@st.composite
def event_dicts(draw: st.DrawFn) -> dict[str, Any]:
    kind = draw(
        st.sampled_from(
            ["send", "receive", "activate", "release", "found", "fault", "moved", "motivation"]
        )
    )
    obj: dict[str, Any] = {"tick": draw(st.integers(1, 6)), "kind": kind}
    optional = [f for f in LOG_FIELDS if f not in ("tick", "kind")]
    for key in draw(st.sets(st.sampled_from(optional))):
        obj[key] = draw(VALUES)
    return obj


@FUZZ
@given(st.lists(event_dicts(), max_size=12), st.sampled_from(sorted(COMPLETABLE)))
def test_conform_never_crashes(objs: list[dict[str, Any]], complete: str) -> None:
    """Any log, valid or not, gets a LogError or a verdict; nothing else escapes."""
    scenario = SCENARIOS["two-robots-one-heavy-lossy"]
    objs.sort(key=lambda o: o["tick"])
    header = {
        "kind": "header",
        "format": "help-alliance-events",
        "version": 1,
        "scenario": scenario.name,
        "complete": [complete],
    }
    data = "".join(dumps(x) for x in [header, *objs, {"tick": 6, "kind": "end"}]).encode()
    try:
        log = parse_log(data, scenario)
    except LogError:
        return
    verdict = conform(scenario, log, Bounds(max_seconds=20))
    assert verdict.status in ("conforms", "diverges", "unknown")


# --- the command line -------------------------------------------------------------------------
def test_conform_exit_codes_json_and_itf(tmp_path: Path) -> None:
    """README: 0 conforms, 1 diverges, 2 bad input or a bound; ITF traces are judged too."""
    three = str(SCENARIO_DIR / "three-robots-one-heavy.yaml")
    good = str(FOLDER / "three-robots-one-heavy.seed1.full.jsonl")
    bad = str(FOLDER / "three-robots-one-heavy.missing-reset.jsonl")
    assert cli("conform", three, good).returncode == 0
    done = cli("conform", three, bad, "--json")
    assert done.returncode == 1
    verdict = json.loads(done.stdout)
    assert verdict["verdict"] == "diverges"
    assert verdict["divergence"]["line"] == 96
    bounded = cli("conform", three, good, "--max-states", "5")
    assert bounded.returncode == 2
    assert "unknown" in bounded.stdout
    other = cli("conform", str(SCENARIO_DIR / "two-robots-one-heavy.yaml"), good)
    assert other.returncode == 2
    assert "but the scenario given is" in other.stderr
    trace = tmp_path / "run.itf.json"
    assert cli("simulate", three, "--quiet", "--out", str(trace)).returncode == 0
    assert cli("conform", three, str(trace)).returncode == 0
    doc = json.loads(trace.read_text())
    doc["states"][3]["robots"]["r1"]["m"][0] += 1
    trace.write_text(json.dumps(doc))
    tampered = cli("conform", three, str(trace))
    assert tampered.returncode == 1
    assert "state 3" in tampered.stdout
    foreign = cli("conform", str(SCENARIO_DIR / "two-robots-one-heavy.yaml"), str(trace))
    assert foreign.returncode == 2
    assert "the trace is of 'three-robots-one-heavy'" in foreign.stderr
    truncated = tmp_path / "cut.jsonl"
    truncated.write_bytes(Path(good).read_bytes()[:-30])
    cut = cli("conform", three, str(truncated))
    assert cut.returncode == 2
    assert "cut.jsonl:" in cut.stderr
    assert "Traceback" not in cut.stderr


def test_conform_bounds_its_memory_at_1024_mib_unless_told(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/conformance.md section 2, "Bounds": without --max-memory, conform stops at 1024 MiB
    resident (or check's default where that is less); --max-memory sets it."""
    asked: list[Bounds] = []

    def judged(scenario: str, log: str, bounds: Bounds, progress: object = None) -> Any:
        asked.append(bounds)
        verdict = oracle_module.ConformVerdict("conforms", 0, 1, 1, 0, 0.0)
        return ConformReport(log, "s", verdict)

    monkeypatch.setattr(conform_cli.commands, "conform_file", judged)
    for extra in ([], ["--max-memory", "5000"]):
        assert main(["conform", "s.yaml", "run.jsonl", *extra]) == 0
    capsys.readouterr()
    machine = default_memory_mib()
    assert asked[0].max_memory_mib == min(1024, machine if machine is not None else 1024)
    assert asked[1].max_memory_mib == 5000


def test_a_header_number_written_as_a_fraction_is_refused(tmp_path: Path) -> None:
    """spec/event-log.md section 5: ``"version": 1.0`` is refused like tick 3.0, exit 2."""
    two = SCENARIOS["two-robots-one-heavy"]
    lines = [{**_full_log(two, 1)[0], "version": 1.0}, {"tick": 0, "kind": "end"}]
    log = tmp_path / "fraction.jsonl"
    log.write_text("".join(dumps(x) for x in lines))
    done = cli("conform", str(SCENARIO_DIR / "two-robots-one-heavy.yaml"), str(log))
    assert done.returncode == 2
    assert "fraction.jsonl:1: version: expected a whole number, found 1.0" in done.stderr


def test_simulate_log_is_a_conforming_log(tmp_path: Path) -> None:
    for name in ("two-robots-one-heavy-crash", "three-robots-partial-fault-lossy"):
        log = tmp_path / f"{name}.jsonl"
        cli(
            "simulate",
            str(SCENARIO_DIR / f"{name}.yaml"),
            "--seed",
            "4",
            "--quiet",
            "--log",
            str(log),
        )
        scenario = SCENARIOS[name]
        assert conform(scenario, read_log(log, scenario)).status == "conforms"


def test_mutant_logs_diverge_where_the_mutant_differs() -> None:
    """The vectors' construction, checked once more on a scenario with a partial fault."""
    scenario = dataclasses.replace(SCENARIOS["three-robots-partial-fault"], mutant="no-help")
    from model_check.conformance.vectors import simulate

    run = simulate(scenario, 1)
    assert run.first_difference is not None
    lines = [json.loads(x) for x in _log_text(scenario, run.events, run.end)]
    verdict = judge(SCENARIOS["three-robots-partial-fault"], lines)
    assert verdict.divergence is not None
    assert verdict.divergence.tick == run.first_difference


def _log_text(scenario: Scenario, events: list[tuple[int, list[Event]]], end: int) -> list[str]:
    from reference.formats.event_log import log_lines

    model = dataclasses.replace(scenario, mutant="")
    return log_lines(model, events, end)


def test_the_readme_example_runs(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """README, "For implementers": the Python example is real code, run from anywhere."""
    readme = (ROOT / "README.md").read_text()
    code = readme.split("```python\n")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})


def test_the_readme_example_log_conforms(tmp_path: Path) -> None:
    """README, "For implementers": the example log is a whole log that conforms, as copied."""
    readme = (ROOT / "README.md").read_text()
    log = tmp_path / "run.jsonl"
    log.write_text(readme.split("```json\n")[1].split("```")[0])
    scenario = SCENARIO_DIR / "two-robots-one-heavy.yaml"
    done = cli("conform", str(scenario), str(log))
    assert (done.returncode, done.stderr) == (0, "")
    assert ": conforms: 14 ticks" in done.stdout
