"""Reading a scenario file (reference.scenario_yaml) against spec/scenario-format.md sections
1, 2 and 4: YAML, the schema, the file; section 3, the semantic rules, is test_scenario.py.

Each bad-scenario test names the section it checks. It asserts the exact ``<source>:<line>:
<field path>:`` prefix of the message, plus the words that say what was expected and found.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from reference.errors import ScenarioError
from reference.scenario import Box, Channel, Fault, Params, Robot, Scenario, Simulation
from reference.scenario_schema import scenario_schema
from reference.scenario_yaml import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent

# Line numbers below refer to this text: line 1 is "name: t".
TEAM = """\
name: t
robots:
  - id: r0
    strength: 2
  - id: r1
    strength: 2
boxes:
  - id: b0
    weight: 3
    distance: 4
"""


def error(text: str) -> str:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text)
    return str(caught.value)


def assert_error(text: str, where: str, *words: str) -> None:
    """The message starts with ``<string>:<where>: `` and contains each of ``words``."""
    message = error(text)
    assert message.startswith(f"<string>:{where}: "), message
    for word in words:
        assert word in message, message


# --- a valid scenario (spec/scenario-format.md section 2) -----------------------------------

FULL = """\
name: full-example
description: every field
params:
  theta: 7
  delta_fast: 3
  delta_slow: 2
  tau: 9
  phi: 10
  psi: 5
  lambda: 50
  broadcast_period: 3
  request_period: 2
  reset_period: 5
  help_interval: 3
  help_value: 2
  type_weight: {heavy: 2, fault: 3}
robots:
  - id: r0
    strength: 2
    speed: 2
    efficiency: 3
  - id: r1
    strength: 3
    params: {delta_fast: 4, type_weight: {heavy: 5}, lambda: 40}
  - {id: r2, strength: 1}
boxes:
  - {id: b0, weight: 4, distance: 5, search: [1, 3], priority: 2, criticality: 2}
  - {id: b1, weight: 1, distance: 2, search: 2}
channel:
  delay: [1, 2]
  loss_budget: 3
faults:
  - {robot: r1, kind: partial, strength: 1, at: 5}
  - {robot: r2, kind: crash, window: [3, 9]}
  - {robot: r0, kind: crash, window: [4, null]}
simulation:
  ticks: 120
  loss_probability: 0
"""


def test_full_scenario_maps_to_dataclasses() -> None:
    """spec/scenario-format.md section 2: every field, with a per-robot override and faults."""
    team = Params(
        theta=7,
        delta_fast=3,
        delta_slow=2,
        tau=9,
        phi=10,
        psi=5,
        lam=50,
        broadcast_period=3,
        request_period=2,
        reset_period=5,
        help_interval=3,
        help_value=2,
        type_weight=(2, 3),
    )
    r1 = Params(**{**team.__dict__, "delta_fast": 4, "lam": 40, "type_weight": (5, 3)})
    expected = Scenario(
        name="full-example",
        description="every field",
        robots=(
            Robot("r0", 2, speed=2, efficiency=3, params=team),
            Robot("r1", 3, params=r1),
            Robot("r2", 1, params=team),
        ),
        boxes=(
            Box("b0", 4, 5, search=(1, 3), priority=2, criticality=2),
            Box("b1", 1, 2, search=(2, 2)),
        ),
        channel=Channel(delay_min=1, delay_max=2, loss_budget=3),
        faults=(
            Fault(robot=1, kind="partial", strength=1, window=(5, 5), forced=True),
            Fault(robot=2, kind="crash", strength=0, window=(3, 9), forced=False),
            Fault(robot=0, kind="crash", strength=0, window=(4, None), forced=False),
        ),
        simulation=Simulation(ticks=120, loss_probability=0.0),
        source="full.yaml",
    )
    scenario = parse_scenario(FULL, "full.yaml")
    assert scenario == expected
    assert isinstance(scenario.simulation.loss_probability, float)
    assert (scenario.n, scenario.m) == (3, 2)


def test_defaults() -> None:
    """spec/scenario-format.md section 2: omitted fields take the documented defaults."""
    scenario = parse_scenario(TEAM)
    assert scenario == Scenario(
        name="t",
        robots=(Robot("r0", 2), Robot("r1", 2)),
        boxes=(Box("b0", 3, 4),),
        source="<string>",
    )
    assert scenario.robots[0].params == Params()


def test_load_scenario_reads_a_file(tmp_path: Path) -> None:
    """spec/scenario-format.md section 2.7: Scenario.source is the path; a BOM is allowed."""
    path = tmp_path / "s.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + TEAM.encode())
    assert load_scenario(path).source == str(path)
    assert load_scenario(str(path)).name == "t"


def test_aliases_and_merge_keys() -> None:
    """spec/scenario-format.md section 1: YAML anchors, aliases and ``<<`` merges work."""
    text = (
        TEAM.replace("name: t\n", "name: t\nparams: &p {theta: 9}\n")
        + "faults:\n  - {robot: r1, kind: crash, at: 1}\n"
    )
    text = text.replace(
        "    strength: 2\n  - id: r1", "    strength: 2\n    params: {<<: *p, psi: 1}\n  - id: r1"
    )
    scenario = parse_scenario(text)
    assert scenario.robots[0].params == Params(theta=9, psi=1)
    assert scenario.robots[1].params == Params(theta=9)


def test_standard_scenarios_load_and_match_the_plain_schema(standard: Scenario) -> None:
    """spec/scenario-format.md section 1: every shipped scenario passes all three stages."""
    assert standard.n >= 1
    data = yaml.safe_load(Path(standard.source).read_text(encoding="utf-8"))
    jsonschema.validate(data, scenario_schema())


# --- the schema file -------------------------------------------------------------------------


def test_schema_file_is_one_source_of_truth() -> None:
    """spec/scenario-format.md: spec/scenario.schema.json is reference/scenario.schema.json."""
    spec = ROOT / "spec" / "scenario.schema.json"
    package = ROOT / "reference" / "scenario.schema.json"
    assert spec.resolve() == package.resolve()
    schema = json.loads(package.read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    assert scenario_schema() == schema


# --- section 2: the schema -------------------------------------------------------------------


def test_theta_must_be_positive() -> None:
    """spec/scenario-format.md section 2.2: theta is an integer > 0."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  theta: 0\n")
    assert error(text) == "<string>:3: params.theta: expected an integer > 0, found 0"


