"""The exact worst- and best-case times of ``check`` (spec/checking.md section 9, D34)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings

from model_check import commands
from model_check.bfs.check import PythonEngine
from model_check.bfs.times import ASKING, OUTSIDE, SHARED, STALE, WALL, Recorder, guarantees
from model_check.commands import UsageError
from model_check.engine import Bounds, Findings, Span, Status, Times, Verdict
from model_check.properties import BY_NAME, shared
from model_check.strategies import scenarios
from reference.model import (
    P_JOINT,
    P_WAIT,
    REQUESTER_PHASES,
    State,
    initial,
    is_terminal,
    successors,
)
from reference.scenario import Box, Fault, Scenario
from reference.scenario_yaml import load_scenario
from reference.simulate import run

from .conftest import SCENARIO_DIR, cli, make
from .test_liveness import graph

MISSION = BY_NAME["mission-completes"]


def _times(sc: Scenario, props: tuple = (MISSION,), bounds: Bounds = Bounds()) -> Findings:
    return PythonEngine().run(sc, props, bounds)


def _variant(name: str, **box: object) -> Scenario:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    return dataclasses.replace(sc, boxes=(dataclasses.replace(sc.boxes[0], **box),))


def test_hand_checked_times_of_two_robots_one_heavy() -> None:
    """spec/checking.md section 9 and D34, on two-robots-one-heavy (r0, r1 of strength 2;
    b0 of weight 3, distance 4; theta 6, delta_fast 2; delays 0), with b0's search window
    varied. Search 1 gives one run: push(b0) reaches theta at t=3 in both robots, both
    searches end at t=4, b0 does not move, both enter wait and request help (both episodes
    begin at t=4). r1 hears r0's request at t=5, accepts at t=6 (D29: it helps the lower id;
    its own episode ends there, without a joint push: no time), r0 pairs at t=7, when r1's
    help-search ends (prepared), r0 answers start at t=8, r1 hears it at t=9 and the pair
    pushes (4 -> 3): r0's episode takes 9 - 4 = 5 ticks. Three more pushes: the mission ends
    at t=12. So 12 / 12 and 5 / 5; two more metres of distance add two pushes (14 / 14, the
    request untouched). Search 2 adds a tick to each search: r0's own (before its episode)
    and r1's help-search (inside it): 14 / 14 and 6 / 6. Search [1, 2]: the best case is the
    run of search 1 (12 and 5). The worst request: r0's search ends at its first tick (wait
    at t=4), r1's at its second (wait at t=5), so r1 accepts a tick later (t=7), and its
    help-search takes two ticks: the pair pushes at t=11, 7 ticks after r0's request; the
    mission ends at t=14, as in the run where every search takes two. No run takes longer:
    the mission is the tick the requester enters wait (4 or 5) plus its episode (at most 7
    from t=4, at most 6 from t=5) plus three pushes."""
    cases = [
        ({"search": (1, 1)}, Span(12, 12), Span(5, 5)),
        ({"search": (1, 1), "distance": 6}, Span(14, 14), Span(5, 5)),
        ({"search": (2, 2)}, Span(14, 14), Span(6, 6)),
        ({"search": (1, 2)}, Span(14, 12), Span(7, 5)),
    ]
    for box, mission, request in cases:
        times = _times(_variant("two-robots-one-heavy", **box)).times
        assert (times.mission, times.request_to_joint_push) == (mission, request), box


def _pushed_jointly(sc: Scenario, s: State, t: State, k: int, j: int) -> bool:
    """D34's end of an episode, straight from its words: the state after the tick has
    shared(S, j) with k the requester, or the tick takes j to the wall and P_j(s, t) = {k, h}
    (spec/properties.md section 1: in that tick the pushers are those who learn j is done)."""
    if t.remaining[j]:
        return t.robots[k].phase == P_JOINT and shared(sc, t, j)
    if not s.remaining[j]:
        return False
    pushers = {i for i in range(len(s.robots)) if t.robots[i].done[j] > s.robots[i].done[j]}
    return k in pushers and len(pushers) == 2


def episode_times(sc: Scenario, states: list[State]) -> list[int]:
    """Every episode time of a run (D34), followed tick by tick."""
    found = []
    for k in range(len(states[0].robots)):
        begun: tuple[int, int] | None = None  # (tick, box)
        for tick in range(1, len(states)):
            s, t = states[tick - 1], states[tick]
            if begun is not None:
                start, j = begun
                r = t.robots[k]
                if _pushed_jointly(sc, s, t, k, j):
                    found.append(tick - start)
                    begun = None
                elif not (
                    t.alive[k]
                    and r.phase in REQUESTER_PHASES
                    and r.behaviour == j
                    and t.remaining[j]
                ):
                    begun = None
            if s.robots[k].phase not in REQUESTER_PHASES and t.robots[k].phase == P_WAIT:
                begun = (tick, t.robots[k].behaviour)
    return found


def every_completing_run(sc: Scenario) -> list[list[State]]:
    """Every run that reaches a state with every box at the wall (depth first; a run that
    comes back to a state of its own is not followed: a cycle)."""
    done: list[list[State]] = []
    path = [initial(sc)]

    def walk() -> None:
        s = path[-1]
        if is_terminal(s):
            if not any(s.remaining):
                done.append(list(path))
            return
        for _, t in successors(sc, s):
            if t not in path:
                path.append(t)
                walk()
                path.pop()

    walk()
    return done


def test_times_are_those_of_every_run() -> None:
    """spec/checking.md section 9: on small standard scenarios where mission-completes
    holds, the worst and best mission times are the longest and shortest of every run that
    completes the mission, enumerated one by one, and the request-to-joint-push times those
    of every episode on them, found tick by tick from D34's words."""
    for name in (
        "two-robots-one-heavy",
        "two-robots-two-heavy",
        "two-robots-one-heavy-crash",
        "two-robots-urgent-help",
        "three-robots-one-heavy",
        "three-robots-priority-crash",
    ):
        sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
        findings = _times(sc)
        assert findings.verdicts[0].status == Status.HOLDS
        runs = every_completing_run(sc)
        lengths = [len(r) - 1 for r in runs]
        assert findings.times.mission == Span(max(lengths), min(lengths)), name
        episodes = [e for r in runs for e in episode_times(sc, r)]
        assert findings.times.request_to_joint_push == Span(max(episodes), min(episodes)), name


