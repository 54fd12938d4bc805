"""``help-alliance sweep``: the verdicts of a scenario over a grid of its parameters
(spec/sweep.md).

Each cell of the grid is the scenario with the cell's values set for the whole team
(:func:`reference.scenario_yaml.with_params`), validated as any scenario file is, and explored
by the Python engine as ``check`` explores it. A cell the scenario's rules refuse is
``invalid``, with the reason. Cells are independent jobs (``model_check.batch.mapped``);
their results come back in the grid's order whatever runs them, so the map and the files do
not depend on ``--jobs``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from model_check import batch
from model_check.bfs.check import PythonEngine
from model_check.commands import UsageError, unknown_name
from model_check.counterexample import trace_path, write_counterexample
from model_check.engine import Bounds, Lasso, Status
from model_check.figures import pyplot
from model_check.properties import BY_NAME
from model_check.render import MARKS, VACUOUS_MARK, verdict_line
from reference.errors import ScenarioError
from reference.scenario import PARAM_FIELDS, Scenario
from reference.scenario_yaml import parse_scenario, with_params

MAX_CELLS = 400
"""The most cells a sweep explores (spec/sweep.md section 1)."""
DEFAULT_PROPERTIES = (
    "mission-completes",
    "every-request-eventually-answered",
    "no-stuck-behaviour",
)
"""The properties a sweep judges unless told: the liveness the parameters decide (section 3)."""
INVALID = "invalid"
INVALID_MARK = "!"

Value = int | float


@dataclass(frozen=True)
class Axis:
    """One ``--param``: a parameter's name as a scenario file names it, and its values."""

    name: str
    values: tuple[Value, ...]


_NUMBER = re.compile(r"-?[0-9]+(\.[0-9]+)?")


