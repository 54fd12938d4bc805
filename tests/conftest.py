"""Shared fixtures: the standard scenarios and small scenarios built in code."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from reference.scenario import Box, Channel, Fault, Params, Robot, Scenario
from reference.scenario_yaml import load_scenario

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "spec" / "scenarios"
STANDARD = sorted(SCENARIO_DIR.glob("*.yaml"))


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