WEAK_PAIR = make((1, 2, 2), (Box("b0", 4, 3),))
"""spec/properties.md 6.1: every run is a livelock of r0 and r1, too weak for b0."""


def test_a_cycle_left_by_a_crash_makes_the_worst_case_unbounded() -> None:
    """spec/checking.md section 9: where r0 may crash at any tick from 1 on, a run may go
    round the livelock of 6.1 (able fails there) any number of times before the crash lets
    r1 and r2 finish: no worst case, and no worst-case run; the best stays. Where the crash
    can only come in ticks 1 to 3, before the livelock, every run that completes is finite."""
    for window, worst in (((1, None), None), ((1, 3), 11)):
        sc = dataclasses.replace(WEAK_PAIR, faults=(Fault(0, "crash", 0, window, False),))
        times = _times(sc).times
        assert times.mission == Span(worst, 11)
        assert (times.worst_run is None) == (worst is None)


def _on_graph(edges: dict[int, list[int]], goals: set[int], asks: list[int]) -> Times:
    """The times of a hand-made graph whose mission-completes holds, robot r0's codes
    ``asks`` (r1 never asks)."""
    g = graph(edges, terminal=frozenset(goals))
    recorder = Recorder(make())
    recorder.goal.extend(int(u in goals) for u in range(len(edges)))
    for c in asks:
        recorder.codes.extend((c, OUTSIDE))
    return guarantees(g, recorder, [Verdict(MISSION, Status.HOLDS)])


def test_longest_and_shortest_paths_on_hand_made_graphs() -> None:
    """spec/checking.md section 9, on graphs small enough to read: 0 -> 1 -> 2 -> 3 -> 4, the
    goal 4; r0 begins an episode on box 0 in 1 (it asks in 1 and 2) and pushes jointly in 3
    (shared) or reaches the wall with its partner in 3 (its code there): 4 and 2 ticks,
    each way. A way round 1 -> 2 -> 1 makes both worst cases unbounded and leaves the best;
    a branch past the request leaves the request's times as they are and makes the best
    mission 2; an episode that ends where another robot got the box to the wall has no time."""
    line = {0: [1], 1: [2], 2: [3], 3: [4], 4: []}
    for end in (SHARED, WALL):
        asks = [OUTSIDE, ASKING, ASKING, end, OUTSIDE]
        times = _on_graph(line, {4}, asks)
        assert (times.mission, times.request_to_joint_push) == (Span(4, 4), Span(2, 2))
        assert times.worst_run == [0, 0, 0, 0]
    asks = [OUTSIDE, ASKING, ASKING, SHARED, OUTSIDE]
    looping = _on_graph({**line, 2: [1, 3]}, {4}, asks)
    assert (looping.mission, looping.request_to_joint_push) == (Span(None, 4), Span(None, 2))
    assert looping.worst_run is None
    # Ids in BFS order: 0 -> 1 -> 3 -> 2 -> 4 asks in 1 and 3; 0 -> 2 -> 4 does not ask.
    skip = {0: [1, 2], 1: [3], 2: [4], 3: [2], 4: []}
    skipping = _on_graph(skip, {4}, [OUTSIDE, ASKING, SHARED, ASKING, OUTSIDE])
    assert (skipping.mission, skipping.request_to_joint_push) == (Span(4, 2), Span(2, 2))
    stale = _on_graph(line, {4}, [OUTSIDE, ASKING, ASKING, STALE, OUTSIDE])
    assert stale.request_to_joint_push is None  # the episode ends without a joint push


