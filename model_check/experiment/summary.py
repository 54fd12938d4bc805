"""The statistics of an experiment per condition and slice: ``summary.csv`` and the table
(spec/experiment.md sections 4 and 5)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from model_check.experiment import stats
from model_check.experiment.runs import Mission, Run
from model_check.experiment.stats import Floats
from reference.model import MESSAGE_KINDS


class Slice(NamedTuple):
    name: str
    holds: Callable[[Mission], bool]


def _slice(field: str, value: object) -> Slice:
    return Slice(f"{field}={value}", lambda m: getattr(m, field) == value)


SLICES: tuple[Slice, ...] = (
    Slice("all", lambda m: True),
    *(_slice("faults", k) for k in ("none", "partial", "crash")),
    *(_slice("heavy_share", k) for k in ("none", "some", "all")),
    *(_slice("team", k) for k in (2, 3, 4)),
)
"""The slices, in the order of the table; a slice's index keys its bootstrap stream."""

QUANTILE_METRICS: tuple[tuple[str, Callable[[Run], float | None]], ...] = (
    ("makespan", lambda r: r.metrics.makespan),
    ("help_requests", lambda r: r.metrics.help_requests),
    ("request_to_accept", lambda r: r.metrics.request_to_accept),
    ("accept_to_joint", lambda r: r.metrics.accept_to_joint),
    ("messages", lambda r: sum(r.metrics.messages)),
    *(
        (f"messages_{kind}", lambda r, k=k: r.metrics.messages[k])
        for k, kind in enumerate(MESSAGE_KINDS)
    ),
    ("give_ups", lambda r: r.metrics.give_ups),
    ("disturbed", lambda r: r.metrics.disturbed),
    ("idle", lambda r: r.metrics.idle),
)
"""The metrics given as median and 90th percentile; ``None`` is a run without the value."""


class Cell(NamedTuple):
    """One line of ``summary.csv``: a statistic of a metric for a condition (or a pair,
    ``help-replace``) on a slice, over ``n`` runs (or pairs) that have the metric."""

    condition: str
    slice: str
    metric: str
    statistic: str
    n: int
    estimate: float
    low: float
    high: float


SUMMARY_HEADER = ("condition", "slice", "metric", "statistic", "n", "estimate", "low", "high")


def summarise(runs: Sequence[Run], conditions: Sequence[str], seed: int) -> list[Cell]:
    """Every cell: per slice, per condition its rates and quantiles, then the first
    condition minus each other, paired by mission."""
    by_condition = {c: [r for r in runs if r.condition == c] for c in conditions}
    missions = [r.mission for r in by_condition[conditions[0]]]
    cells: list[Cell] = []
    for key, sl in enumerate(SLICES):
        chosen = [k for k, m in enumerate(missions) if sl.holds(m)]
        if not chosen:
            continue
        idx = stats.resamples(seed, key, len(chosen))
        table = {c: [by_condition[c][k] for k in chosen] for c in conditions}
        for c in conditions:
            done = sum(r.metrics.completed for r in table[c])
            low, high = stats.wilson(done, len(chosen))
            cells.append(
                Cell(c, sl.name, "completed", "rate", len(chosen), done / len(chosen), low, high)
            )
            for name, get in QUANTILE_METRICS:
                values = _values(table[c], get)
                for statistic, q in (("median", 0.5), ("p90", 0.9)):
                    cells.append(
                        Cell(
                            c,
                            sl.name,
                            name,
                            statistic,
                            _count(values),
                            *stats.quantile_interval(values, q, idx),
                        )
                    )
        first = conditions[0]
        for other in conditions[1:]:
            pair = f"{first}-{other}"
            completed = _values(table[first], lambda r: r.metrics.completed)
            diff = completed - _values(table[other], lambda r: r.metrics.completed)
            cells.append(
                Cell(
                    pair,
                    sl.name,
                    "completed",
                    "mean difference",
                    _count(diff),
                    *stats.mean_interval(diff, idx),
                )
            )
            for name, get in QUANTILE_METRICS:
                diff = _values(table[first], get) - _values(table[other], get)
                cells.append(
                    Cell(
                        pair,
                        sl.name,
                        name,
                        "median difference",
                        _count(diff),
                        *stats.quantile_interval(diff, 0.5, idx),
                    )
                )
    return cells


