"""The semantic rules of a scenario (reference.scenario) against spec/scenario-format.md
section 3: as the loader reports them, naming the line, and as ``validate`` reports them for
a scenario made in code, naming the field."""

from __future__ import annotations

import subprocess
import sys

import pytest

from model_check.bench import ladder_rungs
from reference.errors import ScenarioError
from reference.scenario import Box, Fault, Params, Robot, Scenario, validate

from .test_scenario_yaml import TEAM, assert_error, error

# --- section 3: semantic rules ---------------------------------------------------------------


def test_duplicate_robot_id() -> None:
    """spec/scenario-format.md section 3.1: robot ids are unique."""
    text = TEAM.replace("id: r1", "id: r0")
    assert_error(text, "5", "robots[1].id: expected a unique robot id, found 'r0' again", "line 3")


def test_duplicate_box_id() -> None:
    """spec/scenario-format.md section 3.1: box ids are unique."""
    text = TEAM + "  - {id: b0, weight: 1, distance: 1}\n"
    assert_error(text, "11", "boxes[1].id: expected a unique box id, found 'b0' again")


def test_tau_too_short_for_the_delay() -> None:
    """spec/scenario-format.md section 3.2: tau >= max(periods) + d_max + 1, team default."""
    text = TEAM + "channel:\n  delay: [0, 6]\n"
    assert_error(
        text, "1", "params.tau: expected an integer >= 9 for robot r0", "found 8 (the default)"
    )


def test_tau_too_short_for_one_robot() -> None:
    """spec/scenario-format.md section 3.2: checked on each robot's merged params."""
    text = TEAM.replace(
        "id: r1\n    strength: 2",
        "id: r1\n    strength: 2\n    params: {tau: 4, broadcast_period: 5}",
    )
    message = error(text)
    assert message.startswith("<string>:7: robots[1].params.tau: expected an integer >= 6"), message
    assert "for robot r1" in message
    assert "found 4" in message


def test_psi_above_lambda() -> None:
    """spec/scenario-format.md section 3.3: psi <= lambda."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  psi: 9\n  lambda: 8\n")
    assert_error(text, "3", "params.psi: expected an integer <= lambda (8)", "found 9")


def test_delta_fast_below_delta_slow() -> None:
    """spec/scenario-format.md section 3.4: delta_fast < delta_slow is forbidden."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  delta_fast: 1\n  delta_slow: 2\n")
    assert_error(text, "4", "params.delta_slow: expected an integer <= delta_fast (1)", "found 2")


def test_delta_fast_override_below_team_delta_slow() -> None:
    """spec/scenario-format.md section 3.4: a robot's override is blamed, naming the robot."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  delta_slow: 2\n").replace(
        "id: r1\n    strength: 2", "id: r1\n    strength: 2\n    params: {delta_fast: 1}"
    )
    assert_error(
        text, "9", "robots[1].params.delta_fast: expected an integer >= delta_slow (2) for robot r1"
    )


def test_help_interval_below_request_period() -> None:
    """spec/scenario-format.md section 3.5: help_interval >= request_period."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  help_interval: 1\n")
    assert_error(text, "3", "params.help_interval: expected an integer >= request_period (2)")


def test_heavy_box_in_a_team_of_one() -> None:
    """spec/scenario-format.md section 3.6: a heavy box needs two robots."""
    text = (
        "name: t\nrobots:\n  - {id: r0, strength: 2}\n"
        "boxes:\n  - id: b0\n    weight: 3\n    distance: 1\n"
    )
    assert_error(
        text,
        "6",
        "boxes[0].weight: expected a weight <= 2",
        "a heavy box needs two robots; the team has one",
    )


def test_box_no_pair_can_move() -> None:
    """spec/scenario-format.md section 3.6: weight <= the two largest strengths together."""
    text = TEAM.replace("weight: 3", "weight: 5")
    assert_error(text, "9", "boxes[0].weight: expected a weight <= 4", "found 5")


def test_reversed_ranges() -> None:
    """spec/scenario-format.md section 3.7: search, delay and window ranges are ordered."""
    text = TEAM.replace("distance: 4", "distance: 4\n    search: [3, 1]")
    assert_error(text, "11", "boxes[0].search: expected [lo, hi] with lo <= hi, found [3, 1]")
    assert_error(
        TEAM + "channel:\n  delay: [2, 1]\n", "12", "channel.delay: expected [d_min, d_max]"
    )
    text = TEAM + "faults:\n  - {robot: r0, kind: crash, window: [5, 4]}\n"
    assert_error(text, "12", "faults[0].window: expected [lo, hi] with lo <= hi, found [5, 4]")


