"""``help-alliance bench`` on a few small rungs: the table, the JSON rows, the ladder's scenarios.

No timing is asserted: the numbers depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace

import pytest

from model_check.bench import ladder_rungs, run_bench
from model_check.cli.bench import add_parser
from model_check.commands import UsageError
from reference.scenario import Scenario
from reference.scenario_yaml import parse_scenario

FIELDS = {
    "name",
    "engine",
    "kind",
    "robots",
    "boxes",
    "delay_max",
    "loss_budget",
    "status",
    "states",
    "transitions",
    "seconds",
    "states_per_second",
    "transitions_per_second",
    "peak_rss_mib",
    "bytes_per_state",
}


def bench_args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["bench", *argv])


SMALL = ("--only", "ladder", "--max-rungs", "2", "--rung-seconds", "2")


def test_bench_prints_a_table_row_per_rung(capsys: pytest.CaptureFixture[str]) -> None:
    """The first two ladder rungs are tiny and explored exhaustively, one row each."""
    assert run_bench(bench_args(*SMALL)) == 0
    lines = capsys.readouterr().out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("rung "))
    assert lines[header].split()[:7] == [
        "rung",
        "robots",
        "boxes",
        "delay",
        "loss",
        "states",
        "transitions",
    ]
    rows = [line.split() for line in lines[header + 1 : header + 3]]
    assert [r[0] for r in rows] == ["ladder-r2-b1-d0-l0", "ladder-r2-b1-d0-l1"]
    for r in rows:
        assert int(r[5]) > 0
        assert int(r[6]) > 0
        assert r[-1] == "exhaustive"
    assert not any(line.startswith("ladder-") for line in lines[header + 3 :])
    # two targets (bytes per state, the ten-million-state rung); speed has none since issue 13
    assert sum(line.startswith("target ") for line in lines) == 2
    assert not any("states/s" in line for line in lines if line.startswith("target "))
    assert any("same cyclic nodes: yes" in line for line in lines)


def test_bench_json_is_a_list_of_rows(capsys: pytest.CaptureFixture[str]) -> None:
    """With --json stdout is one JSON document; the human report goes to stderr."""
    assert run_bench(bench_args(*SMALL, "--json")) == 0
    captured = capsys.readouterr()
    rows = json.loads(captured.out)
    assert [r["name"] for r in rows] == ["ladder-r2-b1-d0-l0", "ladder-r2-b1-d0-l1"]
    for r in rows:
        assert set(r) == FIELDS
        assert r["kind"] == "ladder"
        assert r["status"] == "exhaustive"
        assert isinstance(r["states"], int)
        assert r["states"] > 0
        assert isinstance(r["transitions"], int)
        assert r["transitions"] > 0
    assert "target " in captured.err


def test_bench_runs_the_rungs_named(capsys: pytest.CaptureFixture[str]) -> None:
    """--rung picks rungs by name, standard or ladder; a name of neither is an error."""
    args = bench_args("--rung", "two-robots-one-heavy", "--rung", "ladder-r2-b1-d0-l1")
    assert run_bench(args) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines() if line.endswith("exhaustive")] == [
        "two-robots-one-heavy",
        "ladder-r2-b1-d0-l1",
    ]
    assert "the model compiled (mypyc)" in out or "the model as Python source" in out
    with pytest.raises(UsageError, match=r"N in 2\.\.4") as refused:
        run_bench(bench_args("--rung", "ladder-r9-b1-d0-l0"))
    assert "--rung ladder-r9-b1-d0-l0: expected a standard scenario's name" in str(refused.value)


def _yaml(sc: Scenario) -> str:
    """The scenario as a YAML document, written out field by field."""
    robots = "".join(f"  - {{id: {r.name}, strength: {r.strength}}}\n" for r in sc.robots)
    boxes = "".join(
        f"  - {{id: {b.name}, weight: {b.weight}, distance: {b.distance},"
        f" search: [{b.search[0]}, {b.search[1]}]}}\n"
        for b in sc.boxes
    )
    ch = sc.channel
    return (
        f"name: {sc.name}\nrobots:\n{robots}boxes:\n{boxes}"
        f"channel: {{delay: [{ch.delay_min}, {ch.delay_max}], loss_budget: {ch.loss_budget}}}\n"
    )


def test_every_ladder_scenario_passes_the_loader() -> None:
    """The ladder is built in code, so nothing else checks it against the schema and the
    semantic rules: written out as YAML, each loads back as exactly the same scenario."""
    rungs = ladder_rungs()
    assert len({r.scenario.name for r in rungs}) == len(rungs) == 3 * 4 * 3 * 2
    for rung in rungs:
        sc = rung.scenario
        assert parse_scenario(_yaml(sc), "ladder") == replace(sc, source="ladder")


def test_a_rung_whose_process_dies_is_a_failed_row(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each rung runs in a forked process; one that ends without a row (killed for memory,
    say) is reported as failed, with its exit code, and the bench goes on."""
    monkeypatch.setattr("model_check.bench._measure", lambda rung, seconds: os._exit(3))
    assert run_bench(bench_args("--rung", "two-robots-one-heavy", "--json")) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["status"] == "failed: its process ended with exit code 3"
    assert row["states"] is None


def test_a_standard_only_bench_judges_no_ladder_target(capsys: pytest.CaptureFixture[str]) -> None:
    """No standard scenario comes near ten million states: with --only standard there is no
    line for that target, and a 45-state rung shows no bytes per state (start-up is all of it)."""
    assert run_bench(bench_args("--only", "standard", "--rung", "two-robots-one-heavy")) == 0
    lines = capsys.readouterr().out.splitlines()
    assert not any("10000000" in line for line in lines)
    row = next(line.split() for line in lines if line.startswith("two-robots-one-heavy "))
    assert row[-2:] == ["-", "exhaustive"]


def test_a_rung_cut_inside_an_expansion_counts_its_transitions(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Every state but the first is found by a transition, so a rung cut by its time limit,
    even inside one state's expansion (four-robots-two-heavy-lossy's fourth state has more
    successors than two seconds step), has at least states - 1 transitions."""
    args = bench_args("--rung", "four-robots-two-heavy-lossy", "--rung-seconds", "2", "--json")
    assert run_bench(args) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["status"] == "max-seconds"
    assert row["transitions"] >= row["states"] - 1 > 0