def _values(runs: Sequence[Run], get: Callable[[Run], float | None]) -> Floats:
    return np.array([math.nan if (v := get(r)) is None else float(v) for r in runs])


def _count(values: Floats) -> int:
    return int(np.sum(~np.isnan(values)))


def number(x: float) -> str:
    """A statistic as the files write it: four decimals, nothing for no value."""
    return "" if math.isnan(x) else f"{x:.4f}"


def csv_lines(cells: Sequence[Cell]) -> list[str]:
    lines = [",".join(SUMMARY_HEADER)]
    for c in cells:
        lines.append(
            ",".join(
                (
                    c.condition,
                    c.slice,
                    c.metric,
                    c.statistic,
                    str(c.n),
                    number(c.estimate),
                    number(c.low),
                    number(c.high),
                )
            )
        )
    return lines


def table(cells: Sequence[Cell], conditions: Sequence[str], ticks: int) -> list[str]:
    """The table on stdout: completion, makespan and messages per condition and slice, then
    the first condition minus each other, paired by mission (spec/experiment.md 5.1)."""
    at = {(c.condition, c.slice, c.metric, c.statistic): c for c in cells}
    slices = [s.name for s in SLICES if (conditions[0], s.name, "completed", "rate") in at]
    lines: list[str] = []

    def block(title: str, columns: Sequence[Column]) -> None:
        lines.extend(("", title))
        heads = "".join(f"{col.heading:<22}" for col in columns)
        lines.append(f"{'slice':<20}{'missions':>8}  {heads}".rstrip())
        for s in slices:
            n = at[conditions[0], s, "completed", "rate"].n
            shown = "".join(
                f"{col.show(at.get((col.condition, s, *col.what))):<22}" for col in columns
            )
            lines.append(f"{s:<20}{n:>8}  {shown}".rstrip())

    for title, what, scale in (
        (
            f"completion within {ticks} ticks: % of missions [95% Wilson interval]",
            ("completed", "rate"),
            100.0,
        ),
        (
            "makespan of the missions completed: median ticks [95% bootstrap interval]",
            ("makespan", "median"),
            1.0,
        ),
        ("messages sent per mission: median [95% bootstrap interval]", ("messages", "median"), 1.0),
    ):
        block(title, [Column(c, c, what, scale) for c in conditions])
    first = conditions[0]
    for other in conditions[1:]:
        pair = f"{first}-{other}"
        block(
            f"{first} minus {other}, paired by mission: mean (completion) or median"
            " difference [95% bootstrap interval]",
            [
                Column("completion, points", pair, ("completed", "mean difference"), 100.0),
                Column("makespan, ticks", pair, ("makespan", "median difference"), 1.0),
                Column("messages", pair, ("messages", "median difference"), 1.0),
            ],
        )
    return lines


class Column(NamedTuple):
    """A column of the table: a statistic (metric, statistic) of one condition or pair."""

    heading: str
    condition: str
    what: tuple[str, str]
    scale: float

    def show(self, cell: Cell | None) -> str:
        """``est [low, high]`` as integers, signed for a difference; ``-`` for no value."""
        if cell is None or math.isnan(cell.estimate):
            return "-"
        f = "+d" if self.what[1].endswith("difference") else "d"
        # Rounded to an int first: -0.4 is "0", not the "-0" a float format makes of it.
        est, low, high = (round(v * self.scale) for v in (cell.estimate, cell.low, cell.high))
        return f"{est:{f}} [{low:{f}}, {high:{f}}]"
