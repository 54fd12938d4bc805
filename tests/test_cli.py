"""The command line (README.md): timeline, ITF output, exit codes, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .conftest import STANDARD, cli

ITF_VARS = ["tick", "robots", "boxes", "channel", "losses_left", "fired", "clock"]


def test_simulate_runs_the_default_scenario() -> None:
    """README's first command: no argument runs the bundled default scenario."""
    done = cli("simulate")
    assert done.returncode == 0, done.stderr
    assert "scenario three-robots-one-heavy" in done.stdout
    assert "t=1\n" in done.stdout
    assert "mission complete at tick" in done.stdout


@pytest.mark.parametrize("path", STANDARD, ids=[p.stem for p in STANDARD])
def test_simulate_writes_a_valid_itf_trace(path: Path, tmp_path: Path) -> None:
    """spec/trace-format.md: vars, states with every var, #meta with index, step and choice;
    the heavy box's handshake messages appear in the timeline."""
    out = tmp_path / "t.itf.json"
    done = cli("simulate", str(path), "--seed", "1", "--out", str(out))
    may_crash = "crash" in path.read_text()
    complete = "mission complete at tick" in done.stdout
    assert done.returncode == (0 if complete else 1), done.stderr
    assert complete or may_crash, "only a crash may leave a standard mission unfinished"
    trace = json.loads(out.read_text())
    assert trace["vars"] == ITF_VARS
    assert trace["#meta"]["format"] == "ITF"
    for t, state in enumerate(trace["states"]):
        assert set(ITF_VARS) <= set(state)
        assert state["#meta"]["index"] == t == state["tick"]
        assert ("choice" in state["#meta"]) == (t > 0)
    for kind in ("request(", "accept(", "prepared(", "start(", "done("):
        assert kind in done.stdout or may_crash


def test_bad_scenario_exits_2_with_the_field_and_no_traceback(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4: the error names file, line and field."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: bad\nparams:\n  theta: 0\nrobots: [{id: r0, strength: 1}]\n"
        "boxes: [{id: b0, weight: 1, distance: 1}]\n"
    )
    done = cli("simulate", str(bad))
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert f"{bad}:3: params.theta" in done.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("simulate", "--ticks", "0"), "expected a number >= 1"),
        (("simulate", "--seed", "x"), "expected a whole number"),
        (("simulate", "/no/such/scenario.yaml"), "/no/such/scenario.yaml"),
        (("simulate", "--out", "/no/such/dir/t.itf.json"), "--out"),
    ],
)
def test_bad_arguments_exit_2(args: tuple[str, ...], needle: str) -> None:
    done = cli(*args)
    assert done.returncode == 2
    assert needle in done.stderr
    assert "Traceback" not in done.stderr


def test_an_incomplete_mission_exits_1() -> None:
    """README, exit codes: 1 when the tick budget ends before the mission."""
    done = cli("simulate", "--ticks", "5", "--quiet")
    assert done.returncode == 1
    assert "mission not complete after 5 ticks" in done.stdout