def test_nan_loss_probability() -> None:
    """spec/scenario-format.md section 3.7: .nan gets past the schema, not past the loader."""
    assert_error(TEAM + "simulation: {loss_probability: .nan}\n", "11", "found nan")


def test_fault_on_unknown_robot() -> None:
    """spec/scenario-format.md section 3.8: a fault names a robot of the team."""
    text = TEAM + "faults:\n  - robot: r9\n    kind: crash\n    at: 1\n"
    assert_error(text, "12", "faults[0].robot:", "unknown robot id 'r9'", "known: r0, r1")


def test_partial_fault_must_lower_strength() -> None:
    """spec/scenario-format.md section 3.8: a partial strength is below the robot's."""
    text = TEAM + "faults:\n  - robot: r1\n    kind: partial\n    strength: 2\n    at: 1\n"
    assert_error(
        text, "14", "faults[0].strength: expected an integer < 2, the strength of r1", "found 2"
    )


def test_second_crash() -> None:
    """spec/scenario-format.md section 3.8: a robot crashes at most once."""
    text = (
        TEAM + "faults:\n  - {robot: r0, kind: crash, at: 1}\n  - {robot: r0, kind: crash, at: 2}\n"
    )
    assert_error(
        text, "13", "faults[1].kind: expected at most one crash of robot r0", "faults[0], line 12"
    )


# --- validate: the same rules, for a scenario made in code ----------------------------------

PAIR = (Robot("r0", 2), Robot("r1", 2))
HEAVY_BOX = (Box("b0", 3, 4),)


def refusal(scenario: Scenario) -> str:
    with pytest.raises(ScenarioError) as caught:
        validate(scenario)
    return str(caught.value)


def test_validate_returns_a_valid_scenario(standard: Scenario) -> None:
    """spec/scenario-format.md section 3: every standard scenario keeps the rules, and so does
    every rung of the bench's ladder, which is built in code."""
    assert validate(standard) is standard
    for rung in ladder_rungs():
        assert validate(rung.scenario) is rung.scenario


@pytest.mark.parametrize(
    ("scenario", "message"),
    [
        (
            Scenario("t", (PAIR[0], Robot("r0", 2)), HEAVY_BOX),
            "<memory>: robots[1].id: expected a unique robot id, found 'r0' again"
            " (first at robots[0].id)",
        ),
        (
            Scenario("t", (Robot("r0", 2, params=Params(psi=9, lam=8)), PAIR[1]), HEAVY_BOX),
            "<memory>: robots[0].params.psi: expected an integer <= lambda (8) for robot r0:"
            " a robot yields (psi) before it gives up (lambda), found 9",
        ),
        (
            Scenario("t", (PAIR[0], Robot("r1", 2, params=Params(tau=2))), HEAVY_BOX),
            "<memory>: robots[1].params.tau: expected an integer >= 3 for robot r1 (tau >="
            " max(broadcast_period, request_period) + delay max + 1 = max(2, 2) + 0 + 1;"
            " otherwise a live teammate would be presumed stopped), found 2",
        ),
        (
            Scenario("t", PAIR, (Box("b0", 5, 4),)),
            "<memory>: boxes[0].weight: expected a weight <= 4, what the two strongest robots"
            " push together (r0 2 + r1 2; at most two robots share a box), found 5",
        ),
        (
            Scenario("t", PAIR, HEAVY_BOX, faults=(Fault(2, "crash", 0, (1, 1), True),)),
            "<memory>: faults[0].robot: expected a robot id (known: r0, r1),"
            " found unknown robot id 2",
        ),
    ],
)
def test_validate_names_the_field_of_the_broken_rule(scenario: Scenario, message: str) -> None:
    """spec/scenario-format.md sections 3.1, 3.3, 3.2, 3.6 and 3.8, for a scenario made in
    code: the field is named as a file would write it, with no line to give."""
    assert refusal(scenario) == message


def test_the_scenario_module_needs_no_yaml() -> None:
    """The model imports reference.scenario; YAML and JSON Schema are the loader's alone."""
    code = "import reference.scenario, sys; print(sorted({'yaml', 'jsonschema'} & {*sys.modules}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "[]\n"
