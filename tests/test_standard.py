"""The standard set's pins (spec/scenarios/standard.json): tripwires that fail the moment a
change moves the state space of a standard scenario or a byte of what ``simulate`` writes.

A change of rule that moves them is a change of behaviour, to be stated in spec/ and pinned
again with ``python -m model_check.standard --pin``; a refactor never moves them.
"""

from __future__ import annotations

import pytest

from model_check.standard import (
    CHECKED,
    MUTANT_SCENARIOS,
    PINNED,
    SCENARIOS,
    SEEDS,
    simulate_digests,
    state_space,
)
from reference.model import MUTANTS


def test_every_checked_scenario_is_pinned_and_exists() -> None:
    assert set(PINNED["state_spaces"]) == set(CHECKED)
    assert all((SCENARIOS / f"{name}.yaml").is_file() for name in CHECKED)


@pytest.mark.parametrize("name", CHECKED)
def test_state_space_of_a_checked_scenario_is_as_pinned(name: str) -> None:
    """spec/checking.md section 1: states, transitions (every choice of every expanded state)
    and BFS depth of the whole graph."""
    assert state_space(name) == PINNED["state_spaces"][name]


@pytest.mark.parametrize("name", MUTANT_SCENARIOS)
def test_state_space_of_each_mutant_is_as_pinned(name: str) -> None:
    """spec/checking.md section 4: each mutant's rules give the graph they gave."""
    pinned = PINNED["mutant_state_spaces"][name]
    found = {m: state_space(name, m) for m in MUTANTS}
    assert {m: s for m, s in found.items() if s is not None} == pinned


@pytest.mark.parametrize("name", sorted(PINNED["simulate_sha256"]))
def test_simulate_writes_and_prints_what_it_did(name: str) -> None:
    """spec/simulation.md: the same seed gives byte-identical trace, log and timeline."""
    for seed in SEEDS:
        assert simulate_digests(name, seed) == PINNED["simulate_sha256"][name][str(seed)]


def test_every_standard_scenario_has_simulate_pins() -> None:
    assert sorted(PINNED["simulate_sha256"]) == sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
