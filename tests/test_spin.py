"""The Promela twin held to the reference (spec/spin.md section 5).

Over every standard scenario the Python engine finishes, every mutant of the test matrix the
twin renders, and the ladder's small rungs, both engines must agree on the distinct states,
on the transitions between tick states and on the verdict of every property (its vacuity
and an n/a's reason included); any difference fails and names the scenario, the mutant and
the property. A rule changed in the twin alone must be caught. Without SPIN these tests
skip, except under CI, where they fail.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.bench import ladder_scenario
from model_check.bfs.check import PythonEngine
from model_check.counterexample import confirm, load_trace
from model_check.engine import Bounds, Findings, Status
from model_check.properties import BY_NAME, CATALOGUE, able
from model_check.spin.engine import SAFETY, SpinEngine
from model_check.spin.generate import UNSUPPORTED_MUTANTS, always_able, parse_state, render
from model_check.spin.run import (
    Build,
    SpinFailed,
    SpinUnavailable,
    Tools,
    _exact_counts,
    run_pan,
    tools,
)
from model_check.spin.trail import TwinMismatch, follow
from model_check.standard import SCENARIOS, checked
from model_check.strategies import runs, scenarios
from reference.model import MUTANTS, State, initial, successors
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

from .conftest import cli
from .test_check import BOTH_ON_THE_PRIORITY_BOX, BOUNDED, EXPECTED, WEAK_PAIR, WEAK_PAIR_CRASH
from .test_verdict_words import LIGHT, WEAKENED

LADDER = [(2, 1, 0, 0), (2, 1, 1, 0), (2, 1, 0, 1), (2, 2, 0, 0), (2, 2, 1, 0), (3, 2, 0, 0)]
"""The ladder's rungs of at most a few thousand states (model_check/bench.py)."""
RENDERED = [m for m in MUTANTS if m not in UNSUPPORTED_MUTANTS]
MATRIX = [(s, m) for s in EXPECTED for m in ["", *RENDERED] if (s, m) not in BOUNDED]
FAST = "-O0"  # small graphs: compiling pan is what costs
SMALL = 18  # pan's -w for them: a hash table of 2 MiB, not 128


@pytest.fixture(scope="module")
def spin() -> Tools:
    """SPIN and a C compiler; their absence skips, but fails under CI (.ci/run installs them)."""
    try:
        return tools()
    except SpinUnavailable as e:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set and SPIN cannot run, so the cross-check would be hidden: {e}")
        pytest.skip(f"the cross-check with SPIN needs it: {e}")


def _scenario(name: str, mutant: str = "") -> Scenario:
    return dataclasses.replace(load_scenario(SCENARIOS / f"{name}.yaml"), mutant=mutant)


def _differences(sc: Scenario, spin: Findings, python: Findings) -> list[str]:
    """Every way the two engines disagree, each naming scenario, mutant and property."""
    where = f"{sc.name} [{sc.mutant or 'model'}]"
    found = []
    if python.complete:
        if spin.stats.states != python.stats.states:
            found.append(f"{where}: {spin.stats.states} states in SPIN, {python.stats.states}")
        if spin.stats.transitions != python.stats.transitions:
            found.append(
                f"{where}: {spin.stats.transitions} transitions in SPIN, {python.stats.transitions}"
            )
    for a, b in zip(spin.verdicts, python.verdicts, strict=True):
        if a.status != b.status:
            found.append(f"{where}: {a.prop.name} is {a.status} in SPIN, {b.status} in Python")
        elif a.vacuous != b.vacuous:  # spec/checking.md section 2.3: vacuity decided alike
            found.append(
                f"{where}: {a.prop.name} holds vacuously ({a.vacuous}) in SPIN,"
                f" ({b.vacuous}) in Python"
            )
        elif a.status == Status.NOT_APPLICABLE and a.detail != b.detail:
            found.append(f"{where}: {a.prop.name} n/a as {a.detail!r} in SPIN, {b.detail!r}")
    return found


def _agree(sc: Scenario, spin: Tools) -> None:
    python = PythonEngine().run(sc, CATALOGUE, Bounds())
    assert python.complete
    found = SpinEngine(optimise=FAST, hash_bits=SMALL).run(sc, CATALOGUE, Bounds())
    assert _differences(sc, found, python) == []


@pytest.mark.parametrize(
    ("name", "mutant"), MATRIX, ids=[f"{s}[{m or 'model'}]" for s, m in MATRIX]
)
def test_matrix_agrees(name: str, mutant: str, spin: Tools) -> None:
    """Every standard scenario of the matrix and every mutant: states, transitions, verdicts."""
    _agree(_scenario(name, mutant), spin)


