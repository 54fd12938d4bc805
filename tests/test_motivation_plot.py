"""``simulate --plot`` (spec/simulation.md section 5): the figure draws the run's own values."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from model_check.cli import main
from model_check.motivation_plot import MotivationChart, draw
from reference.model import initial, slot_name
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario
from reference.simulate import run

from .conftest import SCENARIO_DIR

SCENARIO = SCENARIO_DIR / "three-robots-one-heavy.yaml"
SEED = 2  # a run with a help request, an acceptance and an impatience reset


def played(scenario: Scenario) -> MotivationChart:
    """The chart of the run of seed SEED, tick by tick as simulate plays it."""
    before = initial(scenario)
    chart = MotivationChart(scenario, before)
    for tick in run(scenario, SEED, scenario.simulation.ticks):
        chart.add(before, tick)
        before = tick.state
    return chart


def test_the_lines_drawn_are_the_trace_motivations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """spec/simulation.md section 5: each line of the figure is a slot's motivation in the
    states of the run, tick by tick, as the trace of the same seed records them; the
    activations are where the trace's behaviour changes."""
    trace, png = tmp_path / "run.itf.json", tmp_path / "run.png"
    args = [str(SCENARIO), "--seed", str(SEED), "--quiet", "--out", str(trace)]
    assert main(["simulate", *args, "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    states = json.loads(trace.read_text())["states"]

    scenario = load_scenario(SCENARIO)
    chart = played(scenario)
    drawn = draw(chart, tmp_path / "again.png", "again")

    assert drawn  # some line is drawn, and each is the trace's
    for (robot, slot), values in drawn.items():
        s = next(s for s in range(len(values)) if slot_name(scenario, s) == slot)
        assert values == [state["robots"][robot]["m"][s] for state in states]
    for series in chart.robots:
        doing = [state["robots"][series.name]["doing"] for state in states]
        changes = [(t, d) for t, d in enumerate(doing) if t and d != doing[t - 1] and d != "idle"]
        assert [(t, slot_name(scenario, s)) for t, s, _ in series.activations] == changes


def test_a_reset_is_marked_where_it_takes_a_motivation_back_to_zero() -> None:
    """spec/simulation.md section 5, spec/motivation.md section 3.4: a reset mark stands at
    the tick the impatience reset zeroed a slot that was above 0, at the height it fell from."""
    scenario = load_scenario(SCENARIO)
    chart = played(scenario)
    resets = [(series, mark) for series in chart.robots for mark in series.resets]
    assert resets
    for series, (t, s, height) in resets:
        assert series.m[s][t - 1] == height > 0
        assert series.m[s][t] == 0
