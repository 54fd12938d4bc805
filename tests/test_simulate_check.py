"""Long runs (issue 16 section 3): ``check --simulate N``, random runs through the properties
(spec/checking.md section 8), and the progress lines of check and conform (spec/checking.md
section 1, spec/conformance.md section 2)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check import render, simulation
from model_check.bfs import explore
from model_check.bfs.check import check
from model_check.cli import main
from model_check.conformance import oracle
from model_check.conformance.oracle import Reading
from model_check.counterexample import confirm, load_trace, read_run, replay
from model_check.engine import Bounds, Snapshot, Stats, Status
from model_check.properties import BY_NAME, CATALOGUE
from model_check.simulation import SimulationEngine
from model_check.standard import ROOT, SCENARIOS
from model_check.strategies import scenarios
from reference.model import MUTANTS, initial
from reference.scenario_yaml import load_scenario
from reference.simulate import run as simulate

from .conftest import cli

TWO = str(SCENARIOS / "two-robots-one-heavy.yaml")
THREE = str(SCENARIOS / "three-robots-one-heavy.yaml")
CRASH = str(SCENARIOS / "two-robots-one-heavy-crash.yaml")


def _json(*args: str) -> dict[str, object]:
    done = cli("check", *args, "--json")
    assert done.returncode in (0, 1, 2), done.stderr
    data = json.loads(done.stdout)
    assert isinstance(data, dict)
    return data


def test_a_violation_found_by_random_runs_is_a_counterexample_replay_confirms(
    tmp_path: Path,
) -> None:
    """spec/checking.md section 8: invariants and step properties judged on every run; a
    violation is a trace as the explorer writes it, its detail names the run and its seed,
    and replay confirms it."""
    args = (THREE, "--mutant", "no-arbitration", "--simulate", "20", "--seed", "3")
    done = cli("check", *args, "--quiet", "--out", str(tmp_path))
    assert done.returncode == 1, done.stderr
    assert "20 random runs of at most 300 ticks, seed 3 (run r is simulate --seed 3+r-1" in (
        done.stdout
    )
    assert "state 13 breaks it (run 8, seed 10)" in done.stdout
    written = sorted(tmp_path.glob("*.itf.json"))
    # named apart from the explorer's shortest counterexamples, which traces/ holds
    assert all(p.name.endswith(".no-arbitration.simulated.itf.json") for p in written)
    assert {p.name.split(".")[1] for p in written} == {
        "at-most-two-per-task",
        "handshake-in-order",
        "joint-push-held",
    }
    for path in written:
        scenario, data = load_trace(str(path), None)
        assert confirm(scenario, data, str(path)) == []
        assert cli("replay", str(path), "--quiet").returncode == 0


def test_run_r_is_the_simulator_run_of_seed_s_plus_r_minus_1(tmp_path: Path) -> None:
    """spec/checking.md section 8: the counterexample of run 8 from seed 3 is the first ticks
    of ``simulate --seed 10``, choice for choice."""
    done = cli(
        "check", THREE, "--mutant", "no-arbitration", "--simulate", "20", "--seed", "3",
        "--property", "at-most-two-per-task", "--quiet", "--out", str(tmp_path),
    )  # fmt: skip
    assert done.returncode == 1
    (path,) = tmp_path.glob("*.itf.json")
    scenario, data = load_trace(str(path), None)
    recorded = read_run(scenario, data, str(path)).steps
    assert recorded == [t.choice for t in simulate(scenario, 10, len(recorded))]


def test_liveness_is_judged_on_the_lasso_a_run_closes(tmp_path: Path) -> None:
    """spec/checking.md section 8: a run that meets a state again closes a lasso, and the
    liveness properties are judged on it: under no-give-up a robot keeps its behaviour
    forever after its partner crashed; the lasso is written with its loop and confirmed."""
    done = cli(
        "check", CRASH, "--mutant", "no-give-up", "--simulate", "5", "--seed", "1",
        "--property", "no-stuck-behaviour", "--quiet", "--out", str(tmp_path),
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert "VIOLATED  a run keeps robot r0's active behaviour the same forever (run 1" in (
        done.stdout
    )
    (path,) = tmp_path.glob("*.itf.json")
    scenario, data = load_trace(str(path), None)
    assert data["loop"] is not None
    assert confirm(scenario, data, str(path)) == []


def test_no_violation_is_never_holds() -> None:
    """spec/checking.md sections 2.1 and 8: random runs that break nothing give `no
    violation in N random runs` (exit 0), never holds; liveness says how many runs it was
    judged on; an n/a is the scenario's."""
    sc = load_scenario(TWO)
    findings = SimulationEngine(6, None, 5).run(sc, CATALOGUE, Bounds())
    said = {v.prop.name: v for v in findings.verdicts}
    assert Status.HOLDS not in {v.status for v in findings.verdicts}
    assert said["one-active-behaviour"].status == Status.NO_VIOLATION
    line = render.verdict_line(said["one-active-behaviour"])
    assert line == "no violation in 6 random runs of at most 200 ticks"
    live = said["mission-completes"]
    assert live.status == Status.NO_VIOLATION
    assert live.detail.endswith(
        "judged on the 6 that closed a lasso or ended where its assumption holds"
    )
    assert said["priority-preemption-possible"].status == Status.NOT_APPLICABLE
    assert findings.runs is not None
    assert (findings.runs.done, findings.runs.ended + findings.runs.lassos) == (6, 6)
    done = cli("check", TWO, "--simulate", "6", "--seed", "5", "--quiet")
    assert done.returncode == 0, done.stderr
    above = done.stdout.split("\nverdicts (")[0].splitlines()
    assert above[-1] == "  and 13 more with no violation in the random runs (--verbose lists them)"
    every = cli("check", TWO, "--simulate", "6", "--seed", "5", "--quiet", "--verbose").stdout
    rows = [x for x in every.split("\nverdicts (")[0].splitlines() if x.startswith("  ")]
    assert len(rows) == len(CATALOGUE)  # no "more hold" line: none holds
    assert not any(x.split(None, 2)[2].startswith("holds") for x in rows)
    assert "summary: 0 holds (0 vacuous), 0 VIOLATED, 0 unknown, 1 n/a, 13 no violation" in (
        done.stdout
    )