def test_negative_rate() -> None:
    """spec/scenario-format.md section 2.2: delta_fast is an integer >= 1 (robot override)."""
    text = TEAM.replace(
        "    strength: 2\n  - id: r1",
        "    strength: 2\n    params:\n      delta_fast: -1\n  - id: r1",
    )
    assert_error(text, "6", "robots[0].params.delta_fast: expected an integer >= 1, found -1")


def test_type_weight_entry() -> None:
    """spec/scenario-format.md section 2.2: type_weight values are integers >= 1."""
    text = TEAM.replace("name: t\n", "name: t\nparams:\n  type_weight:\n    fault: 0\n")
    assert_error(text, "4", "params.type_weight.fault: expected an integer >= 1, found 0")


def test_wrong_type() -> None:
    """spec/scenario-format.md section 2.4: distance is an integer, not text."""
    text = TEAM.replace("distance: 4", "distance: far")
    assert_error(text, "10", "boxes[0].distance: expected an integer >= 1", "the string 'far'")


def test_bool_is_not_an_integer() -> None:
    """spec/scenario-format.md section 2: YAML true is not an integer."""
    text = TEAM.replace("id: r1\n    strength: 2", "id: r1\n    strength: true")
    assert_error(text, "6", "robots[1].strength: expected an integer >= 0", "the boolean true")


def test_float_is_not_an_integer() -> None:
    """spec/scenario-format.md section 2: 2.0 is not an integer (plain JSON Schema says it is)."""
    text = TEAM.replace("weight: 3", "weight: 3.0")
    assert_error(text, "9", "boxes[0].weight: expected an integer >= 1, found 3.0")


def test_unquoted_no_is_a_boolean() -> None:
    """spec/scenario-format.md section 1: YAML 1.1 reads an unquoted ``no`` as false."""
    assert_error(
        TEAM.replace("name: t", "name: no"),
        "1",
        "name: expected a non-empty string",
        "boolean false",
    )


def test_name_pattern() -> None:
    """spec/scenario-format.md section 2.1: name is lowercase letters, digits and '-'."""
    assert_error(TEAM.replace("name: t", "name: Two Robots"), "1", "name: expected", "'Two Robots'")
    # "$" in the pattern means the very end, as in JSON Schema, not "before a final newline".
    assert_error(TEAM.replace("name: t", 'name: "t\\n"'), "1", "name: expected")


def test_unknown_key() -> None:
    """spec/scenario-format.md section 2: a field the tables do not list is an error."""
    text = TEAM.replace("    weight: 3\n", "    weight: 3\n    colour: red\n")
    assert_error(text, "10", "boxes[0].colour: expected one of the fields id, weight", "colour")


def test_unknown_key_top_level() -> None:
    """spec/scenario-format.md section 2.1: unknown top-level field."""
    assert_error(
        TEAM + "seed: 3\n", "11", "seed: expected one of the fields name,", "unknown field seed"
    )


def test_misspelt_key_is_reported_before_the_missing_one() -> None:
    """spec/scenario-format.md section 4.1: an unknown field sorts before a missing field."""
    text = TEAM.replace("id: r1\n    strength: 2", "id: r1\n    strenght: 2")
    assert_error(text, "6", "robots[1].strenght:", "did you mean strength?")


