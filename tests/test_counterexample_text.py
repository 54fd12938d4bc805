"""Counterexamples in the terminal (spec/checking.md section 5): what changed per tick, the
culprits in the verdict line, t=0, the loop, a prefix shared with an earlier counterexample
said once; ``--full`` prints every robot at every tick."""

from __future__ import annotations

from pathlib import Path

from .conftest import SCENARIO_DIR, cli

THREE = str(SCENARIO_DIR / "three-robots-one-heavy.yaml")
TWO = str(SCENARIO_DIR / "two-robots-one-heavy.yaml")


def _check(tmp_path: Path, *args: str) -> list[str]:
    done = cli("check", *args, "--out", str(tmp_path / "t"))
    assert done.returncode == 1, done.stderr
    return done.stdout.splitlines()


def test_the_verdict_line_names_the_culprits(tmp_path: Path) -> None:
    """The robots, box and message of the property's own predicate (model_check/culprits.py),
    once, after where it breaks."""
    lines = _check(tmp_path, THREE, "--mutant", "no-arbitration", "--quiet")
    line = next(x for x in lines if x.startswith("  at-most-two-per-task "))
    assert line.endswith(
        "VIOLATED  state 12 breaks it: robots r0 in help-joint (help b2 of r2),"
        " r1 in help-joint (help b2 of r2); box b2"
    )
    step = next(x for x in lines if x.startswith("  handshake-in-order "))
    assert step.endswith(
        "step 11 breaks it: robot r2 in joint (push b2); box b2; message start(r2 b2 helper r1)"
    )


def test_a_shared_prefix_is_printed_once(tmp_path: Path) -> None:
    """Three violations of one scenario share their first ticks: printed once, then only each
    run's own ticks, the breaking tick always among them."""
    lines = _check(tmp_path, THREE, "--mutant", "no-arbitration")
    assert lines.count("    t=0") == 1
    assert "    t=0..10 as in the counterexample of at-most-two-per-task above" in lines
    assert "    t=0..9 as in the counterexample of handshake-in-order above" in lines
    full = _check(tmp_path, THREE, "--mutant", "no-arbitration", "--full")
    assert len(lines) < len(full) / 2


def test_only_what_changed_and_every_line_is_true(tmp_path: Path) -> None:
    """Each line of the compact listing is a line of the full one (nothing made up), quiet
    ticks fold into one line, and the full listing has every robot at every tick."""
    compact = _check(tmp_path, TWO, "--mutant", "no-help", "--property", "mission-completes")
    full = _check(tmp_path, TWO, "--mutant", "no-help", "--property", "mission-completes", "--full")
    folded = {"t=0", "t=" + "1..2"}
    shown = [x for x in compact if x.startswith("      ") or x.startswith("    t=")]
    for x in shown:
        if "no behaviour, phase or box changes" in x or x.strip() in folded:
            continue
        if x.startswith("    t=") and "back to the state of" in x:
            continue
        if x.startswith("      r0 idle, r1 idle;"):
            continue
        assert x in full, x
    assert "    t=1..2  no behaviour, phase or box changes, no messages (motivation grows)" in (
        compact
    )
    robots = [x for x in full if x.startswith(("      r0     ", "      r1     "))]
    ticks = [x for x in full if x.startswith("    t=") and x[6:].isdigit() and x != "    t=0"]
    assert len(robots) == 2 * len(ticks)


def test_t0_and_the_loop_are_shown(tmp_path: Path) -> None:
    """The run starts at t=0 and a lasso ends with the step back into its loop."""
    lines = _check(tmp_path, TWO, "--mutant", "no-help", "--property", "mission-completes")
    head = lines.index("    t=0")
    assert lines[head + 1] == "      r0 idle, r1 idle; boxes b0:4"
    counterexample = next(x for x in lines if x.startswith("    counterexample: "))
    steps, back = counterexample.split("(")[1].rstrip(")").split(", the last back to state ")
    loop_line = next(x for x in lines if "back to the state of" in x)
    assert loop_line == f"    t={steps.split()[0]}  back to the state of t={back}: the loop repeats"