def test_same_seed_same_output() -> None:
    """spec/checking.md section 8: the same seed gives the same runs and verdicts."""

    def without_time(data: dict[str, object]) -> dict[str, object]:
        scenarios = data["scenarios"]
        assert isinstance(scenarios, list)
        for s in scenarios:
            del s["seconds"], s["peak_rss_mib"]
        bounds = data["bounds"]
        assert isinstance(bounds, dict)
        del bounds["max_memory_mib"]  # the machine's, when none is given
        return data

    args = (THREE, "--simulate", "4", "--seed", "11", "--depth", "40")
    first, again = without_time(_json(*args)), without_time(_json(*args))
    assert first == again
    assert first["simulation"] == {"runs": 4, "seed": 11}
    other = without_time(_json(THREE, "--simulate", "4", "--seed", "12", "--depth", "40"))
    assert other["scenarios"] != first["scenarios"]


def test_the_seed_is_drawn_and_printed_when_not_given() -> None:
    """spec/checking.md section 8: without --seed the seed is drawn at random and printed."""
    data = _json(TWO, "--simulate", "1", "--property", "no-deadlock")
    simulation = data["simulation"]
    assert isinstance(simulation, dict)
    assert isinstance(simulation["seed"], int)


def test_a_bound_cuts_the_runs_short_as_unknown() -> None:
    """spec/checking.md section 8: --max-seconds ends the runs; what was not violated is
    unknown, with the runs done of those asked; a witness never found is unknown, never `no
    witness`; a liveness property no run could judge is unknown."""
    sc = load_scenario(THREE)
    cut = SimulationEngine(5, None, 1).run(sc, CATALOGUE, Bounds(max_seconds=1e-9))
    v = cut.verdicts[0]
    assert (v.status, cut.stopped) == (Status.UNKNOWN, "max-seconds")
    assert render.verdict_line(v) == (
        "unknown (max-seconds 1e-09): no violation in 0 random runs of at most 300 ticks, of"
        " the 5 asked"
    )
    crash = dataclasses.replace(load_scenario(CRASH), mutant="no-give-up")
    props = [BY_NAME["no-stuck-behaviour"], BY_NAME["priority-preemption-possible"]]
    short = SimulationEngine(2, 3, 1).run(crash, props, Bounds())
    live, witness = short.verdicts
    assert (live.status, live.detail) == (
        Status.UNKNOWN,
        "none of 2 random runs of at most 3 ticks closed a lasso or ended",
    )
    assert witness.status == Status.NOT_APPLICABLE  # every box has priority 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--simulate", "3", "--max-states", "9"), "--simulate 3 with --max-states: expected"),
        (("--simulate", "3", "--engine", "spin"), "--simulate 3 with --engine spin: expected"),
        (("--seed", "3",), "--seed: expected it with --simulate N"),
        (("--depth", "3",), "--depth: expected it with --simulate N"),
    ],
)  # fmt: skip
def test_flags_a_simulation_has_no_use_for_are_refused(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], needle: str
) -> None:
    """spec/checking.md section 8: a bound that would not bound is refused, in one line."""
    assert main(["check", TWO, *args]) == 2
    err = capsys.readouterr().err
    assert needle in err
    assert err.count("\n") == 1