def test_missing_required_field_uses_the_parent_line() -> None:
    """spec/scenario-format.md section 4.1: a missing field gets the line of its mapping."""
    text = TEAM.replace("    distance: 4\n", "")
    assert_error(text, "8", "boxes[0].distance: expected an integer >= 1 (required)", "missing")
    assert_error(TEAM.replace("name: t\n", ""), "1", "name: expected", "(required)")


def test_empty_robot_list() -> None:
    """spec/scenario-format.md section 2.1: robots has 1 to 8 entries."""
    text = "name: t\nrobots: []\nboxes:\n  - {id: b0, weight: 1, distance: 1}\n"
    assert_error(text, "2", "robots: expected a list of 1 to 8 robot entries, found an empty list")


def test_search_item() -> None:
    """spec/scenario-format.md section 2.4: search items are integers >= 1."""
    text = TEAM.replace("distance: 4", "distance: 4\n    search: [0, 2]")
    assert_error(text, "11", "boxes[0].search[0]: expected an integer >= 1, found 0")


def test_search_shape() -> None:
    """spec/scenario-format.md section 2.4: search is [lo, hi] or one integer."""
    text = TEAM.replace("distance: 4", "distance: 4\n    search: [1, 2, 3]")
    assert_error(text, "11", "boxes[0].search: expected a list of two integers >= 1", "3 items")
    text = TEAM.replace("distance: 4", "distance: 4\n    search: soon")
    assert_error(text, "11", "boxes[0].search: expected an integer >= 1 or a list", "'soon'")


def test_fault_kind() -> None:
    """spec/scenario-format.md section 2.6: kind is partial or crash."""
    text = TEAM + "faults:\n  - robot: r0\n    kind: melt\n    at: 1\n"
    assert_error(text, "13", "faults[0].kind: expected partial or crash, found the string 'melt'")


def test_partial_fault_needs_strength() -> None:
    """spec/scenario-format.md section 2.6: strength is required for a partial fault."""
    text = TEAM + "faults:\n  - robot: r0\n    kind: partial\n    at: 1\n"
    assert_error(
        text, "12", "faults[0].strength: expected an integer >= 0 (required when kind is partial)"
    )


def test_crash_forbids_strength() -> None:
    """spec/scenario-format.md section 2.6: strength is forbidden for a crash."""
    text = TEAM + "faults:\n  - robot: r0\n    kind: crash\n    strength: 0\n    at: 1\n"
    assert_error(
        text, "14", "faults[0].strength: expected no strength field when kind is crash, found 0"
    )


def test_fault_needs_exactly_one_of_at_or_window() -> None:
    """spec/scenario-format.md section 2.6: exactly one of at and window."""
    text = TEAM + "faults:\n  - robot: r0\n    kind: crash\n"
    assert_error(text, "12", "faults[0]: expected exactly one of at or window, found neither")
    text = TEAM + "faults:\n  - robot: r0\n    kind: crash\n    at: 1\n    window: [1, 2]\n"
    assert_error(text, "15", "faults[0].window: expected exactly one of at or window, found both")


def test_fault_at_tick_zero_could_never_happen() -> None:
    """spec/scenario-format.md section 2.6: tick 0 is the initial state, so at >= 1."""
    text = TEAM + "faults:\n  - robot: r0\n    kind: crash\n    at: 0\n"
    assert_error(text, "14", "faults[0].at: expected an integer >= 1, found 0")
    text = TEAM + "faults:\n  - robot: r0\n    kind: crash\n    window: [0, 3]\n"
    assert_error(text, "14", "faults[0].window[0]: expected an integer >= 1, found 0")


def test_loss_probability_range() -> None:
    """spec/scenario-format.md section 2.7: loss_probability is a number in [0, 1]."""
    text = TEAM + "simulation:\n  loss_probability: 1.5\n"
    assert_error(
        text, "12", "simulation.loss_probability: expected a number between 0 and 1, found 1.5"
    )


def test_duplicate_yaml_key() -> None:
    """spec/scenario-format.md section 1: a key may appear once per mapping."""
    text = TEAM.replace("    weight: 3\n", "    weight: 3\n    weight: 2\n")
    assert_error(
        text, "10", "boxes[0].weight: expected each field once per mapping", "first on line 9"
    )


def test_non_text_key() -> None:
    """spec/scenario-format.md section 1: keys are text."""
    assert_error(TEAM + "3: x\n", "11", "(top level): expected a field name, found the integer 3")


# --- section 4: errors without a field --------------------------------------------------------