@pytest.mark.parametrize("name", [s for s in checked() if s not in EXPECTED])
def test_lossy_checked_agree(name: str, spin: Tools) -> None:
    """The lossy scenarios the Python engine finishes (the model; the matrix skips them)."""
    _agree(_scenario(name), spin)


TINY = {"two-robots-light": LIGHT, "two-robots-one-weakened": WEAKENED}
"""Scenarios of a few states where properties hold vacuously (no heavy box, no joint push)
and are n/a for a robot left alone (spec/checking.md sections 2.2 and 2.3)."""


@pytest.mark.parametrize("name", sorted(TINY))
def test_vacuity_and_reasons_agree(name: str, spin: Tools, tmp_path: Path) -> None:
    file = tmp_path / f"{name}.yaml"
    file.write_text(TINY[name])
    sc = load_scenario(file)
    _agree(sc, spin)
    verdicts = PythonEngine().run(sc, CATALOGUE, Bounds()).verdicts
    assert any(v.vacuous for v in verdicts) or any(
        v.status == Status.NOT_APPLICABLE for v in verdicts
    )


@pytest.mark.parametrize(
    "sc",
    [WEAK_PAIR, WEAK_PAIR_CRASH, dataclasses.replace(WEAK_PAIR_CRASH, mutant="no-help")],
    ids=["weak-pair", "weak-pair-crash", "weak-pair-crash[no-help]"],
)
def test_liveness_after_a_crash_agrees(sc: Scenario, spin: Tools) -> None:
    """spec/properties.md section 2: the claim's accepting loops need able, and its waiting
    loops do not (a stem may start where able fails); no run ending able is n/a in both."""
    _agree(sc, spin)


def test_no_witness_agrees(spin: Tools, tmp_path: Path) -> None:
    """spec/decisions.md D33: the twin also reports `no witness` where no run preempts."""
    file = tmp_path / "both.yaml"
    file.write_text(BOTH_ON_THE_PRIORITY_BOX)
    _agree(load_scenario(file), spin)


@pytest.mark.parametrize("rung", LADDER, ids=[ladder_scenario(*r).name for r in LADDER])
def test_ladder_agrees(rung: tuple[int, int, int, int], spin: Tools) -> None:
    _agree(ladder_scenario(*rung), spin)


@pytest.mark.parametrize(("name", "mutant"), sorted(BOUNDED))
def test_bounded_violations_agree(name: str, mutant: str, spin: Tools) -> None:
    """Where the Python engine stops at its bound (late-delivery on larger scenarios), SPIN
    finds the violations it finds."""
    sc = _scenario(name, mutant)
    props = [BY_NAME[p] for p in EXPECTED[name][mutant]]
    found = SpinEngine(optimise=FAST, hash_bits=SMALL).run(sc, props, Bounds())
    assert {v.prop.name for v in found.verdicts if v.status == Status.VIOLATED} == set(
        EXPECTED[name][mutant]
    )


def _reference_graph(sc: Scenario) -> set[State]:
    seen = {initial(sc)}
    frontier = list(seen)
    while frontier:
        found = {t for s in frontier for _, t in successors(sc, s)} - seen
        seen |= found
        frontier = list(found)
    return seen


def _twin_graph(sc: Scenario, folder: Path, spin: Tools, text: str | None = None) -> set[State]:
    """Every state the twin's search reaches, as the twin prints it (a -DPRINTF verifier)."""
    build = Build(sc, folder, spin, FAST, text)
    verifier = build.verifier([*SAFETY, "-DPRINTF"])
    output = run_pan(verifier, ["-m1000000", "-n", "-w18"], 0, None, printing=True).output
    return {parse_state(sc, line) for line in output.splitlines() if line.startswith("S ")}


@pytest.mark.parametrize(
    ("name", "mutant"),
    [(s, "") for s in EXPECTED] + [("two-robots-one-heavy", m) for m in RENDERED],
)
def test_same_states(name: str, mutant: str, spin: Tools, tmp_path: Path) -> None:
    """Not only as many states: the same states, field for field."""
    sc = _scenario(name, mutant)
    assert _twin_graph(sc, tmp_path, spin) == _reference_graph(sc)


# The rule changed in the twin alone: D14's request types swapped (a box that did not move in
# try asks for help of type fault, one that stopped in push of type heavy).
CHANGED_RULE = (
    "rt = (MY(phase) == P_TRY -> HEAVY : FAULT)",
    "rt = (MY(phase) == P_TRY -> FAULT : HEAVY)",
)


