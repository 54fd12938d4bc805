"""The standard set's pins (spec/scenarios/standard.json): tripwires that fail the moment a
change moves the state space of a standard scenario or a byte of what ``simulate`` writes.

A change of rule that moves them is a change of behaviour, to be stated in spec/ and pinned
again with ``python -m model_check.standard --pin``; a refactor never moves them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from model_check import standard
from model_check.cli import main
from model_check.standard import (
    MUTANT_SCENARIOS,
    SCENARIOS,
    SEEDS,
    checked,
    pinned,
    simulate_digests,
    state_space,
)
from reference.model import MUTANTS

CHECKED = checked()
PINNED = pinned()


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


def test_without_the_repository_check_names_the_missing_set(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An install outside the repository has no spec/: ``check`` without scenarios says so
    in one line and exits 2; nothing reads the set before it is needed."""
    monkeypatch.setattr(standard, "DATA", tmp_path / "standard.json")
    standard._data.cache_clear()
    try:
        assert main(["check", "--out", str(tmp_path)]) == 2
    finally:
        standard._data.cache_clear()
    err = capsys.readouterr().err.strip()
    assert "cannot read the standard set" in err
    assert "name the scenarios to check" in err
    assert len(err.splitlines()) == 1
