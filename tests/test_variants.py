"""The variants of the model (spec/variants.md): their rules, their verdicts on the standard
scenarios, and how they are selected, written and read."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model_check.bfs.check import HOLDS, VIOLATED, check
from model_check.counterexample import load_trace
from model_check.properties import BY_NAME, CATALOGUE
from model_check.standard import ROOT, SCENARIOS
from reference.formats import event_log
from reference.model import (
    DECLARE,
    DONE,
    IDLE,
    MODEL,
    MUTANTS,
    READY,
    REQUEST,
    VARIANTS,
    Acquiescence,
    ImpatienceReset,
    Message,
    SensoryFeedback,
    State,
    choices,
    initial,
    is_terminal,
    rules_of,
    step,
)
from reference.model.rules import remembers
from reference.scenario import Box, Fault, Params, Robot, Scenario
from reference.scenario_yaml import load_scenario

from .conftest import cli, make

QUICK = (
    "two-robots-one-heavy",
    "two-robots-two-heavy",
    "three-robots-one-heavy",
    "three-robots-partial-fault",
    "two-robots-one-heavy-crash",
)
"""The standard scenarios whose graphs take a fraction of a second under every variant."""


def _scenario(name: str, variant: str) -> Scenario:
    return dataclasses.replace(load_scenario(SCENARIOS / f"{name}.yaml"), variant=variant)


def _verdicts(name: str, variant: str) -> dict[str, str]:
    _, verdicts = check(_scenario(name, variant), CATALOGUE)
    return {v.prop.name: v.status for v in verdicts}


def test_the_variants_and_their_switches() -> None:
    """spec/variants.md sections 2 and 3: help is the model; replace and static are the
    records of switches the spec writes down, each off switch a field of Rules."""
    assert VARIANTS["help"].rules == MODEL
    off = {
        name: {f.name for f in dataclasses.fields(v.rules) if not getattr(v.rules, f.name)}
        for name, v in VARIANTS.items()
    }
    assert off["replace"] == {
        "help",
        "wait_requests",
        "reset_every_episode",
        "yield_to_lower_id",
        "priority_suppression",
    }
    assert off["static"] == {"help", "give_up", "yields", "reallocation", "priority_suppression"}
    assert not set(VARIANTS) & set(MUTANTS)
    for name, variant in VARIANTS.items():
        assert rules_of(dataclasses.replace(make(), variant=name)) is variant.rules


def test_the_model_keeps_no_memory_of_teammates() -> None:
    """spec/variants.md section 1: ``heard`` is empty under the model and every mutant, so
    their states are unchanged; replace and static keep one bit per pair."""
    sc = make()
    for mutant in ("", *MUTANTS):
        assert initial(dataclasses.replace(sc, mutant=mutant)).robots[0].heard == ()
    for variant in ("replace", "static"):
        assert remembers(VARIANTS[variant].rules)
        robot = initial(dataclasses.replace(sc, variant=variant)).robots[0]
        assert robot.heard == (0,) * (sc.m * sc.n)


@pytest.mark.parametrize("name", QUICK)
def test_replace_and_static_cannot_share_a_heavy_box(name: str) -> None:
    """spec/variants.md sections 2 and 3, "What to expect": without help, no heavy box is
    ever pushed by two, and the mission does not complete; the model completes every one.
    On three-robots-partial-fault (no heavy box) replace fails by the lockstep lasso of D37,
    static because the weakened robot stops."""
    model = _verdicts(name, "help")
    assert model["mission-completes"] == HOLDS
    heavy = BY_NAME["every-heavy-box-eventually-shared"].applies(_scenario(name, "help"))
    for variant in ("replace", "static"):
        got = _verdicts(name, variant)
        assert got["mission-completes"] == VIOLATED, variant
        if heavy is None:  # the property applies: the scenario has a heavy box
            assert got["every-heavy-box-eventually-shared"] == VIOLATED, variant
        for prop in ("one-active-behaviour", "motivation-bounded", "no-deadlock"):
            assert got[prop] == HOLDS, (variant, prop)


def test_static_leaves_a_robot_stuck_and_replace_does_not() -> None:
    """spec/variants.md sections 2 and 3: under static a robot that cannot finish never
    leaves its task (no-stuck-behaviour violated); under replace it acquiesces (holds)."""
    assert _verdicts("three-robots-partial-fault", "static")["no-stuck-behaviour"] == VIOLATED
    assert _verdicts("three-robots-partial-fault", "replace")["no-stuck-behaviour"] == HOLDS


def _run(sc: Scenario, picks: list[int], ticks: int) -> list[tuple[State, State, list[Message]]]:
    """A run of ``sc`` choosing ``picks[t] mod len(choices)`` in tick t; (before, after, sent)."""
    state, run = initial(sc), []
    for t in range(ticks):
        if is_terminal(state):
            break
        options = choices(sc, state)
        sent: list[Message] = []
        after = step(sc, state, options[picks[t % len(picks)] % len(options)], sent=sent)
        run.append((state, after, sent))
        state = after
    return run


SCENARIOS_DRAWN = st.sampled_from(
    [
        make((2, 2), (Box("b0", 3, 3),)),
        make((2, 2, 2), (Box("b0", 2, 3), Box("b1", 3, 3, search=(1, 2)))),
        make(
            (2, 2, 2),
            (Box("b0", 2, 3), Box("b1", 2, 4, search=(1, 3))),
            faults=(Fault(1, "partial", 1, (3, 6), False),),
        ),
        make(
            (2, 2), (Box("b0", 2, 4, search=(1, 2)),), faults=(Fault(0, "crash", 0, (2, 5), False),)
        ),
    ]
)
PICKS = st.lists(st.integers(0, 50), min_size=1, max_size=40)


@given(SCENARIOS_DRAWN, PICKS)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_static_a_robot_leaves_its_task_only_at_the_wall(sc: Scenario, picks: list[int]) -> None:
    """spec/variants.md section 3 (D38): under static, a live robot with strength left
    changes its behaviour only by selecting from idle, or by going idle when its box reached
    the wall; it never selects a box another robot was heard on; it sends no request."""
    sc = dataclasses.replace(sc, variant="static")
    for before, after, sent in _run(sc, picks, 60):
        assert all(msg.kind != REQUEST for msg in sent)
        for i, (b, a) in enumerate(zip(before.robots, after.robots, strict=True)):
            if not after.alive[i] or after.strength[i] == 0 or b.behaviour == a.behaviour:
                continue
            if b.behaviour == IDLE:
                box = a.behaviour
                others = [k for k in range(sc.n) if k != i]
                assert not any(b.heard[box * sc.n + k] for k in others), "a claimed box"
            else:
                assert a.behaviour == IDLE
                assert after.remaining[b.behaviour] == 0


@given(SCENARIOS_DRAWN, PICKS)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_replace_sends_no_help_message(sc: Scenario, picks: list[int]) -> None:
    """spec/variants.md section 2 (D35): under replace no help message is ever sent
    (request, accept, prepared, start), no help behaviour is active, and a robot in wait
    keeps its task, its periodic message a declaration of it."""
    sc = dataclasses.replace(sc, variant="replace")
    for _, after, sent in _run(sc, picks, 60):
        assert {msg.kind for msg in sent} <= {READY, DECLARE, DONE}
        assert all(r.behaviour < sc.m for r in after.robots)  # push slots or idle


@given(SCENARIOS_DRAWN, PICKS)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_replace_resets_once_per_teammate_and_task(sc: Scenario, picks: list[int]) -> None:
    """spec/variants.md section 2 item 4 (D36): under replace a robot's reset of a push slot
    fires exactly in the ticks in which a teammate is heard on it for the first time (unless
    the slot is the active one), so at most once per teammate, and never for a reason of the
    model's (a new episode). ``heard`` is a 0/1 flag per pair, set once (model.md section 2.2)."""
    sc = dataclasses.replace(sc, variant="replace")
    state, fired = initial(sc), dict.fromkeys(range(sc.n), 0)
    for t in range(60):
        if is_terminal(state):
            break
        options = choices(sc, state)
        record: list = []
        after = step(sc, state, options[picks[t % len(picks)] % len(options)], record)
        for was, now in zip(state.robots, after.robots, strict=True):
            assert set(now.heard) <= {0, 1}
            assert all(b >= a for a, b in zip(was.heard, now.heard, strict=True))
        for i, f in record:
            if f.slot >= sc.m or f.reasons.impatience_reset == ImpatienceReset.ACTIVE:
                continue
            before, now = state.robots[i].heard, after.robots[i].heard
            pairs = range(f.slot * sc.n, (f.slot + 1) * sc.n)
            first = any(now[p] > before[p] for p in pairs)
            assert (f.impatience_reset == 0) == first
            if first:
                assert f.reasons.impatience_reset == ImpatienceReset.FIRST_HEARING
                fired[i] += 1
        state = after
    assert all(count <= (sc.n - 1) * sc.m for count in fired.values())