def test_a_rule_changed_in_the_twin_alone_is_caught(spin: Tools, tmp_path: Path) -> None:
    sc = _scenario("three-robots-one-heavy")
    text = render(sc).text
    assert text.count(CHANGED_RULE[0]) == 1
    changed = text.replace(*CHANGED_RULE)
    build = Build(sc, tmp_path, spin, FAST, changed)
    graph = run_pan(build.verifier(SAFETY), ["-m1000000", "-n", "-w18"], 0, None)
    python = PythonEngine().run(sc, CATALOGUE, Bounds())
    assert (graph.stored - 1, graph.stored + graph.matched - 2) != (
        python.stats.states,
        python.stats.transitions,
    )
    (tmp_path / "printing").mkdir()
    assert _twin_graph(sc, tmp_path / "printing", spin, changed) != _reference_graph(sc)


def test_pan_prints_its_counts_in_full(spin: Tools, tmp_path: Path) -> None:
    """spec/spin.md section 1, "Counts": pan's %9.8g would print 123456789 as 1.2345679e+08,
    which the engine cannot read; the generated source is rewritten to print every digit, and
    a source without those formats (another SPIN) is refused, not misread."""
    sc = _scenario("two-robots-one-heavy")
    build = Build(sc, tmp_path, spin, FAST)
    source = (tmp_path / "pan.c").read_text(encoding="utf-8")
    for words in ("states, stored", "states, matched", "transitions (= stored+matched)"):
        assert f'"%9.8g {words}' not in source
        assert f'"%9.0f {words}' in source
    graph = run_pan(build.verifier(SAFETY), ["-m1000000", "-n", "-w18"], 0, None)
    python = PythonEngine().run(sc, CATALOGUE, Bounds())
    assert (graph.stored - 1, graph.stored + graph.matched - 2) == (
        python.stats.states,
        python.stats.transitions,
    )
    other = source.replace('"%9.0f ', '"%9.8g ').replace("%9.8g states, matched", "%d matched")
    (tmp_path / "pan.c").write_text(other, encoding="utf-8")
    with pytest.raises(SpinFailed, match="states, matched"):
        _exact_counts(tmp_path / "pan.c")


def test_counterexamples_replay_through_the_reference(spin: Tools, tmp_path: Path) -> None:
    """Every trail becomes the ITF trace the Python engine writes, and replay confirms it:
    safety (a state, a step) and a lasso with its loop."""
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    done = cli(
        "check", two, "--engine", "spin", "--mutant", "no-help", "--json", "--out", str(tmp_path)
    )
    assert done.returncode == 1, done.stderr
    rows = json.loads(done.stdout)["verdicts"]
    written = [r for r in rows if r["counterexample"] is not None]
    assert {r["property"] for r in written} == set(EXPECTED["two-robots-one-heavy"]["no-help"])
    assert all(r["loop"] is not None for r in written)
    for row in written:
        scenario, trace = load_trace(str(row["counterexample"]), None)
        assert confirm(scenario, trace, str(row["counterexample"])) == []
    three = str(SCENARIOS / "three-robots-one-heavy.yaml")
    done = cli(
        "check",
        three,
        "--engine",
        "spin",
        "--mutant",
        "no-arbitration",
        "--json",
        "--out",
        str(tmp_path),
    )
    rows = json.loads(done.stdout)["verdicts"]
    for row in (r for r in rows if r["counterexample"] is not None):
        assert row["loop"] is None
        assert cli("replay", str(row["counterexample"]), "--quiet").returncode == 0


def test_the_tables_match(spin: Tools, tmp_path: Path) -> None:
    """check --engine spin prints the Python engine's table and JSON, but for the time and
    the collision odds: SPIN stores states whole (0), the explorer by 64-bit hashes."""
    files = [
        str(SCENARIOS / f"{s}.yaml") for s in ("two-robots-one-heavy", "two-robots-urgent-help")
    ]

    def rows(engine: str) -> list[dict[str, object]]:
        out = str(tmp_path / engine)
        done = cli("check", *files, "--engine", engine, "--json", "--quiet", "--out", out)
        rows = json.loads(done.stdout)["verdicts"]
        return [
            {k: v for k, v in r.items() if k not in ("seconds", "collision_odds")} for r in rows
        ]

    assert rows("spin") == rows("python")


# --- without SPIN, and the twin's limits -------------------------------------------------------