def parse_axis(text: str) -> Axis:
    """``NAME=LO:HI[:STEP]`` (spec/sweep.md section 1); integers unless a bound or the step
    is written with a decimal point. Bad text: a one-line :class:`UsageError`."""
    flag = f"--param {text}"
    name, eq, grid = text.partition("=")
    if not eq:
        raise UsageError(f"{flag}: expected NAME=LO:HI[:STEP], found no '='")
    if name not in PARAM_FIELDS:
        raise unknown_name("--param", name, PARAM_FIELDS, "sweep --help")
    parts = grid.split(":")
    if len(parts) not in (2, 3):
        raise UsageError(f"{flag}: expected LO:HI or LO:HI:STEP, found {grid!r}")
    for part in parts:
        if not _NUMBER.fullmatch(part):
            raise UsageError(f"{flag}: expected a number, found {part!r}")
    lo, hi, step = (Decimal(p) for p in (*parts, "1")[:3])
    if lo > hi:
        raise UsageError(f"{flag}: expected LO <= HI, found {parts[0]} > {parts[1]}")
    if step <= 0:
        raise UsageError(f"{flag}: expected a STEP > 0, found {parts[2]}")
    count = int((hi - lo) // step) + 1
    if count > MAX_CELLS:
        raise UsageError(f"{flag}: {count} values: expected at most {MAX_CELLS}")
    exact = all("." not in p for p in parts)
    return Axis(
        name, tuple(int(v) if exact else float(v) for v in (lo + k * step for k in range(count)))
    )


def parse_axes(texts: Sequence[str]) -> list[Axis]:
    """Every ``--param``, each parameter once, the grid within :data:`MAX_CELLS`."""
    axes = [parse_axis(t) for t in texts]
    names = [a.name for a in axes]
    for name in names:
        if names.count(name) > 1:
            raise UsageError(f"--param {name}: expected each parameter once, found it twice")
    cells = math.prod(len(a.values) for a in axes)
    if cells > MAX_CELLS:
        shape = " x ".join(str(len(a.values)) for a in axes)
        raise UsageError(
            f"--param: {cells} cells ({shape}): expected at most {MAX_CELLS};"
            " take a larger STEP or fewer values"
        )
    return axes


def cell_name(axes: Sequence[Axis], point: Sequence[Value]) -> str:
    """``lambda=6,psi=4``: a cell as its files and the map's lines name it."""
    return ",".join(f"{a.name}={v}" for a, v in zip(axes, point, strict=True))


# --- one cell ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Job:
    """One cell to explore: plain values, so a process pool can send it."""

    text: str  # the cell's scenario, as YAML
    source: str  # its name in messages
    mutant: str  # the rules, which a scenario's text does not carry
    variant: str
    properties: tuple[str, ...]
    bounds: Bounds


@dataclass(frozen=True)
class Outcome:
    """One property's verdict in one cell: its word (a ``Status`` value or ``invalid``), its
    mark on the map, its line in words, and the run of a violation."""

    status: str
    mark: str
    line: str
    lasso: Lasso | None = None


@dataclass(frozen=True)
class Explored:
    """What exploring one cell gave: ``invalid`` is why its values are refused ("" if not)."""

    invalid: str
    outcomes: tuple[Outcome, ...]
    states: int
    seconds: float


def explore(job: Job) -> Explored:
    """Validate and explore one cell, as ``check`` does one scenario."""
    try:
        scenario = parse_scenario(job.text, job.source)
    except ScenarioError as e:
        # The line is the generated text's; the field and the reason are what matter.
        reason = re.sub(rf"^{re.escape(job.source)}:[0-9]+: ", "", str(e))
        return Explored(reason, (), 0, 0.0)
    scenario = dataclasses.replace(scenario, mutant=job.mutant, variant=job.variant)
    props = [BY_NAME[p] for p in job.properties]
    findings = PythonEngine().run(scenario, props, job.bounds)
    outcomes = tuple(
        Outcome(
            str(v.status),
            VACUOUS_MARK if v.vacuous is not None else MARKS[v.status],
            verdict_line(v),
            v.counterexample if v.status == Status.VIOLATED else None,
        )
        for v in findings.verdicts
    )
    return Explored("", outcomes, findings.stats.states, findings.stats.seconds)


# --- the sweep -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cell:
    """One point of the grid, its scenario's text, and what exploring it gave."""

    point: tuple[Value, ...]
    name: str
    text: str
    explored: Explored

    def outcome(self, k: int) -> Outcome:
        """The verdict of the ``k``-th property asked (``invalid`` for a refused cell)."""
        if self.explored.invalid:
            return Outcome(INVALID, INVALID_MARK, f"invalid: {self.explored.invalid}")
        return self.explored.outcomes[k]


@dataclass(frozen=True)
class Sweep:
    """A whole sweep: the scenario, the axes, the properties, every cell in grid order (the
    first axis varies slowest)."""

    file: str
    scenario: Scenario
    axes: tuple[Axis, ...]
    properties: tuple[str, ...]
    cells: tuple[Cell, ...]


def sweep(
    file: str,
    text: str,
    scenario: Scenario,
    axes: Sequence[Axis],
    properties: Sequence[str],
    bounds: Bounds,
    jobs: int,
    dask: str | None = None,
) -> Sweep:
    """Explore every cell of the grid of ``axes`` over the scenario ``text`` (read from
    ``file``, loaded as ``scenario``)."""
    points = list(itertools.product(*(a.values for a in axes)))
    names = [cell_name(axes, p) for p in points]
    texts = [with_params(text, dict(zip((a.name for a in axes), p, strict=True))) for p in points]
    work = [
        Job(t, f"{file} with {n}", scenario.mutant, scenario.variant, tuple(properties), bounds)
        for t, n in zip(texts, names, strict=True)
    ]
    explored = batch.mapped(explore, work, jobs, dask)
    cells = tuple(
        Cell(p, n, t, e) for p, n, t, e in zip(points, names, texts, explored, strict=True)
    )
    return Sweep(file, scenario, tuple(axes), tuple(properties), cells)


def write_counterexamples(result: Sweep, out: Path) -> list[Path]:
    """Write each violated cell's scenario (``NAME.CELL.yaml``) and its counterexamples, one
    per property violated (``NAME.CELL.PROPERTY.itf.json``), into ``out``; every trace names
    its cell's scenario file, so ``replay`` needs nothing else (spec/sweep.md section 4)."""
    written: list[Path] = []
    for cell in result.cells:
        violated = [
            (prop, o.lasso)
            for prop, o in zip(result.properties, cell.explored.outcomes, strict=False)
            if o.lasso is not None
        ]
        if not violated:
            continue
        out.mkdir(parents=True, exist_ok=True)
        scenario_file = out / f"{result.scenario.name}.{cell.name}.yaml"
        header = f"# {result.file} with {cell.name}, written by help-alliance sweep\n"
        scenario_file.write_text(header + cell.text, encoding="utf-8")
        written.append(scenario_file)
        scenario = dataclasses.replace(
            parse_scenario(cell.text, str(scenario_file)),
            mutant=result.scenario.mutant,
            variant=result.scenario.variant,
        )
        for prop, lasso in violated:
            path = trace_path(out, scenario, prop, cell.name)
            write_counterexample(path, scenario, str(scenario_file), prop, lasso)
            written.append(path)
    return written


# --- the map in text -----------------------------------------------------------------------------
LEGEND = (
    f"+ holds, {VACUOUS_MARK} holds vacuously, X violated, ? unknown, - n/a, o no witness,"
    f" {INVALID_MARK} invalid"
)


def _grids(result: Sweep) -> list[tuple[str, list[Cell]]]:
    """The cells in groups of one grid each: one per combination of the values of the axes
    after the second (a heading names it), else one."""
    if len(result.axes) <= 2:
        return [("", list(result.cells))]
    width = len(result.axes[0].values) * len(result.axes[1].values)
    rest = list(itertools.product(*(a.values for a in result.axes[2:])))
    groups = []
    for g, values in enumerate(rest):
        # The first two axes vary slowest: a grid's cells are every len(rest)-th.
        cells = [result.cells[k * len(rest) + g] for k in range(width)]
        groups.append((cell_name(result.axes[2:], values), cells))
    return groups


def map_lines(result: Sweep) -> list[str]:
    """The verdict map: per property, per grid, rows the first parameter's values and columns
    the second's (one parameter: a row); then the legend."""
    lines = []
    axes = result.axes
    rows_axis = axes[0] if len(axes) > 1 else None
    columns = axes[-1] if len(axes) == 1 else axes[1]
    head = f"{rows_axis.name} \\ {columns.name}" if rows_axis else columns.name
    labels = [str(v) for v in rows_axis.values] if rows_axis else [""]
    left = max(len(head), *(len(s) for s in labels))
    width = max(3, *(len(str(v)) + 1 for v in columns.values))
    for k, prop in enumerate(result.properties):
        for heading, cells in _grids(result):
            lines.append(f"{prop}{', ' + heading if heading else ''}")
            lines.append(
                "  " + head.rjust(left) + "".join(f"{v!s:>{width}}" for v in columns.values)
            )
            n = len(columns.values)
            for r, label in enumerate(labels):
                marks = "".join(f"{c.outcome(k).mark:>{width}}" for c in cells[r * n : (r + 1) * n])
                lines.append("  " + label.rjust(left) + marks)
    lines.append(f"({LEGEND})")
    return lines


def detail_lines(result: Sweep, written: Sequence[Path]) -> list[str]:
    """What the marks leave out: why each invalid cell is refused, each unknown's bound, each
    n/a's reason (grouped), the files written, and the count of each verdict per property."""
    lines = []
    for cell in result.cells:
        if cell.explored.invalid:
            lines.append(f"  invalid {cell.name}: {cell.explored.invalid}")
    for k, prop in enumerate(result.properties):
        said: dict[str, list[str]] = {}
        for cell in result.cells:
            o = cell.outcome(k)
            if o.status in (Status.UNKNOWN, Status.NOT_APPLICABLE):
                said.setdefault(o.line, []).append(cell.name)
        for line, where in said.items():
            cells = "every cell" if len(where) == len(result.cells) else ", ".join(where)
            lines.append(f"  {prop} {line} ({cells})")
    traces = [p for p in written if p.name.endswith(".itf.json")]
    if traces:
        lines.append(
            f"  {len(traces)} counterexample(s) of {len(written) - len(traces)} violated cell(s)"
            f" in {traces[0].parent}, each beside its cell's scenario; for example:"
            f" help-alliance replay {traces[0]}"
        )
    for k, prop in enumerate(result.properties):
        words = [cell.outcome(k).status for cell in result.cells]
        counted = ", ".join(f"{words.count(w)} {w}" for w in WORDS if w in words)
        lines.append(f"summary {prop}: {counted}")
    return lines


WORDS = (*(str(s) for s in Status), INVALID)
"""Every word a cell's verdict may be, in the order the summary counts them."""


def exit_code(result: Sweep) -> int:
    """1 a cell violates a property, else 2 a cell's verdict is unknown (a bound was hit),
    else 0 (spec/sweep.md section 3)."""
    words = {cell.outcome(k).status for cell in result.cells for k in range(len(result.properties))}
    if Status.VIOLATED in words:
        return 1
    return 2 if Status.UNKNOWN in words else 0


# --- the map as a figure -------------------------------------------------------------------------
STYLE: dict[str, tuple[str, str, str, str]] = {
    # word: (legend, cell colour, marker, marker colour)
    "holds": ("holds", "#7fc97f", "o", "#1b7837"),
    "vacuous": ("holds vacuously", "#d9f0d3", "o", "#7fbf7b"),
    "violated": ("violated", "#ef6548", "X", "#67000d"),
    "unknown": ("unknown (a bound)", "#fdd49e", "$?$", "#7f2704"),
    "n/a": ("n/a", "#f0f0f0", "_", "#636363"),
    "no witness": ("no witness", "#dadaeb", "D", "#54278f"),
    INVALID: ("invalid values", "#969696", "s", "#252525"),
}


def _style_key(o: Outcome) -> str:
    return "vacuous" if o.mark == VACUOUS_MARK else o.status


def plot_map(result: Sweep, path: str | Path) -> None:
    """Write the map as a PNG: one panel per property, one coloured square with a symbol per
    cell, the parameters' values on the axes (one or two parameters, spec/sweep.md 5)."""
    plt = pyplot()
    axes = result.axes
    columns = axes[-1]
    rows = axes[0] if len(axes) == 2 else None
    nrows = len(rows.values) if rows else 1
    ncols = len(columns.values)
    panels = len(result.properties)
    cell = min(0.45, 9 / max(ncols * panels, 1))
    fig, grid = plt.subplots(
        1,
        panels,
        figsize=(max(2.8, ncols * cell + 1.3) * panels, max(2.2, nrows * cell + 1.8)),
        squeeze=False,
    )
    keys = [_style_key(c.outcome(k)) for k in range(panels) for c in result.cells]
    for k, (ax, prop) in enumerate(zip(grid[0], result.properties, strict=True)):
        for index, c in enumerate(result.cells):
            r, col = divmod(index, ncols)
            _, colour, marker, ink = STYLE[_style_key(c.outcome(k))]
            ax.add_patch(plt.Rectangle((col - 0.5, r - 0.5), 1, 1, fc=colour, ec="white", lw=1))
            ax.scatter(col, r, marker=marker, s=min(120, 2200 / max(ncols, nrows)), color=ink)
        ax.set_xlim(-0.5, ncols - 0.5)
        ax.set_ylim(nrows - 0.5, -0.5)
        ax.set_aspect("equal")
        step = max(1, math.ceil(ncols / 12))
        ax.set_xticks(range(0, ncols, step), [str(v) for v in columns.values[::step]])
        ax.set_xlabel(columns.name)
        if rows:
            step = max(1, math.ceil(nrows / 12))
            ax.set_yticks(range(0, nrows, step), [str(v) for v in rows.values[::step]])
            ax.set_ylabel(rows.name)
        else:
            ax.set_yticks([])
        ax.set_title(prop, fontsize=10)
        for side in ax.spines.values():
            side.set_visible(False)
    present = [key for key in STYLE if key in keys]
    handles = [  # a square of the cell's colour under its symbol, as on the map
        (
            plt.Rectangle((0, 0), 1, 1, fc=STYLE[key][1]),
            plt.Line2D([], [], ls="", marker=STYLE[key][2], color=STYLE[key][3], markersize=8),
        )
        for key in present
    ]
    fig.legend(
        handles,
        [STYLE[key][0] for key in present],
        loc="lower center",
        ncol=len(present),
        frameon=False,
        fontsize=9,
    )
    fig.suptitle(f"{result.scenario.name}: verdict per cell", fontsize=11)
    fig.tight_layout(rect=(0, 0.08, 1, 0.93))
    fig.savefig(path, dpi=110)
    plt.close(fig)
