"""The ``help-alliance`` command line (README.md, section "Command line"): one module per
subcommand, each with its ``add_parser`` and its ``run``. It parses arguments, calls
``model_check.commands`` and prints what ``model_check.render`` makes of the records it
returns; bad input (an ``InputError``) is told here, in one place.

Exit codes: ``simulate``: 0 the mission completed, 1 it did not within the tick budget;
``check``: 0 every property holds, 1 a property is violated, 2 a bound was hit; ``replay``:
0 every step confirmed, 1 the trace leaves the model; ``report``: 0 the page is written;
``conform``: 0 the log conforms, 1 it diverges, 2 a bound was hit; ``sweep``: 0 no cell
violates a property, 1 one does, 2 a bound was hit in one; ``experiment``: 0 its files are
written; ``findings``: 0 the page is written. 2 is also bad input (a scenario, a trace, a
log, a flag, an output path): one line on stderr, no traceback.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import signal
import sys
from typing import Protocol, TextIO

from model_check.cli import (
    bench,
    check,
    conform,
    experiment,
    findings,
    promela,
    replay,
    report,
    simulate,
    sweep,
)
from model_check.cli.arguments import Parser
from reference.errors import InputError


class Command(Protocol):
    """What each subcommand's module has."""

    def add_parser(self, sub: argparse._SubParsersAction[Parser]) -> None: ...

    def run(self, args: argparse.Namespace) -> int: ...


COMMANDS: dict[str, Command] = {
    "simulate": simulate,
    "check": check,
    "sweep": sweep,
    "experiment": experiment,
    "findings": findings,
    "replay": replay,
    "conform": conform,
    "bench": bench,
    "promela": promela,
    "report": report,
}
"""Each subcommand's module, in the order ``--help`` lists them."""


def parser() -> argparse.ArgumentParser:
    top = Parser(
        prog="help-alliance",
        description="Formal model and reference implementation of help-supporting ALLIANCE.",
    )
    top.add_argument(
        "--version",
        action="version",
        version=f"help-alliance {importlib.metadata.version('help-alliance')}",
        help="print the version and exit",
    )
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS.values():
        command.add_parser(sub)
    return top


class _Stdout:
    """Standard output that goes quiet once its reader has gone (``check | head``): the
    command still runs to its end, writes every file it was asked for, and exits with its
    own code, not with whatever the last print left."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.gone = False

    def write(self, text: str) -> int:
        if not self.gone:
            try:
                return self.stream.write(text)
            except BrokenPipeError:
                self._go()
        return len(text)

    def flush(self) -> None:
        if not self.gone:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._go()

    def _go(self) -> None:
        self.gone = True
        # The interpreter flushes the stream once more at exit; let that land nowhere.
        os.dup2(os.open(os.devnull, os.O_WRONLY), self.stream.fileno())

    def __getattr__(self, name: str) -> object:
        return getattr(self.stream, name)


def main(argv: list[str] | None = None) -> int:
    if sys.stdout is None:  # started with standard output closed (``>&-``)
        print("help-alliance: error: the standard output is closed", file=sys.stderr)
        return 2
    args = parser().parse_args(argv)
    stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
    # SIGTERM (what timeout sends) and SIGHUP end the run as an exception, so every file
    # being written is left out, as after Ctrl-C, instead of leaving its temporary file.
    handlers = {sig: signal.signal(sig, _ended) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        code = COMMANDS[args.command].run(args)
        sys.stdout.flush()
        return code
    except InputError as e:
        print(f"help-alliance: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # check, conform and bench report Ctrl-C as a bound themselves
        print("help-alliance: interrupted", file=sys.stderr)
        return 130
    except OSError as e:
        where = e.filename or "the standard output"
        print(f"help-alliance: error: {where}: {e.strerror or e}", file=sys.stderr)
        return 2
    finally:
        sys.stdout = stdout
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


def _ended(signum: int, _: object) -> None:
    print(f"help-alliance: {signal.Signals(signum).name}: stopped", file=sys.stderr)
    raise SystemExit(128 + signum)
