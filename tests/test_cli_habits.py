"""The command-line habits users of TLC, Quint and SPIN bring (issue 16 section 4; README,
"Command line"): a near name for a misspelt one, listings with headers, ``--property a b``,
no empty counterexample folder, a whole ``--help``, and a file told by its content."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pytest

from model_check.cli import COMMANDS, main, parser

from .conftest import run_here as run


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ("check", "--mutant", "no-hlp"),
            "help-alliance: error: --mutant no-hlp: did you mean no-help or no-help-boost?",
        ),
        (
            ("promela", "x.yaml", "--mutant", "solo-hevy"),
            "help-alliance: error: --mutant solo-hevy: did you mean solo-heavy?",
        ),
        (
            ("check", "--property", "no-deadlok"),
            "help-alliance: error: --property no-deadlok: did you mean no-deadlock?",
        ),
        (
            ("check", "--propery", "no-deadlock"),
            "help-alliance check: error: unrecognized argument --propery: did you mean --property?",
        ),
        (
            ("check", "--engine", "spn"),
            "help-alliance check: error: argument --engine: invalid choice: 'spn': did you mean"
            " spin? expected one of python, spin",
        ),
        (
            ("check", "-simulate", "3"),
            "help-alliance check: error: unrecognized argument -simulate: did you mean --simulate?",
        ),
        (
            ("check", "-jsn"),
            "help-alliance check: error: unrecognized argument -jsn: did you mean --json?",
        ),
        (
            ("check", "-q"),
            "help-alliance check: error: unrecognized argument -q: did you mean --quiet?",
        ),
        (
            ("chek",),
            "help-alliance: error: argument COMMAND: invalid choice: 'chek': did you mean check?",
        ),
    ],
)
def test_a_misspelt_name_gets_the_nearest_one(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], line: str
) -> None:
    """Issue 16 section 4: did-you-mean for unknown flags, property names and mutant names,
    in the one line of bad input (exit 2); a flag after one dash, as TLC spells them
    (-simulate), or a letter that begins only one flag, gets the long flag it names."""
    code, out, err = run(capsys, *args)
    assert (code, out) == (2, "")
    assert err.startswith(line), err
    assert err.count("\n") == 1


@pytest.mark.parametrize(
    ("flag", "listing"),
    [("--mutant", "check --list-mutants"), ("--property", "check --list-properties")],
)
def test_an_unknown_name_points_to_its_listing(
    capsys: pytest.CaptureFixture[str], flag: str, listing: str
) -> None:
    """Issue 16 section 4: the unknown-mutant error points to --list-mutants (and the
    unknown-property one to --list-properties); a name near none is offered none."""
    code, _, err = run(capsys, "check", flag, "zzzzzzzz")
    assert code == 2
    assert "did you mean" not in err
    assert err.endswith(f"(help-alliance {listing} lists them)\n"), err


def test_an_unknown_flag_near_none_is_told_as_argparse_tells_it(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Issue 16 section 4: no guess is offered where no flag is near (the dashes every flag
    has do not make one near)."""
    code, _, err = run(capsys, "check", "--foo")
    assert code == 2
    assert "unrecognized arguments: --foo" in err
    assert "did you mean" not in err


@pytest.mark.parametrize(
    ("flag", "header"),
    [
        ("--list-properties", ["property", "kind", "spec", "section", "what", "it", "says"]),
        ("--list-mutants", ["mutant", "what", "it", "changes", "in", "the", "rules"]),
    ],
)
def test_the_listings_have_column_headers(
    capsys: pytest.CaptureFixture[str], flag: str, header: list[str]
) -> None:
    """Issue 16 section 4: --list-properties and --list-mutants start with a header row,
    whose columns start where the rows' columns start."""
    code, out, _ = run(capsys, "check", flag)
    assert code == 0
    first, second, *_ = out.splitlines()
    assert first.split() == header
    starts = [i for i, c in enumerate(first) if c != " " and (i == 0 or first[i - 1] == " ")]
    assert second[starts[1] - 1] == " "
    assert second[starts[1]] != " "


TWO = "spec/scenarios/two-robots-one-heavy.yaml"


@pytest.mark.parametrize(
    "names",
    [
        ("--property", "mission-completes", "no-deadlock"),
        ("--property", "mission-completes", "--property", "no-deadlock"),
    ],
)
def test_property_takes_names_after_it_or_one_each(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, names: tuple[str, ...]
) -> None:
    """Issue 16 section 4, README "check": ``--property a b`` and ``--property a
    --property b`` check the same two properties; the synopsis puts the scenarios first."""
    code, out, err = run(
        capsys, "check", TWO, *names, "--mutant", "no-help", "--out", str(tmp_path)
    )
    assert code == 1, err
    # Named anywhere in the output, however the report is laid out: only these two are.
    assert "mission-completes" in out
    assert "no-deadlock" in out
    assert "one-active-behaviour" not in out
    _, shown, _ = run(capsys, "check", "--help")
    assert "usage: help-alliance check [SCENARIO ...] [--property NAME [NAME ...]]" in shown