def test_replace_yields_to_a_higher_id() -> None:
    """spec/variants.md section 2 item 5 (D37): r0 and r1 both take b0 and cannot move it
    together (D2); under replace r0 yields to r1, a higher id, after psi; under the model it
    never yields to a higher id (D10)."""
    sc = make((1, 2), (Box("b0", 2, 8),))
    why: dict[str, set[int]] = {}
    for variant in ("help", "replace"):
        run = dataclasses.replace(sc, variant=variant)
        state, seen = initial(run), set()
        for _ in range(40):
            if is_terminal(state):
                break
            record: list = []
            state = step(run, state, choices(run, state)[0], record)
            seen |= {f.reasons.acquiescence for i, f in record if i == 0 and f.acquiescence == 0}
        why[variant] = seen
    assert Acquiescence.YIELDS in why["replace"]
    assert Acquiescence.YIELDS not in why["help"]


def test_static_never_takes_over_a_box_heard() -> None:
    """spec/variants.md section 3 item 2 (D38): r0 takes b0 first, cannot move it, and
    stops; r1, slower to select, heard r0 on b0, so b0 is not required of it (CLAIMED) and
    the box never moves. Under replace r1 takes it over and finishes it."""
    robots = (Robot("r0", 1), Robot("r1", 2, params=Params(theta=20)))
    sc = Scenario("late-r1", robots, (Box("b0", 2, 3),))
    static = dataclasses.replace(sc, variant="static")
    state, reasons, active = initial(static), [], set()
    for _ in range(80):
        record: list = []
        state = step(static, state, choices(static, state)[0], record)
        reasons += [f.reasons.sensory_feedback for i, f in record if i == 1 and f.slot == 0]
        active.add(state.robots[1].behaviour)
    assert reasons[-1] == SensoryFeedback.CLAIMED
    assert active == {IDLE}
    assert state.remaining == (3,)
    replace = dataclasses.replace(sc, variant="replace")
    state = initial(replace)
    for _ in range(80):
        if is_terminal(state):
            break
        state = step(replace, state, choices(replace, state)[0])
    assert is_terminal(state)


