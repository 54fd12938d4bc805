"""The worked examples of spec/motivation.md section 5, re-run number for number."""

from __future__ import annotations

from reference.model import (
    ACCEPT,
    PREPARED,
    REQUEST,
    Choice,
    Factors,
    help_slot,
    initial,
    is_terminal,
    options,
    step,
)
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario, parse_scenario

from .conftest import SCENARIO_DIR

EXAMPLE_B = """\
name: worked-example-b
params: {phi: 12}
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2, params: {delta_fast: 1}}
  - {id: r2, strength: 2, params: {theta: 200}}
boxes:
  - {id: b0, weight: 2, distance: 10, priority: 1, criticality: 2}
  - {id: b1, weight: 2, distance: 10}
channel: {loss_budget: 4}
faults:
  - {robot: r0, kind: partial, strength: 1, at: 8}
"""


def run_eager(
    sc: Scenario, robot: int, slot: int, lost: set[tuple[int, int, int, int]], ticks: int
) -> dict[int, Factors]:
    """Every forced fault, every search as early as it may end, every copy delivered except
    those named in ``lost`` as (tick, receiver, kind, sender); the factors of one slot."""
    state = initial(sc)
    rows: dict[int, Factors] = {}
    for t in range(1, ticks + 1):
        if is_terminal(state):
            break
        opts = options(sc, state)
        lose = tuple(
            idx
            for idx, c in enumerate(state.channel)
            if (t, c.receiver, c.msg.kind, c.msg.sender) in lost
        )
        choice = Choice(
            tuple(f for f, forced in opts.faults if forced),
            tuple(i for i, _ in opts.found),
            tuple(idx for idx, _, _ in opts.copies if idx not in lose),
            lose,
        )
        record: list[tuple[int, Factors]] = []
        state = step(sc, state, choice, record)
        for i, f in record:
            if i == robot and f.slot == slot:
                rows[t] = f
    return rows


def test_5_1_two_robots_one_heavy_box() -> None:
    """Section 5.1: r1's help(b0, r0) is suppressed while r1 searches, then (D29) 4 at tick 5
    and 6 (= theta) at tick 6; the box moves from tick 9 and is at the wall at tick 12."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    rows = run_eager(sc, 1, help_slot(sc, 0, 0), set(), 20)
    assert (rows[5].previous, rows[5].impatience, rows[5].help_request, rows[5].motivation) == (
        0,
        2,
        1,
        4,
    )
    assert (rows[6].previous, rows[6].motivation) == (4, 6)
    assert all(rows[t].motivation == 6 for t in range(7, 12))
    assert max(rows) == 12


def test_5_2_every_help_weight_in_one_step() -> None:
    """Section 5.2: r2's help(b0, r0) is 16, 48, 104 (= (48 + 1*2*1*2) * 2), then 0."""
    sc = parse_scenario(EXAMPLE_B)
    lost = {(10, 2, ACCEPT, 1), (11, 2, REQUEST, 0)}
    rows = run_eager(sc, 2, help_slot(sc, 0, 0), lost, 12)
    assert [(rows[t].impatience, rows[t].motivation) for t in (9, 10, 11, 12)] == [
        (8, 16),
        (8, 48),
        (4, 104),
        (4, 0),
    ]
    assert rows[12].sensory_feedback == 0


def test_5_3_an_acceptance_holds_motivation_at_zero_for_reset_period() -> None:
    """Section 5.3: the acceptance heard at tick 10 holds m at 0 through tick 15; m restarts
    from 0 at 16 (8, then 24) and stops at 18 when r0 names r1."""
    sc = parse_scenario(EXAMPLE_B)
    lost = {(t, 0, kind, 1) for t in (10, 11, 13, 15) for kind in (ACCEPT, PREPARED)}
    rows = run_eager(sc, 2, help_slot(sc, 0, 0), lost, 18)
    assert [rows[t].impatience_reset for t in range(9, 19)] == [1, 0, 0, 0, 0, 0, 0, 1, 1, 1]
    assert [rows[t].motivation for t in range(9, 19)] == [16, 0, 0, 0, 0, 0, 0, 8, 24, 0]
    assert rows[18].sensory_feedback == 0