def test_a_scenario_after_property_is_told_where_it_goes(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Issue 16 section 4: --property takes every name up to the next flag, so a scenario
    after it is told to go before it (or after --), in one line, exit 2."""
    code, out, err = run(capsys, "check", "--property", "mission-completes", TWO)
    assert (code, out) == (2, "")
    assert err == (
        f"help-alliance: error: --property {TWO}: expected a property, found a scenario file:"
        " name the scenarios before --property, or end its names with --\n"
    )


def test_check_makes_its_out_folder_only_for_a_counterexample(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Issue 16 section 4: ``check`` writes a counterexample folder only when it has a
    counterexample to write, and --help says the default."""
    out = tmp_path / "new" / "deep"
    code, _, err = run(capsys, "check", TWO, "--property", "mission-completes", "--out", str(out))
    assert code == 0, err
    assert list(tmp_path.iterdir()) == []
    code, _, err = run(
        capsys,
        "check",
        TWO,
        "--mutant",
        "no-help",
        "--property",
        "mission-completes",
        "--out",
        str(out),
    )
    assert code == 1, err
    assert [p.name for p in out.iterdir()] == [
        "two-robots-one-heavy.mission-completes.no-help.itf.json"
    ]
    _, shown, _ = run(capsys, "check", "--help")
    assert "made when there is one to\n                        write (default: traces)" in shown


def subcommands() -> dict[str, argparse.ArgumentParser]:
    (action,) = (a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_help_describes_every_flag_and_ends_with_codes_and_examples(name: str) -> None:
    """Issue 16 section 4: every flag in --help has a description; each subcommand's help
    ends with its exit codes and two examples, each a line of that subcommand."""
    command = subcommands()[name]
    undescribed = [a.dest for a in command._actions if not a.help]
    assert undescribed == []
    shown = command.format_help()
    codes, examples = shown.split("\nexit codes:\n")[1].split("\nexamples:\n")
    assert re.fullmatch(r"(  \d+  .*\n(     .*\n)*)+", codes), codes
    lines = examples.splitlines()
    assert len(lines) == 2
    assert all(line.startswith(f"  help-alliance {name} ") for line in lines)


def test_help_says_progress_turns_itself_on_at_a_terminal() -> None:
    """Issue 16 section 4: say that --progress turns itself on at a terminal (as check.run
    does, when stderr is one)."""
    shown = " ".join(subcommands()["check"].format_help().split())
    assert "--progress report progress on stderr (on by itself when stderr is a terminal)" in shown


@pytest.fixture(scope="module")
def run_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A trace and an event log of one run of TWO, named for neither kind (``run.json``,
    ``run.txt``)."""
    folder = tmp_path_factory.mktemp("run")
    trace, log = folder / "run.json", folder / "run.txt"
    assert main(["simulate", TWO, "--quiet", "--out", str(trace), "--log", str(log)]) == 0
    return trace, log


@pytest.mark.parametrize("command", ["replay", "report"])
def test_a_command_given_an_event_log_names_the_one_that_takes_it(
    capsys: pytest.CaptureFixture[str], run_files: tuple[Path, Path], command: str
) -> None:
    """Issue 16 section 4: replay (and report) given an event log tell it by its header
    line and name conform, in one line, exit 2."""
    _, log = run_files
    code, out, err = run(capsys, command, str(log))
    assert (code, out) == (2, "")
    assert err == (
        f"help-alliance: error: {log}: expected an ITF trace, found an event log:"
        f" help-alliance conform SCENARIO {log} judges it\n"
    )


def test_conform_tells_a_trace_from_a_log_by_content(
    capsys: pytest.CaptureFixture[str], run_files: tuple[Path, Path], tmp_path: Path
) -> None:
    """Issue 16 section 4: conform given an ITF trace without the .itf.json suffix judges
    it as a trace, and a log named .itf.json as a log: both conform."""
    trace, log = run_files
    misnamed = tmp_path / "log.itf.json"
    misnamed.write_bytes(log.read_bytes())
    for given in (trace, misnamed):
        code, out, err = run(capsys, "conform", TWO, str(given))
        assert code == 0, err
        assert out.startswith(f"{given}: conforms"), out
    one_line = tmp_path / "flat"
    one_line.write_text(json.dumps(json.loads(trace.read_text())))  # ITF on a single line
    code, out, err = run(capsys, "conform", TWO, str(one_line))
    assert code == 0, err