def test_missing_spin_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(SpinUnavailable, match="apt-get install spin"):
        tools()
    done = subprocess.run(
        [sys.executable, "-m", "model_check", "check", "--engine", "spin"],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "PATH": str(tmp_path)},
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1
    assert "apt-get install spin" in done.stderr


def test_promela_writes_the_twin(tmp_path: Path) -> None:
    out = tmp_path / "m.pml"
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    done = cli("promela", two, "--mutant", "no-help", "--out", str(out))
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    assert "#define MUT_NO_HELP 1" in text
    assert "never {" in text
    assert cli("promela", two).stdout == render(load_scenario(two)).text


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_able_throughout_holds_on_every_run(data: st.DataObject) -> None:
    """spec/spin.md section 2, "Able throughout": where the twin renders ABLE as 1, able
    holds in every state of every run, under every mutant the twin renders."""
    sc = dataclasses.replace(data.draw(scenarios()), mutant=data.draw(st.sampled_from(RENDERED)))
    if always_able(sc):
        assert all(able(sc, s) for _, s in data.draw(runs(sc)))


def test_a_claim_waits_only_where_able_can_change() -> None:
    """spec/spin.md section 2: with no fault and able at the start, instances accept at once
    (no wait_ loops) and ABLE is 1; with a fault ABLE is the predicate, and they wait."""
    calm = render(load_scenario(SCENARIOS / "two-robots-two-heavy-lossy.yaml")).text
    assert "#define ABLE 1 " in calm
    assert "wait_" not in calm
    assert "goto accept_mission" in calm
    faulty = render(load_scenario(SCENARIOS / "three-robots-partial-fault.yaml")).text
    assert "#define ABLE (((alive[0] && strength[0] > 0)" in faulty
    assert "goto wait_mission" in faulty
    for text in (calm, faulty):  # T0 is entered only for what starts there
        assert "    :: LIVE(12) || LIVE(13) || LIVE(21) -> goto T0" in text


def test_what_the_twin_does_not_render_is_one_line() -> None:
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    done = cli("promela", two, "--mutant", "no-saturation")
    assert done.returncode == 2
    assert "does not render" in done.stderr
    assert done.stderr.count("\n") == 1
    done = cli("check", two, "--engine", "spin", "--max-states", "10")
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1


def test_a_twin_mismatch_names_tick_and_field() -> None:
    sc = _scenario("two-robots-one-heavy")
    s0 = initial(sc)
    line = _state_line(sc, s0)
    follow(sc, [line])  # the initial state alone: nothing to part on
    with pytest.raises(TwinMismatch, match=r"state 0: .* state.remaining\[0\]"):
        follow(sc, [_state_line(sc, s0._replace(remaining=(9,)))])
    with pytest.raises(TwinMismatch, match="tick 1: the twin chose"):
        follow(sc, [line, "C 0 0 1"])  # delivers a copy of an empty channel
    first = successors(sc, s0)[0][1]
    robots = (first.robots[0]._replace(elapsed=7), *first.robots[1:])
    with pytest.raises(TwinMismatch, match=r"state 1: .*robots\[0\].elapsed: 7 in the twin"):
        follow(sc, [line, "C 0 0", _state_line(sc, first._replace(robots=robots))])


def _state_line(sc: Scenario, s: State) -> str:
    """The S line the twin prints for ``s`` (the template's print_state)."""
    words: list[int] = []
    for r in s.robots:
        words += [r.behaviour, r.phase, r.elapsed, r.active_age, r.send_age, r.partner]
        words += [r.partner_age, r.rtype, *r.m, *r.done, *r.by, *r.age, *r.tenure]
        words += [*r.req_age, *r.req_partner, *r.req_type, *r.reset_age]
    words += [*s.remaining, *s.strength, *s.alive, *s.fired, len(s.channel)]
    for c in s.channel:
        words += [c.receiver, *c.msg, c.age]
    words += [s.losses_left, s.clock]
    return "S " + " ".join(map(str, words))


def test_state_lines_read_back() -> None:
    sc = _scenario("three-robots-priority-crash")
    for s in list(_reference_graph(sc))[:50]:
        assert parse_state(sc, _state_line(sc, s)) == s


def test_spin_is_on_the_path_in_ci() -> None:
    """Under CI, SPIN must be there (.ci/run installs it): a skip cannot hide the cross-check."""
    if os.environ.get("CI"):
        assert shutil.which("spin") is not None