# --- progress ---------------------------------------------------------------------------------
def test_a_progress_line_says_what_runs_against_its_bounds() -> None:
    """Issue 16 section 3, spec/checking.md section 1: the scenario, elapsed time of the bound
    and the share used, states/s, queue, depth, memory, the growth of the last levels, and the
    time left: from the nearest bound, or from levels that shrink."""
    stats = Stats(states=3000, transitions=9000, depth=6, seconds=15.0, peak_rss_mib=100.0)
    growing = Snapshot(stats, queue=1200, expanded=1800, levels=(1, 10, 200, 1000, 1789))
    line = render.progress("three-robots-one-heavy", growing, Bounds(max_seconds=60))
    assert line == (
        "three-robots-one-heavy: 15 s of max-seconds 60 (25%), 3,000 states (200/s, 1,200"
        " queued, depth 6), 100 MiB; last levels x10.00 x20.00 x5.00; about 45 s left"
        " (max-seconds)"
    )
    shrinking = Snapshot(stats, queue=1200, expanded=1800, levels=(1, 1000, 1500, 300, 199))
    line = render.progress("x", shrinking, Bounds(max_memory_mib=400))
    # 2,801 states in the complete levels and 300 * 0.2 / 0.8 = 75 to come; 1,800 expanded in
    # 15 s: (2,876 - 1,800) * 15 / 1,800 = 9 s
    assert line.endswith(
        "100 MiB of max-memory 400 (25%); last levels x1000.00 x1.50 x0.20; about 9 s left"
        " (if the levels keep shrinking)"
    )
    assert render.progress("x", growing, Bounds()).endswith(": no estimate while they grow")
    runs = Snapshot(stats, runs=(3, 12))
    assert render.progress("x", runs, Bounds()).startswith("x: 15 s, run 4 of 12, 3,000 states")
    assert render.progress("x", runs, Bounds()).endswith(
        "; about 45 s left (the runs at this pace)"
    )


