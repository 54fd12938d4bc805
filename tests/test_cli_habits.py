"""The command-line habits users of TLC, Quint and SPIN bring (issue 16 section 4; README,
"Command line"): a near name for a misspelt one, listings with headers, ``--property a b``,
no empty counterexample folder, a whole ``--help``, and a file told by its content."""

from __future__ import annotations

import pytest

from model_check.cli import main


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``help-alliance ARGS`` in this interpreter: its exit code, stdout and stderr."""
    try:
        code = main(list(args))
    except SystemExit as e:  # argparse's own exits: --help, a bad flag
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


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
            ("chek",),
            "help-alliance: error: argument COMMAND: invalid choice: 'chek': did you mean check?",
        ),
    ],
)
def test_a_misspelt_name_gets_the_nearest_one(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], line: str
) -> None:
    """Issue 16 section 4: did-you-mean for unknown flags, property names and mutant names,
    in the one line of bad input (exit 2)."""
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
