"""The simulator on the standard scenarios (spec/simulation.md, spec/handshake.md).

The standard scenarios of spec/scenarios/ must complete within their tick budget, heavy boxes
through the handshake in order, and a partially faulty robot must be helped, not replaced.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from model_check.counterexample import portable
from reference.formats.itf import trace_to_itf
from reference.model import (
    ACCEPT,
    DONE,
    IDLE,
    P_H_JOINT,
    P_JOINT,
    PREPARED,
    PUSHING_PHASES,
    REQUEST,
    START,
    initial,
    iter_choices,
    slot_name,
    slot_task,
)
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario
from reference.simulate import Tick, run
from reference.timeline import timeline

from .conftest import SCENARIO_DIR

SEEDS = range(1, 6)


def ticks(sc: Scenario, seed: int) -> list[Tick]:
    return list(run(sc, seed, sc.simulation.ticks))


def able(sc: Scenario) -> None:
    """Skip a scenario whose robots may crash: mission-completes assumes none does."""
    if any(f.kind == "crash" for f in sc.faults):
        pytest.skip("a robot may crash: the mission need not complete (spec/properties.md)")


def test_every_standard_scenario_completes_within_its_budget(standard: Scenario) -> None:
    """spec/simulation.md section 1: with the seeds 1..5, every box reaches the wall before
    the scenario's tick budget (simulation.ticks)."""
    able(standard)
    for seed in SEEDS:
        run_ = ticks(standard, seed)
        assert not any(run_[-1].state.remaining), f"seed {seed}"
        assert len(run_) < standard.simulation.ticks


def _sent(run_: list[Tick], box: int) -> list[tuple[int, int]]:
    """(tick, kind) of every message about ``box`` when it was sent."""
    seen = []
    for t in run_:
        for kind in sorted(
            {c.msg.kind for c in t.state.channel if c.age == 0 and c.msg.box == box}
        ):
            seen.append((t.tick, kind))
    return seen


def test_heavy_boxes_are_pushed_by_two_after_the_handshake_in_order(standard: Scenario) -> None:
    """spec/handshake.md section 2: a heavy box (heavier than any one robot is strong) moves
    only with two robots in joint, after request < accept < prepared < start, and its owner
    reports done."""
    able(standard)
    heavy = [
        j
        for j, b in enumerate(standard.boxes)
        if b.weight > max(r.strength for r in standard.robots)
    ]
    for seed in SEEDS:
        run_ = ticks(standard, seed)
        for j in heavy:
            first: dict[int, int] = {}
            for tick, kind in _sent(run_, j):
                first.setdefault(kind, tick)
            order = [first[k] for k in (REQUEST, ACCEPT, PREPARED, START, DONE)]
            assert order == sorted(order), f"seed {seed} box {j}: {first}"
            moves = [
                t
                for before, t in zip([None, *run_], run_, strict=False)
                if (before.state if before else initial(standard)).remaining[j]
                > t.state.remaining[j]
            ]
            assert moves
            for t in moves:
                if t.state.remaining[j]:
                    phases = sorted(
                        r.phase
                        for r in t.state.robots
                        if r.behaviour != IDLE
                        and slot_task(standard, r.behaviour)[0] == j
                        and r.phase in PUSHING_PHASES
                    )
                    assert phases == [P_JOINT, P_H_JOINT]  # a helper not chosen may wait
                assert t.tick > first[START]