def test_check_prints_progress_only_when_asked_or_at_a_terminal(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Issue 16 section 3: with --progress, the lines go to stderr and name the scenario;
    without it, on a stderr that is no terminal, none (piped output stays clean)."""
    monkeypatch.setattr(explore, "PROGRESS_SECONDS", 0.0)
    args = ["check", TWO, "--mutant", "no-help", "--quiet", "--out", str(tmp_path)]
    assert main([*args, "--progress", "--max-seconds", "600"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err
    assert all(line.startswith("two-robots-one-heavy [no-help]: ") for line in err)
    assert " s of max-seconds 600 (0%), " in err[-1]
    assert "queued, depth " in err[-1]
    assert "MiB of max-memory " in err[-1]
    assert main(args) == 1
    assert capsys.readouterr().err == ""


def test_a_simulation_reports_the_run_it_is_at(monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 16 section 3: --simulate's progress gives the runs done of those asked."""
    monkeypatch.setattr(simulation, "PROGRESS_SECONDS", 0.0)
    seen: list[Snapshot] = []
    SimulationEngine(3, 10, 1).run(load_scenario(TWO), CATALOGUE, Bounds(), seen.append)
    assert seen
    assert {s.runs for s in seen} == {(0, 3), (1, 3), (2, 3)}
    assert seen[-1].stats.states > seen[0].stats.states


def test_conform_prints_its_progress_through_the_log(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Issue 16 section 3, spec/conformance.md section 2: conform's progress names the log and
    the scenario and gives the lines read of the log's total, the tick judged, the frontier
    and the model steps."""
    log = tmp_path / "run.jsonl"
    assert main(["simulate", TWO, "--quiet", "--seed", "4", "--log", str(log)]) == 0
    events = len(log.read_text().splitlines()) - 2
    capsys.readouterr()
    monkeypatch.setattr(oracle, "PROGRESS_SECONDS", 0.0)
    assert main(["conform", TWO, str(log), "--progress"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err
    assert all(line.startswith(f"conform {log} (two-robots-one-heavy): ") for line in err)
    assert f" of {events:,} (" in err[-1]
    assert ", tick " in err[-1]
    assert " model steps (" in err[-1]
    line = render.conform_progress(
        "conform run.jsonl",
        Reading(12288, 300, 3, 9520, 12.0, 46.0),
        50000,
        Bounds(max_seconds=60, max_memory_mib=1024),
    )
    assert line == (
        "conform run.jsonl: 12 s of max-seconds 60 (20%), line 12,288 of 50,000 (25%), tick"
        " 300, frontier 3 states, 9,520 model steps (793/s), 46 MiB of max-memory 1,024 (4%);"
        " about 37 s left if the rest reads as fast"
    )


def test_the_readme_example_of_simulate_runs(tmp_path: Path) -> None:
    """README, "Command line": the example of check --simulate prints what it shows (a line
    ending in "..." shows its beginning)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = next(b for b in readme.split("```\n$ ")[1:] if "--simulate" in b.split("\n")[0])
    command, *shown = block.split("\n```")[0].splitlines()
    args = command.split()[1:]
    out = args.index("--out")
    args[out + 1] = str(tmp_path / args[out + 1])
    done = cli(*args)
    assert done.returncode == 1, done.stderr
    printed = done.stdout.splitlines()
    for line in shown:
        if line.strip() == "...":
            continue
        if line.endswith("..."):
            assert any(x.startswith(line[:-3]) for x in printed), line
        else:
            assert line in printed, line


@settings(max_examples=30, deadline=None)
@given(st.data())
def test_random_runs_find_only_what_the_explorer_finds(data: st.DataObject) -> None:
    """spec/checking.md section 8: a random run judges with the explorer's predicates, and a
    lasso it closes is a cycle of the graph, so on a graph explored whole every violation
    the runs find is one the explorer finds (the runs may miss some), and each is a path of
    the model whose lasso closes where it says."""
    sc = dataclasses.replace(
        data.draw(scenarios(max_robots=2, max_boxes=2)),
        mutant=data.draw(st.sampled_from(["", *MUTANTS])),
    )
    seed = data.draw(st.integers(0, 2**16))
    sim = SimulationEngine(4, 40, seed).run(sc, CATALOGUE, Bounds())
    graph, explored = check(sc, CATALOGUE, Bounds(max_states=5000))
    for ran, whole in zip(sim.verdicts, explored, strict=True):
        assert ran.status != Status.NO_WITNESS
        if ran.status != Status.VIOLATED:
            continue
        assert ran.counterexample is not None
        walked = replay(sc, ran.counterexample.stem + ran.counterexample.cycle)
        if ran.counterexample.loop is not None:
            states = [initial(sc)] + [s for _, s in walked]
            assert states[-1] == states[ran.counterexample.loop]
        if graph.complete:
            assert whole.status == Status.VIOLATED, ran.prop.name