@pytest.mark.parametrize(
    ("flag", "value", "bound"),
    [("--max-depth", "1", "max-depth"), ("--max-memory", "1", "max-memory")],
)
def test_a_bound_leaves_every_verdict_unknown(
    flag: str, value: str, bound: str, spin: Tools, tmp_path: Path
) -> None:
    """A search pan cut short (its depth, MEMLIM) decides nothing: unknown, never holds."""
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    done = cli("check", two, "--engine", "spin", flag, value, "--json", "--out", str(tmp_path))
    assert done.returncode == 2, done.stderr
    rows = json.loads(done.stdout)["verdicts"]
    assert {r["verdict"] for r in rows} == {"unknown", "n/a"}
    assert all(r["bound"] == bound for r in rows if r["verdict"] == "unknown")
    # spec/checking.md 2.4: depth-first, so the states stored and no complete depth
    safety = [r for r in rows if r["kind"] == "invariant"]
    assert all(r["complete_depth"] is None and r["frontier_depth"] is None for r in safety)
    assert all("states stored (depth-first: no depth is complete)" in r["detail"] for r in safety)


SLOW_CHANNEL = """\
name: two-robots-slow-channel
description: Two robots, two heavy boxes; copies delayed up to 3 ticks, up to 3 lost.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 3, search: [1, 2]}
  - {id: b1, weight: 3, distance: 3, search: [1, 2]}
channel:
  delay: [0, 3]
  loss_budget: 3
"""
"""A scenario whose safety search takes pan some seconds (300,000 transitions)."""


def _pan_of(pid: int) -> int | None:
    """The pid of the verifier (pan-...) that process ``pid`` runs, if it runs one now."""
    children = Path(f"/proc/{pid}/task/{pid}/children")
    for child in children.read_text().split() if children.exists() else []:
        try:
            command = Path(f"/proc/{child}/cmdline").read_bytes().split(b"\0")[0]
        except OSError:  # it ended meanwhile
            continue
        if Path(command.decode()).name.startswith("pan-"):
            return int(child)
    return None


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc to find pan")
def test_a_signal_to_python_alone_reaches_pan(spin: Tools, tmp_path: Path) -> None:
    """spec/spin.md section 3: SIGINT to the Python process alone (not Ctrl-C to the process
    group) is passed on to pan, which reports: every verdict unknown, interrupted, with the
    states pan stored, and check's exit code for a bound (2)."""
    file = tmp_path / "slow.yaml"
    file.write_text(SLOW_CHANNEL)
    command = [sys.executable, "-m", "model_check", "check", str(file), "--engine", "spin"]
    with subprocess.Popen(
        [*command, "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as run:
        deadline = time.monotonic() + 600  # pan's C compiler is slow on a busy machine
        while _pan_of(run.pid) is None and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _pan_of(run.pid) is not None, "pan never started"
        time.sleep(1)  # pan has stored states
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=120)
    assert run.returncode == 2, err
    rows = json.loads(out)["verdicts"]
    assert {r["verdict"] for r in rows} == {"unknown", "n/a"}
    assert all(r["bound"] == "interrupted" for r in rows if r["verdict"] == "unknown")
    safety = [r for r in rows if r["kind"] == "invariant"]
    stored = [
        int(r["detail"].split(" states stored")[0].split()[-1].replace(",", "")) for r in safety
    ]
    assert min(stored) > 0


def test_bitstate_finds_but_never_holds(spin: Tools, tmp_path: Path) -> None:
    """A bitstate search may miss states: its violations are real (replayed through the
    reference), and every other verdict stays unknown."""
    two = str(SCENARIOS / "two-robots-one-heavy.yaml")
    done = cli(
        "check", two, "--engine", "spin", "--spin-storage", "bitstate", "--mutant",
        "solo-heavy", "--json", "--out", str(tmp_path),
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    rows = {r["property"]: r for r in json.loads(done.stdout)["verdicts"]}
    assert rows.pop("heavy-box-never-moves-alone")["verdict"] == "violated"
    assert {r["verdict"] for r in rows.values()} == {"unknown", "n/a"}


def test_bench_both_engines_side_by_side(spin: Tools, tmp_path: Path) -> None:
    """bench --engine both: a row per engine for each rung, the same graph, and the ratio."""
    done = cli(
        "bench",
        "--engine",
        "both",
        "--rung",
        "ladder-r2-b1-d1-l0",
        "--rung-seconds",
        "600",
        "--json",
    )
    assert done.returncode == 0, done.stderr
    python, twin = json.loads(done.stdout)
    assert (python["engine"], twin["engine"]) == ("python", "spin")
    assert (python["states"], python["transitions"]) == (twin["states"], twin["transitions"])
    assert "python / spin time:" in done.stderr
