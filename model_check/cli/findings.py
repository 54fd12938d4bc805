"""``help-alliance findings``: regenerate docs/findings.md and its figures (issue 15 section 7)."""

from __future__ import annotations

import argparse
from pathlib import Path

from model_check import commands, findings
from model_check.cli.arguments import Parser, epilog
from model_check.commands import UsageError
from model_check.figures import pyplot


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    cmd = sub.add_parser(
        "findings",
        help="regenerate docs/findings.md, its numbers and its figures",
        description="Run the checks, the lambda-by-psi sweep and the experiment"
        f" (--runs {findings.RUNS} --seed {findings.SEED}) behind docs/findings.md, and write"
        f" findings.md and its figures ({findings.FIGURES}/*.png) to --out. The same code gives"
        " the same page: it holds no timings.",
        epilog=epilog(
            [
                (0, "findings.md and its figures are written"),
                (2, "bad input (--out) or matplotlib missing (the plot extra)"),
            ],
            "findings --out docs",
            "findings --out /tmp/findings",
        ),
    )
    cmd.add_argument(
        "--out", default="docs", metavar="DIR", help="folder for findings.md (default: docs)"
    )


def run(args: argparse.Namespace) -> int:
    if not args.out:
        raise UsageError("--out '': expected a folder name, found an empty one")
    out = Path(args.out)
    commands.writable_folder(out, "--out")
    pyplot()  # a missing matplotlib is told before the work, not after it
    path = findings.write(out)
    print(f"findings: {path} and {out / findings.FIGURES}/completion.png, makespan.png")
    return 0