# --- selection, traces and logs (spec/variants.md section 4) --------------------------------
HEAVY = str(SCENARIOS / "two-robots-one-heavy.yaml")
SCHEMA = json.loads((ROOT / "spec" / "event-log.schema.json").read_text())


def test_check_a_variant_writes_its_counterexample_and_replays_it(tmp_path: Path) -> None:
    """spec/variants.md section 4, trace-format.md section 1: the counterexample of a variant
    is named after it, its #meta names it, replay and conform run it under it."""
    out = tmp_path / "out"
    r = cli("check", HEAVY, "--variant", "replace", "--property", "mission-completes",
            "--out", str(out), "--quiet", "--json")  # fmt: skip
    assert r.returncode == 1, r.stderr
    data = json.loads(r.stdout)
    assert [(v["variant"], v["mutant"]) for v in data["scenarios"]] == [("replace", None)]
    assert [v["verdict"] for v in data["verdicts"]] == ["violated"]
    trace = out / "two-robots-one-heavy.mission-completes.replace.itf.json"
    data = json.loads(trace.read_text())
    assert data["#meta"]["variant"] == "replace"
    assert "heard" in data["states"][0]["robots"]["r0"]
    scenario, _ = load_trace(str(trace), None)
    assert scenario.variant == "replace"
    assert cli("replay", str(trace)).returncode == 0
    assert cli("conform", HEAVY, str(trace)).returncode == 0
    table = cli("check", HEAVY, "--variant", "static", "--property", "no-deadlock", "--out",
                str(out))  # fmt: skip
    assert "two-robots-one-heavy [static]" in table.stdout


def test_a_model_trace_names_no_variant_and_writes_no_memory(tmp_path: Path) -> None:
    """trace-format.md sections 1 and 2: the model's trace is as it always was."""
    out = tmp_path / "run.itf.json"
    assert cli("simulate", HEAVY, "--quiet", "--out", str(out)).returncode == 0
    data = json.loads(out.read_text())
    assert "variant" not in data["#meta"]
    assert "heard" not in data["states"][0]["robots"]["r0"]


def test_conform_judges_a_log_under_the_variant_it_names(tmp_path: Path) -> None:
    """event-log.md section 1.1: the header's variant; the same log judged as the model's
    diverges."""
    log = tmp_path / "run.jsonl"
    r = cli("simulate", HEAVY, "--variant", "replace", "--quiet", "--ticks", "30", "--log",
            str(log))  # fmt: skip
    assert r.returncode == 1, r.stderr
    header = json.loads(log.read_text().splitlines()[0])
    assert header["variant"] == "replace"
    jsonschema.validate(header, SCHEMA)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**header, "variant": "replac"}, SCHEMA)
    assert cli("conform", HEAVY, str(log)).returncode == 0
    lines = log.read_text().splitlines()
    del header["variant"]
    as_model = [event_log.dumps(header).strip(), *lines[1:]]
    (tmp_path / "as-model.jsonl").write_text("\n".join(as_model) + "\n")
    assert cli("conform", HEAVY, str(tmp_path / "as-model.jsonl")).returncode == 1


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("check", "--variant", "replac"), "--variant replac: did you mean replace?"),
        (("simulate", "--variant", "statc"), "did you mean static?"),
        (("check", "--mutant", "no-help", "--variant", "replace"), "expected one of the two"),
        (("promela", HEAVY, "--variant", "replace"), "renders only the model"),
    ],
)
def test_bad_variants_are_refused_in_one_line(args: tuple[str, ...], needle: str) -> None:
    """spec/variants.md section 4: exit 2, one line, no traceback."""
    r = cli(*args)
    assert r.returncode == 2
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("command", ["check", "simulate"])
def test_list_variants(command: str) -> None:
    """spec/variants.md: --list-variants lists each variant with its summary."""
    r = cli(command, "--list-variants")
    assert r.returncode == 0
    for name, variant in VARIANTS.items():
        assert f"{name:10} {variant.summary}" in r.stdout
