"""``help-alliance sweep`` (spec/sweep.md): the grid, the cells, the map, the files."""

from __future__ import annotations

from pathlib import Path

import pytest

from model_check import sweep
from model_check.commands import UsageError, replay_file
from model_check.engine import Bounds
from reference.scenario_yaml import load_scenario, parse_scenario, with_params

from .conftest import SCENARIO_DIR
from .conftest import run_here as run

HEAVY = SCENARIO_DIR / "two-robots-one-heavy.yaml"


@pytest.mark.parametrize(
    ("param", "said"),
    [
        ("lamda=1:3", "--param lamda: did you mean lambda? expected one of theta,"),
        ("lambda", "--param lambda: expected NAME=LO:HI[:STEP], found no '='"),
        ("lambda=5:3", "--param lambda=5:3: expected LO <= HI, found 5 > 3"),
        ("lambda=1:3:0", "--param lambda=1:3:0: expected a STEP > 0, found 0"),
        ("lambda=1:x", "--param lambda=1:x: expected a number, found 'x'"),
        ("lambda=1", "--param lambda=1: expected LO:HI or LO:HI:STEP, found '1'"),
        ("lambda=1:1000", "--param lambda=1:1000: 1000 values: expected at most 400"),
    ],
)
def test_a_bad_param_is_one_line_naming_it(
    capsys: pytest.CaptureFixture[str], param: str, said: str
) -> None:
    """spec/sweep.md section 1: a --param that is no grid of a known parameter is refused
    before anything runs, in one line that names it (exit 2)."""
    code, out, err = run(capsys, "sweep", str(HEAVY), "--param", param)
    assert (code, out) == (2, "")
    assert err.startswith(f"help-alliance: error: {said}"), err
    assert err.count("\n") == 1


def test_the_grid_is_capped_and_each_parameter_given_once() -> None:
    """spec/sweep.md section 1: at most 400 cells in all; a parameter once."""
    with pytest.raises(UsageError, match=r"--param: 441 cells \(21 x 21\): expected at most 400"):
        sweep.parse_axes(["lambda=0:20", "psi=0:20"])
    with pytest.raises(UsageError, match="expected each parameter once"):
        sweep.parse_axes(["psi=1:2", "psi=3:4"])


def test_grids_of_integers_and_of_decimals() -> None:
    """spec/sweep.md section 1: LO to HI by STEP (default 1), HI included when on the grid;
    decimals exactly as written, with no drift of binary fractions."""
    assert sweep.parse_axis("lambda=4:10:3").values == (4, 7, 10)
    assert sweep.parse_axis("lambda=4:9:3").values == (4, 7)
    assert sweep.parse_axis("psi=2:4").values == (2, 3, 4)
    assert sweep.parse_axis("psi=0.1:0.3:0.1").values == (0.1, 0.2, 0.3)


def test_a_cell_sets_the_value_for_every_robot() -> None:
    """spec/sweep.md section 2: the value goes into the team's params and out of every
    robot's own, so every robot has it."""
    text = HEAVY.read_text().replace(
        "{id: r1, strength: 2}", "{id: r1, strength: 2, params: {lambda: 30, tau: 9}}"
    )
    cell = parse_scenario(with_params(text, {"lambda": 7}))
    assert [r.params.lam for r in cell.robots] == [7, 7]
    assert [r.params.tau for r in cell.robots] == [8, 9]  # what is not swept stays


def result(
    tmp: Path, jobs: int = 1, props: tuple[str, ...] = ("mission-completes",)
) -> sweep.Sweep:
    axes = sweep.parse_axes(["lambda=3:8:5", "psi=3:4"])
    return sweep.sweep(
        str(HEAVY), HEAVY.read_text(), load_scenario(HEAVY), axes, props, Bounds(), jobs
    )


def test_a_two_by_two_map_shows_the_lambda_boundary(tmp_path: Path) -> None:
    """spec/sweep.md sections 2 and 3, spec/properties.md section 6.3: on
    two-robots-one-heavy, lambda shorter than a help set-up never moves the box (violated at
    lambda 3), lambda 8 completes; psi 4 > lambda 3 is refused by the scenario's rules
    (spec/scenario-format.md 3.3), so that cell is invalid, with the reason."""
    swept = result(tmp_path)
    assert sweep.map_lines(swept) == [
        "mission-completes",
        "  lambda \\ psi  3  4",
        "             3  X  !",
        "             8  +  +",
        "(+ holds, ~ holds vacuously, X violated, ? unknown, - n/a, o no witness, ! invalid)",
    ]
    invalid = swept.cells[1].explored.invalid
    assert invalid.startswith("params.psi: expected an integer <= lambda (3)"), invalid
    assert sweep.exit_code(swept) == 1


