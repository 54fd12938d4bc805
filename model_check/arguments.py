"""Command-line value types shared by every subcommand: each says what it expected."""

from __future__ import annotations

import argparse
import re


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
