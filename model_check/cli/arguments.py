"""Command-line value types and options shared by the subcommands: each says what it expected."""

from __future__ import annotations

import argparse
import difflib
import re
import textwrap
from collections.abc import Sequence
from typing import Any, NoReturn

from model_check.standard import DEFAULT_SCENARIO, ROOT


class HelpFormatter(argparse.HelpFormatter):
    """Fills each paragraph of a description or epilog on its own, and keeps a paragraph of
    indented lines under a heading (exit codes, examples) line by line, as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        fill = super()._fill_text  # bound out here: a bare super() fails inside a generator
        return "\n\n".join(
            textwrap.indent(part, indent) if "\n " in part else fill(part, width, indent)
            for part in text.split("\n\n")
        )


class Parser(argparse.ArgumentParser):
    """argparse, with a bad argument told in one line like every other bad input (exit 2),
    and the nearest flag named for one it does not know (issue 16 section 4)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        # Each subcommand's parser sees its own leftovers first: it knows the flags they
        # were likely meant to be, which the top parser, reporting them, does not.
        parsed, extras = super().parse_known_args(args, namespace)
        flags = [o[2:] for o in self._option_string_actions if o.startswith("--")]
        for extra in (e for e in extras if re.match(r"--?[A-Za-z]", e)):
            # Compared without the dashes, which every flag shares and would make alike; a
            # word after one dash (TLC's -simulate, -depth) is the long flag it names, and
            # a letter the one long flag it begins, if only one does.
            name = extra.lstrip("-").split("=", 1)[0]
            near = difflib.get_close_matches(name, flags, n=1)
            if len(name) == 1:
                near = [f for f in flags if f.startswith(name)]
            if len(near) == 1:
                self.error(f"unrecognized argument {extra}: did you mean --{near[0]}?")
        return parsed, extras

    def error(self, message: str) -> NoReturn:
        choice = re.fullmatch(
            r"(argument .*: invalid choice: '(.*)') \(choose from (.*)\)", message
        )
        if choice is not None:  # a subcommand or a choice of a flag (--engine) misspelt
            known = re.findall(r"'([^']*)'", choice[3])
            near = difflib.get_close_matches(choice[2], known, n=1)
            guess = f"did you mean {near[0]}? " if near else ""
            message = f"{choice[1]}: {guess}expected one of {', '.join(known)}"
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def epilog(codes: Sequence[tuple[int, str]], *examples: str) -> str:
    """The end of a subcommand's ``--help``: its exit codes, then examples (issue 16 section 4)."""
    lines = [
        textwrap.fill(what, 78, initial_indent=f"  {code}  ", subsequent_indent="     ")
        for code, what in codes
    ]
    shown = "\n".join(f"  help-alliance {example}" for example in examples)
    return "exit codes:\n" + "\n".join(lines) + "\n\nexamples:\n" + shown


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
    command.add_argument(
        "--max-seconds",
        type=seconds,
        metavar="S",
        help="wall-clock bound in seconds (default: none)",
    )
    command.add_argument(
        "--max-memory",
        type=positive,
        metavar="MIB",
        help=f"resident size bound (default: {memory})",
    )


def add_progress(command: argparse.ArgumentParser) -> None:
    """``--progress``, shared by check and experiment: on by itself at a terminal."""
    command.add_argument(
        "--progress",
        action="store_true",
        help="report progress on stderr (on by itself when stderr is a terminal)",
    )


def add_executor(command: argparse.ArgumentParser, jobs: str) -> None:
    """Where many independent jobs run (``model_check.batch``): ``--jobs N`` processes, or
    ``--dask ADDRESS``; ``jobs`` says what a job is."""
    command.add_argument(
        "--jobs",
        type=positive,
        default=1,
        metavar="N",
        help=f"processes to run {jobs} in (default 1: this one)",
    )
    command.add_argument(
        "--dask",
        metavar="ADDRESS",
        help=f"run {jobs} on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786);"
        " needs help-alliance[dask]",
    )


def add_scenario(command: argparse.ArgumentParser) -> None:
    """The one scenario a command runs, the standard default when none is given (simulate,
    sweep)."""
    command.add_argument(
        "scenario",
        nargs="?",
        default=str(DEFAULT_SCENARIO),
        help=f"scenario YAML (default: {DEFAULT_SCENARIO.relative_to(ROOT)})",
    )