def test_each_counterexample_replays_from_its_cell_scenario(tmp_path: Path) -> None:
    """spec/sweep.md section 4: a violated cell's scenario and counterexample go to --out,
    named by the cell's values; replay confirms the trace from the scenario it names."""
    written = sweep.write_counterexamples(result(tmp_path), tmp_path)
    assert [p.name for p in written] == [
        "two-robots-one-heavy.lambda=3,psi=3.yaml",
        "two-robots-one-heavy.lambda=3,psi=3.mission-completes.itf.json",
    ]
    report = replay_file(str(written[1]), None)
    assert report.problems == []
    assert report.scenario.robots[0].params.lam == 3


def test_the_output_is_the_same_whatever_jobs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """spec/sweep.md section 6: cells run on a process pool with --jobs, or on a Dask
    cluster with --dask (here a local one); the map, the lines and every file written are the
    same as in one process."""
    distributed = pytest.importorskip("distributed")
    monkeypatch.chdir(tmp_path)
    outs = {}
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        for name, where in (
            ("1", ("--jobs", "1")),
            ("2", ("--jobs", "2")),
            ("dask", ("--dask", cluster.scheduler_address)),
        ):
            args = ["sweep", str(HEAVY), "--param", "lambda=6:9", "--param", "psi=3:4"]
            code, out, _ = run(capsys, *args, *where, "--out", f"j{name}")
            files = {p.name: p.read_bytes() for p in sorted(Path(f"j{name}").iterdir())}
            outs[name] = (code, out.replace(f"j{name}", "DIR"), files)
    assert outs["1"] == outs["2"] == outs["dask"]
    assert outs["1"][0] == 1
    # lambda 6 and 7 fail at psi 3 and 4: each cell's scenario, and the traces of the two
    # default properties that fail (mission-completes, every-request-eventually-answered).
    assert len(outs["1"][2]) == 4 * 3


def test_more_than_two_params_make_one_grid_per_value_of_the_rest(tmp_path: Path) -> None:
    """spec/sweep.md section 3: a third parameter gives a grid per value, headed by it."""
    axes = sweep.parse_axes(["lambda=7:8", "psi=4:4", "help_interval=2:3"])
    swept = sweep.sweep(
        str(HEAVY),
        HEAVY.read_text(),
        load_scenario(HEAVY),
        axes,
        ["mission-completes"],
        Bounds(),
        1,
    )
    lines = sweep.map_lines(swept)
    assert lines[0] == "mission-completes, help_interval=2"
    assert lines[4] == "mission-completes, help_interval=3"
    assert lines[2:4] == lines[6:8] == ["             7  X", "             8  +"]


def test_the_plot_is_a_png_and_needs_one_or_two_params(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/sweep.md section 5: --plot writes the map as a PNG; three parameters are refused
    before anything runs."""
    png = tmp_path / "map.png"
    args = ["sweep", str(HEAVY), "--param", "lambda=7:8", "--out", str(tmp_path / "o")]
    code, _, _ = run(capsys, *args, "--plot", str(png))
    assert code == 1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run(capsys, *args, "--param", "psi=3:4", "--param", "tau=8:9", "--plot", "x.png")
    assert code == 2
    assert "--plot x.png: expected one or two --param, found 3" in err


def test_a_bound_makes_a_cell_unknown_and_the_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """spec/sweep.md section 3: a cell whose search hits a bound is `?` with its bound in the
    lines below the map, and the sweep exits 2 when nothing is violated."""
    args = ["sweep", str(HEAVY), "--param", "lambda=8:9", "--max-states", "10"]
    code, out, _ = run(capsys, *args, "--property", "mission-completes", "--out", str(tmp_path))
    assert code == 2
    assert "\n  lambda  8  9\n          ?  ?\n" in out
    assert "mission-completes unknown (max-states 10): no verdict short of the whole graph" in out