def test_times_are_not_reported_without_a_holds() -> None:
    """spec/checking.md section 9: not reported, with the reason in one phrase, unless
    mission-completes holds."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    cases = [
        (dataclasses.replace(sc, mutant="no-help"), (MISSION,), Bounds(), "VIOLATED"),
        (sc, (MISSION,), Bounds(max_states=10), "unknown"),
        (WEAK_PAIR, (MISSION,), Bounds(), "n/a"),
        (sc, (BY_NAME["no-deadlock"],), Bounds(), "not checked"),
    ]
    for scenario, props, bounds, word in cases:
        times = _times(scenario, props, bounds).times
        assert (times.mission, times.reason) == (None, f"mission-completes {word}")


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(scenarios(max_robots=2, max_boxes=1))
def test_every_simulation_lies_within_the_times(sc: Scenario) -> None:
    """spec/checking.md section 9: on random small scenarios where mission-completes holds,
    every seeded simulation that completes the mission (reference/simulate.py) completes it
    within [best, worst], and each of its episodes (D34) takes between the best and the worst
    request-to-joint-push time."""
    findings = _times(sc, (MISSION,), Bounds(max_states=2000))
    assume(findings.verdicts[0].status == Status.HOLDS)
    mission, request = findings.times.mission, findings.times.request_to_joint_push
    assert mission is not None
    for seed in range(10):
        states = [initial(sc)] + [tick.state for tick in run(sc, seed, 400)]
        if any(states[-1].remaining):
            continue  # a run left out (able fails at its end), or one cut by the ticks
        assert mission.best <= len(states) - 1 <= (mission.worst or len(states))
        for took in episode_times(sc, states):
            assert request is not None
            assert request.best <= took <= (request.worst or took)


def test_the_worst_case_run_is_written_and_replays(tmp_path: Path) -> None:
    """spec/checking.md section 9: check --worst-case writes the run of the worst mission
    time as SCENARIO.worst-case.itf.json, replay confirms it, its length is the worst time;
    --json gives the times per scenario beside the verdicts and the summary."""
    scenario = str(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    out = tmp_path / "out"
    done = cli("check", scenario, "--worst-case", "--out", str(out), "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert {"scenarios", "summary", "verdicts"} <= set(data)
    trace = out / "two-robots-one-heavy.worst-case.itf.json"
    [search] = data["scenarios"]
    assert search["times"] == {
        "mission": {"worst": 14, "best": 12},
        "request_to_joint_push": {"worst": 7, "best": 5},
        "reason": None,
        "worst_case": str(trace),
    }
    written = json.loads(trace.read_text())
    assert written["#meta"]["property"] == "mission-completes"
    assert len(written["states"]) - 1 == 14
    replayed = cli("replay", str(trace))
    assert replayed.returncode == 0, replayed.stderr
    assert "confirmed: 14 steps" in replayed.stdout


def test_the_default_output_says_the_times_and_writes_nothing(tmp_path: Path) -> None:
    """spec/checking.md section 9: without --worst-case a check where everything holds
    writes no file; the block under the table gives worst / best per scenario, or why not;
    --worst-case is refused with the spin engine, which computes no times."""
    heavy = str(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    out = tmp_path / "out"
    done = cli("check", heavy, "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert not out.exists()
    line = next(x for x in done.stdout.splitlines() if x.endswith("   7 / 5"))
    assert line.split() == ["two-robots-one-heavy", "14", "/", "12", "7", "/", "5"]
    helpless = cli("check", heavy, "--mutant", "no-help", "--out", str(out), "--quiet")
    assert "not reported: mission-completes VIOLATED" in helpless.stdout
    spin = cli("check", heavy, "--engine", "spin", "--worst-case")
    assert spin.returncode == 2
    assert "--worst-case: expected --engine python" in spin.stderr


def test_a_worst_case_file_in_the_way_is_refused_before_the_run(tmp_path: Path) -> None:
    """spec/checking.md sections 5 and 9: with --worst-case, the worst-case trace's name is
    looked at before the run, as a counterexample's is: a folder there is refused."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    (tmp_path / "two-robots-one-heavy.worst-case.itf.json").mkdir()
    commands.prepare_out(str(tmp_path), [("f", sc)], [MISSION])  # not asked: not looked at
    with pytest.raises(UsageError, match="where the worst-case run would go, found a folder"):
        commands.prepare_out(str(tmp_path), [("f", sc)], [MISSION], worst_case=True)
