"""README "Command line": one error hierarchy. Every exception the project raises on purpose
is a HelpAllianceError; an InputError is bad input, told in one line with exit 2."""

from __future__ import annotations

import pytest

from reference.errors import (
    HelpAllianceError,
    InputError,
    Invalid,
    LogError,
    ScenarioError,
    TooLarge,
    quote,
)


@pytest.mark.parametrize("error", [ScenarioError, LogError, TooLarge])
def test_bad_input_is_an_input_error(error: type[Exception]) -> None:
    """What the command line turns into exit 2 is an InputError, and still a ValueError."""
    assert issubclass(error, InputError)
    assert issubclass(error, ValueError)


def test_a_problem_without_its_file_is_not_a_value_error() -> None:
    """Invalid is raised inside JSON parsing, whose ``except ValueError`` must not take it."""
    assert issubclass(Invalid, HelpAllianceError)
    assert not issubclass(Invalid, ValueError)


@pytest.mark.parametrize(
    ("value", "expected", "words", "text"),
    [
        ("r1", None, "the string 'r1'", "'r1'"),
        (None, None, "an empty value (null)", "null"),
        (True, "integer", "the boolean true (a boolean is not a number)", "true"),
        (2.0, "integer", "2.0 (a number with a decimal point; write 2)", "2.0"),
        ([1, 2], None, "a list of 2 items", "[1, 2]"),
        ("x" * 50, None, f"the string '{'x' * 37}...'", "'" + "x" * 36 + "..."),
    ],
)
def test_quote_says_what_was_found(value: object, expected: str, words: str, text: str) -> None:
    """One quoting helper, in words (scenarios, traces) or as JSON text (log lines, choices)."""
    assert quote(value, expected) == words
    assert quote(value, json=True) == text