def test_yaml_syntax_error() -> None:
    """spec/scenario-format.md section 4.1: YAML syntax errors give the line."""
    text = TEAM.replace("    strength: 2\n  - id: r1", "   strength: 2\n  - id: r1")
    assert_error(text, "4", "YAML syntax error:")
    assert_error("name: [t\n", "2", "YAML syntax error:")


def test_yaml_unknown_tag() -> None:
    """spec/scenario-format.md section 4.1: the safe loader builds no custom tags."""
    assert_error(TEAM.replace("name: t", "name: !!python/object:os.system t"), "1", "YAML error:")


def test_two_documents() -> None:
    """spec/scenario-format.md section 4.1: one document per file."""
    assert_error(TEAM + "---\nname: u\n", "11", "YAML syntax error:", "single document")


def test_alias_bomb_and_recursion() -> None:
    """spec/scenario-format.md section 1: no self-reference, at most 100000 values."""
    bomb = "a: &a [" + ",".join(["1"] * 50) + "]\n"
    for name, prev in (("b", "a"), ("c", "b"), ("d", "c")):
        bomb += f"{name}: &{name} [" + ",".join([f"*{prev}"] * 50) + "]\n"
    assert_error(bomb, "1", "YAML error:", "more than 100000 values")
    assert_error("name: &a [*a]\n", "1", "YAML error:", "recursive")


@pytest.mark.parametrize("text", ["", "   \n", "# only a comment\n"])
def test_empty_file(text: str) -> None:
    """spec/scenario-format.md section 4.1: an empty document."""
    assert error(text) == (
        "<string>:1: expected a scenario (a mapping with name, robots and boxes),"
        " found an empty document"
    )


def test_top_level_list() -> None:
    """spec/scenario-format.md section 4.1: the top level is a mapping."""
    assert_error(
        "- name: t\n- robots: []\n", "1", "expected a mapping at the top level", "a list of 2 items"
    )


def test_missing_file(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4.1: a file that does not exist."""
    path = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match=r"nope\.yaml: cannot read the scenario: no such file"):
        load_scenario(path)


def test_directory(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4.1: a directory is not a scenario file."""
    with pytest.raises(ScenarioError, match="it is a directory"):
        load_scenario(tmp_path)


def test_a_file_too_large_is_refused_unread(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4.1: at most 1 MiB is read, so an endless input
    (``/dev/zero``) ends in an error, not a full memory."""
    path = tmp_path / "big.yaml"
    path.write_bytes(TEAM.encode() + b"#" * (1 << 20))
    with pytest.raises(
        ScenarioError, match=r"big\.yaml: cannot read the scenario: expected at most 1 MiB"
    ):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="expected at most 1 MiB, found more"):
        load_scenario("/dev/zero")
    with pytest.raises(ScenarioError, match="embedded null byte"):
        load_scenario("a\x00b.yaml")


CAPPED = {
    "boxes[0].distance": TEAM.replace("distance: 4", "distance: {v}"),
    "boxes[0].weight": TEAM.replace("weight: 3", "weight: {v}"),
    "robots[0].strength": TEAM.replace("strength: 2", "strength: {v}", 1),
    "params.tau": TEAM + "params: {{tau: {v}}}\n",
    "params.theta": TEAM + "params: {{theta: {v}}}\n",
    "channel.loss_budget": TEAM + "channel: {{loss_budget: {v}}}\n",
}


@given(field=st.sampled_from(sorted(CAPPED)), excess=st.integers(1, 2**70))
def test_every_integer_is_at_most_a_billion(field: str, excess: int) -> None:
    """spec/scenario-format.md section 2: "Integer" means at most 10^9 (a larger value would
    overflow the explorer's 64-bit keys); above it the message says so, at the cap it does
    not."""
    big = 10**9 + excess
    message = error(CAPPED[field].format(v=big))
    assert f"{field}: expected an integer <= 1000000000 (every integer of a scenario is)" in message
    assert message.endswith(f"found {big}")
    at_cap = CAPPED[field].format(v=10**9)
    if field != "boxes[0].weight":  # rule 3.6 refuses that one: a box no one moves
        parse_scenario(at_cap)


def test_not_utf8(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4.1: the file is UTF-8."""
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"name: t\ndescription: caf\xe9\n")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert str(caught.value) == (
        f"{path}:2: expected UTF-8 text, found the byte 0xe9 (offset 24), which is not UTF-8"
    )


def test_empty_file_on_disk(tmp_path: Path) -> None:
    """spec/scenario-format.md section 4.1: an empty file names the file."""
    path = tmp_path / "empty.yaml"
    path.write_text("")
    with pytest.raises(ScenarioError, match=r"empty\.yaml:1: expected a scenario"):
        load_scenario(path)


def test_error_is_a_value_error() -> None:
    """spec/scenario-format.md section 4.1: ScenarioError is a ValueError."""
    assert issubclass(ScenarioError, ValueError)
