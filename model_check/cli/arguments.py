"""Command-line value types and options shared by the subcommands: each says what it expected."""

from __future__ import annotations

import argparse
import re
from typing import NoReturn


class Parser(argparse.ArgumentParser):
    """argparse, with a bad argument told in one line like every other bad input (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def whole_number(text: str) -> int:
    # ASCII digits only: int() would also take ' 5', '1_000' and '٣'.
    if not re.fullmatch(r"-?[0-9]+", text):
        raise argparse.ArgumentTypeError(f"expected a whole number, found {text!r}")
    return int(text)


def natural(text: str) -> int:
    """A number >= 0: a seed, since ``random.Random(-n)`` is ``random.Random(n)``."""
    value = whole_number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, found {value}")
    return value


def positive(text: str) -> int:
    value = whole_number(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, found {value}")
    return value


def seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, found {text!r}") from None
    if not 0 < value <= MAX_SECONDS:  # nan and inf too: a bound must bound
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds > 0 and at most {MAX_SECONDS:g}, found {text}"
        )
    return value


MAX_SECONDS = 1e9
"""About 31 years: more is no bound (and overflows the bench's interval timer)."""


def add_bounds(
    command: argparse.ArgumentParser,
    states: str,
    memory: str = "the size at start plus 80%% of the memory available",
) -> None:
    """The explorer's bounds, shared by check and conform (spec/checking.md section 1);
    ``memory`` says what ``--max-memory`` is when not given."""
    command.add_argument("--max-states", type=positive, metavar="N", help=states)
    command.add_argument("--max-seconds", type=seconds, metavar="S")
    command.add_argument(
        "--max-memory",
        type=positive,
        metavar="MIB",
        help=f"resident size bound (default: {memory})",
    )