def test_a_partially_faulty_robot_is_helped_not_replaced() -> None:
    """spec/world.md section 5 (D23): r2 loses strength pushing b2 at tick 6; it keeps b2
    (its behaviour never changes until b2 is at the wall), asks for help of type fault, and
    b2 is then pushed by r2 in joint with a helper."""
    for name in ("three-robots-partial-fault", "three-robots-partial-fault-lossy"):
        sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
        r2 = 2
        for seed in SEEDS:
            run_ = ticks(sc, seed)
            after_fault = [t for t in run_ if t.tick >= 6 and t.state.remaining[2]]
            assert {t.state.robots[r2].behaviour for t in after_fault} == {2}
            joint = [t for t in after_fault if t.state.robots[r2].phase == P_JOINT]
            assert joint, f"{name} seed {seed}"
            requests = {c.msg.a for t in run_ for c in t.state.channel if c.msg.kind == REQUEST}
            assert requests == {1}  # type fault only: r2 never found b2 too heavy to try
            assert not any(run_[-1].state.remaining)


def test_the_same_seed_gives_a_byte_identical_trace(standard: Scenario, tmp_path: Path) -> None:
    """spec/simulation.md section 2: the RNG is the only source of choice, so the same seed
    gives a byte-identical trace: here, the file ``simulate --out`` writes in a fresh
    interpreter with another hash seed (set iteration order must not leak into a run) is the
    one this process builds. And the seed does choose: a scenario whose run ever has two
    choices in a state gets another trace from some other seed."""

    def text(seed: int) -> str:
        path = [(t.choice, t.state) for t in ticks(standard, seed)]
        source = f"help-alliance simulate, seed {seed}"
        trace = trace_to_itf(standard, initial(standard), path, source)
        trace["#meta"]["scenario-file"] = portable(standard.source, out)  # as simulate names it
        # The whole trace in one json.dumps, as simulate wrote it before it wrote state by state.
        return json.dumps({**trace, "states": list(trace["states"])}, indent=1) + "\n"

    out = tmp_path / "seed3.itf.json"
    args = ["simulate", standard.source, "--seed", "3", "--quiet", "--out", str(out)]
    done = subprocess.run(
        [sys.executable, "-m", "model_check", *args],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "PYTHONHASHSEED": "12345"},
    )
    assert done.returncode in (0, 1), done.stderr  # complete or not, the trace is written
    assert out.read_text() == text(3)
    # two-robots-urgent-help has one choice per state, so every seed gives the same run; the
    # others, lossy or not (searches and faults are drawn too), must differ for some seed.
    states = [initial(standard), *(t.state for t in ticks(standard, 3))]
    forks = any(len(list(itertools.islice(iter_choices(standard, s), 2))) > 1 for s in states)
    seed3 = json.loads(text(3))["states"]
    differ = any(json.loads(text(seed))["states"] != seed3 for seed in range(4, 14))
    assert differ == forks


def test_the_timeline_shows_the_motivation_the_state_holds() -> None:
    """spec/simulation.md section 3: each slot shown has the value the state holds after the
    tick; where the tick zeroed equation (1)'s value (a preempted active slot, an inhibited
    candidate, the slot of a box that reached the wall), that value and the reason follow the
    factors. Each of the three occurs in these runs."""
    reasons = set()
    for name in ("two-robots-two-heavy", "three-robots-priority-crash"):
        sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
        for seed in SEEDS:
            before = initial(sc)
            for tick in ticks(sc, seed):
                lines = timeline(sc, before, tick)
                for i, r in enumerate(tick.state.robots):
                    (line,) = [x for x in lines if x.startswith(f"  {sc.robots[i].name} ")]
                    for j, f in tick.factors:
                        shown = f"{slot_name(sc, f.slot)}={r.m[f.slot]} ["
                        if j != i or shown not in line:
                            continue
                        rest = line.split(shown, 1)[1].split("]", 1)[0]
                        if r.m[f.slot] != f.motivation:
                            reason = rest.rsplit(", ", 1)[1]
                            assert rest.endswith(f" = {f.motivation}, {reason}")
                            reasons.add(reason)
                    assert all(
                        f"{slot_name(sc, f.slot)}={f.motivation} [" not in line
                        or r.m[f.slot] == f.motivation
                        for j, f in tick.factors
                        if j == i
                    )
                before = tick.state
    assert reasons == {"preempted", "inhibited", "done"}
