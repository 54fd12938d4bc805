"""``help-alliance experiment``: randomised missions under every condition, measured; the
table, ``runs.csv``, ``summary.csv`` and the figures (spec/experiment.md)."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from model_check import batch, commands
from model_check.cli.arguments import (
    Parser,
    add_executor,
    add_progress,
    epilog,
    natural,
    positive,
)
from model_check.commands import UsageError
from model_check.experiment import plots, runs, summary
from model_check.experiment.missions import TICKS
from model_check.figures import pyplot
from reference.io import write_text
from reference.model import VARIANTS

PROGRESS_SECONDS = 2.0
"""How often the progress line is printed, as check prints its own."""


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    exp = sub.add_parser(
        "experiment",
        help="run randomised missions under every condition and compare them",
        description="Draw randomised box-pushing missions from the seed, run each under every "
        "condition (a variant of the model) with the same environment seed, measure each run, "
        "and write runs.csv, summary.csv and the figures to --out; print the table of "
        "completion, makespan and messages per condition and slice, with 95% intervals "
        "(spec/experiment.md). The same seed gives the same files, whatever --jobs or --dask.",
        epilog=epilog(
            [
                (0, "the experiment ran and its files are written"),
                (2, "bad input (a flag, --out, --dask) or a missing extra (plot, dask)"),
            ],
            "experiment --runs 200 --seed 1 --jobs 2",
            "experiment --runs 20 --conditions help --out /tmp/experiment --no-figures",
        ),
    )
    exp.add_argument(
        "--runs", type=positive, default=200, metavar="N", help="missions to draw (default 200)"
    )
    exp.add_argument("--seed", type=natural, default=1, metavar="S", help="seed >= 0 (default 1)")
    exp.add_argument(
        "--conditions",
        default=",".join(VARIANTS),
        metavar="A,B,...",
        help="the variants to compare, comma-separated; differences are the first minus each"
        f" other (default: {','.join(VARIANTS)})",
    )
    exp.add_argument(
        "--out",
        default="experiment",
        metavar="DIR",
        help="folder for runs.csv, summary.csv and the figures (default: experiment)",
    )
    add_executor(exp, "the missions")
    add_progress(exp)
    exp.add_argument(
        "--no-figures", action="store_true", help="write no figures (no matplotlib needed)"
    )
    exp.add_argument(
        "--list-conditions", action="store_true", help="print the conditions (the variants)"
    )


def run(args: argparse.Namespace) -> int:
    if args.list_conditions:
        for line in conditions_listing():
            print(line)
        return 0
    conditions = parse_conditions(args.conditions)
    batch.refuse_both(args.jobs, args.dask)
    if not args.out:
        raise UsageError("--out '': expected a folder name, found an empty one")
    out = Path(args.out)
    commands.writable_folder(out, "--out")
    if not args.no_figures:
        pyplot()  # a missing matplotlib is told before the run, not after it
    watch = _progress(args.runs, len(conditions)) if args.progress or sys.stderr.isatty() else None
    start = time.monotonic()
    done = runs.experiment(args.seed, args.runs, conditions, args.jobs, args.dask, watch)
    seconds = time.monotonic() - start
    cells = summary.summarise(done, conditions, args.seed)
    out.mkdir(parents=True, exist_ok=True)
    written = ["runs.csv", "summary.csv"]
    write_text(out / "runs.csv", "".join(f"{line}\n" for line in runs.csv_lines(done)))
    write_text(out / "summary.csv", "".join(f"{line}\n" for line in summary.csv_lines(cells)))
    if not args.no_figures:
        plots.completion(out / "completion.png", cells, conditions, TICKS)
        plots.makespans(out / "makespan.png", done, conditions, TICKS)
        written += ["completion.png", "makespan.png"]
    print(
        f"experiment: {args.runs} missions x {len(conditions)} conditions"
        f" ({', '.join(conditions)}), seed {args.seed}, {seconds:.1f} s;"
        f" {', '.join(written)} in {out}"
    )
    for line in summary.table(cells, conditions, TICKS):
        print(line)
    return 0


def conditions_listing() -> list[str]:
    rows = [("condition", "what it is"), *((n, v.summary) for n, v in VARIANTS.items())]
    return [f"{name:12} {what}" for name, what in rows]


def parse_conditions(text: str) -> list[str]:
    """The conditions of ``--conditions``: known variants, each once."""
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise UsageError(
            f"--conditions {text!r}: expected variant names separated by commas, found an empty one"
        )
    for name in names:
        if name not in VARIANTS:
            raise commands.unknown_name(
                "--conditions", name, VARIANTS, "experiment --list-conditions"
            )
    twice = next((n for k, n in enumerate(names) if n in names[:k]), None)
    if twice is not None:
        raise UsageError(f"--conditions {text}: expected each condition once, found {twice} again")
    return names


def _progress(missions: int, conditions: int) -> Callable[[int], None]:
    """A progress line on stderr every PROGRESS_SECONDS and at the end: runs done (a mission
    under one condition), runs per second, time left."""
    start = time.monotonic()
    last = start

    def tell(done: int) -> None:
        nonlocal last
        now = time.monotonic()
        if now - last < PROGRESS_SECONDS and done < missions:
            return
        last = now
        print(progress_line(done * conditions, missions * conditions, now - start), file=sys.stderr)

    return tell


def progress_line(done: int, total: int, seconds: float) -> str:
    rate = done / seconds if seconds > 0 else 0.0
    left = f"{(total - done) / rate:.0f} s left" if rate > 0 else "time left unknown"
    return f"  ... {done}/{total} runs, {rate:.1f} runs/s, {left}"
