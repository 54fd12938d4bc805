"""Shared fixtures: the standard scenarios and small scenarios built in code."""

from __future__ import annotations

import subprocess
import sys
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import pytest

from reference.model import Choice, State, initial, successors
from reference.scenario import Box, Channel, Fault, Params, Robot, Scenario
from reference.scenario_yaml import load_scenario

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "spec" / "scenarios"
STANDARD = sorted(SCENARIO_DIR.glob("*.yaml"))

FIXTURES = Path(__file__).resolve().parent / "scenarios"
"""Scenarios that test one rule, outside the standard set (spec/scenarios/standard.json)."""


def fixture(name: str) -> Scenario:
    return load_scenario(FIXTURES / f"{name}.yaml")


def transitions(sc: Scenario) -> Iterator[tuple[State, Choice, State]]:
    """Every transition of the scenario's reachable graph, breadth first."""
    start = initial(sc)
    seen, queue = {start}, deque([start])
    while queue:
        state = queue.popleft()
        for choice, after in successors(sc, state):
            yield state, choice, after
            if after not in seen:
                seen.add(after)
                queue.append(after)


def make(
    strengths: tuple[int, ...] = (2, 2),
    boxes: tuple[Box, ...] = (Box("b0", 3, 4),),
    params: Params = Params(),
    channel: Channel = Channel(),
    faults: tuple[Fault, ...] = (),
    efficiency: tuple[int, ...] | None = None,
) -> Scenario:
    """A scenario built in code: robots r0, r1, ... with the given strengths."""
    eff = efficiency or (1,) * len(strengths)
    robots = tuple(
        Robot(f"r{i}", s, efficiency=e, params=params)
        for i, (s, e) in enumerate(zip(strengths, eff, strict=True))
    )
    return Scenario("test", robots, boxes, channel, faults)


@pytest.fixture(params=STANDARD, ids=[p.stem for p in STANDARD])
def standard(request: pytest.FixtureRequest) -> Scenario:
    return load_scenario(request.param)


def run_here(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``help-alliance ARGS`` in this interpreter: its exit code, stdout and stderr."""
    from model_check.cli import main

    try:
        code = main(list(args))
    except SystemExit as e:  # argparse's own exits: --help, a bad flag
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    """``help-alliance ARGS`` in a fresh interpreter, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "model_check", *args], capture_output=True, text=True, check=False
    )


LOG_FIELDS = (
    "tick",
    "robot",
    "kind",
    "message",
    "from",
    "box",
    "task",
    "requester",
    "value",
    "type",
    "partner",
    "helper",
    "jointly",
    "fault",
    "strength",
    "remaining",
)
"""Every field name an event log line may have (spec/event-log.md), for fuzz tests."""
