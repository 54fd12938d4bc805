"""``help-alliance report``: an ITF trace as one self-contained HTML page (spec/report.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from model_check.cli.arguments import Parser, epilog
from model_check.report import CheckReport
from model_check.trace_report import read_page, render
from reference.io import write_text


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    rep = sub.add_parser(
        "report",
        help="write an ITF trace as one HTML page: header, sequence chart, motivation, steps",
        description="Read an ITF trace (a counterexample of check, a trace of simulate), "
        "confirm every step through the model as replay does, and write one self-contained "
        "HTML page: the verdict and its culprits, a message sequence chart, the motivation of "
        "each robot over time, and the step table.",
        epilog=epilog(
            [(0, "the page is written"), (2, "bad input (not a trace, or a trace replay rejects)")],
            "report traces/two-robots-one-heavy.mission-completes.no-help.itf.json",
            "report run.itf.json -o run.html",
        ),
    )
    rep.add_argument("trace", help="an .itf.json trace")
    rep.add_argument(
        "-o", "--out", metavar="FILE", help="the page to write (default: the trace's name, .html)"
    )
    rep.add_argument("--scenario", help="the scenario (default: the one the trace names)")


def page_path(trace: str) -> Path:
    """Beside the trace, named as it is with ``.html`` for ``.itf.json``."""
    path = Path(trace)
    return path.with_name(path.name.removesuffix(".itf.json").removesuffix(".json") + ".html")


def write_report(trace: str, out: str | Path | None = None, scenario: str | None = None) -> Path:
    """Write the page of ``trace`` to ``out`` (default: beside it); where it went."""
    target = Path(out) if out is not None else page_path(trace)
    write_text(target, render(read_page(trace, scenario)))
    return target


def reports_beside(report: CheckReport) -> None:
    """``check --report``: a page beside each counterexample ``check`` wrote."""
    for judged in report.judged:
        if judged.written is not None:
            write_report(str(judged.written.path))


def run(args: argparse.Namespace) -> int:
    print(f"report: {write_report(args.trace, args.out, args.scenario)}")
    return 0
